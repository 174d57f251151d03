#pragma once
// The remote viewer protocol (`amrvr view --remote` <-> `amrvr coordinator --serve`) as a pure
// codec, in the framing of the cluster protocol (protocol.hpp) but with its own id, so a viewer
// that dials the node port (or a node the viewer port) is told "not our protocol", never
// misunderstood:
//   0: protocol id "AMRVR-VIEW" + u16 version (12 bytes)
//   1: command (1 byte)
//   2: a fixed-size little-endian header, one layout per command
//   3: the body, whose size the header states
// A viewer sends REQUESTs (a scene, an image size, whether the camera is moving); the server
// answers the newest one with a FRAME (JPEG while moving, PNG at rest: the paper's §4) or an ERROR.
// Request ids increase per client, so a late FRAME for an older camera is recognised and dropped.
// Decoding checks every size against the header and the limits before copying anything.
#include "cluster/protocol.hpp"

#include <cstdint>
#include <string>
#include <string_view>
#include <variant>

namespace amrvr::cluster::remote {

inline constexpr std::string_view kProtocolId = "AMRVR-VIEW";
inline constexpr std::uint16_t kProtocolVersion = 1;

enum class Command : std::uint8_t {
  Request = 1,   // viewer -> server: render this scene
  Frame = 2,     // server -> viewer: the encoded image of a request
  Error = 3,     // either way: your message (or request) was rejected, and why
  Heartbeat = 4, // viewer -> server: are you there? server -> viewer: yes (answered at once)
  Bye = 5,       // viewer -> server: forget me
};
[[nodiscard]] std::string_view to_string(Command c);

struct Limits {
  std::uint32_t max_image_dim = 8192;         // per axis of a requested/returned image
  std::uint32_t max_scene_bytes = 1u << 20;   // scene JSON of a REQUEST
  std::uint32_t max_image_bytes = 256u << 20; // encoded image of a FRAME
  std::uint32_t max_text_bytes = 4096;        // error message
};

enum class Encoding : std::uint8_t {
  Jpeg = 1, // lossy, while the camera moves
  Png = 2,  // lossless, when it rests
};
[[nodiscard]] std::string_view to_string(Encoding e);

enum class ErrorCode : std::uint8_t {
  Malformed = 1,       // the message could not be decoded
  VersionMismatch = 2, // the peer speaks another protocol version
  BadRequest = 3,      // a well-formed REQUEST whose scene cannot be rendered (DataError)
  RenderFailed = 4,    // the render itself failed (nodes missing, ...)
  Unexpected = 5,      // a valid message that makes no sense here (a FRAME sent to the server)
};

struct Request {
  std::uint64_t request_id = 0; // increasing per client; FRAME/ERROR echo it
  std::uint32_t width = 0;      // image size: overrides the scene's "size"
  std::uint32_t height = 0;
  bool moving = false;           // true: JPEG; false: lossless PNG
  std::uint8_t jpeg_quality = 0; // 1..100; 0: the server's default
  std::string scene;             // scene JSON (render/scene.hpp)
  friend bool operator==(const Request&, const Request&) = default;
};

struct Frame {
  std::uint64_t request_id = 0;
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  Encoding encoding = Encoding::Png;
  std::uint32_t superseded = 0; // this client's requests dropped unrendered since its last FRAME
  std::uint64_t render_us = 0;  // server: rendering (on the nodes, composited)
  std::uint64_t encode_us = 0;  // server: JPEG/PNG encoding
  std::uint64_t queued_us = 0;  // server: from the request's arrival to the start of its render
  std::string image;            // the encoded image (JPEG or PNG bytes)
  friend bool operator==(const Frame&, const Frame&) = default;
};

struct Error {
  ErrorCode code = ErrorCode::Malformed;
  std::uint64_t request_id = 0; // the request concerned, 0 if none
  std::string message;
  friend bool operator==(const Error&, const Error&) = default;
};
struct Heartbeat {
  friend bool operator==(const Heartbeat&, const Heartbeat&) = default;
};
struct Bye {
  friend bool operator==(const Bye&, const Bye&) = default;
};

using Message = std::variant<Request, Frame, Error, Heartbeat, Bye>;
[[nodiscard]] Command command_of(const Message& m);

// Texts over limits.max_text_bytes are truncated; sizes over the limits are the caller's bug
// (AMRVR_ASSERT).
[[nodiscard]] Frames encode(const Message& m, const Limits& limits = {});
// Throws cluster::VersionMismatch (protocol.hpp) for another version of this protocol and
// ProtocolError naming the frame and field, expected vs actual, for anything else.
[[nodiscard]] Message decode(const Frames& frames, const Limits& limits = {});

// The ERROR reply for a message that failed to decode.
[[nodiscard]] Error error_reply(const ProtocolError& e);

} // namespace amrvr::cluster::remote
