// The wire codec: every message round-trips, and every class of malformed message is rejected
// with a ProtocolError naming the frame and field.
#include "cluster/protocol.hpp"

#include <doctest/doctest.h>

#include <string>

using namespace amrvr::cluster;

namespace {

Frames frames_of(const Message& m) {
  return encode(m);
}

std::string error_of(const Frames& f) {
  try {
    (void)decode(f);
  } catch (const VersionMismatch& e) {
    return std::string("version: ") + e.what();
  } catch (const amrvr::ProtocolError& e) {
    return e.what();
  }
  return "";
}

Result sample_result() {
  Result r;
  r.frame_id = 0x0102030405060708ULL;
  r.part = 0x0a0b0c0d;
  r.rect = {-3, 7, 2, 3};
  r.format = PixelFormat::Rgba16F;
  r.pixels = std::string(2 * 3 * 8, '\0');
  for (std::size_t i = 0; i < r.pixels.size(); ++i)
    r.pixels[i] = static_cast<char>(i * 7);
  return r;
}

Work sample_work() {
  Work w;
  w.frame_id = 42;
  w.part = 3;
  w.patches = {5, 0, 0xfffffffeu, 17};
  w.settings = std::string("camera\0blob", 11);
  return w;
}

ExchangePlan sample_plan() {
  ExchangePlan p;
  p.rank = 1;
  p.ranks = 3;
  p.op = BlendOp::Max;
  p.format = PixelFormat::Rgba16F;
  p.deadline_ms = 1234;
  p.peers = {{"tcp://127.0.0.1:1", ""}, {"tcp://h:2", std::string(40, 'k')}, {"ipc://x", ""}};
  PlanRound a;
  a.keep = {0, 0, 10, 5};
  a.sends = {{0, {-2, 3, 4, 5}}, {2, {0, 0, 0, 0}}};
  a.receives = {0, 2};
  PlanRound b;
  b.keep = {};
  b.sends = {{0, {1, 1, 1, 1}}};
  p.rounds = {a, b};
  return p;
}

} // namespace

TEST_CASE("cluster protocol: every message round-trips") {
  Work planned = sample_work();
  planned.exchange = sample_plan();
  Result timed = sample_result();
  timed.peer_bytes_sent = 0x1122334455ULL;
  timed.render_us = 77;
  timed.exchange_us = 0xfffffff0u;
  Work exact = sample_work();
  exact.format = PixelFormat::Rgba32F;
  Work exact_planned = exact;
  exact_planned.exchange = sample_plan();
  exact_planned.exchange->format = PixelFormat::Rgba32F;
  Piece piece{99, 3, 2, {-1, 4, 1, 2}, PixelFormat::Rgba32F, std::string(32, 'p')};
  const Message all[] = {Hello{3, "host:1234", "", ""},
                         Hello{0, "n", "tcp://127.0.0.1:4000", std::string(40, 'z')},
                         planned,
                         exact,
                         exact_planned,
                         timed,
                         piece,
                         Piece{},
                         Heartbeat{},
                         sample_work(),
                         Work{},
                         sample_result(),
                         Result{9, 2, {0, 0, 0, 0}, PixelFormat::Rgba32F, ""},
                         Error{ErrorCode::VersionMismatch, 77, "version 2, expected 1"},
                         Bye{}};
  for (const auto& m : all) {
    CAPTURE(to_string(command_of(m)));
    const Frames f = encode(m);
    REQUIRE(f.size() == 4);
    CHECK(decode(f) == m);
  }
}

TEST_CASE("cluster protocol: little-endian layout, whatever the host") {
  const Frames f = encode(sample_work());
  CHECK(f[0] == std::string("AMRVR\x03\x00", 7));
  CHECK(f[1] == std::string("\x03", 1));
  // u64 frame id 42, u32 patch count 4, u32 settings bytes 11, u32 part 3, u32 plan bytes 0,
  // u8 pixel format 1 (RGBA16F) and three reserved zero bytes.
  CHECK(f[2] ==
        std::string("\x2a\0\0\0\0\0\0\0\x04\0\0\0\x0b\0\0\0\x03\0\0\0\0\0\0\0\x01\0\0\0", 28));
  CHECK(f[3].substr(0, 8) == std::string("\x05\0\0\0\0\0\0\0", 8));
  CHECK(f[3].substr(8, 4) == std::string("\xfe\xff\xff\xff", 4));
  const Frames r = encode(sample_result());
  CHECK(r[2].substr(0, 8) == std::string("\x08\x07\x06\x05\x04\x03\x02\x01", 8));
  CHECK(r[2].substr(8, 4) == std::string("\xfd\xff\xff\xff", 4)); // x = -3
  CHECK(r[2].size() == 56);
  CHECK(r[2].substr(36, 4) == std::string("\x0d\x0c\x0b\x0a", 4)); // part
}

