#include "amr/validate.hpp"

#include "amr/box_index.hpp"
#include "core/error.hpp"

#include <sstream>

namespace amrvr::amr {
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

  for (int l = 0; l < h.num_levels(); ++l) {
    const Level& lev = h.levels[static_cast<std::size_t>(l)];
    const std::string L = "level " + std::to_string(l);
    if (lev.domain.empty()) add(L + ": empty domain " + lev.domain.str());
    if (lev.grids.empty()) add(L + ": no grids");
    if (l < h.finest_level()) {
      if (lev.ratio_to_next < 2)
        add(L + ": refinement ratio to level " + std::to_string(l + 1) + " is " +
            std::to_string(lev.ratio_to_next) + ", must be an integer >= 2");
      else if (!(h.levels[static_cast<std::size_t>(l) + 1].domain ==
                 lev.domain.refine(lev.ratio_to_next)))
        add("level " + std::to_string(l + 1) + ": domain " +
            h.levels[static_cast<std::size_t>(l) + 1].domain.str() + " is not level " +
            std::to_string(l) + "'s domain " + lev.domain.str() + " refined by " +
            std::to_string(lev.ratio_to_next));
    }
    const std::vector<Box> boxes = lev.boxes();
    for (std::size_t i = 0; i < boxes.size(); ++i) {
      if (boxes[i].empty())
        add(L + " grid " + std::to_string(i) + ": empty box " + boxes[i].str());
      else if (!lev.domain.contains(boxes[i]))
        add(L + " grid " + std::to_string(i) + ": box " + boxes[i].str() +
            " lies outside the level domain " + lev.domain.str());
    }
    const BoxIndex index(boxes);
    for (std::size_t i = 0; i < boxes.size(); ++i)
      for (int j : index.intersecting(boxes[i]))
        if (static_cast<std::size_t>(j) > i)
          add(L + ": grids " + std::to_string(i) + " and " + std::to_string(j) +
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
