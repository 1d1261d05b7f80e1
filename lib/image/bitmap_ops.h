// Pixel operations on bitmaps as colmap's image reader performs them
// (FreeImage, Debian's libfreeimage-dev, the library colmap 3.8 reads images
// with): grey conversion and resampling, so features extracted from the
// result match colmap's bit for bit.
#pragma once

#include <filesystem>

#include "image/bitmap.h"

namespace anchorloc {

// The bitmap in 8-bit grey: RGB by FreeImage_ConvertToGreyscale (Rec. 709
// luma, 0.2126 R + 0.7152 G + 0.0722 B); grey as it is. Throws
// anchorloc::Error for another channel count.
Bitmap ToGreyBitmap(const Bitmap& bitmap);

// Resamples an 8-bit grey or RGB bitmap to width x height (each at least 1)
// by FreeImage_Rescale's bilinear filter (widened by the reduction when
// shrinking), as colmap's Bitmap::Rescale. Throws anchorloc::Error for an
// empty bitmap or size.
Bitmap ResizeBilinear(const Bitmap& bitmap, int width, int height);

// Reads an image file of any format FreeImage knows (PNG, JPEG, TIFF, BMP,
// ...) in 8-bit grey, converted as colmap's reader converts it
// (FreeImage_ConvertToGreyscale). Throws anchorloc::Error naming the file if
// it cannot be read.
Bitmap ReadGreyImage(const std::filesystem::path& path);

}  // namespace anchorloc