TEST_CASE("cluster protocol: wrong frame count") {
  Frames f = frames_of(Heartbeat{});
  f.pop_back();
  CHECK(error_of(f).find("expected 4 frames") != std::string::npos);
  CHECK(error_of(f).find("got 3") != std::string::npos);
  f.push_back("");
  f.push_back("");
  CHECK(error_of(f).find("got 5") != std::string::npos);
  CHECK(error_of({}).find("got 0") != std::string::npos);
}

TEST_CASE("cluster protocol: wrong id and wrong version are told apart") {
  Frames f = frames_of(Heartbeat{});
  f[0] = "ZMQ";
  CHECK(error_of(f).find("frame 0 (protocol id)") != std::string::npos);
  f[0] = std::string("AMRVX\x01\x00", 7);
  CHECK(error_of(f).find("another id") != std::string::npos);
  f[0] = std::string("AMRVR\x01\x00", 7); // version 1: before peer exchange
  try {
    (void)decode(f);
    FAIL("no exception");
  } catch (const VersionMismatch& e) {
    CHECK(e.received() == 1);
    CHECK(e.expected() == 3);
    const Error reply = error_reply(e);
    CHECK(reply.code == ErrorCode::VersionMismatch);
    CHECK(reply.message == "protocol version 1, expected 3");
  }
  f[0] = std::string("AMRVR\x02\x00", 7); // version 2: WORK without a pixel format
  CHECK(error_of(f) == "version: protocol version 2, expected 3");
  f[0] = std::string("AMRVR\x02\x01", 7); // version 258: the high byte is read too
  CHECK(error_of(f) == "version: protocol version 258, expected 3");
}

TEST_CASE("cluster protocol: unknown command and short or long headers") {
  Frames f = frames_of(sample_work());
  f[1] = std::string("\x09", 1);
  CHECK(error_of(f).find("unknown command 9") != std::string::npos);
  f[1] = "";
  CHECK(error_of(f).find("frame 1 (command): expected 1 bytes, got 0") != std::string::npos);

  f = frames_of(sample_work());
  f[2].pop_back();
  CHECK(error_of(f).find("frame 2 (WORK header): expected 28 bytes, got 27") != std::string::npos);
  f = frames_of(sample_result());
  f[2] += "x";
  CHECK(error_of(f).find("frame 2 (RESULT header): expected 56 bytes, got 57") !=
        std::string::npos);
  f = frames_of(Heartbeat{});
  f[2].push_back('x');
  CHECK(error_of(f).find("HEARTBEAT header") != std::string::npos);
  f = frames_of(Bye{});
  f[3].push_back('x');
  CHECK(error_of(f).find("frame 3 (BYE body): expected 0 bytes, got 1") != std::string::npos);
  const Error reply = error_reply(amrvr::ProtocolError("x"));
  CHECK(reply.code == ErrorCode::Malformed);
}

TEST_CASE("cluster protocol: body size must match the header") {
  Frames f = frames_of(sample_work());
  f[3].pop_back();
  CHECK(error_of(f).find("frame 3 (WORK body): expected 27 bytes, got 26") != std::string::npos);
  f = frames_of(sample_result());
  f[3] += "extra";
  CHECK(error_of(f).find("frame 3 (RESULT body): expected 48 bytes, got 53") != std::string::npos);
  f = frames_of(Hello{1, "abc", "", ""});
  f[3] = "ab";
  CHECK(error_of(f).find("frame 3 (HELLO body): expected 3 bytes, got 2") != std::string::npos);
  f = frames_of(Error{ErrorCode::Internal, 0, "boom"});
  f[3] = "";
  CHECK(error_of(f).find("frame 3 (ERROR body): expected 4 bytes, got 0") != std::string::npos);
  // RESULT's pixel_bytes must agree with width x height x format.
  f = frames_of(sample_result());
  f[2][28] = 49; // pixel_bytes low byte: 48 -> 49
  CHECK(error_of(f).find("pixel_bytes: expected 48 (2x3 pixels), got 49") != std::string::npos);
}

TEST_CASE("cluster protocol: absurd counts are rejected before allocation") {
  Frames f = frames_of(sample_work());
  f[2][8] = '\xff'; // patch_count = 0xffffffff
  f[2][9] = '\xff';
  f[2][10] = '\xff';
  f[2][11] = '\xff';
  CHECK(error_of(f).find("patch_count = 4294967295 exceeds the limit 1048576") !=
        std::string::npos);
  f = frames_of(sample_work());
  f[2][15] = '\x7f'; // settings_bytes huge
  CHECK(error_of(f).find("settings_bytes") != std::string::npos);
  f = frames_of(sample_result());
  f[2][19] = '\x01'; // width = 2 + 2^24
  CHECK(error_of(f).find("(RESULT header) width = 16777218") != std::string::npos);
  f = frames_of(sample_result());
  f[2][24] = 7; // format
  CHECK(error_of(f).find("unknown pixel format 7") != std::string::npos);
  f = frames_of(sample_result());
  f[2][25] = 1;
  CHECK(error_of(f).find("reserved") != std::string::npos);
  f = frames_of(sample_result());
  f[2][8] = '\xff'; // x = INT32_MAX-ish: x + w overflows
  f[2][9] = '\xff';
  f[2][10] = '\xff';
  f[2][11] = '\x7f';
  CHECK(error_of(f).find("overflows int32") != std::string::npos);
  f = frames_of(Hello{0, "n", "", ""});
  f[2][7] = 1; // name_bytes = 2^24 + 1
  CHECK(error_of(f).find("name_bytes") != std::string::npos);
  f = frames_of(Error{ErrorCode::Internal, 0, ""});
  f[2][0] = 0;
  CHECK(error_of(f).find("unknown error code 0") != std::string::npos);

  Limits tight;
  tight.max_patches = 3;
  CHECK_THROWS_AS((void)decode(encode(sample_work()), tight), amrvr::ProtocolError);
}

