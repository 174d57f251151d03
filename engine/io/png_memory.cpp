#include "io/png_memory.hpp"

#include "core/error.hpp"

#include <png.h>

#include <algorithm>
#include <cstring>
#include <memory>

namespace amrvr::io {
namespace {

// As in image.cpp: libpng's errors longjmp back (throwing through C frames is unsafe); the
// message is kept and thrown once libpng has been torn down.
struct PngError {
  std::string message;
};

void error_fn(png_structp png, png_const_charp msg) {
  auto* e = static_cast<PngError*>(png_get_error_ptr(png));
  if (e != nullptr) e->message = msg;
  png_longjmp(png, 1);
}
void warning_fn(png_structp, png_const_charp) {}

void write_fn(png_structp png, png_bytep data, png_size_t n) {
  static_cast<std::string*>(png_get_io_ptr(png))->append(reinterpret_cast<const char*>(data), n);
}
void flush_fn(png_structp) {}

struct Source {
  std::string_view bytes;
  std::size_t pos = 0;
};
void read_fn(png_structp png, png_bytep data, png_size_t n) {
  auto* s = static_cast<Source*>(png_get_io_ptr(png));
  if (n > s->bytes.size() - s->pos) png_error(png, "truncated data");
  std::memcpy(data, s->bytes.data() + s->pos, n);
  s->pos += n;
}

} // namespace

std::string encode_png(int width, int height, int channels, std::span<const std::uint8_t> pixels,
                       int compression_level) {
  AMRVR_ASSERT(width > 0 && height > 0 && (channels == 3 || channels == 4));
  AMRVR_ASSERT(compression_level >= 0 && compression_level <= 9);
  const std::size_t stride = static_cast<std::size_t>(width) * static_cast<std::size_t>(channels);
  AMRVR_ASSERT(pixels.size() == stride * static_cast<std::size_t>(height));
  PngError err;
  std::string out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &err, error_fn, warning_fn);
  if (png == nullptr) throw std::runtime_error("PNG encoding: libpng could not start");
  png_infop info = png_create_info_struct(png);
  std::vector<png_bytep> rows(static_cast<std::size_t>(height));
  for (int j = 0; j < height; ++j)
    rows[static_cast<std::size_t>(j)] =
        const_cast<png_bytep>(pixels.data() + static_cast<std::size_t>(j) * stride);
  volatile bool ok = false; // read after a possible longjmp
  if (info != nullptr && setjmp(png_jmpbuf(png)) == 0) {
    png_set_write_fn(png, &out, write_fn, flush_fn);
    png_set_compression_level(png, compression_level);
    png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8,
                 channels == 4 ? PNG_COLOR_TYPE_RGBA : PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    png_write_image(png, rows.data());
    png_write_end(png, nullptr);
    ok = true;
  }
  png_destroy_write_struct(&png, info != nullptr ? &info : nullptr);
  if (!ok) throw std::runtime_error("PNG encoding failed: " + err.message);
  return out;
}

Rgba8Image decode_png(std::string_view bytes, const std::string& origin, std::size_t max_pixels) {
  if (bytes.size() < 8 || png_sig_cmp(reinterpret_cast<png_const_bytep>(bytes.data()), 0, 8) != 0)
    throw DataError(origin + ": not a PNG image (bad signature)");
  PngError err;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &err, error_fn, warning_fn);
  if (png == nullptr) throw std::runtime_error(origin + ": libpng could not start");
  png_infop info = png_create_info_struct(png);
  Rgba8Image img;
  Source src{bytes, 8};
  std::vector<png_bytep> rows; // outside the setjmp scope: a longjmp must not skip destructors
  volatile bool ok = false;
  if (info != nullptr && setjmp(png_jmpbuf(png)) == 0) {
    png_set_read_fn(png, &src, read_fn);
    png_set_sig_bytes(png, 8);
    // Bound the header's dimensions before libpng allocates anything for rows.
    png_set_user_limits(png, 65536, 65536);
    png_read_info(png, info);
    const png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
    const int bit_depth = png_get_bit_depth(png, info);
    const int color = png_get_color_type(png, info);
    if (bit_depth == 16) png_set_strip_16(png);
    if (color == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
    if (color == PNG_COLOR_TYPE_GRAY && bit_depth < 8) png_set_expand_gray_1_2_4_to_8(png);
    if (png_get_valid(png, info, PNG_INFO_tRNS) != 0) png_set_tRNS_to_alpha(png);
    if (color == PNG_COLOR_TYPE_GRAY || color == PNG_COLOR_TYPE_GRAY_ALPHA)
      png_set_gray_to_rgb(png);
    if (color == PNG_COLOR_TYPE_RGB || color == PNG_COLOR_TYPE_GRAY ||
        color == PNG_COLOR_TYPE_PALETTE)
      png_set_filler(png, 0xff, PNG_FILLER_AFTER);
    if (png_get_interlace_type(png, info) != PNG_INTERLACE_NONE)
      (void)png_set_interlace_handling(png);
    png_read_update_info(png, info);
    if (w == 0 || h == 0 || std::size_t{w} * h > max_pixels) {
      err.message = std::to_string(w) + "x" + std::to_string(h) + " pixels exceeds the limit of " +
                    std::to_string(max_pixels);
    } else if (png_get_rowbytes(png, info) != std::size_t{w} * 4) {
      err.message = "unsupported pixel layout";
    } else {
      img.width = static_cast<int>(w);
      img.height = static_cast<int>(h);
      img.rgba.resize(std::size_t{w} * h * 4);
      rows.resize(h);
      for (png_uint_32 j = 0; j < h; ++j)
        rows[j] = img.rgba.data() + static_cast<std::size_t>(j) * w * 4;
      png_read_image(png, rows.data());
      png_read_end(png, nullptr);
      ok = true;
    }
  }
  png_destroy_read_struct(&png, info != nullptr ? &info : nullptr, nullptr);
  if (!ok) throw DataError(origin + ": bad PNG: " + err.message);
  return img;
}

} // namespace amrvr::io
