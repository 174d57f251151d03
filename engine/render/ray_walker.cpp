#include "render/ray_walker.hpp"

#include "core/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace amrvr::render {

namespace {
constexpr double inf = std::numeric_limits<double>::infinity();
}

RayWalker::RayWalker(const amr::Hierarchy& h, const spatial::KdTree& tree) : h_(h), tree_(tree) {
  AMRVR_ASSERT(tree.root() >= 0 && !tree.nodes().empty());
  root_ = tree.nodes()[static_cast<std::size_t>(tree.root())].fine_box;
  AMRVR_ASSERT(!root_.empty());
  split_world_.reserve(tree.nodes().size());
  for (const auto& node : tree.nodes())
    split_world_.push_back(node.axis >= 0 ? fine_to_world(node.axis, node.split) : 0.0);
  ratio_.reserve(tree.patches().size());
  for (const auto& patch : tree.patches()) {
    std::array<int, 3> r{};
    for (int a = 0; a < 3; ++a) {
      const int fl = patch.fine_box.length(a), cl = patch.box.length(a);
      AMRVR_ASSERT(cl > 0 && fl % cl == 0);
      r[static_cast<std::size_t>(a)] = fl / cl;
    }
    ratio_.push_back(r);
  }
  for (int a = 0; a < 3; ++a) {
    dom_lo_[a] = fine_to_world(a, root_.lo[a]);
    dom_hi_[a] = fine_to_world(a, root_.hi[a] + 1);
  }
}

double RayWalker::fine_to_world(int axis, int fine_index) const {
  // Same interpolation as Hierarchy::world_bounds, so the far face is exactly prob_hi.
  const double n = root_.length(axis);
  const double t = (fine_index - root_.lo[axis]) / n;
  return h_.prob_lo[axis] + t * (h_.prob_hi[axis] - h_.prob_lo[axis]);
}

double RayWalker::patch_face(int patch, int axis, int index) const {
  const auto& p = tree_.patches()[static_cast<std::size_t>(patch)];
  const int r = ratio_[static_cast<std::size_t>(patch)][static_cast<std::size_t>(axis)];
  return fine_to_world(axis, p.fine_box.lo[axis] + (index - p.box.lo[axis]) * r);
}

amr::IntVect RayWalker::patch_cell_at(int patch, const Vec3& pos) const {
  const auto& p = tree_.patches()[static_cast<std::size_t>(patch)];
  amr::IntVect c{};
  for (int a = 0; a < 3; ++a) {
    const double lo = patch_face(patch, a, p.box.lo[a]);
    const double hi = patch_face(patch, a, p.box.hi[a] + 1);
    const double x = (pos[a] - lo) / (hi - lo) * p.box.length(a);
    int i = p.box.lo[a];
    if (x > 0.0)
      i += static_cast<int>(std::min(std::floor(x), static_cast<double>(p.box.length(a) - 1)));
    c[a] = std::clamp(i, p.box.lo[a], p.box.hi[a]);
  }
  return c;
}

bool RayWalker::clip_to_domain(const Ray& ray, double& t0, double& t1) const {
  t0 = ray.t_min;
  t1 = inf;
  for (int a = 0; a < 3; ++a) {
    const double o = ray.origin[a], d = ray.dir[a];
    if (d == 0.0) {
      if (!(o >= dom_lo_[a] && o < dom_hi_[a])) return false;
      continue;
    }
    double ta = (dom_lo_[a] - o) / d, tb = (dom_hi_[a] - o) / d;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 < t1;
}

void RayWalker::patches_along(const Ray& ray, std::vector<PatchSegment>& out) const {
  out.clear();
  double t0 = 0.0, t1 = 0.0;
  if (!clip_to_domain(ray, t0, t1)) return;
  struct Item {
    int node;
    double t0, t1;
  };
  // At most tree depth + 1 entries; one stack per thread, so no allocation after the first rays.
  thread_local std::vector<Item> stack;
  stack.clear();
  stack.push_back({tree_.root(), t0, t1});
  const auto& nodes = tree_.nodes();
  while (!stack.empty()) {
    const Item it = stack.back();
    stack.pop_back();
    const auto& node = nodes[static_cast<std::size_t>(it.node)];
    if (node.axis < 0) {
      if (node.patch >= 0) out.push_back({node.patch, it.t0, it.t1});
      continue;
    }
    const int a = node.axis;
    const double xs = split_world_[static_cast<std::size_t>(it.node)];
    const double o = ray.origin[a], d = ray.dir[a];
    if (d == 0.0) {
      stack.push_back({o < xs ? node.left : node.right, it.t0, it.t1});
      continue;
    }
    const double ts = (xs - o) / d;
    const int near_child = d > 0.0 ? node.left : node.right;
    const int far_child = d > 0.0 ? node.right : node.left;
    const double near_end = std::min(it.t1, ts);
    const double far_start = std::max(it.t0, ts);
    if (far_start < it.t1) stack.push_back({far_child, far_start, it.t1});
    if (it.t0 < near_end) stack.push_back({near_child, it.t0, near_end});
  }
}

void RayWalker::cells_along(const Ray& ray, int patch, double t0, double t1,
                            std::vector<CellSegment>& out) const {
  out.clear();
  if (!(t0 < t1)) return;
  const auto& p = tree_.patches()[static_cast<std::size_t>(patch)];
  // Entry cell: from the position at t0, then corrected so that its [t_enter, t_exit) on every
  // axis holds t0 under the same face formula the kd splits use.
  const Vec3 pos = ray.origin + t0 * ray.dir;
  amr::IntVect c = patch_cell_at(patch, pos);
  std::array<int, 3> step{};
  std::array<double, 3> next{};
  auto face_t = [&](int a, int index) {
    return (patch_face(patch, a, index) - ray.origin[a]) / ray.dir[a];
  };
  auto exit_t = [&](int a, int ci) { return step[a] > 0 ? face_t(a, ci + 1) : face_t(a, ci); };
  auto enter_t = [&](int a, int ci) { return step[a] > 0 ? face_t(a, ci) : face_t(a, ci + 1); };
  for (int a = 0; a < 3; ++a) {
    const double d = ray.dir[a];
    if (d == 0.0) {
      step[a] = 0;
      next[a] = inf;
      continue;
    }
    step[a] = d > 0.0 ? 1 : -1;
    const int last = step[a] > 0 ? p.box.hi[a] : p.box.lo[a];
    const int first = step[a] > 0 ? p.box.lo[a] : p.box.hi[a];
    while (c[a] != last && exit_t(a, c[a]) <= t0)
      c[a] += step[a];
    while (c[a] != first && enter_t(a, c[a]) > t0)
      c[a] -= step[a];
    next[a] = exit_t(a, c[a]);
  }
  double t = t0;
  for (;;) {
    const double tn = std::min({t1, next[0], next[1], next[2]});
    if (tn > t) {
      out.push_back({c, t, tn});
      t = tn;
    }
    if (tn >= t1) break;
    bool inside = true;
    for (int a = 0; a < 3; ++a) {
      if (next[a] != tn) continue;
      c[a] += step[a];
      if (c[a] < p.box.lo[a] || c[a] > p.box.hi[a]) {
        inside = false; // rounding put the exit before t1; the remainder is a sliver
        break;
      }
      next[a] = exit_t(a, c[a]);
    }
    if (!inside) {
      if (t < t1 && !out.empty()) out.back().t1 = t1;
      break;
    }
  }
}

} // namespace amrvr::render
