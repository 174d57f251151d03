// Bytes -> frames -> cluster::remote::decode (the remote viewer codec). Only ProtocolError may
// escape the decoder; anything else (another exception, a sanitizer report, a hang, an allocation
// beyond the limits) is a bug. Same input layout as fuzz_protocol.cpp: byte 0 = frame count
// (mod 8), then per frame a u16 little-endian length and that many bytes (clamped to what is left).
#include "cluster/remote_protocol.hpp"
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
