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
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace amrvr::cluster {

inline constexpr std::string_view kProtocolId = "AMRVR";
// 2: HELLO names the node's peer endpoint and key, WORK may carry an exchange plan, RESULT
// carries the node's timings and peer traffic, PIECE (node to node) is new.
// 3: WORK names the pixel format of its RESULT and PIECEs (the frame's precision; a plan's
// format must equal it), so rgba32f frames travel as float32.
inline constexpr std::uint16_t kProtocolVersion = 3;

// One ZeroMQ message part per element; bytes, not text.
using Frames = std::vector<std::string>;

enum class Command : std::uint8_t {
  Hello = 1,     // node -> coordinator: I exist; who I am
  Heartbeat = 2, // both ways: still alive (Paranoid Pirate)
  Work = 3,      // coordinator -> node: render these patches for this frame
  Result = 4,    // node -> coordinator: the partial image of a frame
  Error = 5,     // either way: your message was rejected, and why
  Bye = 6,       // either way: orderly goodbye
  Piece = 7,     // node -> node: an image piece of one exchange round (compositing)
};
[[nodiscard]] std::string_view to_string(Command c);

// Upper bounds applied while decoding; anything above is rejected before allocation.
struct Limits {
  std::uint32_t max_patches = 1u << 20;
  std::uint32_t max_image_dim = 16384;      // per axis of a partial image
  std::uint32_t max_blob_bytes = 16u << 20; // camera/settings blob of a WORK message
  std::uint32_t max_text_bytes = 4096;      // node name, error message, endpoint, key
  std::uint32_t max_ranks = 4096;           // ranks of an exchange plan
  std::uint32_t max_rounds = 64;            // rounds of an exchange plan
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

// The coordinator picks one per frame from the target the frame is drawn into (session.hpp).
enum class PixelFormat : std::uint8_t {
  Rgba16F = 1, // premultiplied RGBA, IEEE half, little-endian (frames drawn into rgba16f, rgba8)
  Rgba32F = 2, // premultiplied RGBA, IEEE float, little-endian (frames drawn into rgba32f)
};
[[nodiscard]] std::size_t bytes_per_pixel(PixelFormat f);

enum class ErrorCode : std::uint8_t {
  Malformed = 1,       // the message could not be decoded
  VersionMismatch = 2, // the peer speaks another protocol version
  NotRegistered = 3,   // a node talked before HELLO (or after being declared dead)
  Unexpected = 4,      // a valid message that makes no sense now
  Internal = 5,        // the receiver failed while handling a valid message
};

// How two images combine (compositor.hpp): on the wire in exchange plans.
enum class BlendOp : std::uint8_t {
  Over = 1, // premultiplied front-over-back; order matters
  Add = 2,  // emission: a sum, any order
  Max = 3,  // maximum intensity projection, any order
};

struct Hello {
  std::uint32_t device = 0;    // GPU index on the node's machine
  std::string name;            // for logs and reports: host:pid or similar
  std::string peer_endpoint;   // where other nodes send this node image pieces ("" = none)
  std::string peer_public_key; // CURVE: the Z85 public key of the peer socket ("" = plain)
  friend bool operator==(const Hello&, const Hello&) = default;
};
struct Heartbeat {
  friend bool operator==(const Heartbeat&, const Heartbeat&) = default;
};

// One rank's part of a compositing schedule (compositor.hpp), sent with its WORK: after
// rendering, per round, the node sends crop(its image, region) to each `sends` rank, waits for
// one PIECE from each `receives` rank, and composites them with crop(its image, keep) in rank
// order. After the last round it returns its image as the RESULT (empty where it keeps nothing).
struct PeerAddress {
  std::string endpoint;
  std::string public_key; // "" = plain TCP (loopback)
  friend bool operator==(const PeerAddress&, const PeerAddress&) = default;
};
struct PlanSend {
  std::uint32_t to = 0;
  Rect region;
  friend bool operator==(const PlanSend&, const PlanSend&) = default;
};
struct PlanRound {
  Rect keep;
  std::vector<PlanSend> sends;
  std::vector<std::uint32_t> receives; // source ranks
  friend bool operator==(const PlanRound&, const PlanRound&) = default;
};
struct ExchangePlan {
  std::uint32_t rank = 0;
  std::uint32_t ranks = 1;
  BlendOp op = BlendOp::Over;
  PixelFormat format = PixelFormat::Rgba16F; // of the pieces
  std::uint32_t deadline_ms = 60000;         // for the whole exchange, from the WORK's arrival
  std::vector<PeerAddress> peers;            // per rank (this rank's own entry too)
  std::vector<PlanRound> rounds;
  friend bool operator==(const ExchangePlan&, const ExchangePlan&) = default;
};
struct Work {
  std::uint64_t frame_id = 0;
  std::uint32_t part = 0;               // which piece of the frame's work, in back-to-front order
  std::vector<std::uint32_t> patches;   // patch indices, in the node's back-to-front order
  std::string settings;                 // camera and render settings, opaque to the codec
  std::optional<ExchangePlan> exchange; // none: return the partial image itself (gather)
  PixelFormat format = PixelFormat::Rgba16F; // of the RESULT's pixels (and the plan's pieces)
  friend bool operator==(const Work&, const Work&) = default;
};
struct Result {
  std::uint64_t frame_id = 0;
  std::uint32_t part = 0;                    // the WORK part this answers
  Rect rect;                                 // screen rectangle the pixels cover
  PixelFormat format = PixelFormat::Rgba16F; //
  std::string pixels;                        // rect.area() * bytes_per_pixel(format) bytes
  // What the node measured (zero without an exchange but the render time):
  std::uint64_t peer_bytes_sent = 0; // pixel bytes of the PIECEs it sent to other nodes
  std::uint32_t render_us = 0;       // rendering its patches
  std::uint32_t exchange_us = 0;     // the exchange rounds (waiting for peers included)
  friend bool operator==(const Result&, const Result&) = default;
};
struct Piece {
  std::uint64_t frame_id = 0;
  std::uint32_t round = 0;
  std::uint32_t from = 0; // sender's rank
  Rect rect;
  PixelFormat format = PixelFormat::Rgba16F;
  std::string pixels; // rect.area() * bytes_per_pixel(format) bytes
  friend bool operator==(const Piece&, const Piece&) = default;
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

using Message = std::variant<Hello, Heartbeat, Work, Result, Error, Bye, Piece>;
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
