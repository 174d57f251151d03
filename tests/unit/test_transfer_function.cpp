// Transfer function tables, lookups (the GPU 1D texture's arithmetic), files, presets, and the
// stable opacity correction.
#include "render/transfer_function.hpp"

#include "core/error.hpp"
#include "render/frame.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <string>

using namespace amrvr;
using render::TfScale;
using render::TransferFunction;

namespace {

std::string message_of(const std::string& json) {
  try {
    (void)TransferFunction::from_json(json, "my_tf.json");
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

} // namespace

TEST_CASE("Transfer function: table entries at texel centres, linear between them, clamp to edge") {
  // A ramp 0 -> 1 in every channel over u in [0, 1], 4 entries: entry i = (i + 0.5) / 4.
  const TransferFunction tf({{0.0, {0, 0, 0, 0}}, {1.0, {1, 1, 1, 1}}}, 10.0, 20.0, TfScale::Linear,
                            4);
  REQUIRE(tf.entries() == 4);
  for (int i = 0; i < 4; ++i)
    CHECK(tf.table()[static_cast<std::size_t>(i)][0] == doctest::Approx((i + 0.5) / 4));
  CHECK(tf.lookup(10.0)[0] == doctest::Approx(0.125));  // below the first centre: clamped
  CHECK(tf.lookup(-1e30)[3] == doctest::Approx(0.125)); // far below
  CHECK(tf.lookup(11.25)[0] == doctest::Approx(0.125)); // exactly at centre 0 (u = 0.125)
  CHECK(tf.lookup(12.5)[0] == doctest::Approx(0.25));   // halfway between entries 0 and 1
  CHECK(tf.lookup(15.0)[1] == doctest::Approx(0.5));
  CHECK(tf.lookup(20.0)[2] == doctest::Approx(0.875)); // above the last centre: clamped
  CHECK(tf.lookup(1e300)[0] == doctest::Approx(0.875));
  // Non-finite values are transparent.
  CHECK(tf.lookup(std::nan(""))[3] == 0.0);
  CHECK(tf.lookup(INFINITY)[3] == 0.0);
  CHECK(tf.lookup(-INFINITY)[0] == 0.0);
  CHECK(tf.max_opacity_in(10.0, 12.0) == doctest::Approx(0.375)); // entries 0 and 1
  CHECK(tf.max_opacity_in(10.0, 20.0) == doctest::Approx(0.875));
}

TEST_CASE("Transfer function: log scale, zero range and presets") {
  const TransferFunction tf({{0.0, {0, 0, 0, 0}}, {1.0, {1, 1, 1, 1}}}, 1e-30, 1e30, TfScale::Log,
                            1024);
  CHECK(tf.coordinate(1.0) == doctest::Approx(0.5));
  CHECK(tf.coordinate(1e-20) == doctest::Approx(10.0 / 60));
  CHECK(tf.lookup(1.0)[0] == doctest::Approx(0.5).epsilon(1e-12));
  CHECK(tf.lookup(0.0)[0] == doctest::Approx(0.5 / 1024)); // log of 0: first entry
  CHECK(tf.lookup(-5.0)[0] == doctest::Approx(0.5 / 1024));
  CHECK_THROWS_AS(TransferFunction({{0.0, {0, 0, 0, 0}}}, 0.0, 1.0, TfScale::Log), DataError);

  const TransferFunction zero({{0.0, {0, 0, 0, 0}}, {1.0, {1, 1, 1, 1}}}, 3.0, 3.0, TfScale::Linear,
                              2);
  CHECK(zero.lookup(3.0)[0] == doctest::Approx(0.5)); // u = 0.5: between the two entries
  CHECK(zero.lookup(2.0)[0] == doctest::Approx(0.25));
  CHECK(zero.lookup(4.0)[0] == doctest::Approx(0.75));

  for (const auto& name : TransferFunction::preset_names()) {
    CAPTURE(name);
    const auto p = TransferFunction::preset(name, 0.0, 2.0, TfScale::Linear, 0.4);
    CHECK(p.lookup(0.0)[3] < 0.01);
    CHECK(p.lookup(2.0)[3] == doctest::Approx(0.4).epsilon(0.01));
    CHECK(p.lookup(1.0)[3] == doctest::Approx(0.2).epsilon(0.01));
  }
  CHECK(TransferFunction::is_preset("viridis"));
  CHECK(TransferFunction::preset("grey", 0, 1).lookup(1.0)[0] > 0.99);
  try {
    (void)TransferFunction::preset("jet", 0, 1);
    FAIL("no throw");
  } catch (const DataError& e) {
    CHECK(std::string(e.what()).find("viridis") != std::string::npos);
  }
}

TEST_CASE("Transfer function: JSON files parse, and errors name the file and the field") {
  const auto tf = TransferFunction::from_json(
      R"({"range": [0, 4], "scale": "linear", "entries": 8,
          "points": [{"value": 0, "r": 0, "g": 0, "b": 1, "a": 0},
                     {"value": 4, "r": 1, "g": 0, "b": 0, "a": 0.5}]})",
      "t.json");
  CHECK(tf.entries() == 8);
  CHECK(tf.vmin() == 0.0);
  CHECK(tf.vmax() == 4.0);
  CHECK(tf.lookup(2.0)[0] == doctest::Approx(0.5));
  CHECK(tf.lookup(2.0)[3] == doctest::Approx(0.25));
  // Without a range, the points' values are the range; log scale.
  const auto lg = TransferFunction::from_json(
      R"({"scale": "log", "points": [{"value": 1, "r": 0, "g": 0, "b": 0, "a": 0},
                                     {"value": 100, "r": 1, "g": 1, "b": 1, "a": 1}]})",
      "l.json");
  CHECK(lg.lookup(10.0)[0] == doctest::Approx(0.5));

  const std::string pts = R"("points": [{"value": 0, "r": 0, "g": 0, "b": 0, "a": 0}])";
  struct Bad {
    std::string json, field;
  };
  const std::vector<Bad> bad = {
      {"{", "not valid JSON"},
      {"[]", "JSON object"},
      {R"({"range": [0, 1]})", "points: missing"},
      {R"({"points": []})", "points: expected a non-empty array"},
      {R"({"points": [{"value": 0, "r": 0, "g": 0, "b": 0}]})", "points[0].a"},
      {R"({"points": [{"value": 0, "r": 0, "g": 2, "b": 0, "a": 0}]})", "points[0].g"},
      {R"({"points": [{"value": "x", "r": 0, "g": 0, "b": 0, "a": 0}]})", "points[0].value"},
      {R"({"points": [{"value": 0, "r": 0, "g": 0, "b": 0, "a": 0, "alpha": 1}]})",
       "points[0].alpha: unknown key"},
      {R"({"points": [{"value": 2, "r": 0, "g": 0, "b": 0, "a": 0},
                      {"value": 1, "r": 0, "g": 0, "b": 0, "a": 0}]})",
       "points[1].value"},
      {R"({"scale": "exp", )" + pts + "}", "scale: expected"},
      {R"({"entries": 1, )" + pts + "}", "entries: expected an integer in 2..65536"},
      {R"({"range": [1], )" + pts + "}", "range: expected 2 numbers"},
      {R"({"range": [2, 1], )" + pts + "}", "range: range [2, 1] has max < min"},
      {R"({"scale": "log", "range": [0, 1], "points": [{"value": 1, "r": 0, "g": 0, "b": 0, "a": 0}]})",
       "range"},
      {R"({"colour": 1, )" + pts + "}", "colour: unknown key"},
  };
  for (const auto& b : bad) {
    CAPTURE(b.json);
    const std::string msg = message_of(b.json);
    CHECK(msg.find("my_tf.json") == 0);
    CHECK(msg.find(b.field) != std::string::npos);
  }
  CHECK_THROWS_AS(TransferFunction::from_file("/nonexistent/tf.json"), DataError);
}

