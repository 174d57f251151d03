// Bytes -> frames -> cluster::decode. Only ProtocolError may escape the decoder; anything else
// (another exception, a sanitizer report, a hang, an allocation beyond the limits) is a bug.
// Input layout: byte 0 = frame count (mod 8), then per frame a u16 little-endian length and that
// many bytes (clamped to what is left), so the fuzzer can reach every frame independently.
#include "cluster/partial_image.hpp"
#include "cluster/protocol.hpp"
#include "core/error.hpp"

#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  amrvr::cluster::Frames frames(data[0] % 8);
  std::size_t pos = 1;
  for (auto& f : frames) {
    std::size_t len = 0;
    if (pos + 2 <= size) {
      len = static_cast<std::size_t>(data[pos]) | (static_cast<std::size_t>(data[pos + 1]) << 8);
      pos += 2;
    } else {
      pos = size;
    }
    if (len > size - pos) len = size - pos;
    f.assign(reinterpret_cast<const char*>(data + pos), len);
    pos += len;
  }
  amrvr::cluster::Limits limits;
  limits.max_image_dim = 256; // keeps each run's allocation small without weakening the checks
  try {
    const auto m = amrvr::cluster::decode(frames, limits);
    // The encoding is canonical: what decodes must encode to the very same frames.
    AMRVR_ASSERT(amrvr::cluster::encode(m, limits) == frames);
    if (const auto* r = std::get_if<amrvr::cluster::Result>(&m)) {
      const auto img = amrvr::cluster::from_result(*r);
      AMRVR_ASSERT(img.rgba.size() == r->rect.area() * 4);
    }
  } catch (const amrvr::ProtocolError&) {
  }
  return 0;
}
