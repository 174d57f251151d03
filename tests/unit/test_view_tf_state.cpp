// view::TfState: the viewer's transfer function under its keys (T, shift+T, [ and ]), without a
// window.
#include "view/tf_state.hpp"

#include <doctest/doctest.h>

using namespace amrvr;
using render::TransferFunction;

TEST_CASE("viewer TF state: a preset cycles, wraps, keeps its range, and its opacity scales within "
          "bounds") {
  const auto& names = TransferFunction::preset_names();
  REQUIRE(names.size() >= 2);
  render::TfSpec spec;
  spec.preset = names[1];
  spec.opacity = 0.5;
  view::TfState s(TransferFunction::preset(names[1], 2.0, 8.0, render::TfScale::Linear, 0.5), spec,
                  {0.0, 1.0});
  CHECK(s.preset() == 1);
  CHECK(s.opacity() == 0.5);
  s.cycle_preset(-1);
  CHECK(s.preset() == 0);
  s.cycle_preset(-1);
  CHECK(s.preset() == static_cast<int>(names.size()) - 1); // wraps
  REQUIRE(s.tf());
  CHECK(s.tf()->name() == "preset " + names.back());
  CHECK(s.tf()->vmin() == 2.0); // the range stays the frame's, not the field's
  CHECK(s.tf()->vmax() == 8.0);
  CHECK(s.scale_opacity(1.25));
  CHECK(s.opacity() == doctest::Approx(0.625));
  for (int i = 0; i < 20; ++i)
    (void)s.scale_opacity(1.25);
  CHECK(s.opacity() == 1.0);
  for (int i = 0; i < 100; ++i)
    (void)s.scale_opacity(1.0 / 1.25);
  CHECK(s.opacity() == 1e-4);
  const auto named = s.spec();
  REQUIRE(named);
  CHECK(named->preset == names.back());
  CHECK(named->range == std::array<double, 2>{2.0, 8.0});
  CHECK(named->opacity == 1e-4);
  CHECK(s.describe().find(names.back()) != std::string::npos);
}

TEST_CASE(
    "viewer TF state: the scene's own table stays until a preset key, and [ ] leave it alone") {
  const TransferFunction file({{0.0, {1, 0, 0, 0.1}}, {1.0, {0, 0, 1, 0.9}}}, 0.0, 4.0,
                              render::TfScale::Linear, 256, "tf.json");
  render::TfSpec spec;
  spec.file = "tf.json";
  view::TfState s(file, spec, {0.0, 1.0});
  CHECK(s.preset() == -1);
  CHECK_FALSE(s.spec()); // the scene keeps naming its file
  CHECK_FALSE(s.scale_opacity(1.25));
  REQUIRE(s.tf());
  CHECK(s.tf()->name() == "tf.json");
  s.cycle_preset(1);
  CHECK(s.preset() == 0);
  CHECK(s.tf()->name() == "preset " + TransferFunction::preset_names()[0]);
  CHECK(s.tf()->vmax() == 4.0);
}

TEST_CASE("viewer TF state: a raw-field frame has no TF, and a dvr frame gets a preset over the "
          "field range") {
  view::TfState s(std::nullopt, std::nullopt, {-1.0, 3.0});
  CHECK_FALSE(s.tf());
  CHECK_FALSE(s.spec());
  const TransferFunction d = s.dvr_tf();
  CHECK(d.vmin() == -1.0);
  CHECK(d.vmax() == 3.0);
  CHECK(s.scale_opacity(2.0)); // the first opacity key picks the first preset
  CHECK(s.preset() == 0);
  REQUIRE(s.tf());
  CHECK(s.opacity() == doctest::Approx(0.4));
}
