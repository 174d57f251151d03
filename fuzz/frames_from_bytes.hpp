#pragma once
// The fuzz input layout of the two wire-codec fuzzers (fuzz_protocol, fuzz_remote_protocol):
// byte 0 = frame count (mod 8), then per frame a u16 little-endian length and that many bytes
// (clamped to what is left), so the fuzzer can reach every frame independently.
#include "cluster/protocol.hpp"

#include <cstddef>
#include <cstdint>

namespace amrvr::fuzz {

inline cluster::Frames frames_from_bytes(const std::uint8_t* data, std::size_t size) {
  cluster::Frames frames(size == 0 ? 0 : data[0] % 8);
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
  return frames;
}

} // namespace amrvr::fuzz
