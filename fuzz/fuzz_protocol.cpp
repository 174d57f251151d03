// Bytes -> frames -> cluster::decode. Only ProtocolError may escape the decoder; anything else
// (another exception, a sanitizer report, a hang, an allocation beyond the limits) is a bug.
// Input layout: frames_from_bytes.hpp.
#include "cluster/partial_image.hpp"
#include "cluster/protocol.hpp"
#include "core/error.hpp"
#include "fuzz/frames_from_bytes.hpp"

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const amrvr::cluster::Frames frames = amrvr::fuzz::frames_from_bytes(data, size);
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
