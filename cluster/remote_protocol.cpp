#include "cluster/remote_protocol.hpp"
#include "cluster/wire_codec.hpp"

#include <algorithm>

namespace amrvr::cluster::remote {
namespace {

using wire::Reader;
using wire::Writer;

constexpr std::size_t kRequestHeader = 24;
constexpr std::size_t kFrameHeader = 56;
constexpr std::size_t kErrorHeader = 16;
constexpr std::uint8_t kFlagMoving = 1;

constexpr std::string_view kMalformed = "malformed viewer message: ";

[[noreturn]] void fail(std::string_view what) {
  wire::fail(kMalformed, what);
}
void expect_size(std::string_view frame, std::size_t actual, std::uint64_t expected) {
  wire::expect_size(kMalformed, frame, actual, expected);
}
using wire::body_name;
using wire::header_name;

void expect_range(const std::string& field, std::uint64_t actual, std::uint64_t lo,
                  std::uint64_t hi) {
  if (actual < lo || actual > hi)
    fail(field + " = " + std::to_string(actual) + ", expected " + std::to_string(lo) + ".." +
         std::to_string(hi));
}

void expect_zero(const std::string& field, std::uint64_t v) {
  if (v != 0) fail(field + ": reserved, expected 0, got " + std::to_string(v));
}

std::string_view clip(std::string_view s, std::uint32_t limit) {
  return s.substr(0, std::min<std::size_t>(s.size(), limit));
}

} // namespace

std::string_view to_string(Command c) {
  switch (c) {
  case Command::Request:
    return "REQUEST";
  case Command::Frame:
    return "FRAME";
  case Command::Error:
    return "ERROR";
  case Command::Heartbeat:
    return "HEARTBEAT";
  case Command::Bye:
    return "BYE";
  }
  return "UNKNOWN";
}

std::string_view to_string(Encoding e) {
  switch (e) {
  case Encoding::Jpeg:
    return "jpeg";
  case Encoding::Png:
    return "png";
  }
  return "unknown";
}

Command command_of(const Message& m) {
  return std::visit(
      [](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, Request>)
          return Command::Request;
        else if constexpr (std::is_same_v<T, Frame>)
          return Command::Frame;
        else if constexpr (std::is_same_v<T, Error>)
          return Command::Error;
        else if constexpr (std::is_same_v<T, Heartbeat>)
          return Command::Heartbeat;
        else
          return Command::Bye;
      },
      m);
}

Frames encode(const Message& m, const Limits& limits) {
  const std::string id = wire::id_frame(kProtocolId, kProtocolVersion);
  Writer header;
  Writer body;
  std::visit(
      [&](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, Request>) {
          AMRVR_ASSERT(v.width >= 1 && v.width <= limits.max_image_dim);
          AMRVR_ASSERT(v.height >= 1 && v.height <= limits.max_image_dim);
          AMRVR_ASSERT(v.jpeg_quality <= 100);
          AMRVR_ASSERT(v.scene.size() <= limits.max_scene_bytes);
          header.u64(v.request_id);
          header.u32(v.width);
          header.u32(v.height);
          header.u8(v.moving ? kFlagMoving : 0);
          header.u8(v.jpeg_quality);
          header.u8(0);
          header.u8(0);
          header.u32(static_cast<std::uint32_t>(v.scene.size()));
          body.bytes(v.scene);
        } else if constexpr (std::is_same_v<T, Frame>) {
          AMRVR_ASSERT(v.width >= 1 && v.width <= limits.max_image_dim);
          AMRVR_ASSERT(v.height >= 1 && v.height <= limits.max_image_dim);
          AMRVR_ASSERT(v.image.size() <= limits.max_image_bytes);
          header.u64(v.request_id);
          header.u32(v.width);
          header.u32(v.height);
          header.u8(static_cast<std::uint8_t>(v.encoding));
          header.u8(0);
          header.u8(0);
          header.u8(0);
          header.u32(v.superseded);
          header.u64(v.render_us);
          header.u64(v.encode_us);
          header.u64(v.queued_us);
          header.u32(static_cast<std::uint32_t>(v.image.size()));
          header.u32(0);
          body.bytes(v.image);
        } else if constexpr (std::is_same_v<T, Error>) {
          const auto text = clip(v.message, limits.max_text_bytes);
          header.u8(static_cast<std::uint8_t>(v.code));
          header.u8(0);
          header.u8(0);
          header.u8(0);
          header.u32(static_cast<std::uint32_t>(text.size()));
          header.u64(v.request_id);
          body.bytes(text);
        }
        // HEARTBEAT and BYE: empty header and body.
      },
      m);
  Writer c;
  c.u8(static_cast<std::uint8_t>(command_of(m)));
  return {id, c.take(), header.take(), body.take()};
}