TEST_CASE("Transfer function: the example files in tests/data/tf parse") {
  int n = 0;
  for (const auto& e :
       std::filesystem::directory_iterator(std::string(AMRVR_TEST_DATA_DIR) + "/tf")) {
    if (e.path().extension() != ".json") continue;
    CAPTURE(e.path().string());
    const auto tf = TransferFunction::from_file(e.path());
    CHECK(tf.entries() >= 2);
    ++n;
  }
  CHECK(n >= 2);
}

TEST_CASE(
    "Transfer function: segment opacity is stable from tiny exponents to near-opaque alphas") {
  // Against the same closed form in long double (1 - (1 - a)^e with pow would itself cancel),
  // relative error <= 1e-12 (issue 7 asks <= 1e-5).
  for (double a : {1e-7, 1e-4, 0.01, 0.3, 0.9, 1 - 1e-4, 1 - 1e-7})
    for (double e : {std::ldexp(1.0, -20), 1e-3, 0.125, 1.0, 3.0, 64.0}) {
      const long double want =
          -std::expm1l(static_cast<long double>(e) * std::log1pl(-static_cast<long double>(a)));
      const double got = render::segment_opacity(a, e * 0.5, 0.5);
      CAPTURE(a);
      CAPTURE(e);
      CHECK(std::abs(static_cast<long double>(got) - want) <= 1e-12L * want);
    }
  CHECK(render::segment_opacity(1.0, 0.1, 1.0) == 1.0);
  CHECK(render::segment_opacity(0.5, 0.0, 1.0) == 0.0);
  CHECK(render::segment_opacity(0.0, 5.0, 1.0) == 0.0);
}

TEST_CASE(
    "Transfer function: one rule says which grids are invisible, also without a range or a TF") {
  // Opacity 0 below u = 0.5 of [0, 10], rising to 1 at u = 1.
  const TransferFunction tf({{0.0, {1, 1, 1, 0}}, {0.5, {1, 1, 1, 0}}, {1.0, {1, 1, 1, 1}}}, 0.0,
                            10.0, TfScale::Linear);
  render::ResolvedFrame rf;
  rf.desc.tf = tf;
  amr::Grid low, high, unknown;
  low.ranges = {{0.0, 3.0}};
  high.ranges = {{2.0, 9.0}};
  CHECK(render::invisible_under_tf(rf, low));
  CHECK_FALSE(render::invisible_under_tf(rf, high));
  CHECK(render::max_grid_opacity(rf, high) == doctest::Approx(tf.max_opacity_in(2.0, 9.0)));
  // No recorded range: the whole table decides (this TF reaches 1 somewhere).
  CHECK(render::max_grid_opacity(rf, unknown) == tf.max_opacity_in(0.0, 10.0));
  CHECK(render::max_grid_opacity(rf, unknown) > 0.99);
  const TransferFunction zero({{0.0, {1, 1, 1, 0}}, {1.0, {1, 1, 1, 0}}}, 0.0, 10.0,
                              TfScale::Linear);
  rf.desc.tf = zero;
  CHECK(render::invisible_under_tf(rf, unknown));
  // No TF, or an empty one (which resolve() drops): raw values, nothing is skipped.
  rf.desc.tf.reset();
  CHECK_FALSE(render::invisible_under_tf(rf, low));
  rf.desc.tf = TransferFunction();
  CHECK_FALSE(render::invisible_under_tf(rf, low));
  CHECK(render::max_grid_opacity(rf, low) == 1.0);
}
