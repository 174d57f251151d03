// Progressive refinement (engine/view/refinement.hpp): the stages the paper's §5 describes, driven
// with explicit times.
#include "view/refinement.hpp"

#include "core/error.hpp"

#include <doctest/doctest.h>

using namespace amrvr;
using view::RenderRequest;

TEST_CASE("refinement: moving -> transient level at reduced resolution, rest -> full quality, then "
          "idle") {
  view::RefinementSettings s;
  s.still_level = 2;
  s.transient_level = 0;
  s.moving_scale = 0.5;
  s.rest_seconds = 0.2;
  s.intermediate_stage = true;
  view::Refinement r(s, 2);
  // A fresh view goes straight to full quality.
  REQUIRE(r.next(0.0).has_value());
  CHECK(*r.next(0.0) == RenderRequest{2, 1.0, true});
  r.rendered(*r.next(0.0));
  CHECK(r.at_full_quality());
  CHECK_FALSE(r.next(1.0).has_value());
  CHECK(r.wait_seconds(1.0) < 0.0);

  r.changed(10.0); // the camera moves
  CHECK(*r.next(10.0) == RenderRequest{0, 0.5, false});
  r.rendered(*r.next(10.0));
  CHECK_FALSE(r.at_full_quality());
  CHECK_FALSE(r.next(10.1).has_value()); // nothing new until it moves again or rests
  CHECK(r.wait_seconds(10.1) == doctest::Approx(0.1));
  r.changed(10.15);
  CHECK(*r.next(10.2) == RenderRequest{0, 0.5, false});
  r.rendered(*r.next(10.2));
  // Rest: transient level at full resolution first, then the still level.
  CHECK(*r.next(10.4) == RenderRequest{0, 1.0, false});
  r.rendered(*r.next(10.4));
  CHECK(*r.next(10.5) == RenderRequest{2, 1.0, true});
  r.rendered(*r.next(10.5));
  CHECK(r.at_full_quality());
  CHECK_FALSE(r.next(11.0).has_value());
}

TEST_CASE("refinement: a key press (not moving) refines at once, equal stages are skipped") {
  view::RefinementSettings s;
  s.still_level = 1;
  s.transient_level = 1;
  s.moving_scale = 1.0;
  view::Refinement r(s, 2);
  r.rendered(*r.next(0.0));
  r.changed(5.0, false);
  CHECK(*r.next(5.0) == RenderRequest{1, 1.0, true});
  r.changed(6.0, true);
  // Moving with the still settings is already full quality: one image, then idle.
  CHECK(*r.next(6.0) == RenderRequest{1, 1.0, true});
  r.rendered(*r.next(6.0));
  CHECK_FALSE(r.next(7.0).has_value());
}

TEST_CASE("refinement: automatic transient level and level changes") {
  view::RefinementSettings s; // still: finest, transient: two coarser
  view::Refinement r(s, 3);
  CHECK(r.still_level() == 3);
  CHECK(r.transient_level() == 1);
  r.set_still_level(1);
  CHECK(r.transient_level() == 0);
  r.set_still_level(99);
  CHECK(r.still_level() == 3);
  CHECK(r.transient_level() == 1);
  view::Refinement fixed({.transient_level = 2}, 3);
  fixed.set_still_level(1);
  CHECK(fixed.transient_level() == 1); // never finer than the still level
  CHECK_THROWS_AS(view::Refinement({.moving_scale = 0.0}, 3), DataError);
  CHECK_THROWS_AS(view::Refinement({.still_level = 4}, 3), DataError);
  CHECK_THROWS_AS(view::Refinement({.transient_level = 5}, 3), DataError);
  CHECK_THROWS_AS(view::Refinement({.rest_seconds = -1.0}, 3), DataError);
}

TEST_CASE("refinement: without the intermediate stage a rest goes straight to full quality") {
  view::RefinementSettings s;
  s.still_level = 2;
  s.transient_level = 0;
  view::Refinement r(s, 2);
  r.rendered(*r.next(0.0));
  r.changed(1.0);
  CHECK(*r.next(1.0) == RenderRequest{0, 0.5, false});
  r.rendered(*r.next(1.0));
  CHECK(*r.next(1.5) == RenderRequest{2, 1.0, true});
}

TEST_CASE("refinement: while levels stream in, requests are capped at the loaded level, full "
          "quality at the still") {
  view::RefinementSettings s;
  s.still_level = 2;
  s.transient_level = 0;
  view::Refinement r(s, 2);
  r.set_available_level(-1); // structure only
  CHECK_FALSE(r.next(0.0).has_value());
  r.set_available_level(0);
  CHECK(*r.next(0.0) == RenderRequest{0, 1.0, false});
  r.rendered(*r.next(0.0));
  CHECK_FALSE(r.at_full_quality());
  CHECK_FALSE(r.next(0.1).has_value()); // nothing new until a level arrives
  r.set_available_level(1);
  CHECK(*r.next(0.2) == RenderRequest{1, 1.0, false});
  r.rendered(*r.next(0.2));
  // Moving meanwhile: the transient level (0) is loaded, the moving frame is not capped.
  r.changed(0.3);
  CHECK(*r.next(0.3) == RenderRequest{0, 0.5, false});
  r.rendered(*r.next(0.3));
  CHECK(*r.next(0.6) == RenderRequest{1, 1.0, false}); // rest: the finest loaded level
  r.rendered(*r.next(0.6));
  r.set_available_level(2);
  CHECK(*r.next(0.7) == RenderRequest{2, 1.0, true});
  r.rendered(*r.next(0.7));
  CHECK(r.at_full_quality());
  CHECK_FALSE(r.next(0.8).has_value());
  r.set_available_level(9);
  CHECK(r.available_level() == 2);
}

TEST_CASE("refinement: the budget's transient setting") {
  view::Refinement r({}, 3);
  r.set_transient(2, 0.7);
  CHECK(r.transient_level() == 2);
  CHECK(r.moving_scale() == 0.7);
  r.rendered(*r.next(0.0));
  r.changed(1.0);
  CHECK(*r.next(1.0) == RenderRequest{2, 0.7, false});
  r.set_transient(9, 1.0);
  CHECK(r.transient_level() == 3); // never finer than the still level
  r.set_still_level(1);
  CHECK(r.transient_level() == 1); // no longer follows the still level automatically: just clamped
  CHECK_THROWS_AS(r.set_transient(0, 0.0), DataError);
  CHECK_THROWS_AS(r.set_transient(0, 1.5), DataError);
}
