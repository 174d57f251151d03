#include "amr/validate.hpp"

#include "amr/box_index.hpp"
#include "core/error.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace amrvr::amr {
namespace {

// Regions of the domain that no grid of any level covers, in the finest level's index space (at
// most `max`). A region is split at faces of the grids that cut it until each piece lies inside
// one grid of its level, or meets none, and then is looked up one level finer, so the work grows
// with the number of grids rather than with the number of cells.
std::vector<Box> uncovered_regions(const Hierarchy& h, std::size_t max) {
  std::vector<std::vector<Box>> boxes;
  std::vector<BoxIndex> index;
  for (const Level& l : h.levels) {
    boxes.push_back(l.boxes());
    index.emplace_back(boxes.back());
  }
  struct Work {
    Box box;
    int level;
    std::vector<int> grids; // of `level`, intersecting box
  };
  std::vector<Box> gaps;
  std::vector<Work> stack;
  stack.push_back({h.levels[0].domain, 0, index[0].intersecting(h.levels[0].domain)});
  while (!stack.empty() && gaps.size() < max) {
    Work w = std::move(stack.back());
    stack.pop_back();
    const auto& lb = boxes[static_cast<std::size_t>(w.level)];
    if (w.grids.empty()) {
      if (w.level == h.finest_level()) {
        gaps.push_back(w.box);
        continue;
      }
      const Box fine = w.box.refine(h.levels[static_cast<std::size_t>(w.level)].ratio_to_next);
      stack.push_back(
          {fine, w.level + 1, index[static_cast<std::size_t>(w.level) + 1].intersecting(fine)});
      continue;
    }
    if (std::any_of(w.grids.begin(), w.grids.end(),
                    [&](int g) { return lb[static_cast<std::size_t>(g)].contains(w.box); }))
      continue;
    // A grid that meets the box without containing it has a face inside it: split there, at the
    // face nearest the box's middle (relative to its extent) so the pieces shrink fast.
    int axis = -1, plane = 0;
    double best = 2.0;
    for (int g : w.grids)
      for (int a = 0; a < 3; ++a)
        for (int p :
             {lb[static_cast<std::size_t>(g)].lo[a], lb[static_cast<std::size_t>(g)].hi[a] + 1})
          if (p > w.box.lo[a] && p <= w.box.hi[a]) {
            const double t =
                std::abs((p - w.box.lo[a]) / static_cast<double>(w.box.length(a)) - 0.5);
            if (t < best) {
              best = t;
              axis = a;
              plane = p;
            }
          }
    AMRVR_ASSERT(axis >= 0);
    Box left = w.box, right = w.box;
    left.hi[axis] = plane - 1;
    right.lo[axis] = plane;
    for (const Box& part : {left, right}) {
      Work c{part, w.level, {}};
      for (int g : w.grids)
        if (lb[static_cast<std::size_t>(g)].intersects(part)) c.grids.push_back(g);
      stack.push_back(std::move(c));
    }
  }
  return gaps;
}

} // namespace

std::vector<std::string> find_violations(const Hierarchy& h, std::size_t max_messages) {
  std::vector<std::string> out;
  auto add = [&](const std::string& s) {
    if (out.size() < max_messages) out.push_back(s);
  };
  if (h.levels.empty()) add("hierarchy has no levels");
  if (h.fields.empty()) add("hierarchy has no fields");
  for (int d = 0; d < 3; ++d)
    if (!(h.prob_hi[d] > h.prob_lo[d]))
      add("prob_hi[" + std::to_string(d) + "] is not greater than prob_lo[" + std::to_string(d) +
          "]");

  const bool leaf_only = h.kind == HierarchyKind::LeafOnly;
  // The coverage search of a leaf-only hierarchy needs consistent level domains and ratios and no
  // overlaps; otherwise those violations are the ones to fix first.
  bool coverable = !h.levels.empty();
  auto fault = [&](const std::string& s) {
    coverable = false;
    add(s);
  };
  for (int l = 0; l < h.num_levels(); ++l) {
    const Level& lev = h.levels[static_cast<std::size_t>(l)];
    const std::string L = "level " + std::to_string(l);
    if (lev.domain.empty()) add(L + ": empty domain " + lev.domain.str());
    if (lev.grids.empty() && h.kind == HierarchyKind::Nested) add(L + ": no grids");
    if (l < h.finest_level()) {
      if (lev.ratio_to_next < 2)
        fault(L + ": refinement ratio to level " + std::to_string(l + 1) + " is " +
              std::to_string(lev.ratio_to_next) + ", must be an integer >= 2");
      else if (!(h.levels[static_cast<std::size_t>(l) + 1].domain ==
                 lev.domain.refine(lev.ratio_to_next)))
        fault("level " + std::to_string(l + 1) + ": domain " +
              h.levels[static_cast<std::size_t>(l) + 1].domain.str() + " is not level " +
              std::to_string(l) + "'s domain " + lev.domain.str() + " refined by " +
              std::to_string(lev.ratio_to_next));
    }
    const std::vector<Box> boxes = lev.boxes();
    for (std::size_t i = 0; i < boxes.size(); ++i) {
      if (boxes[i].empty())
        fault(L + " grid " + std::to_string(i) + ": empty box " + boxes[i].str());
      else if (!lev.domain.contains(boxes[i]))
        fault(L + " grid " + std::to_string(i) + ": box " + boxes[i].str() +
              " lies outside the level domain " + lev.domain.str());
    }
    const BoxIndex index(boxes);
    for (std::size_t i = 0; i < boxes.size(); ++i)
      for (int j : index.intersecting(boxes[i]))
        if (static_cast<std::size_t>(j) > i)
          fault(L + ": grids " + std::to_string(i) + " and " + std::to_string(j) +
                " overlap: " + boxes[i].str() + " and " + boxes[static_cast<std::size_t>(j)].str());
    if (l == 0) continue;
    const Level& coarse = h.levels[static_cast<std::size_t>(l) - 1];
    const int r = coarse.ratio_to_next;
    if (r < 2) continue;
    const BoxIndex coarse_index(coarse.boxes());
    for (std::size_t i = 0; i < boxes.size(); ++i) {
      if (boxes[i].empty()) continue;
      if (!boxes[i].aligned_to({r, r, r}))
        add(L + " grid " + std::to_string(i) + ": box " + boxes[i].str() +
            " partially refines level " + std::to_string(l - 1) + " cells (not aligned to ratio " +
            std::to_string(r) + ")");
      if (leaf_only) continue;
      const Box c = boxes[i].coarsen(r);
      const auto covered = coarse_index.covered_cells(c);
      if (covered != c.num_cells()) {
        std::ostringstream s;
        s << L << " grid " << i << ": box " << boxes[i].str() << " is not nested in level " << l - 1
          << " (" << c.num_cells() - covered << " of " << c.num_cells()
          << " underlying coarse cells have no level " << l - 1 << " grid)";
        add(s.str());
      }
    }
  }
  if (leaf_only && coverable)
    for (const Box& gap : uncovered_regions(h, max_messages))
      add("level " + std::to_string(h.finest_level()) + " cells " + gap.str() +
          ": no grid of any level covers them (a leaf-only hierarchy must cover the domain)");
  return out;
}

void validate(const Hierarchy& h) {
  const auto v = find_violations(h);
  if (v.empty()) return;
  std::string msg = h.name + ": invalid AMR hierarchy:";
  for (const auto& s : v)
    msg += "\n  " + s;
  throw DataError(msg);
}

} // namespace amrvr::amr
