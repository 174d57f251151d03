// The remote viewer codec (cluster/remote_protocol.hpp) and the frame image codecs (io/jpeg.hpp,
// io/png_memory.hpp), without sockets: round trips, every malformed field an error naming it, a
// wrong version a VersionMismatch, corrupt JPEG/PNG data a DataError (never exit() or a crash),
// and the JPEG error bound stated as PSNR against the original pixels.
#include "cluster/remote_protocol.hpp"
#include "io/jpeg.hpp"
#include "io/png_memory.hpp"

#include "core/error.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

using namespace amrvr;
namespace remote = amrvr::cluster::remote;

namespace {

remote::Request sample_request() {
  remote::Request r;
  r.request_id = 0x0102030405060708ull;
  r.width = 640;
  r.height = 480;
  r.moving = true;
  r.jpeg_quality = 75;
  r.scene = R"({"format_version": 1, "dataset": "preset:small"})";
  return r;
}

remote::Frame sample_frame() {
  remote::Frame f;
  f.request_id = 42;
  f.width = 3;
  f.height = 2;
  f.encoding = remote::Encoding::Jpeg;
  f.superseded = 7;
  f.render_us = 123456;
  f.encode_us = 789;
  f.queued_us = 5;
  f.image = std::string("\xff\xd8 not really a jpeg \xff\xd9", 24);
  return f;
}

void put_u32(std::string& s, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i)
    s[at + static_cast<std::size_t>(i)] = static_cast<char>((v >> (8 * i)) & 0xffu);
}

std::string decode_error(const cluster::Frames& f) {
  try {
    (void)remote::decode(f);
  } catch (const ProtocolError& e) {
    return e.what();
  }
  return "(decoded)";
}

// A smooth test image with an edge and some texture: what a rendered frame looks like.
std::vector<std::uint8_t> test_image(int w, int h, int channels) {
  std::vector<std::uint8_t> p(static_cast<std::size_t>(w) * h * channels);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      const double x = (i + 0.5) / w, y = (j + 0.5) / h;
      const double r = std::hypot(x - 0.5, y - 0.5);
      const double v[4] = {255.0 * x, 255.0 * (r < 0.3 ? 0.8 : 0.2),
                           127.5 + 100.0 * std::sin(12.0 * y), 200.0};
      for (int c = 0; c < channels; ++c)
        p[(static_cast<std::size_t>(j) * w + i) * channels + c] =
            static_cast<std::uint8_t>(std::lround(std::clamp(v[c], 0.0, 255.0)));
    }
  return p;
}

// PSNR over the RGB channels of `orig` (3 or 4 channels) against decoded RGBA.
double psnr_rgb(const std::vector<std::uint8_t>& orig, int channels, const io::Rgba8Image& dec) {
  double se = 0.0;
  std::size_t n = 0;
  const std::size_t pixels = static_cast<std::size_t>(dec.width) * dec.height;
  for (std::size_t p = 0; p < pixels; ++p)
    for (int c = 0; c < 3; ++c) {
      const double d = double(orig[p * channels + c]) - double(dec.rgba[p * 4 + c]);
      se += d * d;
      ++n;
    }
  const double mse = se / double(n);
  return mse == 0.0 ? 1e9 : 10.0 * std::log10(255.0 * 255.0 / mse);
}

} // namespace

TEST_CASE("remote protocol: every message round-trips, canonically") {
  const std::vector<remote::Message> messages{
      sample_request(), sample_frame(),
      remote::Error{remote::ErrorCode::BadRequest, 9,
                    "viewer request 9: camera.eye: expected 3 numbers"},
      remote::Heartbeat{}, remote::Bye{}};
  for (const auto& m : messages) {
    const cluster::Frames f = remote::encode(m);
    REQUIRE(f.size() == 4);
    CHECK(f[0].substr(0, 10) == "AMRVR-VIEW");
    CHECK(f[0].size() == 12);
    const remote::Message back = remote::decode(f);
    CHECK(back == m);
    CHECK(remote::encode(back) == f);
  }
  // Fixed header sizes: the layout is the contract with other implementations.
  CHECK(remote::encode(sample_request())[2].size() == 24);
  CHECK(remote::encode(sample_frame())[2].size() == 56);
  CHECK(remote::encode(remote::Error{})[2].size() == 16);
  // Little-endian on the wire, whatever the host.
  CHECK(static_cast<unsigned char>(remote::encode(sample_request())[2][0]) == 0x08);
}

