#include "io/jpeg.hpp"

#include "core/error.hpp"

// jpeglib.h needs size_t and FILE declared first.
#include <csetjmp>
#include <cstdio>
#include <jpeglib.h>

#include <cstdlib>
#include <memory>

namespace amrvr::io {
namespace {

// libjpeg's error manager extended with a jump target and the first message. error_exit jumps
// back (never exit()); emit_message records the first warning (level -1: corrupt data).
struct ErrorManager {
  jpeg_error_mgr pub{};
  std::jmp_buf jump{};
  char message[JMSG_LENGTH_MAX] = {};
  bool warned = false;
  char warning[JMSG_LENGTH_MAX] = {};
};

extern "C" void error_exit_fn(j_common_ptr cinfo) {
  auto* err = reinterpret_cast<ErrorManager*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, err->message);
  std::longjmp(err->jump, 1);
}

extern "C" void emit_message_fn(j_common_ptr cinfo, int msg_level) {
  auto* err = reinterpret_cast<ErrorManager*>(cinfo->err);
  if (msg_level < 0 && !err->warned) {
    err->warned = true;
    (*cinfo->err->format_message)(cinfo, err->warning);
  }
}

void install(jpeg_error_mgr& pub) {
  jpeg_std_error(&pub);
  pub.error_exit = error_exit_fn;
  pub.emit_message = emit_message_fn;
}

// The state a longjmp may cross lives behind pointers (not in registers of the jumping frame), and
// every object with a destructor is created before setjmp, so the jump skips no destructor.
struct EncodeState {
  jpeg_compress_struct cinfo{};
  ErrorManager err;
  unsigned char* out = nullptr;
  unsigned long out_size = 0;
};

bool encode_into(EncodeState& s, int width, int height, int channels, const std::uint8_t* pixels,
                 int quality) {
  if (setjmp(s.err.jump) != 0) return false;
  jpeg_create_compress(&s.cinfo);
  jpeg_mem_dest(&s.cinfo, &s.out, &s.out_size);
  s.cinfo.image_width = static_cast<JDIMENSION>(width);
  s.cinfo.image_height = static_cast<JDIMENSION>(height);
  s.cinfo.input_components = channels;
  s.cinfo.in_color_space = channels == 4 ? JCS_EXT_RGBX : JCS_RGB;
  jpeg_set_defaults(&s.cinfo);
  jpeg_set_quality(&s.cinfo, quality, TRUE);
  if (quality >= 90)
    for (int c = 0; c < s.cinfo.num_components; ++c) {
      s.cinfo.comp_info[c].h_samp_factor = 1;
      s.cinfo.comp_info[c].v_samp_factor = 1;
    }
  s.cinfo.dct_method = JDCT_ISLOW;
  jpeg_start_compress(&s.cinfo, TRUE);
  const std::size_t stride = static_cast<std::size_t>(width) * static_cast<std::size_t>(channels);
  while (s.cinfo.next_scanline < s.cinfo.image_height) {
    // libjpeg's API takes non-const rows but only reads them.
    JSAMPROW row = const_cast<JSAMPROW>(pixels + s.cinfo.next_scanline * stride);
    jpeg_write_scanlines(&s.cinfo, &row, 1);
  }
  jpeg_finish_compress(&s.cinfo);
  return true;
}

struct DecodeState {
  jpeg_decompress_struct cinfo{};
  ErrorManager err;
  Rgba8Image* img = nullptr;
  std::string problem; // set before returning false without a libjpeg error
};

bool decode_into(DecodeState& s, std::string_view bytes, std::size_t max_pixels) {
  if (setjmp(s.err.jump) != 0) return false;
  jpeg_create_decompress(&s.cinfo);
  jpeg_mem_src(&s.cinfo, reinterpret_cast<const unsigned char*>(bytes.data()),
               static_cast<unsigned long>(bytes.size()));
  jpeg_read_header(&s.cinfo, TRUE);
  const std::size_t w = s.cinfo.image_width, h = s.cinfo.image_height;
  if (s.cinfo.progressive_mode) {
    s.problem = "progressive JPEG (only baseline is expected)";
    return false;
  }
  if (w == 0 || h == 0 || w * h > max_pixels) {
    s.problem = std::to_string(w) + "x" + std::to_string(h) + " pixels exceeds the limit of " +
                std::to_string(max_pixels);
    return false;
  }
  s.cinfo.out_color_space = JCS_EXT_RGBA;
  s.cinfo.dct_method = JDCT_ISLOW;
  jpeg_start_decompress(&s.cinfo);
  if (s.cinfo.output_components != 4 || s.cinfo.output_width != w || s.cinfo.output_height != h) {
    s.problem = "unexpected output layout";
    return false;
  }
  Rgba8Image& img = *s.img;
  img.width = static_cast<int>(w);
  img.height = static_cast<int>(h);
  img.rgba.assign(w * h * 4, 0);
  while (s.cinfo.output_scanline < s.cinfo.output_height) {
    JSAMPROW row = img.rgba.data() + static_cast<std::size_t>(s.cinfo.output_scanline) * w * 4;
    if (jpeg_read_scanlines(&s.cinfo, &row, 1) != 1) {
      s.problem = "truncated data";
      return false;
    }
  }
  jpeg_finish_decompress(&s.cinfo);
  return true;
}

} // namespace

std::string encode_jpeg(int width, int height, int channels, std::span<const std::uint8_t> pixels,
                        int quality) {
  AMRVR_ASSERT(width > 0 && height > 0 && (channels == 3 || channels == 4));
  AMRVR_ASSERT(quality >= 1 && quality <= 100);
  AMRVR_ASSERT(pixels.size() == static_cast<std::size_t>(width) * static_cast<std::size_t>(height) *
                                    static_cast<std::size_t>(channels));
  auto s = std::make_unique<EncodeState>();
  s->cinfo.err = &s->err.pub;
  install(s->err.pub);
  const bool ok = encode_into(*s, width, height, channels, pixels.data(), quality);
  std::string out;
  if (ok && s->out != nullptr) out.assign(reinterpret_cast<const char*>(s->out), s->out_size);
  jpeg_destroy_compress(&s->cinfo);
  std::free(s->out); // jpeg_mem_dest's buffer is malloc()ed
  if (!ok) throw std::runtime_error(std::string("JPEG encoding failed: ") + s->err.message);
  return out;
}

Rgba8Image decode_jpeg(std::string_view bytes, const std::string& origin, std::size_t max_pixels) {
  if (bytes.size() < 4)
    throw DataError(origin + ": not a JPEG image (" + std::to_string(bytes.size()) + " bytes)");
  Rgba8Image img;
  auto s = std::make_unique<DecodeState>();
  s->img = &img;
  s->cinfo.err = &s->err.pub;
  install(s->err.pub);
  const bool ok = decode_into(*s, bytes, max_pixels);
  jpeg_destroy_decompress(&s->cinfo);
  if (!ok)
    throw DataError(
        origin + ": bad JPEG: " + (s->problem.empty() ? std::string(s->err.message) : s->problem));
  if (s->err.warned) throw DataError(origin + ": corrupt JPEG: " + std::string(s->err.warning));
  return img;
}

} // namespace amrvr::io
