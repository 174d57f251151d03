#pragma once
// JPEG in memory (libjpeg-turbo through its libjpeg 6b API, jpeglib.h), for the remote viewer's
// frames while the camera moves (the paper's §4: lossy while moving, lossless at rest).
//
// libjpeg reports errors by calling error_exit(), which by default calls exit(). Here it longjmps
// back into the encode/decode function, which cleans up and throws; corrupt or truncated data
// (what libjpeg only *warns* about and would decode as grey) is an error too, since a frame off
// the network that is not exactly what the server encoded must not be shown as if it were.
#include "io/image.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace amrvr::io {

// `pixels` is width·height·channels bytes, row 0 at the top; channels 3 (RGB) or 4 (RGBA: the
// alpha byte is ignored, JPEG has none). quality 1..100. Baseline (not progressive); chroma
// subsampled 4:2:0 below quality 90, full 4:4:4 from 90 on (thin grid lines keep their colour).
// A bad size or quality is the caller's bug (AMRVR_ASSERT); libjpeg failing is a runtime_error.
[[nodiscard]] std::string encode_jpeg(int width, int height, int channels,
                                      std::span<const std::uint8_t> pixels, int quality);

// Decodes baseline JPEG to RGBA8 (alpha 255). DataError naming `origin` for anything libjpeg
// rejects or warns about, for progressive/multi-scan files (never sent by encode_jpeg, and the
// classic way to make a decoder spend unbounded time), and for images over `max_pixels` (checked
// from the header, before any pixel is allocated).
[[nodiscard]] Rgba8Image decode_jpeg(std::string_view bytes, const std::string& origin,
                                     std::size_t max_pixels = std::size_t{1} << 26);

} // namespace amrvr::io
