// Reading and writing COLMAP 3.8 sparse model folders (binary and text).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "scene/reconstruction.h"
#include "util/binary_io.h"

namespace anchorloc {

// Reads a model folder holding cameras/images/points3D as .bin (preferred when
// both exist) or .txt. Extra files of newer COLMAP versions (rigs.bin,
// frames.bin, ...) are ignored with a warning. Throws anchorloc::Error naming
// the file, the record and the problem on malformed input.
Reconstruction ReadReconstruction(const std::filesystem::path& folder);

// The files of a model folder ReadReconstruction warns about, by name: all
// but the model's three (with `extension`, ".bin" or ".txt"), colmap's
// project.ini and what our commands write beside a model (anchor_log.csv,
// anchors.txt, registration_log.csv, trajectory.txt, matches.txt, state.txt).
std::vector<std::string> UnknownModelFolderFiles(const std::filesystem::path& folder,
                                                 const std::string& extension);

// Read cameras/images/points3D.{bin,txt} of a folder; throw as above. Both
// check the model with Reconstruction::CheckConsistency after reading.
Reconstruction ReadReconstructionBinary(const std::filesystem::path& folder);
Reconstruction ReadReconstructionText(const std::filesystem::path& folder);

// Writes cameras.bin, images.bin, points3D.bin into an existing folder.
void WriteReconstructionBinary(const Reconstruction& reconstruction,
                               const std::filesystem::path& folder);

// Writes cameras.txt, images.txt, points3D.txt exactly as COLMAP 3.8 does.
void WriteReconstructionText(const Reconstruction& reconstruction,
                             const std::filesystem::path& folder);

namespace internal {

// ReadReconstructionBinary on bytes already in memory; each reader's name()
// stands for its file in error messages (lets tests corrupt bytes cheaply).
Reconstruction ReadReconstructionBinary(BinaryReader* cameras, BinaryReader* images,
                                        BinaryReader* points3D);

// Largest deviation of a quaternion's norm from 1 that the readers accept.
constexpr double kMaxQuaternionNormError = 1e-6;

// What is wrong with a camera read from a file (parameter count, non-finite
// parameters), or an empty string if nothing is.
std::string CameraProblem(const Camera& camera);

// What is wrong with a quaternion read from a file (non-finite, or norm off
// by more than kMaxQuaternionNormError), or an empty string.
std::string QuaternionProblem(const Eigen::Quaterniond& rotation);

// The quaternion as COLMAP writes it, (w, x, y, z) and normalized; one that
// is already unit to rounding (|norm - 1| <= 4 eps) is returned unchanged.
Eigen::Vector4d QvecForWriting(const Eigen::Quaterniond& rotation);

// Observations counted over images, as COLMAP's file headers count them.
size_t NumObservationsOfImages(const Reconstruction& reconstruction);

}  // namespace internal
}  // namespace anchorloc
