// `amrvr view --budget-ms` (engine/view/transient_budget.hpp): the moving setting picked from a
// measured front. Expected choices are worked out by hand from the stated rule: frame time scales
// with pixel count from the measured size; at the preferred scale the most accurate point that
// fits; the scale drops by 1/sqrt(2) steps until something fits, then rises while it still fits.
#include "view/transient_budget.hpp"

#include "core/error.hpp"

#include <doctest/doctest.h>

#include <cmath>

using namespace amrvr;

namespace {

render::FrontPoint point(const char* renderer, const char* device, int level, double spc,
                         const char* sampling, double ms, double rmse) {
  render::FrontPoint p;
  p.renderer = renderer;
  p.device = device;
  p.max_level = level;
  p.samples_per_cell = spc;
  p.sampling = sampling;
  p.target = "rgba16f";
  p.volume_precision = "float32";
  p.size = 100; // measured at 100x100 = 10^4 pixels
  p.frame_ms = ms;
  p.rmse_vs_full = rmse;
  return p;
}

const std::vector<render::FrontPoint> kFront = {
    point("vulkan", "dev", 0, 0.5, "nearest", 10, 0.05),
    point("vulkan", "dev", 1, 1.0, "linear", 40, 0.01),
    point("vulkan", "dev", 2, 1.0, "linear", 160, 0.001),
    point("vulkan", "other", 2, 1.0, "linear", 1, 0.0), // another device: never a candidate
    point("cpu", "cpu", 2, 1.0, "nearest", 5, 0.0),     // the CPU renderer: only for a CPU viewer
};

view::TransientRequest request(double budget_ms, int still = 2) {
  view::TransientRequest r;
  r.renderer = "vulkan";
  r.device = "dev";
  r.width = 200; // 4x the measured pixels at scale 1, 1x at the default moving scale 0.5
  r.height = 200;
  r.still_level = still;
  r.budget_ms = budget_ms;
  return r;
}

} // namespace

TEST_CASE("view budget: the most accurate point that fits at the moving scale, spare budget buys "
          "resolution") {
  // 50 ms: at 0.5 (10^4 px) level 1 takes 40 ms and fits, level 2 (160) does not; at 0.71
  // (141^2 px) level 1 would take 79.5 ms: the scale stays.
  auto c = view::choose_transient(kFront, request(50));
  REQUIRE(c);
  CHECK(c->fits);
  CHECK(c->point.max_level == 1);
  CHECK(c->point.samples_per_cell == 1.0);
  CHECK(c->scale == 0.5);
  CHECK(c->predicted_ms == doctest::Approx(40));
  // 100 ms: level 1 still the most accurate that fits at 0.5; it fits at 0.71 (79.5 ms), not at 1
  // (160).
  c = view::choose_transient(kFront, request(100));
  REQUIRE(c);
  CHECK(c->point.max_level == 1);
  CHECK(c->scale == doctest::Approx(std::sqrt(0.5)));
  CHECK(c->predicted_ms == doctest::Approx(40.0 * 141 * 141 / 1e4));
  // 200 ms: level 2 fits at 0.5 (160 ms).
  c = view::choose_transient(kFront, request(200));
  REQUIRE(c);
  CHECK(c->point.max_level == 2);
  CHECK(c->scale == 0.5);
  // ... but never finer than the still level: with still level 1, level 1 fits up to full size.
  c = view::choose_transient(kFront, request(200, 1));
  REQUIRE(c);
  CHECK(c->point.max_level == 1);
  CHECK(c->scale == 1.0);
  CHECK(c->predicted_ms == doctest::Approx(160));
}

TEST_CASE("view budget: a tight budget lowers the resolution, nothing fits -> the fastest at the "
          "smallest scale") {
  // 5 ms: level 0 takes 10 ms at 0.5, 5.04 ms at 0.35 (71^2 px), 2.5 ms at 0.25: it fits there.
  auto c = view::choose_transient(kFront, request(5));
  REQUIRE(c);
  CHECK(c->fits);
  CHECK(c->point.max_level == 0);
  CHECK(c->point.sampling == "nearest");
  CHECK(c->scale == 0.25);
  CHECK(c->predicted_ms == doctest::Approx(2.5));
  c = view::choose_transient(kFront, request(1));
  REQUIRE(c);
  CHECK_FALSE(c->fits);
  CHECK(c->point.max_level == 0);
  CHECK(c->scale == 0.25);
  CHECK(view::describe(*c, 1).find("nothing fits") != std::string::npos);
  CHECK(view::describe(*c, 1).find("level 0, 25 % resolution") != std::string::npos);
}

TEST_CASE("view budget: only the viewer's renderer and device, bad requests") {
  view::TransientRequest r = request(50);
  r.renderer = "cpu";
  auto c = view::choose_transient(kFront, r);
  REQUIRE(c);
  CHECK(c->point.renderer == "cpu");
  CHECK(c->scale == 1.0); // 5 ms at 10^4 px, 20 ms at full size
  r = request(50);
  r.device = "unmeasured GPU";
  CHECK_FALSE(view::choose_transient(kFront, r).has_value());
  CHECK_FALSE(view::choose_transient({}, request(50)).has_value());
  CHECK_THROWS_AS((void)view::choose_transient(kFront, request(0)), DataError);
  r = request(50);
  r.preferred_scale = 0;
  CHECK_THROWS_AS((void)view::choose_transient(kFront, r), DataError);
}
