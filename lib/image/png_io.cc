#include "image/png_io.h"

#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <png.h>

#include "util/error.h"

namespace anchorloc {
namespace {

// libpng reports errors by longjmp; the message is kept here so the C++
// exception is thrown only after control is back in a frame without libpng.
struct PngErrorState {
  char message[256] = "unknown libpng error";
};

void OnPngError(png_structp png, png_const_charp message) {
  auto* state = static_cast<PngErrorState*>(png_get_error_ptr(png));
  std::snprintf(state->message, sizeof(state->message), "%s", message);
  png_longjmp(png, 1);
}

void OnPngWarning(png_structp, png_const_charp) {}

// Owns a FILE* so every exit path closes it.
class File {
 public:
  File(const std::filesystem::path& path, const char* mode)
      : file_(std::fopen(path.c_str(), mode)) {}
  ~File() {
    if (file_ != nullptr) std::fclose(file_);
  }
  File(const File&) = delete;
  File& operator=(const File&) = delete;
  FILE* get() const { return file_; }
  // Closes now and reports whether buffered data reached the disk.
  bool Close() {
    const bool ok = std::fclose(file_) == 0;
    file_ = nullptr;
    return ok;
  }

 private:
  FILE* file_;
};

// Runs the libpng write calls; returns false (with state.message set) on error.
bool WritePngStream(const Bitmap& bitmap, FILE* file, png_bytep* rows, PngErrorState* state) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, state, OnPngError, OnPngWarning);
  if (png == nullptr) return false;
  png_infop info = png_create_info_struct(png);
  if (info == nullptr) {
    png_destroy_write_struct(&png, nullptr);
    return false;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_init_io(png, file);
  png_set_compression_level(png, 6);
  png_set_IHDR(png, info, bitmap.width, bitmap.height, 8,
               bitmap.channels == 1 ? PNG_COLOR_TYPE_GRAY : PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  png_write_image(png, rows);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

// Runs the libpng read calls into `bitmap`; returns false on error.
bool ReadPngStream(FILE* file, Bitmap* bitmap, std::vector<png_bytep>* rows, PngErrorState* state) {
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, state, OnPngError, OnPngWarning);
  if (png == nullptr) return false;
  png_infop info = png_create_info_struct(png);
  if (info == nullptr) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    return false;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  png_init_io(png, file);
  png_read_info(png, info);
  const png_byte color_type = png_get_color_type(png, info);
  const png_byte bit_depth = png_get_bit_depth(png, info);
  if (color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (color_type == PNG_COLOR_TYPE_GRAY && bit_depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (bit_depth == 16) png_set_strip_16(png);
  png_set_tRNS_to_alpha(png);
  png_set_strip_alpha(png);
  png_read_update_info(png, info);
  const int channels = png_get_channels(png, info);
  if (channels != 1 && channels != 3) {
    std::snprintf(state->message, sizeof(state->message), "unsupported channel count %d", channels);
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  *bitmap = Bitmap(static_cast<int>(png_get_image_width(png, info)),
                   static_cast<int>(png_get_image_height(png, info)), channels);
  rows->resize(bitmap->height);
  for (int row = 0; row < bitmap->height; ++row) {
    (*rows)[row] = bitmap->data.data() + static_cast<size_t>(row) * bitmap->width * channels;
  }
  png_read_image(png, rows->data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return true;
}

}  // namespace

void WritePng(const Bitmap& bitmap, const std::filesystem::path& path) {
  if (bitmap.width <= 0 || bitmap.height <= 0 || (bitmap.channels != 1 && bitmap.channels != 3) ||
      bitmap.data.size() != static_cast<size_t>(bitmap.width) * bitmap.height * bitmap.channels) {
    ThrowError(path.string(), ": cannot write PNG of a malformed bitmap (", bitmap.width, "x",
               bitmap.height, "x", bitmap.channels, ", ", bitmap.data.size(), " bytes)");
  }
  std::vector<png_bytep> rows(bitmap.height);
  for (int row = 0; row < bitmap.height; ++row) {
    // libpng only reads through these pointers when writing.
    rows[row] = const_cast<png_bytep>(bitmap.data.data()) +
                static_cast<size_t>(row) * bitmap.width * bitmap.channels;
  }
  File file(path, "wb");
  if (file.get() == nullptr) {
    ThrowError(path.string(), ": cannot open for writing: ", std::strerror(errno));
  }
  PngErrorState state;
  if (!WritePngStream(bitmap, file.get(), rows.data(), &state)) {
    ThrowError(path.string(), ": PNG write failed: ", state.message);
  }
  if (!file.Close()) ThrowError(path.string(), ": write failed: ", std::strerror(errno));
}

Bitmap ReadPng(const std::filesystem::path& path) {
  File file(path, "rb");
  if (file.get() == nullptr) {
    ThrowError(path.string(), ": cannot open for reading: ", std::strerror(errno));
  }
  png_byte signature[8];
  if (std::fread(signature, 1, sizeof(signature), file.get()) != sizeof(signature) ||
      png_sig_cmp(signature, 0, sizeof(signature)) != 0) {
    ThrowError(path.string(), ": not a PNG file (bad signature)");
  }
  std::rewind(file.get());
  Bitmap bitmap;
  std::vector<png_bytep> rows;
  PngErrorState state;
  if (!ReadPngStream(file.get(), &bitmap, &rows, &state)) {
    ThrowError(path.string(), ": PNG read failed: ", state.message);
  }
  return bitmap;
}

}  // namespace anchorloc
