#include "gen/berger_rigoutsos.hpp"

#include "core/error.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdlib>

namespace amrvr::gen {
namespace {

using amr::Box;
using amr::IntVect;

Box bounding_box(const std::vector<IntVect>& p, std::size_t begin, std::size_t end) {
  Box b{p[begin], p[begin]};
  for (std::size_t i = begin + 1; i < end; ++i)
    for (int d = 0; d < 3; ++d) {
      b.lo[d] = std::min(b.lo[d], p[i][d]);
      b.hi[d] = std::max(b.hi[d], p[i][d]);
    }
  return b;
}

struct Cut {
  int dim = -1;
  int offset = 0;          // the upper side starts at box.lo[dim] + offset
  std::int64_t score = -1; // larger is better
  int off_centre = 0;      // tie break: nearer the middle wins
};

// Keeps `c` if it beats `best`: higher score, then nearer the centre, then the longer side.
void consider(Cut& best, const Cut& c, const Box& box) {
  if (c.score > best.score) {
    best = c;
    return;
  }
  if (c.score < best.score) return;
  if (c.off_centre < best.off_centre ||
      (c.off_centre == best.off_centre && box.length(c.dim) > box.length(best.dim)))
    best = c;
}

// The cut Berger–Rigoutsos makes in `box`, or dim -1 when no side is long enough to cut.
Cut choose_cut(const std::vector<IntVect>& p, std::size_t begin, std::size_t end, const Box& box,
               int min_width) {
  std::array<std::vector<std::int64_t>, 3> sig;
  for (int d = 0; d < 3; ++d)
    sig[static_cast<std::size_t>(d)].assign(static_cast<std::size_t>(box.length(d)), 0);
  for (std::size_t i = begin; i < end; ++i)
    for (int d = 0; d < 3; ++d)
      ++sig[static_cast<std::size_t>(d)][static_cast<std::size_t>(p[i][d] - box.lo[d])];

  // Offsets allowed for a cut: both sides at least min_width long.
  auto allowed = [&](int d, int off) {
    return off >= min_width && box.length(d) - off >= min_width;
  };
  auto off_centre = [&](int d, int off) { return std::abs(2 * off - box.length(d)); };

  // 1. Holes: an empty plane separates the points with no waste at all.
  Cut best;
  for (int d = 0; d < 3; ++d) {
    const auto& s = sig[static_cast<std::size_t>(d)];
    for (int i = 1; i + 1 < box.length(d); ++i)
      if (s[static_cast<std::size_t>(i)] == 0)
        for (int off : {i, i + 1}) // either side of an empty plane cuts cleanly
          if (allowed(d, off)) consider(best, {d, off, 0, off_centre(d, off)}, box);
  }
  if (best.dim >= 0) return best;

  // 2. Inflection points: a sign change of the signature's Laplacian marks an edge between a
  // dense and a sparse region; the largest jump in the Laplacian is the sharpest edge.
  for (int d = 0; d < 3; ++d) {
    const auto& s = sig[static_cast<std::size_t>(d)];
    const int n = box.length(d);
    if (n < 4) continue;
    auto lap = [&](int i) {
      return s[static_cast<std::size_t>(i - 1)] - 2 * s[static_cast<std::size_t>(i)] +
             s[static_cast<std::size_t>(i + 1)];
    };
    for (int i = 1; i + 2 < n; ++i) {
      const std::int64_t a = lap(i), b = lap(i + 1);
      if ((a < 0 && b > 0) || (a > 0 && b < 0)) {
        const int off = i + 1;
        if (allowed(d, off)) consider(best, {d, off, std::abs(b - a), off_centre(d, off)}, box);
      }
    }
  }
  if (best.dim >= 0) return best;

  // 3. Bisect the longest side that can be cut.
  for (int d = 0; d < 3; ++d) {
    const int off = box.length(d) / 2;
    if (allowed(d, off) && (best.dim < 0 || box.length(d) > box.length(best.dim)))
      best = {d, off, 0, 0};
  }
  return best;
}

} // namespace

std::vector<Cluster> cluster_points(std::vector<IntVect>& points, const ClusterOptions& options) {
  AMRVR_ASSERT(options.min_width >= 1);
  AMRVR_ASSERT(options.efficiency > 0.0 && options.efficiency <= 1.0);
  std::vector<Cluster> out;
  if (points.empty()) return out;
  // Explicit stack, lower halves first, so the output order depends on the points only.
  std::vector<std::pair<std::size_t, std::size_t>> todo{{0, points.size()}};
  while (!todo.empty()) {
    const auto [begin, end] = todo.back();
    todo.pop_back();
    const Box box = bounding_box(points, begin, end);
    const double eff = static_cast<double>(end - begin) / static_cast<double>(box.num_cells());
    AMRVR_ASSERT_MSG(eff <= 1.0, "duplicate points given to cluster_points");
    const Cut cut =
        eff >= options.efficiency ? Cut{} : choose_cut(points, begin, end, box, options.min_width);
    if (cut.dim < 0) {
      out.push_back({box, begin, end});
      continue;
    }
    const int split = box.lo[cut.dim] + cut.offset;
    const auto mid = std::partition(points.begin() + static_cast<std::ptrdiff_t>(begin),
                                    points.begin() + static_cast<std::ptrdiff_t>(end),
                                    [&](const IntVect& q) { return q[cut.dim] < split; });
    const auto m = static_cast<std::size_t>(mid - points.begin());
    // Both sides hold points: the bounding box's end planes are never empty.
    AMRVR_ASSERT(m > begin && m < end);
    todo.emplace_back(m, end);
    todo.emplace_back(begin, m);
  }
  return out;
}

std::vector<amr::Box> berger_rigoutsos(std::vector<IntVect> points, const ClusterOptions& options) {
  std::vector<amr::Box> boxes;
  for (const auto& c : cluster_points(points, options))
    boxes.push_back(c.box);
  return boxes;
}

} // namespace amrvr::gen
