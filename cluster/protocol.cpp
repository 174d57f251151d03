#include "cluster/protocol.hpp"

#include <algorithm>
#include <array>
#include <limits>

namespace amrvr::cluster {
namespace {

// Explicit little-endian (de)serialisation: byte by byte, so host order and struct padding never
// reach the wire.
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

// Reads a buffer whose size the caller has already checked; AMRVR_ASSERT guards that promise.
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

constexpr std::size_t kIdFrameBytes = kProtocolId.size() + 2;
constexpr std::size_t kHelloHeader = 8;
constexpr std::size_t kWorkHeader = 20;
constexpr std::size_t kResultHeader = 40;
constexpr std::size_t kErrorHeader = 16;

[[noreturn]] void fail(std::string_view what) {
  throw ProtocolError("malformed message: " + std::string(what));
}

std::string header_name(Command c) {
  return "frame 2 (" + std::string(to_string(c)) + " header)";
}
std::string body_name(Command c) {
  return "frame 3 (" + std::string(to_string(c)) + " body)";
}

void expect_size(std::string_view frame, std::size_t actual, std::uint64_t expected) {
  if (actual != expected)
    fail(std::string(frame) + ": expected " + std::to_string(expected) + " bytes, got " +
         std::to_string(actual));
}

void expect_at_most(const std::string& field, std::uint64_t actual, std::uint64_t limit) {
  if (actual > limit)
    fail(field + " = " + std::to_string(actual) + " exceeds the limit " + std::to_string(limit));
}

std::string_view clip(std::string_view s, std::uint32_t limit) {
  return s.substr(0, std::min<std::size_t>(s.size(), limit));
}

} // namespace

std::string_view to_string(Command c) {
  switch (c) {
  case Command::Hello:
    return "HELLO";
  case Command::Heartbeat:
    return "HEARTBEAT";
  case Command::Work:
    return "WORK";
  case Command::Result:
    return "RESULT";
  case Command::Error:
    return "ERROR";
  case Command::Bye:
    return "BYE";
  }
  return "UNKNOWN";
}

std::size_t bytes_per_pixel(PixelFormat f) {
  switch (f) {
  case PixelFormat::Rgba16F:
    return 8;
  case PixelFormat::Rgba32F:
    return 16;
  }
  AMRVR_ASSERT_MSG(false, "unknown PixelFormat");
  return 0;
}

Command command_of(const Message& m) {
  return std::visit(
      [](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, Hello>)
          return Command::Hello;
        else if constexpr (std::is_same_v<T, Heartbeat>)
          return Command::Heartbeat;
        else if constexpr (std::is_same_v<T, Work>)
          return Command::Work;
        else if constexpr (std::is_same_v<T, Result>)
          return Command::Result;
        else if constexpr (std::is_same_v<T, Error>)
          return Command::Error;
        else
          return Command::Bye;
      },
      m);
}

VersionMismatch::VersionMismatch(std::uint16_t received, std::uint16_t expected)
    : ProtocolError("protocol version " + std::to_string(received) + ", expected " +
                    std::to_string(expected)),
      received_(received), expected_(expected) {}