Message decode(const Frames& frames, const Limits& limits) {
  const std::uint8_t raw = wire::decode_envelope(kMalformed, frames, kProtocolId, kProtocolVersion,
                                                 static_cast<std::uint8_t>(Command::Request),
                                                 static_cast<std::uint8_t>(Command::Bye));
  const auto cmd = static_cast<Command>(raw);
  const std::string_view hdr = frames[2];
  const std::string_view body = frames[3];
  Reader h(hdr);

  switch (cmd) {
  case Command::Request: {
    expect_size(header_name(cmd), hdr.size(), kRequestHeader);
    Request m;
    m.request_id = h.u64();
    m.width = h.u32();
    m.height = h.u32();
    const std::uint8_t flags = h.u8();
    const std::uint8_t quality = h.u8();
    const std::uint8_t r0 = h.u8();
    const std::uint8_t r1 = h.u8();
    const std::uint32_t scene_bytes = h.u32();
    expect_range(header_name(cmd) + " width", m.width, 1, limits.max_image_dim);
    expect_range(header_name(cmd) + " height", m.height, 1, limits.max_image_dim);
    if ((flags & ~kFlagMoving) != 0)
      fail(header_name(cmd) + " flags: unknown bits " + std::to_string(flags & ~kFlagMoving));
    expect_range(header_name(cmd) + " jpeg_quality", quality, 0, 100);
    expect_zero(header_name(cmd) + " reserved bytes", std::uint64_t{r0} | r1);
    expect_range(header_name(cmd) + " scene_bytes", scene_bytes, 0, limits.max_scene_bytes);
    expect_size(body_name(cmd), body.size(), scene_bytes);
    m.moving = (flags & kFlagMoving) != 0;
    m.jpeg_quality = quality;
    m.scene = std::string(body);
    return m;
  }
  case Command::Frame: {
    expect_size(header_name(cmd), hdr.size(), kFrameHeader);
    Frame m;
    m.request_id = h.u64();
    m.width = h.u32();
    m.height = h.u32();
    const std::uint8_t encoding = h.u8();
    const std::uint8_t r0 = h.u8();
    const std::uint8_t r1 = h.u8();
    const std::uint8_t r2 = h.u8();
    m.superseded = h.u32();
    m.render_us = h.u64();
    m.encode_us = h.u64();
    m.queued_us = h.u64();
    const std::uint32_t image_bytes = h.u32();
    const std::uint32_t r3 = h.u32();
    expect_range(header_name(cmd) + " width", m.width, 1, limits.max_image_dim);
    expect_range(header_name(cmd) + " height", m.height, 1, limits.max_image_dim);
    if (encoding != static_cast<std::uint8_t>(Encoding::Jpeg) &&
        encoding != static_cast<std::uint8_t>(Encoding::Png))
      fail(header_name(cmd) + " encoding: unknown encoding " + std::to_string(encoding) +
           ", expected 1 (JPEG) or 2 (PNG)");
    expect_zero(header_name(cmd) + " reserved bytes", std::uint64_t{r0} | r1 | r2 | r3);
    expect_range(header_name(cmd) + " image_bytes", image_bytes, 1, limits.max_image_bytes);
    expect_size(body_name(cmd), body.size(), image_bytes);
    m.encoding = static_cast<Encoding>(encoding);
    m.image = std::string(body);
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
    m.request_id = h.u64();
    expect_range(header_name(cmd) + " code", code, static_cast<std::uint8_t>(ErrorCode::Malformed),
                 static_cast<std::uint8_t>(ErrorCode::Unexpected));
    expect_zero(header_name(cmd) + " reserved bytes", std::uint64_t{r0} | r1 | r2);
    expect_range(header_name(cmd) + " message_bytes", message_bytes, 0, limits.max_text_bytes);
    expect_size(body_name(cmd), body.size(), message_bytes);
    m.code = static_cast<ErrorCode>(code);
    m.message = std::string(body);
    return m;
  }
  case Command::Heartbeat:
  case Command::Bye:
    expect_size(header_name(cmd), hdr.size(), 0);
    expect_size(body_name(cmd), body.size(), 0);
    if (cmd == Command::Bye) return Bye{};
    return Heartbeat{};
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

} // namespace amrvr::cluster::remote
