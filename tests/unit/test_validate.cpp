// amr::validate: each violation class is reported with its level, grid indices and boxes.
#include "amr/validate.hpp"
#include "core/error.hpp"
#include "unit/test_plotfile_support.hpp"

#include <doctest/doctest.h>

using namespace amrvr;
using amr::Box;

namespace {

bool has(const std::vector<std::string>& v, const std::string& s) {
  for (const auto& m : v)
    if (m.find(s) != std::string::npos) return true;
  return false;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& m : v)
    s += m + "\n";
  return s;
}

} // namespace

TEST_CASE("validate accepts the mixed-ratio test hierarchy") {
  const amr::Hierarchy h = test::mixed_ratio_hierarchy();
  CHECK(amr::find_violations(h).empty());
  CHECK_NOTHROW(amr::validate(h));
}

TEST_CASE("validate reports overlapping grids of one level") {
  amr::Hierarchy h = test::mixed_ratio_hierarchy();
  h.levels[1].grids[1].box = Box{{4, 2, 2}, {9, 9, 9}};
  const auto v = amr::find_violations(h);
  CHECK_MESSAGE(has(v, "level 1: grids 0 and 1 overlap: ((2,2,2) (5,9,9)) and ((4,2,2) (9,9,9))"),
                joined(v));
  try {
    amr::validate(h);
    FAIL("no throw");
  } catch (const DataError& e) {
    CHECK(std::string(e.what()).rfind("mixed: invalid AMR hierarchy:", 0) == 0);
  }
}

TEST_CASE("validate reports partially refined coarse cells") {
  amr::Hierarchy h = test::mixed_ratio_hierarchy();
  h.levels[1].grids[0].box = Box{{3, 2, 2}, {5, 9, 9}};
  const auto v = amr::find_violations(h);
  CHECK_MESSAGE(has(v, "level 1 grid 0: box ((3,2,2) (5,9,9)) partially refines level 0 cells (not "
                       "aligned to ratio 2)"),
                joined(v));
}

TEST_CASE("validate reports grids not nested in the next coarser level") {
  amr::Hierarchy h = test::mixed_ratio_hierarchy();
  h.levels[2].grids[1].box = Box{{36, 8, 12}, {43, 15, 19}};
  const auto v = amr::find_violations(h);
  CHECK_MESSAGE(has(v, "level 2 grid 1: box ((36,8,12) (43,15,19)) is not nested in level 1 (4 of "
                       "8 underlying coarse cells have no level 1 grid)"),
                joined(v));
}

TEST_CASE("validate reports bad ratios, domains and boxes outside the domain") {
  amr::Hierarchy h = test::mixed_ratio_hierarchy();
  h.levels[0].ratio_to_next = 1;
  auto v = amr::find_violations(h);
  CHECK_MESSAGE(has(v, "level 0: refinement ratio to level 1 is 1, must be an integer >= 2"),
                joined(v));

  h = test::mixed_ratio_hierarchy();
  h.levels[2].domain = Box{{0, 0, 0}, {31, 31, 31}};
  v = amr::find_violations(h);
  CHECK_MESSAGE(has(v, "level 2: domain ((0,0,0) (31,31,31)) is not level 1's domain ((0,0,0) "
                       "(15,15,15)) refined by 4"),
                joined(v));

  h = test::mixed_ratio_hierarchy();
  h.levels[0].grids[1].box = Box{{4, 0, 0}, {8, 7, 7}};
  v = amr::find_violations(h);
  CHECK_MESSAGE(
      has(v,
          "level 0 grid 1: box ((4,0,0) (8,7,7)) lies outside the level domain ((0,0,0) (7,7,7))"),
      joined(v));

  h = test::mixed_ratio_hierarchy();
  h.levels[1].grids.clear();
  v = amr::find_violations(h);
  CHECK(has(v, "level 1: no grids"));
}
