// Bytes -> frames -> cluster::remote::decode (the remote viewer codec). Only ProtocolError may
// escape the decoder; anything else (another exception, a sanitizer report, a hang, an allocation
// beyond the limits) is a bug. Input layout: frames_from_bytes.hpp, as for fuzz_protocol.cpp.
#include "cluster/remote_protocol.hpp"
#include "core/error.hpp"
#include "fuzz/frames_from_bytes.hpp"

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const amrvr::cluster::Frames frames = amrvr::fuzz::frames_from_bytes(data, size);
  amrvr::cluster::remote::Limits limits;
  limits.max_scene_bytes = 4096; // small limits keep each run cheap without weakening the checks
  limits.max_image_bytes = 4096;
  try {
    const auto m = amrvr::cluster::remote::decode(frames, limits);
    // The encoding is canonical: what decodes must encode to the very same frames.
    AMRVR_ASSERT(amrvr::cluster::remote::encode(m, limits) == frames);
  } catch (const amrvr::ProtocolError&) {
  }
  return 0;
}
