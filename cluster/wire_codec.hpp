#pragma once
// What the wire codecs (protocol.cpp, remote_protocol.cpp) share: explicit little-endian
// (de)serialisation, byte by byte, so host order and struct padding never reach the wire (the
// Reader reads a buffer whose size the caller has already checked; AMRVR_ASSERT guards that
// promise), the id/version/command envelope and the size checks with their messages.
#include "cluster/protocol.hpp" // Frames, ProtocolError, VersionMismatch
#include "core/error.hpp"

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace amrvr::cluster::wire {

class Writer {
public:
  void u8(std::uint8_t v) { out_.push_back(static_cast<char>(v)); }
  void u16(std::uint16_t v) { put(v, 2); }
  void u32(std::uint32_t v) { put(v, 4); }
  void i32(std::int32_t v) { put(static_cast<std::uint32_t>(v), 4); }
  void u64(std::uint64_t v) { put(v, 8); }
  void bytes(std::string_view s) { out_.append(s); }
  std::string take() { return std::move(out_); }

private:
  void put(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i)
      out_.push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
  }
  std::string out_;
};

class Reader {
public:
  explicit Reader(std::string_view s) : s_(s) {}
  std::uint8_t u8() { return static_cast<std::uint8_t>(get(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(get(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(get(4)); }
  std::int32_t i32() { return static_cast<std::int32_t>(static_cast<std::uint32_t>(get(4))); }
  std::uint64_t u64() { return get(8); }
  std::string_view bytes(std::size_t n) {
    AMRVR_ASSERT(n <= s_.size() - pos_);
    const auto r = s_.substr(pos_, n);
    pos_ += n;
    return r;
  }

private:
  std::uint64_t get(int n) {
    AMRVR_ASSERT(static_cast<std::size_t>(n) <= s_.size() - pos_);
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i)
      v |= static_cast<std::uint64_t>(
               static_cast<unsigned char>(s_[pos_ + static_cast<std::size_t>(i)]))
           << (8 * i);
    pos_ += static_cast<std::size_t>(n);
    return v;
  }
  std::string_view s_;
  std::size_t pos_ = 0;
};

// The checks both codecs make. `prefix` says what failed to decode ("malformed message: ").
[[noreturn]] inline void fail(std::string_view prefix, std::string_view what) {
  throw ProtocolError(std::string(prefix) + std::string(what));
}

inline void expect_size(std::string_view prefix, std::string_view frame, std::size_t actual,
                        std::uint64_t expected) {
  if (actual != expected)
    fail(prefix, std::string(frame) + ": expected " + std::to_string(expected) + " bytes, got " +
                     std::to_string(actual));
}

// Frame names in messages; `to_string(c)` is the codec's own (found by ADL).
template <class Command> std::string header_name(Command c) {
  return "frame 2 (" + std::string(to_string(c)) + " header)";
}
template <class Command> std::string body_name(Command c) {
  return "frame 3 (" + std::string(to_string(c)) + " body)";
}

// Frame 0: the protocol id and its u16 version.
inline std::string id_frame(std::string_view protocol_id, std::uint16_t version) {
  Writer w;
  w.bytes(protocol_id);
  w.u16(version);
  return w.take();
}

// Frames 0 and 1 of a 4-frame message: the id first (a stranger's traffic is "not our protocol",
// not a version clash), then the version (VersionMismatch), then one command byte in
// [first, last], which is returned.
inline std::uint8_t decode_envelope(std::string_view prefix, const Frames& frames,
                                    std::string_view protocol_id, std::uint16_t version,
                                    std::uint8_t first, std::uint8_t last) {
  if (frames.size() != 4)
    fail(prefix,
         "expected 4 frames (id, command, header, body), got " + std::to_string(frames.size()));
  const std::string_view id = frames[0];
  const std::size_t id_bytes = protocol_id.size() + 2;
  if (id.size() != id_bytes || id.substr(0, protocol_id.size()) != protocol_id)
    fail(prefix, "frame 0 (protocol id): expected \"" + std::string(protocol_id) +
                     "\" + u16 version (" + std::to_string(id_bytes) + " bytes), got " +
                     std::to_string(id.size()) + " bytes" +
                     (id.size() >= protocol_id.size() ? " with another id" : ""));
  const std::uint16_t got = Reader(id.substr(protocol_id.size())).u16();
  if (got != version) throw VersionMismatch(got, version);
  expect_size(prefix, "frame 1 (command)", frames[1].size(), 1);
  const auto raw = static_cast<std::uint8_t>(frames[1][0]);
  if (raw < first || raw > last)
    fail(prefix, "frame 1 (command): unknown command " + std::to_string(raw) + ", expected " +
                     std::to_string(first) + ".." + std::to_string(last));
  return raw;
}

} // namespace amrvr::cluster::wire
