#pragma once
// PNG in memory (libpng): the remote viewer's lossless frames (the camera at rest), and the codec
// under image.hpp's write_png/read_png, which add only the file I/O.
#include "io/image.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace amrvr::io {

// `pixels` is width·height·channels bytes (3: RGB, 4: RGBA), row 0 at the top. zlib level 0..9:
// the remote server uses a fast level (frames are encoded once and sent once).
[[nodiscard]] std::string encode_png(int width, int height, int channels,
                                     std::span<const std::uint8_t> pixels,
                                     int compression_level = 6);

// Any PNG libpng understands, converted to 8-bit RGBA. DataError naming `origin` on bad data or
// on an image over `max_pixels` (checked from the header before allocating).
[[nodiscard]] Rgba8Image decode_png(std::string_view bytes, const std::string& origin,
                                    std::size_t max_pixels = std::size_t{1} << 26);

} // namespace amrvr::io
