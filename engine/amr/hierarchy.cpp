#include "amr/hierarchy.hpp"

#include "core/error.hpp"

namespace amrvr::amr {

const char* to_string(HierarchyKind k) {
  return k == HierarchyKind::Nested ? "nested" : "leaf-only";
}

std::int64_t Level::num_cells() const {
  std::int64_t n = 0;
  for (const auto& g : grids)
    n += g.box.num_cells();
  return n;
}

std::vector<Box> Level::boxes() const {
  std::vector<Box> b;
  b.reserve(grids.size());
  for (const auto& g : grids)
    b.push_back(g.box);
  return b;
}

std::int64_t Hierarchy::num_grids() const {
  std::int64_t n = 0;
  for (const auto& l : levels)
    n += static_cast<std::int64_t>(l.grids.size());
  return n;
}

std::int64_t Hierarchy::num_cells() const {
  std::int64_t n = 0;
  for (const auto& l : levels)
    n += l.num_cells();
  return n;
}

int Hierarchy::field_index(const std::string& field) const {
  for (std::size_t i = 0; i < fields.size(); ++i)
    if (fields[i] == field) return static_cast<int>(i);
  std::string names;
  for (const auto& f : fields)
    names += (names.empty() ? "" : ", ") + f;
  throw DataError(name + ": no field named '" + field + "' (fields: " + names + ")");
}

int Hierarchy::ratio_between(int from, int to) const {
  AMRVR_ASSERT(from >= 0 && to < num_levels() && from <= to);
  int r = 1;
  for (int l = from; l < to; ++l)
    r *= levels[static_cast<std::size_t>(l)].ratio_to_next;
  return r;
}

Vec3d Hierarchy::cell_size(int level) const {
  const Box& d = levels.at(static_cast<std::size_t>(level)).domain;
  Vec3d dx{};
  for (int i = 0; i < 3; ++i)
    dx[i] = (prob_hi[i] - prob_lo[i]) / d.length(i);
  return dx;
}

std::pair<Vec3d, Vec3d> Hierarchy::world_bounds(int level, const Box& box) const {
  const Box& d = levels.at(static_cast<std::size_t>(level)).domain;
  Vec3d lo{}, hi{};
  for (int i = 0; i < 3; ++i) {
    // Interpolate between prob_lo and prob_hi so the domain's far face is exactly prob_hi.
    const double n = d.length(i);
    const double t0 = (box.lo[i] - d.lo[i]) / n;
    const double t1 = (box.hi[i] + 1 - d.lo[i]) / n;
    lo[i] = prob_lo[i] + t0 * (prob_hi[i] - prob_lo[i]);
    hi[i] = prob_lo[i] + t1 * (prob_hi[i] - prob_lo[i]);
  }
  return {lo, hi};
}

bool same_structure(const Hierarchy& a, const Hierarchy& b) {
  if (a.prob_lo != b.prob_lo || a.prob_hi != b.prob_hi || a.fields != b.fields ||
      a.levels.size() != b.levels.size())
    return false;
  for (std::size_t l = 0; l < a.levels.size(); ++l) {
    const Level &la = a.levels[l], &lb = b.levels[l];
    if (!(la.domain == lb.domain) || la.ratio_to_next != lb.ratio_to_next ||
        la.grids.size() != lb.grids.size())
      return false;
    for (std::size_t g = 0; g < la.grids.size(); ++g)
      if (!(la.grids[g].box == lb.grids[g].box)) return false;
  }
  return true;
}

} // namespace amrvr::amr