Frames encode(const Message& m, const Limits& limits) {
  Writer id;
  id.bytes(kProtocolId);
  id.u16(kProtocolVersion);
  const Command cmd = command_of(m);
  Writer header;
  Writer body;
  std::visit(
      [&](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, Hello>) {
          const auto name = clip(v.name, limits.max_text_bytes);
          header.u32(v.device);
          header.u32(static_cast<std::uint32_t>(name.size()));
          body.bytes(name);
        } else if constexpr (std::is_same_v<T, Work>) {
          AMRVR_ASSERT(v.patches.size() <= limits.max_patches);
          AMRVR_ASSERT(v.settings.size() <= limits.max_blob_bytes);
          header.u64(v.frame_id);
          header.u32(static_cast<std::uint32_t>(v.patches.size()));
          header.u32(static_cast<std::uint32_t>(v.settings.size()));
          header.u32(v.part);
          for (const auto p : v.patches)
            body.u32(p);
          body.bytes(v.settings);
        } else if constexpr (std::is_same_v<T, Result>) {
          AMRVR_ASSERT(v.rect.w >= 0 && v.rect.h >= 0);
          AMRVR_ASSERT(static_cast<std::uint32_t>(v.rect.w) <= limits.max_image_dim &&
                       static_cast<std::uint32_t>(v.rect.h) <= limits.max_image_dim);
          AMRVR_ASSERT(v.pixels.size() == v.rect.area() * bytes_per_pixel(v.format));
          header.u64(v.frame_id);
          header.i32(v.rect.x);
          header.i32(v.rect.y);
          header.u32(static_cast<std::uint32_t>(v.rect.w));
          header.u32(static_cast<std::uint32_t>(v.rect.h));
          header.u8(static_cast<std::uint8_t>(v.format));
          header.u8(0);
          header.u8(0);
          header.u8(0);
          header.u64(v.pixels.size());
          header.u32(v.part);
          body.bytes(v.pixels);
        } else if constexpr (std::is_same_v<T, Error>) {
          const auto text = clip(v.message, limits.max_text_bytes);
          header.u8(static_cast<std::uint8_t>(v.code));
          header.u8(0);
          header.u8(0);
          header.u8(0);
          header.u32(static_cast<std::uint32_t>(text.size()));
          header.u64(v.frame_id);
          body.bytes(text);
        }
        // HEARTBEAT and BYE: empty header and body.
      },
      m);
  Writer c;
  c.u8(static_cast<std::uint8_t>(cmd));
  return {id.take(), c.take(), header.take(), body.take()};
}

