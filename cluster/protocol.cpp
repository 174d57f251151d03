#include "cluster/protocol.hpp"
#include "cluster/wire_codec.hpp"

#include <algorithm>
#include <array>
#include <limits>

namespace amrvr::cluster {
namespace {

using wire::Reader;
using wire::Writer;

constexpr std::size_t kHelloHeader = 16;
constexpr std::size_t kWorkHeader = 28;
constexpr std::size_t kResultHeader = 56;
constexpr std::size_t kErrorHeader = 16;
constexpr std::size_t kPieceHeader = 44;
constexpr std::size_t kPlanFixed = 24;

constexpr std::string_view kMalformed = "malformed message: ";

[[noreturn]] void fail(std::string_view what) {
  wire::fail(kMalformed, what);
}
void expect_size(std::string_view frame, std::size_t actual, std::uint64_t expected) {
  wire::expect_size(kMalformed, frame, actual, expected);
}
using wire::body_name;
using wire::header_name;

void expect_at_most(const std::string& field, std::uint64_t actual, std::uint64_t limit) {
  if (actual > limit)
    fail(field + " = " + std::to_string(actual) + " exceeds the limit " + std::to_string(limit));
}

std::string_view clip(std::string_view s, std::uint32_t limit) {
  return s.substr(0, std::min<std::size_t>(s.size(), limit));
}

// A rectangle as x, y (i32), w, h (u32): 16 bytes.
void put_rect(Writer& w, const Rect& r, const Limits& limits) {
  AMRVR_ASSERT(r.w >= 0 && r.h >= 0);
  AMRVR_ASSERT(static_cast<std::uint32_t>(r.w) <= limits.max_image_dim &&
               static_cast<std::uint32_t>(r.h) <= limits.max_image_dim);
  w.i32(r.x);
  w.i32(r.y);
  w.u32(static_cast<std::uint32_t>(r.w));
  w.u32(static_cast<std::uint32_t>(r.h));
}

Rect checked_rect(std::int32_t x, std::int32_t y, std::uint32_t w, std::uint32_t h,
                  const std::string& field, const Limits& limits) {
  expect_at_most(field + " width", w, limits.max_image_dim);
  expect_at_most(field + " height", h, limits.max_image_dim);
  // A rectangle reaching past the int32 range is meaningless on any screen.
  if (std::int64_t{x} + w > std::numeric_limits<std::int32_t>::max() ||
      std::int64_t{y} + h > std::numeric_limits<std::int32_t>::max())
    fail(field + " rect: x + width or y + height overflows int32");
  return {x, y, static_cast<std::int32_t>(w), static_cast<std::int32_t>(h)};
}

PixelFormat checked_format(std::uint8_t format, const std::string& field) {
  if (format != static_cast<std::uint8_t>(PixelFormat::Rgba16F) &&
      format != static_cast<std::uint8_t>(PixelFormat::Rgba32F))
    fail(field + " format: unknown pixel format " + std::to_string(format) +
         ", expected 1 (RGBA16F) or 2 (RGBA32F)");
  return static_cast<PixelFormat>(format);
}

std::string format_name(PixelFormat f) {
  return std::to_string(static_cast<int>(f)) +
         (f == PixelFormat::Rgba16F ? " (RGBA16F)" : " (RGBA32F)");
}

// The variable-length exchange plan: every read first checks what is left, so a short or lying
// plan is a ProtocolError naming the field, never a read past the end.
class Cursor {
public:
  Cursor(std::string_view s, std::string name) : s_(s), name_(std::move(name)) {}
  void need(std::size_t n, const char* what) const {
    if (n > s_.size() - pos_)
      fail(name_ + " " + what + ": needs " + std::to_string(n) + " bytes at offset " +
           std::to_string(pos_) + ", " + std::to_string(s_.size() - pos_) + " left");
  }
  std::uint8_t u8(const char* what) { return static_cast<std::uint8_t>(get(1, what)); }
  std::uint32_t u32(const char* what) { return static_cast<std::uint32_t>(get(4, what)); }
  std::int32_t i32(const char* what) {
    return static_cast<std::int32_t>(static_cast<std::uint32_t>(get(4, what)));
  }
  std::string text(const char* what, const Limits& limits) {
    const std::uint32_t n = u32(what);
    expect_at_most(name_ + " " + what + " bytes", n, limits.max_text_bytes);
    need(n, what);
    std::string out(s_.substr(pos_, n));
    pos_ += n;
    return out;
  }
  Rect rect(const char* what, const Limits& limits) {
    need(16, what);
    const std::int32_t x = i32(what);
    const std::int32_t y = i32(what);
    const std::uint32_t w = u32(what);
    const std::uint32_t h = u32(what);
    return checked_rect(x, y, w, h, name_ + " " + what, limits);
  }
  [[nodiscard]] std::size_t left() const { return s_.size() - pos_; }
  [[nodiscard]] const std::string& name() const { return name_; }

private:
  std::uint64_t get(int n, const char* what) {
    need(static_cast<std::size_t>(n), what);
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
  std::string name_;
};

std::string encode_plan(const ExchangePlan& p, const Limits& limits) {
  AMRVR_ASSERT(p.ranks >= 1 && p.ranks <= limits.max_ranks && p.rank < p.ranks);
  AMRVR_ASSERT(p.peers.size() == p.ranks && p.rounds.size() <= limits.max_rounds);
  Writer w;
  w.u32(p.rank);
  w.u32(p.ranks);
  w.u8(static_cast<std::uint8_t>(p.op));
  w.u8(static_cast<std::uint8_t>(p.format));
  w.u8(0);
  w.u8(0);
  w.u32(p.deadline_ms);
  w.u32(static_cast<std::uint32_t>(p.peers.size()));
  w.u32(static_cast<std::uint32_t>(p.rounds.size()));
  for (const auto& peer : p.peers) {
    AMRVR_ASSERT(peer.endpoint.size() <= limits.max_text_bytes &&
                 peer.public_key.size() <= limits.max_text_bytes);
    w.u32(static_cast<std::uint32_t>(peer.endpoint.size()));
    w.bytes(peer.endpoint);
    w.u32(static_cast<std::uint32_t>(peer.public_key.size()));
    w.bytes(peer.public_key);
  }
  for (const auto& r : p.rounds) {
    AMRVR_ASSERT(r.sends.size() <= p.ranks && r.receives.size() <= p.ranks);
    put_rect(w, r.keep, limits);
    w.u32(static_cast<std::uint32_t>(r.sends.size()));
    w.u32(static_cast<std::uint32_t>(r.receives.size()));
    for (const auto& t : r.sends) {
      AMRVR_ASSERT(t.to < p.ranks && t.to != p.rank);
      w.u32(t.to);
      put_rect(w, t.region, limits);
    }
    for (const auto from : r.receives) {
      AMRVR_ASSERT(from < p.ranks && from != p.rank);
      w.u32(from);
    }
  }
  return w.take();
}

ExchangePlan decode_plan(std::string_view bytes, const Limits& limits) {
  Cursor c(bytes, "frame 3 (WORK body) exchange plan");
  c.need(kPlanFixed, "header");
  ExchangePlan p;
  p.rank = c.u32("rank");
  p.ranks = c.u32("ranks");
  const std::uint8_t op = c.u8("op");
  const std::uint8_t format = c.u8("format");
  const std::uint8_t r0 = c.u8("reserved");
  const std::uint8_t r1 = c.u8("reserved");
  p.deadline_ms = c.u32("deadline_ms");
  const std::uint32_t peer_count = c.u32("peer_count");
  const std::uint32_t round_count = c.u32("round_count");
  if (p.ranks < 1) fail(c.name() + " ranks: expected at least 1, got 0");
  expect_at_most(c.name() + " ranks", p.ranks, limits.max_ranks);
  if (p.rank >= p.ranks)
    fail(c.name() + " rank: " + std::to_string(p.rank) +
         " is not below ranks = " + std::to_string(p.ranks));
  if (op < static_cast<std::uint8_t>(BlendOp::Over) || op > static_cast<std::uint8_t>(BlendOp::Max))
    fail(c.name() + " op: unknown blend op " + std::to_string(op) + ", expected 1..3");
  p.op = static_cast<BlendOp>(op);
  p.format = checked_format(format, c.name());
  if (r0 != 0 || r1 != 0) fail(c.name() + " reserved bytes: expected 0");
  if (peer_count != p.ranks)
    fail(c.name() + " peer_count: expected ranks = " + std::to_string(p.ranks) + ", got " +
         std::to_string(peer_count));
  expect_at_most(c.name() + " round_count", round_count, limits.max_rounds);
  // Each peer takes at least 8 bytes: a lying count fails here, before any allocation.
  c.need(std::size_t{8} * peer_count, "peers");
  p.peers.resize(peer_count);
  for (auto& peer : p.peers) {
    peer.endpoint = c.text("peer endpoint", limits);
    peer.public_key = c.text("peer public key", limits);
  }
  c.need(std::size_t{24} * round_count, "rounds");
  p.rounds.resize(round_count);
  const auto check_rank = [&](std::uint32_t r, const char* what) {
    if (r >= p.ranks || r == p.rank)
      fail(c.name() + " " + what + " rank " + std::to_string(r) + ": expected another rank below " +
           std::to_string(p.ranks));
  };
  for (auto& r : p.rounds) {
    r.keep = c.rect("keep", limits);
    const std::uint32_t sends = c.u32("send_count");
    const std::uint32_t receives = c.u32("receive_count");
    expect_at_most(c.name() + " send_count", sends, p.ranks);
    expect_at_most(c.name() + " receive_count", receives, p.ranks);
    c.need(std::size_t{20} * sends + std::size_t{4} * receives, "sends and receives");
    r.sends.resize(sends);
    for (auto& t : r.sends) {
      t.to = c.u32("send to");
      check_rank(t.to, "send to");
      t.region = c.rect("send region", limits);
    }
    r.receives.resize(receives);
    for (auto& from : r.receives) {
      from = c.u32("receive from");
      check_rank(from, "receive from");
    }
  }
  if (c.left() != 0)
    fail(c.name() + ": " + std::to_string(c.left()) + " bytes after the last round");
  return p;
}

// The pixel block RESULT and PIECE headers share, in wire order: rect (x, y, w, h), format,
// three reserved zero bytes and the pixel byte count, which must equal the rect's pixels in that
// format and the body's size. Returns the checked rect and format; the body is the pixels.
struct PixelBlock {
  Rect rect;
  PixelFormat format;
};
PixelBlock read_pixel_block(Reader& h, std::string_view body, const std::string& header,
                            const std::string& body_field, const Limits& limits) {
  const std::int32_t x = h.i32();
  const std::int32_t y = h.i32();
  const std::uint32_t w = h.u32();
  const std::uint32_t hh = h.u32();
  const std::uint8_t format = h.u8();
  const std::uint8_t r0 = h.u8();
  const std::uint8_t r1 = h.u8();
  const std::uint8_t r2 = h.u8();
  const std::uint64_t pixel_bytes = h.u64();
  PixelBlock p{checked_rect(x, y, w, hh, header, limits), checked_format(format, header)};
  if (r0 != 0 || r1 != 0 || r2 != 0) fail(header + " reserved bytes: expected 0");
  const std::uint64_t expected_pixels =
      std::uint64_t{w} * hh * bytes_per_pixel(p.format); // <= 2^28 * 16: no overflow
  if (pixel_bytes != expected_pixels)
    fail(header + " pixel_bytes: expected " + std::to_string(expected_pixels) + " (" +
         std::to_string(w) + "x" + std::to_string(hh) + " pixels), got " +
         std::to_string(pixel_bytes));
  expect_size(body_field, body.size(), pixel_bytes);
  return p;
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
  case Command::Piece:
    return "PIECE";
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
        else if constexpr (std::is_same_v<T, Piece>)
          return Command::Piece;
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
  const std::string id = wire::id_frame(kProtocolId, kProtocolVersion);
  const Command cmd = command_of(m);
  Writer header;
  Writer body;
  std::visit(
      [&](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, Hello>) {
          const auto name = clip(v.name, limits.max_text_bytes);
          const auto endpoint = clip(v.peer_endpoint, limits.max_text_bytes);
          const auto key = clip(v.peer_public_key, limits.max_text_bytes);
          header.u32(v.device);
          header.u32(static_cast<std::uint32_t>(name.size()));
          header.u32(static_cast<std::uint32_t>(endpoint.size()));
          header.u32(static_cast<std::uint32_t>(key.size()));
          body.bytes(name);
          body.bytes(endpoint);
          body.bytes(key);
        } else if constexpr (std::is_same_v<T, Work>) {
          AMRVR_ASSERT(v.patches.size() <= limits.max_patches);
          AMRVR_ASSERT(v.settings.size() <= limits.max_blob_bytes);
          header.u64(v.frame_id);
          header.u32(static_cast<std::uint32_t>(v.patches.size()));
          header.u32(static_cast<std::uint32_t>(v.settings.size()));
          header.u32(v.part);
          const std::string plan = v.exchange ? encode_plan(*v.exchange, limits) : std::string();
          header.u32(static_cast<std::uint32_t>(plan.size()));
          AMRVR_ASSERT(!v.exchange || v.exchange->format == v.format);
          header.u8(static_cast<std::uint8_t>(v.format));
          header.u8(0);
          header.u8(0);
          header.u8(0);
          for (const auto p : v.patches)
            body.u32(p);
          body.bytes(v.settings);
          body.bytes(plan);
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
          header.u32(v.render_us);
          header.u64(v.peer_bytes_sent);
          header.u32(v.exchange_us);
          body.bytes(v.pixels);
        } else if constexpr (std::is_same_v<T, Piece>) {
          AMRVR_ASSERT(v.pixels.size() == v.rect.area() * bytes_per_pixel(v.format));
          header.u64(v.frame_id);
          header.u32(v.round);
          header.u32(v.from);
          put_rect(header, v.rect, limits);
          header.u8(static_cast<std::uint8_t>(v.format));
          header.u8(0);
          header.u8(0);
          header.u8(0);
          header.u64(v.pixels.size());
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
  return {id, c.take(), header.take(), body.take()};
}

Message decode(const Frames& frames, const Limits& limits) {
  const std::uint8_t raw = wire::decode_envelope(kMalformed, frames, kProtocolId, kProtocolVersion,
                                                 static_cast<std::uint8_t>(Command::Hello),
                                                 static_cast<std::uint8_t>(Command::Piece));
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
    const std::uint32_t endpoint_bytes = h.u32();
    const std::uint32_t key_bytes = h.u32();
    expect_at_most(header_name(cmd) + " name_bytes", name_bytes, limits.max_text_bytes);
    expect_at_most(header_name(cmd) + " endpoint_bytes", endpoint_bytes, limits.max_text_bytes);
    expect_at_most(header_name(cmd) + " key_bytes", key_bytes, limits.max_text_bytes);
    expect_size(body_name(cmd), body.size(),
                std::uint64_t{name_bytes} + endpoint_bytes + key_bytes);
    m.name = std::string(body.substr(0, name_bytes));
    m.peer_endpoint = std::string(body.substr(name_bytes, endpoint_bytes));
    m.peer_public_key = std::string(body.substr(std::size_t{name_bytes} + endpoint_bytes));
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
    const std::uint32_t plan_bytes = h.u32();
    const std::uint8_t format = h.u8();
    const std::uint8_t r0 = h.u8();
    const std::uint8_t r1 = h.u8();
    const std::uint8_t r2 = h.u8();
    m.format = checked_format(format, header_name(cmd));
    if (r0 != 0 || r1 != 0 || r2 != 0) fail(header_name(cmd) + " reserved bytes: expected 0");
    expect_at_most(header_name(cmd) + " patch_count", patch_count, limits.max_patches);
    expect_at_most(header_name(cmd) + " settings_bytes", settings_bytes, limits.max_blob_bytes);
    expect_at_most(header_name(cmd) + " plan_bytes", plan_bytes, limits.max_blob_bytes);
    // All are 32-bit, so this sum cannot overflow 64 bits.
    expect_size(body_name(cmd), body.size(),
                std::uint64_t{4} * patch_count + settings_bytes + plan_bytes);
    Reader b(body);
    m.patches.resize(patch_count);
    for (auto& p : m.patches)
      p = b.u32();
    m.settings = std::string(b.bytes(settings_bytes));
    if (plan_bytes > 0) {
      m.exchange = decode_plan(b.bytes(plan_bytes), limits);
      // One precision per frame: pieces in another format than the RESULT would be a mix-up.
      if (m.exchange->format != m.format)
        fail(body_name(cmd) + " exchange plan format: " + format_name(m.exchange->format) +
             ", expected the WORK header's " + format_name(m.format));
    }
    return m;
  }
  case Command::Result: {
    expect_size(header_name(cmd), hdr.size(), kResultHeader);
    Result m;
    m.frame_id = h.u64();
    const PixelBlock p = read_pixel_block(h, body, header_name(cmd), body_name(cmd), limits);
    m.rect = p.rect;
    m.format = p.format;
    m.part = h.u32();
    m.render_us = h.u32();
    m.peer_bytes_sent = h.u64();
    m.exchange_us = h.u32();
    m.pixels = std::string(body);
    return m;
  }
  case Command::Piece: {
    expect_size(header_name(cmd), hdr.size(), kPieceHeader);
    Piece m;
    m.frame_id = h.u64();
    m.round = h.u32();
    m.from = h.u32();
    const PixelBlock p = read_pixel_block(h, body, header_name(cmd), body_name(cmd), limits);
    m.rect = p.rect;
    m.format = p.format;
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
