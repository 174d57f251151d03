// Pre-integrated transfer functions (render/preintegration.hpp): each segment's result against a
// direct numerical integration of the same TF along the same linear values, and the cases that
// make the method worth having, where point sampling misses a narrow TF peak.
#include "render/preintegration.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <utility>
#include <vector>

using Ends = std::vector<std::pair<double, double>>;

namespace render = amrvr::render;

namespace {

// A TF over [0, 1]: zero except a white peak at u = 0.5, `half_width` wide on each side (0.01:
// 2.6 entries of 256).
render::TransferFunction spike(double peak_alpha, double half_width = 0.01) {
  return render::TransferFunction({{0.0, {0, 0, 0, 0}},
                                   {0.5 - half_width, {1, 1, 1, 0}},
                                   {0.5, {1, 1, 1, peak_alpha}},
                                   {0.5 + half_width, {1, 1, 1, 0}},
                                   {1.0, {0, 0, 0, 0}}},
                                  0.0, 1.0, render::TfScale::Linear);
}

// The segment composited from `n` equal sub-segments of the linear values, each with the TF at
// its midpoint: the limit preintegration stands for (the exact CPU renderer's method).
render::Rgba sub_stepped(const render::TransferFunction& tf, double front, double back, double s,
                         double ref, bool dvr, int n = 20000) {
  render::Rgba acc{};
  for (int i = 0; i < n; ++i) {
    const double v = front + (back - front) * (i + 0.5) / n;
    const render::Rgba c = tf.lookup(v);
    if (dvr) {
      const double a = (1.0 - acc[3]) * render::segment_opacity(c[3], s / n, ref);
      for (int k = 0; k < 3; ++k)
        acc[k] += a * c[k];
      acc[3] += a;
    } else {
      for (int k = 0; k < 3; ++k)
        acc[k] += c[k] * c[3] * s / n / ref;
      acc[3] += c[3] * s / n / ref;
    }
  }
  return acc;
}

} // namespace

TEST_CASE("preintegration: emission is the TF's mean over the values a segment crosses") {
  const auto tf = spike(0.9);
  const auto t = render::preintegrate(tf);
  for (const auto& [f, b] : Ends{{0.2, 0.8}, {0.8, 0.2}, {0.45, 0.53}, {-0.5, 1.5}, {0.6, 0.9}}) {
    CAPTURE(f);
    CAPTURE(b);
    const render::Rgba p = render::preintegrated_emission(tf, t, f, b, 0.5, 1.0);
    const render::Rgba e = sub_stepped(tf, f, b, 0.5, 1.0, false);
    for (int k = 0; k < 4; ++k)
      CHECK(p[k] == doctest::Approx(e[k]).epsilon(1e-4).scale(1.0));
  }
  // The midpoint of a segment from 0.2 to 0.8 is the peak's value; from 0.3 to 0.8 it is not, and
  // point sampling there sees nothing while the segment crosses the whole peak.
  const render::Rgba p = render::preintegrated_emission(tf, t, 0.3, 0.8, 1.0, 1.0);
  CHECK(tf.lookup(0.55)[3] == 0.0);
  CHECK(p[3] > 0.01);
}

TEST_CASE("preintegration: dvr opacity and colour follow the exact integral to the tables' "
          "resolution and to second order in the segment's opacity") {
  // λ(α) is taken as linear between two entries: the tables' error falls with the peak's width in
  // entries, so this peak is 13 entries wide a side (render/preintegration.hpp).
  const auto tf = spike(0.5, 0.05);
  const auto t = render::preintegrate(tf);
  for (const double s : {0.05, 0.3, 1.0}) {
    for (const auto& [f, b] : Ends{{0.2, 0.8}, {0.8, 0.3}, {0.495, 0.505}, {0.0, 1.0}}) {
      CAPTURE(s);
      CAPTURE(f);
      CAPTURE(b);
      const render::Rgba p = render::preintegrated_dvr(tf, t, f, b, s, 1.0);
      const render::Rgba e = sub_stepped(tf, f, b, s, 1.0, true);
      CHECK(p[3] == doctest::Approx(e[3]).epsilon(5e-4).scale(1.0));
      // Attenuation inside the segment is not modelled: the colour may miss by about α²/2.
      for (int k = 0; k < 3; ++k)
        CHECK(std::abs(p[k] - e[k]) <= 0.5 * e[3] * e[3] + 5e-4 * e[3] + 1e-6);
    }
  }
}

TEST_CASE("preintegration: a constant TF and ends less than one entry apart give point sampling") {
  const render::TransferFunction flat({{0.0, {0.2, 0.4, 0.6, 0.3}}}, 0.0, 1.0,
                                      render::TfScale::Linear);
  const auto t = render::preintegrate(flat);
  const render::Rgba d = render::preintegrated_dvr(flat, t, 0.1, 0.9, 0.7, 2.0);
  const double a = render::segment_opacity(0.3, 0.7, 2.0);
  CHECK(d[3] == doctest::Approx(a).epsilon(1e-12));
  CHECK(d[0] == doctest::Approx(0.2 * a).epsilon(1e-12));
  CHECK(d[2] == doctest::Approx(0.6 * a).epsilon(1e-12));

  const auto tf = spike(0.9);
  const auto ts = render::preintegrate(tf);
  const double v = 0.5, dv = 0.5 / 256.0; // half an entry apart
  const render::Rgba close =
      render::preintegrated_emission(tf, ts, v - dv / 2, v + dv / 2, 1.0, 1.0);
  const render::Rgba mid = tf.lookup(v);
  CHECK(close[3] == doctest::Approx(mid[3]).epsilon(1e-12));
  CHECK(render::preintegrated_dvr(tf, ts, NAN, 0.5, 1.0, 1.0)[3] == 0.0);
  CHECK(render::preintegrated_emission(tf, ts, 0.2, 0.8, 0.0, 1.0)[3] == 0.0);
}