TEST_CASE("remote protocol: a wrong version is a VersionMismatch, answered as such") {
  cluster::Frames f = remote::encode(sample_request());
  f[0][10] = 2; // version 2
  CHECK_THROWS_AS((void)remote::decode(f), cluster::VersionMismatch);
  try {
    (void)remote::decode(f);
  } catch (const ProtocolError& e) {
    const remote::Error reply = remote::error_reply(e);
    CHECK(reply.code == remote::ErrorCode::VersionMismatch);
    CHECK(reply.message.find("version 2, expected 1") != std::string::npos);
  }
  // The cluster's node protocol on this socket is "not our protocol", not a version clash.
  cluster::Hello hello;
  hello.name = "node";
  cluster::Frames node = cluster::encode(hello);
  CHECK(decode_error(node).find("frame 0 (protocol id)") != std::string::npos);
  CHECK(remote::error_reply(ProtocolError("x")).code == remote::ErrorCode::Malformed);
}

TEST_CASE("remote protocol: malformed messages are errors naming the field") {
  const cluster::Frames good = remote::encode(sample_request());
  auto with = [&](auto&& change) {
    cluster::Frames f = good;
    change(f);
    return decode_error(f);
  };
  CHECK(with([](cluster::Frames& f) { f.pop_back(); }).find("expected 4 frames") !=
        std::string::npos);
  CHECK(with([](cluster::Frames& f) { f[1] = std::string(1, '\x09'); }).find("unknown command 9") !=
        std::string::npos);
  CHECK(with([](cluster::Frames& f) { f[1] = ""; }).find("frame 1 (command)") != std::string::npos);
  CHECK(with([](cluster::Frames& f) {
          f[2].pop_back();
        }).find("REQUEST header): expected 24 bytes, got 23") != std::string::npos);
  CHECK(with([](cluster::Frames& f) { put_u32(f[2], 8, 0); }).find("width = 0") !=
        std::string::npos);
  CHECK(with([](cluster::Frames& f) { put_u32(f[2], 12, 100000); }).find("height = 100000") !=
        std::string::npos);
  CHECK(with([](cluster::Frames& f) { f[2][16] = 3; }).find("flags: unknown bits 2") !=
        std::string::npos);
  CHECK(with([](cluster::Frames& f) { f[2][17] = 101; }).find("jpeg_quality = 101") !=
        std::string::npos);
  CHECK(with([](cluster::Frames& f) { f[2][18] = 1; }).find("reserved") != std::string::npos);
  // A size claim larger than the body is caught before any copy, and one above the limit before
  // any comparison with the body.
  CHECK(with([](cluster::Frames& f) { put_u32(f[2], 20, 5000); }).find("expected 5000 bytes") !=
        std::string::npos);
  CHECK(with([](cluster::Frames& f) {
          put_u32(f[2], 20, 0xffffffffu);
        }).find("scene_bytes = 4294967295") != std::string::npos);

  cluster::Frames frame = remote::encode(sample_frame());
  frame[2][16] = 3; // encoding
  CHECK(decode_error(frame).find("unknown encoding 3") != std::string::npos);
  frame = remote::encode(sample_frame());
  put_u32(frame[2], 48, 0); // image_bytes 0
  CHECK(decode_error(frame).find("image_bytes = 0") != std::string::npos);
  frame = remote::encode(sample_frame());
  frame[3].push_back('x'); // body longer than the header says
  CHECK(decode_error(frame).find("FRAME body): expected 24 bytes, got 25") != std::string::npos);
  cluster::Frames err = remote::encode(remote::Error{});
  err[2][0] = 0;
  CHECK(decode_error(err).find("code = 0") != std::string::npos);
  cluster::Frames hb = remote::encode(remote::Heartbeat{});
  hb[3] = "x";
  CHECK(decode_error(hb).find("HEARTBEAT body)") != std::string::npos);
}

