#pragma once
// A hierarchy of 4³-cell blocks on three levels (ratio 2), as Athena++ refines meshblocks, made in
// memory in both kinds: nested (every refined block is kept under its eight children) and its
// leaf-only equivalent (refined blocks removed, leaving holes in levels 0 and 1). The leaves and
// their data are the same in both, so every renderer must draw the same image from either.
#include "amr/hierarchy.hpp"
#include "amr/memory_source.hpp"

#include <cmath>

namespace amrvr::test {

inline amr::Hierarchy block_hierarchy(amr::HierarchyKind kind) {
  using amr::Box;
  using amr::IntVect;
  const bool leaf_only = kind == amr::HierarchyKind::LeafOnly;
  amr::Hierarchy h;
  h.name = leaf_only ? "blocks-leaf-only" : "blocks-nested";
  h.kind = kind;
  h.fields = {"density", "temp"};
  h.prob_lo = {-1.0, 0.0, 0.5};
  h.prob_hi = {1.0, 2.0, 2.5};
  auto block = [](IntVect lo) { return Box{lo, {lo[0] + 3, lo[1] + 3, lo[2] + 3}}; };
  // The eight blocks of one level that refine block `parent` of the level below.
  auto children = [&](const Box& parent, std::vector<amr::Grid>& out) {
    for (int k = 0; k < 8; ++k)
      out.push_back({block({2 * parent.lo[0] + 4 * (k & 1), 2 * parent.lo[1] + 4 * ((k >> 1) & 1),
                            2 * parent.lo[2] + 4 * ((k >> 2) & 1)}),
                     {}});
  };
  amr::Level l0{{{0, 0, 0}, {7, 7, 7}}, 2, {}};
  amr::Level l1{{{0, 0, 0}, {15, 15, 15}}, 2, {}};
  amr::Level l2{{{0, 0, 0}, {31, 31, 31}}, 0, {}};
  const Box refined0[] = {block({0, 0, 0}), block({4, 4, 0})};
  const Box refined1 = block({4, 4, 4}); // inside level-0 block (0,0,0)
  for (int k = 0; k < 8; ++k) {
    const Box b = block({4 * (k & 1), 4 * ((k >> 1) & 1), 4 * ((k >> 2) & 1)});
    if (!leaf_only || (!(b == refined0[0]) && !(b == refined0[1]))) l0.grids.push_back({b, {}});
  }
  for (const Box& p : refined0) {
    std::vector<amr::Grid> kids;
    children(p, kids);
    for (const auto& g : kids)
      if (!leaf_only || !(g.box == refined1)) l1.grids.push_back(g);
  }
  children(refined1, l2.grids);
  h.levels = {l0, l1, l2};
  amr::fill_from_function(h, [](int c, const amr::Vec3d& p) {
    return c == 0 ? 1.0 + 0.5 * std::sin(3.0 * p[0]) * std::cos(2.0 * p[1]) + 0.2 * p[2]
                  : p[0] + 2.0 * p[1] + 3.0 * p[2];
  });
  return h;
}

} // namespace amrvr::test
