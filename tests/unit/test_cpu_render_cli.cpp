// `amrvr render` end to end: files written, their meaning, and errors for bad options.
#include "io/image.hpp"
#include "support/temp_dir.hpp"

#include "gen/presets.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <string>

using namespace amrvr;

namespace {

int run_amrvr(const std::string& args, std::string* out = nullptr) {
  return test::run_command(std::string(AMRVR_BINARY) + " " + args + " 2>&1", out);
}

} // namespace

TEST_CASE("amrvr render: writes the PNG and the raw .npy with the documented meaning") {
  test::TempDir dir("amrvr-render-cli");
  const std::string png = (dir / "c.png").string(), npy = (dir / "c.npy").string();
  std::string out;
  // Orthographic along -x through the constant preset: raw emission R = value · path length.
  REQUIRE(run_amrvr("render preset:constant --renderer cpu --size 24x16 --mode emission --ortho "
                    "--dir -1,0,0 --threads 3 "
                    "--out " +
                        png + " --raw " + npy,
                    &out) == 0);
  CAPTURE(out);
  const auto img = io::read_png(png);
  CHECK(img.width == 24);
  CHECK(img.height == 16);
  const auto raw = io::read_npy(npy);
  REQUIRE(raw.shape == std::vector<std::size_t>{16, 24, 4});
  // Pixels whose rays pass through the domain have R = A (value 1) = the domain's x extent.
  const auto h = gen::make_preset("constant");
  const double extent = h.prob_hi[0] - h.prob_lo[0];
  int hits = 0;
  for (std::size_t p = 0; p < 16 * 24; ++p) {
    CHECK(raw.data[p * 4] == doctest::Approx(raw.data[p * 4 + 3]).epsilon(1e-6));
    if (raw.data[p * 4 + 3] == 0.0f) continue;
    ++hits;
    CHECK(raw.data[p * 4 + 3] == doctest::Approx(extent).epsilon(1e-6));
  }
  CHECK(hits > 16 * 24 / 4); // the default width frames the domain: many rays cross it

  // dvr with a preset, slice integration and linear sampling runs too.
  REQUIRE(
      run_amrvr(
          "render preset:small --renderer cpu --size 20x20 --tf magma --tf-opacity 0.5 --sampling "
          "linear "
          "--cpu-integration slice --samples-per-cell 2 --eye 2,2,2 --center 0.5,0.5,0.5 --fov 40 "
          "--quiet --raw " +
              npy,
          &out) == 0);
  CHECK(out.empty());
  const auto dvr = io::read_npy(npy);
  double total_alpha = 0.0;
  for (std::size_t p = 0; p < 400; ++p) {
    CHECK(dvr.data[p * 4 + 3] >= 0.0f);
    CHECK(dvr.data[p * 4 + 3] <= 1.0f);
    total_alpha += static_cast<double>(dvr.data[p * 4 + 3]);
  }
  CHECK(total_alpha > 0.0);
}

TEST_CASE("amrvr render: bad options are clear errors") {
  test::TempDir dir("amrvr-render-cli-bad");
  const std::string png = " --out " + (dir / "x.png").string();
  struct Bad {
    std::string args, message;
  };
  const std::vector<Bad> bad = {
      {"render preset:small" + png + " --renderer opengl",
       "--renderer: expected vulkan or cpu, got 'opengl'"},
      {"render preset:small" + png + " --mode xray", "mode"},
      {"render preset:small" + png + " --sampling cubic", "sampling"},
      {"render preset:small" + png + " --eye 1,2", "--eye"},
      {"render preset:small" + png + " --eye 0.5,0.5,0.5", "coincide"},
      {"render preset:small" + png + " --eye 0,0,5 --center 0,0,0", "parallel"},
      {"render preset:small" + png + " --size 0x5", "--size"},
      {"render preset:small" + png + " --tf jet", "jet"},
      {"render preset:small" + png + " --tf /nonexistent/tf.json", "/nonexistent/tf.json"},
      {"render preset:small" + png + " --field nope", "nope"},
      {"render preset:small" + png + " --max-level 9", "max level"},
      {"render preset:small" + png + " --cpu-integration fast", "exact or slice"},
      {"render preset:small" + png + " --eye 1e200,1e200,1e200", "too large to normalize"},
      {"render preset:small" + png + " --dir 0,0,-1", "--dir needs --ortho"},
      {"render preset:small" + png + " --threads 5000",
       "--threads: expected a thread count in 0..1024"},
      {"render preset:small" + png + " --size 20000x20000", "exceeds 2^28 pixels"},
      {"patches preset:small --max-level 9", "--max-level: 9 is not a level"},
      {"render preset:small", "--out"},
  };
  for (const auto& b : bad) {
    CAPTURE(b.args);
    std::string out;
    CHECK(run_amrvr(b.args, &out) != 0);
    CAPTURE(out);
    CHECK(out.find("error: ") != std::string::npos);
    CHECK(out.find(b.message) != std::string::npos);
  }
}
