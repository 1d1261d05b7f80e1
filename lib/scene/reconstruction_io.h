// Reading and writing COLMAP 3.8 sparse model folders (binary and text).
#pragma once

#include <filesystem>

#include "scene/reconstruction.h"

namespace anchorloc {

// Reads a model folder holding cameras/images/points3D as .bin (preferred when
// both exist) or .txt. Extra files of newer COLMAP versions (rigs.bin,
// frames.bin, ...) are ignored with a warning. Throws anchorloc::Error naming
// the file, the record and the problem on malformed input.
Reconstruction ReadReconstruction(const std::filesystem::path& folder);

Reconstruction ReadReconstructionBinary(const std::filesystem::path& folder);
Reconstruction ReadReconstructionText(const std::filesystem::path& folder);

// Writes cameras.bin, images.bin, points3D.bin into an existing folder.
void WriteReconstructionBinary(const Reconstruction& reconstruction,
                               const std::filesystem::path& folder);

// Writes cameras.txt, images.txt, points3D.txt exactly as COLMAP 3.8 does.
void WriteReconstructionText(const Reconstruction& reconstruction,
                             const std::filesystem::path& folder);

}  // namespace anchorloc