Message decode(const Frames& frames, const Limits& limits) {
  if (frames.size() != 4)
    fail("expected 4 frames (id, command, header, body), got " + std::to_string(frames.size()));

  // Frame 0: the id first, so a stranger's traffic is "not our protocol", not a version clash.
  const std::string_view id = frames[0];
  if (id.size() != kIdFrameBytes || id.substr(0, kProtocolId.size()) != kProtocolId)
    fail("frame 0 (protocol id): expected \"AMRVR\" + u16 version (" +
         std::to_string(kIdFrameBytes) + " bytes), got " + std::to_string(id.size()) + " bytes" +
         (id.size() >= kProtocolId.size() ? " with another id" : ""));
  const std::uint16_t version = Reader(id.substr(kProtocolId.size())).u16();
  if (version != kProtocolVersion) throw VersionMismatch(version, kProtocolVersion);

  expect_size("frame 1 (command)", frames[1].size(), 1);
  const auto raw = static_cast<std::uint8_t>(frames[1][0]);
  if (raw < static_cast<std::uint8_t>(Command::Hello) ||
      raw > static_cast<std::uint8_t>(Command::Bye))
    fail("frame 1 (command): unknown command " + std::to_string(raw) + ", expected 1..6");
  const auto cmd = static_cast<Command>(raw);
  const std::string_view hdr = frames[2];
  const std::string_view body = frames[3];
  Reader h(hdr);

  switch (cmd) {
  case Command::Hello: {
    expect_size(header_name(cmd), hdr.size(), kHelloHeader);
    Hello m;
    m.device = h.u32();
    const std::uint32_t name_bytes = h.u32();
    expect_at_most(header_name(cmd) + " name_bytes", name_bytes, limits.max_text_bytes);
    expect_size(body_name(cmd), body.size(), name_bytes);
    m.name = std::string(body);
    return m;
  }
  case Command::Heartbeat:
  case Command::Bye:
    expect_size(header_name(cmd), hdr.size(), 0);
    expect_size(body_name(cmd), body.size(), 0);
    if (cmd == Command::Bye) return Bye{};
    return Heartbeat{};
  case Command::Work: {
    expect_size(header_name(cmd), hdr.size(), kWorkHeader);
    Work m;
    m.frame_id = h.u64();
    const std::uint32_t patch_count = h.u32();
    const std::uint32_t settings_bytes = h.u32();
    m.part = h.u32();
    expect_at_most(header_name(cmd) + " patch_count", patch_count, limits.max_patches);
    expect_at_most(header_name(cmd) + " settings_bytes", settings_bytes, limits.max_blob_bytes);
    // Both are 32-bit, so this sum cannot overflow 64 bits.
    expect_size(body_name(cmd), body.size(), std::uint64_t{4} * patch_count + settings_bytes);
    Reader b(body);
    m.patches.resize(patch_count);
    for (auto& p : m.patches)
      p = b.u32();
    m.settings = std::string(b.bytes(settings_bytes));
    return m;
  }
  case Command::Result: {
    expect_size(header_name(cmd), hdr.size(), kResultHeader);
    Result m;
    m.frame_id = h.u64();
    m.rect.x = h.i32();
    m.rect.y = h.i32();
    const std::uint32_t w = h.u32();
    const std::uint32_t hh = h.u32();
    const std::uint8_t format = h.u8();
    const std::uint8_t r0 = h.u8();
    const std::uint8_t r1 = h.u8();
    const std::uint8_t r2 = h.u8();
    const std::uint64_t pixel_bytes = h.u64();
    m.part = h.u32();
    expect_at_most(header_name(cmd) + " width", w, limits.max_image_dim);
    expect_at_most(header_name(cmd) + " height", hh, limits.max_image_dim);
    if (format != static_cast<std::uint8_t>(PixelFormat::Rgba16F) &&
        format != static_cast<std::uint8_t>(PixelFormat::Rgba32F))
      fail(header_name(cmd) + " format: unknown pixel format " + std::to_string(format) +
           ", expected 1 (RGBA16F) or 2 (RGBA32F)");
    if (r0 != 0 || r1 != 0 || r2 != 0) fail(header_name(cmd) + " reserved bytes: expected 0");
    m.format = static_cast<PixelFormat>(format);
    // A rectangle reaching past the int32 range is meaningless on any screen.
    const std::int64_t x_end = std::int64_t{m.rect.x} + w;
    const std::int64_t y_end = std::int64_t{m.rect.y} + hh;
    if (x_end > std::numeric_limits<std::int32_t>::max() ||
        y_end > std::numeric_limits<std::int32_t>::max())
      fail(header_name(cmd) + " rect: x + width or y + height overflows int32");
    m.rect.w = static_cast<std::int32_t>(w);
    m.rect.h = static_cast<std::int32_t>(hh);
    const std::uint64_t expected_pixels =
        std::uint64_t{w} * hh * bytes_per_pixel(m.format); // <= 2^28 * 16: no overflow
    if (pixel_bytes != expected_pixels)
      fail(header_name(cmd) + " pixel_bytes: expected " + std::to_string(expected_pixels) + " (" +
           std::to_string(w) + "x" + std::to_string(hh) + " pixels), got " +
           std::to_string(pixel_bytes));
    expect_size(body_name(cmd), body.size(), pixel_bytes);
    m.pixels = std::string(body);
    return m;
  }
  case Command::Error: {
    expect_size(header_name(cmd), hdr.size(), kErrorHeader);
    Error m;
    const std::uint8_t code = h.u8();
    const std::uint8_t r0 = h.u8();
    const std::uint8_t r1 = h.u8();
    const std::uint8_t r2 = h.u8();
    const std::uint32_t message_bytes = h.u32();
    m.frame_id = h.u64();
    if (code < static_cast<std::uint8_t>(ErrorCode::Malformed) ||
        code > static_cast<std::uint8_t>(ErrorCode::Internal))
      fail(header_name(cmd) + " code: unknown error code " + std::to_string(code) +
           ", expected 1..5");
    if (r0 != 0 || r1 != 0 || r2 != 0) fail(header_name(cmd) + " reserved bytes: expected 0");
    m.code = static_cast<ErrorCode>(code);
    expect_at_most(header_name(cmd) + " message_bytes", message_bytes, limits.max_text_bytes);
    expect_size(body_name(cmd), body.size(), message_bytes);
    m.message = std::string(body);
    return m;
  }
  }
  fail("frame 1 (command): unhandled command"); // unreachable: the range was checked above
}

Error error_reply(const ProtocolError& e) {
  Error r;
  r.code = dynamic_cast<const VersionMismatch*>(&e) != nullptr ? ErrorCode::VersionMismatch
                                                               : ErrorCode::Malformed;
  r.message = e.what();
  return r;
}

} // namespace amrvr::cluster