TEST_CASE("jpeg: round trip within a stated PSNR, RGB and RGBA input") {
  const int w = 96, h = 64;
  for (const int channels : {3, 4}) {
    const auto pixels = test_image(w, h, channels);
    const std::string q90 = io::encode_jpeg(w, h, channels, pixels, 90);
    const std::string q50 = io::encode_jpeg(w, h, channels, pixels, 50);
    REQUIRE(q90.size() > 100);
    CHECK(static_cast<unsigned char>(q90[0]) == 0xff);
    CHECK(static_cast<unsigned char>(q90[1]) == 0xd8); // SOI
    const io::Rgba8Image d90 = io::decode_jpeg(q90, "q90");
    const io::Rgba8Image d50 = io::decode_jpeg(q50, "q50");
    REQUIRE(d90.width == w);
    REQUIRE(d90.height == h);
    for (std::size_t p = 3; p < d90.rgba.size(); p += 4)
      REQUIRE(d90.rgba[p] == 255);
    const double p90 = psnr_rgb(pixels, channels, d90);
    const double p50 = psnr_rgb(pixels, channels, d50);
    MESSAGE("JPEG ", channels, " channels: quality 90 ", q90.size(), " bytes PSNR ", p90,
            " dB; quality 50 ", q50.size(), " bytes PSNR ", p50, " dB");
    CHECK(p90 > 35.0); // the bound stated in the README
    CHECK(p50 > 26.0);
    CHECK(p90 < 1e9); // lossy: not equal (a decoder returning the input would not be JPEG)
    CHECK(q50.size() < q90.size());
  }
}

TEST_CASE("png in memory: exact round trip, RGB and RGBA") {
  const int w = 33, h = 17; // odd sizes: no row padding assumption
  for (const int channels : {3, 4}) {
    const auto pixels = test_image(w, h, channels);
    for (const int level : {0, 3, 9}) {
      const std::string png = io::encode_png(w, h, channels, pixels, level);
      const io::Rgba8Image d = io::decode_png(png, "png");
      REQUIRE(d.width == w);
      REQUIRE(d.height == h);
      for (std::size_t p = 0; p < static_cast<std::size_t>(w) * h; ++p)
        for (int c = 0; c < 4; ++c) {
          const int expected = c < channels ? pixels[p * channels + c] : 255;
          REQUIRE(int(d.rgba[p * 4 + c]) == expected);
        }
    }
  }
}

TEST_CASE("jpeg and png: corrupt, truncated and oversized data are DataErrors") {
  const int w = 64, h = 48;
  const auto pixels = test_image(w, h, 3);
  const std::string jpeg = io::encode_jpeg(w, h, 3, pixels, 80);
  const std::string png = io::encode_png(w, h, 3, pixels);

  CHECK_THROWS_AS((void)io::decode_jpeg("", "empty"), DataError);
  CHECK_THROWS_AS((void)io::decode_jpeg("hello world, not a jpeg", "text"), DataError);
  CHECK_THROWS_AS((void)io::decode_jpeg(jpeg.substr(0, jpeg.size() / 2), "half"), DataError);
  CHECK_THROWS_AS((void)io::decode_jpeg(jpeg.substr(0, 20), "header only"), DataError);
  // Scrambled entropy-coded data: libjpeg only warns ("corrupt JPEG data"); that is an error here.
  int rejected = 0;
  for (std::size_t at = jpeg.size() / 2; at < jpeg.size() - 2; at += 37) {
    std::string bad = jpeg;
    bad[at] = static_cast<char>(bad[at] ^ 0x5a);
    try {
      (void)io::decode_jpeg(bad, "flipped");
    } catch (const DataError&) {
      ++rejected;
    }
  }
  MESSAGE("JPEG with one byte flipped in the scan: ", rejected, " rejected");
  CHECK(rejected > 0);
  try {
    (void)io::decode_jpeg(jpeg.substr(0, jpeg.size() / 2), "frame 7");
    FAIL("decoded a truncated JPEG");
  } catch (const DataError& e) {
    CHECK(std::string(e.what()).find("frame 7") != std::string::npos);
  }
  CHECK_THROWS_AS((void)io::decode_jpeg(jpeg, "small limit", 100), DataError);

  CHECK_THROWS_AS((void)io::decode_png("", "empty"), DataError);
  CHECK_THROWS_AS((void)io::decode_png(png.substr(0, png.size() - 20), "truncated"), DataError);
  std::string bad_png = png;
  bad_png[png.size() / 2] = static_cast<char>(bad_png[png.size() / 2] ^ 0x5a); // CRC mismatch
  CHECK_THROWS_AS((void)io::decode_png(bad_png, "flipped"), DataError);
  CHECK_THROWS_AS((void)io::decode_png(png, "small limit", 100), DataError);
  // Still usable after all that: nothing global was disturbed.
  CHECK(io::decode_jpeg(jpeg, "again").width == w);
  CHECK(io::decode_png(png, "again").width == w);
}
