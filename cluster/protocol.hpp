#pragma once
// The cluster wire protocol as a pure codec: a message is four ZeroMQ frames
//   0: protocol id "AMRVR" + u16 version (7 bytes)
//   1: command (1 byte)
//   2: a fixed-size little-endian header, one layout per command
//   3: the body, whose size the header states
// Nothing here touches a socket, so the decoder is unit-tested and fuzzed on its own. Decoding
// checks every size against the header before copying anything and bounds every count, so a
// hostile peer can neither make us allocate unboundedly nor read out of bounds.
#include "core/error.hpp"

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace amrvr::cluster {

inline constexpr std::string_view kProtocolId = "AMRVR";
inline constexpr std::uint16_t kProtocolVersion = 1;

// One ZeroMQ message part per element; bytes, not text.
using Frames = std::vector<std::string>;

enum class Command : std::uint8_t {
  Hello = 1,     // node -> coordinator: I exist; who I am
  Heartbeat = 2, // both ways: still alive (Paranoid Pirate)
  Work = 3,      // coordinator -> node: render these patches for this frame
  Result = 4,    // node -> coordinator: the partial image of a frame
  Error = 5,     // either way: your message was rejected, and why
  Bye = 6,       // either way: orderly goodbye
};
[[nodiscard]] std::string_view to_string(Command c);

// Upper bounds applied while decoding; anything above is rejected before allocation.
struct Limits {
  std::uint32_t max_patches = 1u << 20;
  std::uint32_t max_image_dim = 16384;      // per axis of a partial image
  std::uint32_t max_blob_bytes = 16u << 20; // camera/settings blob of a WORK message
  std::uint32_t max_text_bytes = 4096;      // node name, error message
};

// A screen rectangle in pixels; w or h == 0 is an empty image.
struct Rect {
  std::int32_t x = 0;
  std::int32_t y = 0;
  std::int32_t w = 0;
  std::int32_t h = 0;
  [[nodiscard]] bool empty() const { return w <= 0 || h <= 0; }
  [[nodiscard]] std::size_t area() const {
    return empty() ? 0 : static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  }
  friend bool operator==(const Rect&, const Rect&) = default;
};

enum class PixelFormat : std::uint8_t {
  Rgba16F = 1, // premultiplied RGBA, IEEE half, little-endian (the normal wire format)
  Rgba32F = 2, // premultiplied RGBA, IEEE float, little-endian (exact, for tests/debugging)
};
[[nodiscard]] std::size_t bytes_per_pixel(PixelFormat f);

enum class ErrorCode : std::uint8_t {
  Malformed = 1,       // the message could not be decoded
  VersionMismatch = 2, // the peer speaks another protocol version
  NotRegistered = 3,   // a node talked before HELLO (or after being declared dead)
  Unexpected = 4,      // a valid message that makes no sense now
  Internal = 5,        // the receiver failed while handling a valid message
};

struct Hello {
  std::uint32_t device = 0; // GPU index on the node's machine
  std::string name;         // for logs and reports: host:pid or similar
  friend bool operator==(const Hello&, const Hello&) = default;
};
struct Heartbeat {
  friend bool operator==(const Heartbeat&, const Heartbeat&) = default;
};
struct Work {
  std::uint64_t frame_id = 0;
  std::uint32_t part = 0;             // which piece of the frame's work, in back-to-front order
  std::vector<std::uint32_t> patches; // patch indices, in the node's back-to-front order
  std::string settings;               // camera and render settings, opaque to the codec
  friend bool operator==(const Work&, const Work&) = default;
};
struct Result {
  std::uint64_t frame_id = 0;
  std::uint32_t part = 0;                    // the WORK part this answers
  Rect rect;                                 // screen rectangle the pixels cover
  PixelFormat format = PixelFormat::Rgba16F; //
  std::string pixels;                        // rect.area() * bytes_per_pixel(format) bytes
  friend bool operator==(const Result&, const Result&) = default;
};
struct Error {
  ErrorCode code = ErrorCode::Malformed;
  std::uint64_t frame_id = 0; // the frame concerned, 0 if none
  std::string message;
  friend bool operator==(const Error&, const Error&) = default;
};
struct Bye {
  friend bool operator==(const Bye&, const Bye&) = default;
};

using Message = std::variant<Hello, Heartbeat, Work, Result, Error, Bye>;
[[nodiscard]] Command command_of(const Message& m);

// A well-formed id frame with another version. Distinct from other ProtocolErrors so the receiver
// can answer ERROR(VersionMismatch, "version X, expected Y").
class VersionMismatch : public ProtocolError {
public:
  VersionMismatch(std::uint16_t received, std::uint16_t expected);
  [[nodiscard]] std::uint16_t received() const { return received_; }
  [[nodiscard]] std::uint16_t expected() const { return expected_; }

private:
  std::uint16_t received_;
  std::uint16_t expected_;
};

// Texts longer than limits.max_text_bytes are truncated (an error message must always go out);
// a pixel buffer of the wrong size or counts above the limits are the caller's bug (AMRVR_ASSERT).
[[nodiscard]] Frames encode(const Message& m, const Limits& limits = {});
// Throws VersionMismatch or ProtocolError naming the frame and field, expected vs actual.
[[nodiscard]] Message decode(const Frames& frames, const Limits& limits = {});

// The ERROR reply for a message that failed to decode.
[[nodiscard]] Error error_reply(const ProtocolError& e);

} // namespace amrvr::cluster
