#include "image/bitmap_ops.h"

#include <cstring>
#include <memory>

#include <FreeImage.h>

#include "util/error.h"

namespace anchorloc {
namespace {

using FreeImagePtr = std::unique_ptr<FIBITMAP, decltype(&FreeImage_Unload)>;

// The bitmap as a FreeImage bitmap (8-bit grey or 24-bit colour; FreeImage's
// rows run bottom-up and its colour bytes in FI_RGBA_* order).
FreeImagePtr ToFreeImage(const Bitmap& bitmap) {
  if (bitmap.channels != 1 && bitmap.channels != 3) {
    ThrowError("bitmap with ", bitmap.channels, " channels; 1 or 3 expected");
  }
  FreeImagePtr image(FreeImage_Allocate(bitmap.width, bitmap.height, 8 * bitmap.channels),
                     &FreeImage_Unload);
  if (!image)
    ThrowError("FreeImage cannot allocate a ", bitmap.width, " x ", bitmap.height, " bitmap");
  if (bitmap.channels == 1) {
    RGBQUAD* palette = FreeImage_GetPalette(image.get());  // a grey ramp
    for (int i = 0; i < 256; ++i) {
      palette[i].rgbRed = palette[i].rgbGreen = palette[i].rgbBlue = static_cast<BYTE>(i);
    }
  }
  for (int r = 0; r < bitmap.height; ++r) {
    BYTE* line = FreeImage_GetScanLine(image.get(), bitmap.height - 1 - r);
    for (int c = 0; c < bitmap.width; ++c) {
      if (bitmap.channels == 1) {
        line[c] = bitmap.At(c, r);
      } else {
        line[3 * c + FI_RGBA_RED] = bitmap.At(c, r, 0);
        line[3 * c + FI_RGBA_GREEN] = bitmap.At(c, r, 1);
        line[3 * c + FI_RGBA_BLUE] = bitmap.At(c, r, 2);
      }
    }
  }
  return image;
}

// A FreeImage bitmap of 8 or 24 bits per pixel as a Bitmap.
Bitmap FromFreeImage(FIBITMAP* image) {
  const int bits = static_cast<int>(FreeImage_GetBPP(image));
  if (bits != 8 && bits != 24) ThrowError("FreeImage returned ", bits, " bits per pixel");
  Bitmap bitmap(static_cast<int>(FreeImage_GetWidth(image)),
                static_cast<int>(FreeImage_GetHeight(image)), bits / 8);
  for (int r = 0; r < bitmap.height; ++r) {
    const BYTE* line = FreeImage_GetScanLine(image, bitmap.height - 1 - r);
    for (int c = 0; c < bitmap.width; ++c) {
      if (bitmap.channels == 1) {
        bitmap.At(c, r) = line[c];
      } else {
        bitmap.At(c, r, 0) = line[3 * c + FI_RGBA_RED];
        bitmap.At(c, r, 1) = line[3 * c + FI_RGBA_GREEN];
        bitmap.At(c, r, 2) = line[3 * c + FI_RGBA_BLUE];
      }
    }
  }
  return bitmap;
}

}  // namespace

Bitmap ToGreyBitmap(const Bitmap& bitmap) {
  if (bitmap.channels == 1) return bitmap;
  if (bitmap.channels != 3) {
    ThrowError("ToGreyBitmap: ", bitmap.channels, " channels; 1 or 3 expected");
  }
  const FreeImagePtr grey(FreeImage_ConvertToGreyscale(ToFreeImage(bitmap).get()),
                          &FreeImage_Unload);
  if (!grey) ThrowError("ToGreyBitmap: FreeImage could not convert the bitmap");
  return FromFreeImage(grey.get());
}

Bitmap ResizeBilinear(const Bitmap& bitmap, int width, int height) {
  if (bitmap.width < 1 || bitmap.height < 1 || width < 1 || height < 1) {
    ThrowError("ResizeBilinear: ", bitmap.width, " x ", bitmap.height, " to ", width, " x ", height,
               ": sizes must be positive");
  }
  const FreeImagePtr resized(
      FreeImage_Rescale(ToFreeImage(bitmap).get(), width, height, FILTER_BILINEAR),
      &FreeImage_Unload);
  if (!resized) ThrowError("ResizeBilinear: FreeImage could not resample the bitmap");
  return FromFreeImage(resized.get());
}

Bitmap ReadGreyImage(const std::filesystem::path& path) {
  const std::string name = path.string();
  FREE_IMAGE_FORMAT format = FreeImage_GetFileType(name.c_str(), 0);
  if (format == FIF_UNKNOWN) format = FreeImage_GetFIFFromFilename(name.c_str());
  if (format == FIF_UNKNOWN || !FreeImage_FIFSupportsReading(format)) {
    ThrowError(name, ": not an image file FreeImage can read");
  }
  const FreeImagePtr image(FreeImage_Load(format, name.c_str(), 0), &FreeImage_Unload);
  if (!image) ThrowError(name, ": cannot read the image");
  const bool grey =
      FreeImage_GetBPP(image.get()) == 8 && FreeImage_GetColorType(image.get()) == FIC_MINISBLACK;
  if (grey) return FromFreeImage(image.get());
  const FreeImagePtr converted(FreeImage_ConvertToGreyscale(image.get()), &FreeImage_Unload);
  if (!converted || FreeImage_GetBPP(converted.get()) != 8) {
    ThrowError(name, ": cannot convert the image to 8-bit grey");
  }
  return FromFreeImage(converted.get());
}

}  // namespace anchorloc
