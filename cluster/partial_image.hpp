#pragma once
// A node's partial image: premultiplied RGBA float32 covering a screen rectangle (the part of the
// screen its patches project to). Outside the rectangle the image is transparent black, which is
// what lets compositing crop every piece it sends.
#include "cluster/protocol.hpp"

#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace amrvr::cluster {

[[nodiscard]] Rect intersect(const Rect& a, const Rect& b);
// The smallest rectangle holding both; an empty rectangle does not count.
[[nodiscard]] Rect bounding(const Rect& a, const Rect& b);

struct PartialImage {
  Rect rect;
  std::vector<float> rgba; // rect.area() * 4, row-major, premultiplied

  [[nodiscard]] static PartialImage transparent(const Rect& r);
  // The pixel at screen (x, y); transparent outside the rectangle.
  [[nodiscard]] std::array<float, 4> at(int x, int y) const;
  [[nodiscard]] float* pixel(int x, int y); // x, y inside rect
  [[nodiscard]] const float* pixel(int x, int y) const;
};

// The part of `img` inside `r` (rect = intersect(img.rect, r)).
[[nodiscard]] PartialImage crop(const PartialImage& img, const Rect& r);
// Shrinks the rectangle to the pixels that are not all zero, so empty borders are never sent.
[[nodiscard]] PartialImage trim(const PartialImage& img);

// Wire conversion (little-endian; float16 rounds to nearest even).
[[nodiscard]] std::string pack_pixels(const PartialImage& img, PixelFormat f);
// Throws ProtocolError when the byte count does not match the rectangle.
[[nodiscard]] PartialImage unpack_pixels(const Rect& r, PixelFormat f, std::string_view bytes);
[[nodiscard]] Result to_result(std::uint64_t frame_id, std::uint32_t part, const PartialImage& img,
                               PixelFormat f);
[[nodiscard]] PartialImage from_result(const Result& r);

} // namespace amrvr::cluster
