#include "cluster/partial_image.hpp"

#include "core/half.hpp"

#include <algorithm>
#include <bit>

namespace amrvr::cluster {

Rect intersect(const Rect& a, const Rect& b) {
  const std::int32_t x0 = std::max(a.x, b.x);
  const std::int32_t y0 = std::max(a.y, b.y);
  const std::int32_t x1 = std::min(a.x + a.w, b.x + b.w);
  const std::int32_t y1 = std::min(a.y + a.h, b.y + b.h);
  if (x1 <= x0 || y1 <= y0) return {x0, y0, 0, 0};
  return {x0, y0, x1 - x0, y1 - y0};
}

Rect bounding(const Rect& a, const Rect& b) {
  if (a.empty()) return b.empty() ? Rect{} : b;
  if (b.empty()) return a;
  const std::int32_t x0 = std::min(a.x, b.x);
  const std::int32_t y0 = std::min(a.y, b.y);
  const std::int32_t x1 = std::max(a.x + a.w, b.x + b.w);
  const std::int32_t y1 = std::max(a.y + a.h, b.y + b.h);
  return {x0, y0, x1 - x0, y1 - y0};
}

PartialImage PartialImage::transparent(const Rect& r) {
  PartialImage img;
  img.rect = r.empty() ? Rect{r.x, r.y, 0, 0} : r;
  img.rgba.assign(img.rect.area() * 4, 0.0f);
  return img;
}

float* PartialImage::pixel(int x, int y) {
  return rgba.data() + (static_cast<std::size_t>(y - rect.y) * static_cast<std::size_t>(rect.w) +
                        static_cast<std::size_t>(x - rect.x)) *
                           4;
}
const float* PartialImage::pixel(int x, int y) const {
  return const_cast<PartialImage*>(this)->pixel(x, y);
}

std::array<float, 4> PartialImage::at(int x, int y) const {
  if (rect.empty() || x < rect.x || y < rect.y || x >= rect.x + rect.w || y >= rect.y + rect.h)
    return {0, 0, 0, 0};
  const float* p = pixel(x, y);
  return {p[0], p[1], p[2], p[3]};
}

PartialImage crop(const PartialImage& img, const Rect& r) {
  PartialImage out = PartialImage::transparent(intersect(img.rect, r));
  for (int y = out.rect.y; y < out.rect.y + out.rect.h; ++y)
    std::copy_n(img.pixel(out.rect.x, y), static_cast<std::size_t>(out.rect.w) * 4,
                out.pixel(out.rect.x, y));
  return out;
}

PartialImage trim(const PartialImage& img) {
  int x0 = img.rect.x + img.rect.w, y0 = img.rect.y + img.rect.h, x1 = img.rect.x, y1 = img.rect.y;
  for (int y = img.rect.y; y < img.rect.y + img.rect.h; ++y)
    for (int x = img.rect.x; x < img.rect.x + img.rect.w; ++x) {
      const float* p = img.pixel(x, y);
      if (p[0] != 0 || p[1] != 0 || p[2] != 0 || p[3] != 0) {
        x0 = std::min(x0, x);
        y0 = std::min(y0, y);
        x1 = std::max(x1, x + 1);
        y1 = std::max(y1, y + 1);
      }
    }
  if (x1 <= x0) return PartialImage::transparent({img.rect.x, img.rect.y, 0, 0});
  return crop(img, {x0, y0, x1 - x0, y1 - y0});
}

std::string pack_pixels(const PartialImage& img, PixelFormat f) {
  std::string out;
  out.reserve(img.rgba.size() * (f == PixelFormat::Rgba16F ? 2 : 4));
  for (const float v : img.rgba) {
    if (f == PixelFormat::Rgba16F) {
      const std::uint16_t h = float_to_half(v);
      out.push_back(static_cast<char>(h & 0xffu));
      out.push_back(static_cast<char>(h >> 8));
    } else {
      const auto u = std::bit_cast<std::uint32_t>(v);
      for (int i = 0; i < 4; ++i)
        out.push_back(static_cast<char>((u >> (8 * i)) & 0xffu));
    }
  }
  return out;
}

PartialImage unpack_pixels(const Rect& r, PixelFormat f, std::string_view bytes) {
  const std::size_t expected = r.area() * bytes_per_pixel(f);
  if (bytes.size() != expected)
    throw ProtocolError("partial image " + std::to_string(r.w) + "x" + std::to_string(r.h) +
                        ": expected " + std::to_string(expected) + " pixel bytes, got " +
                        std::to_string(bytes.size()));
  PartialImage img = PartialImage::transparent(r);
  const auto byte = [&](std::size_t i) {
    return static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[i]));
  };
  for (std::size_t i = 0; i < img.rgba.size(); ++i) {
    if (f == PixelFormat::Rgba16F) {
      img.rgba[i] = half_to_float(static_cast<std::uint16_t>(byte(2 * i) | (byte(2 * i + 1) << 8)));
    } else {
      const std::uint32_t u =
          byte(4 * i) | (byte(4 * i + 1) << 8) | (byte(4 * i + 2) << 16) | (byte(4 * i + 3) << 24);
      img.rgba[i] = std::bit_cast<float>(u);
    }
  }
  return img;
}

Result to_result(std::uint64_t frame_id, std::uint32_t part, const PartialImage& img,
                 PixelFormat f) {
  Result r;
  r.frame_id = frame_id;
  r.part = part;
  r.rect = img.rect.empty() ? Rect{img.rect.x, img.rect.y, 0, 0} : img.rect;
  r.format = f;
  r.pixels = pack_pixels(img, f);
  return r;
}

PartialImage from_result(const Result& r) {
  return unpack_pixels(r.rect, r.format, r.pixels);
}

} // namespace amrvr::cluster