TEST_CASE("cluster protocol: texts are clipped to the limit on encode") {
  const std::string long_text(5000, 'e');
  const auto m = std::get<Error>(decode(encode(Error{ErrorCode::Internal, 1, long_text})));
  CHECK(m.message.size() == Limits{}.max_text_bytes);
}

TEST_CASE("cluster protocol: a malformed exchange plan is rejected naming the field") {
  Work w = sample_work();
  w.exchange = sample_plan();
  const Frames good = frames_of(w);
  const std::size_t plan_at = 4 * w.patches.size() + w.settings.size();
  // Truncated: the header's plan_bytes no longer matches the body.
  Frames f = good;
  f[3].pop_back();
  CHECK(error_of(f).find("frame 3 (WORK body): expected") != std::string::npos);
  // Truncated consistently (plan_bytes lowered too): the plan reader runs out.
  f = good;
  f[3].resize(f[3].size() - 3);
  f[2][20] = static_cast<char>(static_cast<unsigned char>(f[2][20]) - 3);
  CHECK(error_of(f).find("exchange plan") != std::string::npos);
  // rank >= ranks.
  f = good;
  f[3][plan_at] = 3;
  CHECK(error_of(f).find("rank: 3 is not below ranks = 3") != std::string::npos);
  // A lying peer count.
  f = good;
  f[3][plan_at + 16] = 9;
  CHECK(error_of(f).find("peer_count: expected ranks = 3, got 9") != std::string::npos);
  // Unknown blend op.
  f = good;
  f[3][plan_at + 8] = 4;
  CHECK(error_of(f).find("unknown blend op 4") != std::string::npos);
  // Absurd rank count before any allocation.
  f = good;
  f[3][plan_at + 7] = 0x7f;
  CHECK(error_of(f).find("ranks = ") != std::string::npos);
  // A receive from itself (encode() asserts against it: patch a valid plan's last receive).
  ExchangePlan self = sample_plan();
  self.rounds[1].receives = {0};
  Work bad = sample_work();
  bad.exchange = self;
  f = frames_of(bad);
  f[3][f[3].size() - 4] = 1;
  CHECK(error_of(f).find("receive from rank 1: expected another rank") != std::string::npos);
  // Trailing bytes after the last round.
  f = good;
  f[3] += "xy";
  f[2][20] = static_cast<char>(static_cast<unsigned char>(f[2][20]) + 2);
  CHECK(error_of(f).find("bytes after the last round") != std::string::npos);
}

TEST_CASE("cluster protocol: PIECE sizes are checked like RESULT's") {
  Piece p{5, 0, 1, {0, 0, 2, 2}, PixelFormat::Rgba16F, std::string(32, 'a')};
  Frames f = frames_of(p);
  CHECK(f[2].size() == 44);
  f[3].pop_back();
  CHECK(error_of(f).find("frame 3 (PIECE body): expected 32 bytes, got 31") != std::string::npos);
  f = frames_of(p);
  f[2][24] = 0x7f; // width = 2 + 0x7f000000... beyond the limit
  f[2][27] = 0x7f;
  CHECK(error_of(f).find("(PIECE header) width") != std::string::npos);
  f = frames_of(p);
  f[2][32] = 3;
  CHECK(error_of(f).find("unknown pixel format 3") != std::string::npos);
}

TEST_CASE("cluster protocol: WORK names its pixel format, and its plan must agree") {
  Frames f = frames_of(sample_work());
  f[2][24] = 9;
  CHECK(error_of(f) ==
        "malformed message: frame 2 (WORK header) format: unknown pixel format 9, expected 1 "
        "(RGBA16F) or 2 (RGBA32F)");
  f = frames_of(sample_work());
  f[2][27] = 1;
  CHECK(error_of(f) == "malformed message: frame 2 (WORK header) reserved bytes: expected 0");
  // A float32 WORK whose plan says float16 (encode() asserts against it: patch the header).
  Work w = sample_work();
  w.exchange = sample_plan();
  f = frames_of(w);
  f[2][24] = static_cast<char>(PixelFormat::Rgba32F);
  CHECK(error_of(f) == "malformed message: frame 3 (WORK body) exchange plan format: 1 (RGBA16F), "
                       "expected the WORK header's 2 (RGBA32F)");
}
