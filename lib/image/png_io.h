// PNG reading and writing with libpng.
#pragma once

#include <filesystem>

#include "image/bitmap.h"

namespace anchorloc {

// Writes an 8-bit grey or RGB PNG. Output is a pure function of the pixels
// (no time stamp, fixed compression settings), so equal bitmaps give
// byte-identical files. Throws anchorloc::Error naming the file on failure.
void WritePng(const Bitmap& bitmap, const std::filesystem::path& path);

// Reads a PNG as 8-bit grey (grey and grey+alpha files) or RGB (colour files);
// alpha is dropped and 16-bit samples are reduced. Throws naming the file.
Bitmap ReadPng(const std::filesystem::path& path);

}  // namespace anchorloc
