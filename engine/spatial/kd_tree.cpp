#include "spatial/kd_tree.hpp"

#include "amr/box_index.hpp"
#include "core/error.hpp"
#include "spatial/cost.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <utility>

namespace amrvr::spatial {

using amr::Box;
using amr::Hierarchy;

namespace {

// split_costly_leaves never makes patches smaller than this many cells of their level.
constexpr std::int64_t kMinPatchCells = 64;

// In double: a fine index domain may exceed 2^21 cells a side, where Box::num_cells() overflows.
double volume(const Box& b) {
  if (b.empty()) return 0.0;
  return static_cast<double>(b.length(0)) * b.length(1) * b.length(2);
}

std::string level_grid(int level, int index) {
  return "level " + std::to_string(level) + " grid " + std::to_string(index);
}

} // namespace

class KdTreeBuilder {
public:
  KdTreeBuilder(const Hierarchy& h, int max_level, const KdTreeOptions& options)
      : h_(h), options_(options) {
    if (h.levels.empty()) throw DataError(h.name + ": cannot build a kd-tree: no levels");
    top_ = (max_level < 0 || max_level > h.finest_level()) ? h.finest_level() : max_level;
    if (h.kind == amr::HierarchyKind::LeafOnly && top_ < h.finest_level())
      throw DataError(h.name + ": max level " + std::to_string(top_) +
                      " would leave holes: a leaf-only hierarchy has no data under its level " +
                      std::to_string(top_ + 1) + " grids, so every level is drawn (max level " +
                      std::to_string(h.finest_level()) + ")");
    check_levels();
  }

  // Patches name grid grid_ids[level][i] instead of i (a tree built over a subset of the grids).
  void set_grid_ids(std::vector<std::vector<int>> ids) { grid_ids_ = std::move(ids); }

  KdTree run() {
    const auto t0 = std::chrono::steady_clock::now();
    compute_fine_boxes();
    for (const auto& f : fine_) {
      total_grids_ += static_cast<double>(f.size());
      index_.push_back(std::make_unique<amr::BoxIndex>(f));
    }
    compute_weights();
    estimated_total_ = orphan_weight_;
    for (double w : weight_[0])
      estimated_total_ += w;
    if (!(estimated_total_ > 0.0)) estimated_total_ = 1.0;
    nodes_.reserve(static_cast<std::size_t>(8.0 * total_grids_) + 16);
    nodes_.push_back(Node{fine_domain_, -1, 0, -1, -1, -1, -1});
    for (int l = 0; l <= top_; ++l)
      insert_level(l);
    split_costly_leaves(options_.max_patch_cost_fraction);
    KdTree tree = finish();
    tree.stats_.build_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return tree;
  }

private:
  struct Node {
    Box box;
    int axis = -1;
    int split = 0;
    int left = -1, right = -1;
    int level = -1; // leaf: level of the grid shown, -1 when none
    int grid = -1;  // leaf: grid index within that level
  };
  struct Item {
    Box c;
    double w;   // estimated cost it adds inside the leaf
    double cut; // 1: cutting a grid costs one more grid load, whatever its size
    bool face;  // its faces are unconditional candidates
  };
  struct Event {
    int x;
    double a, bb, cut, w; // w/len, w*lo/len, cut penalty, w
  };
  struct Scratch {
    std::vector<Event> by_lo, by_hi;
    std::vector<double> a_lo, b_lo, c_lo, a_hi, b_hi, c_hi, w_hi;
    std::vector<int> x_lo, x_hi, cand;
  };
  struct Work {
    int node;
    std::vector<int> grids; // grids of the level being inserted that intersect the node
    std::vector<int> finer; // grids of the next level that intersect it (for balance only)
  };

  void check_levels() {
    const Box& d0 = h_.levels[0].domain;
    if (d0.empty()) throw DataError(h_.name + ": level 0 has an empty domain " + d0.str());
    ratio_to_top_.assign(static_cast<std::size_t>(top_) + 1, 1);
    std::int64_t r = 1;
    for (int l = top_ - 1; l >= 0; --l) {
      const int rl = h_.levels[static_cast<std::size_t>(l)].ratio_to_next;
      if (rl < 1)
        throw DataError(h_.name + ": level " + std::to_string(l) + " refinement ratio is " +
                        std::to_string(rl) + ", expected an integer >= 1");
      r *= rl;
      if (r * (std::int64_t{std::abs(d0.lo[0])} + std::abs(d0.hi[0]) + std::abs(d0.lo[1]) +
               std::abs(d0.hi[1]) + std::abs(d0.lo[2]) + std::abs(d0.hi[2]) + 1) >
          std::numeric_limits<int>::max())
        throw DataError(
            h_.name + ": level " + std::to_string(top_) +
            " index space exceeds the int range (ratio to level 0: " + std::to_string(r) + ")");
      ratio_to_top_[static_cast<std::size_t>(l)] = static_cast<int>(r);
    }
    fine_domain_ = d0.refine(ratio_to_top_[0]);
    for (int l = 1; l <= top_; ++l) {
      const Box expect = d0.refine(h_.ratio_between(0, l));
      if (!(h_.levels[static_cast<std::size_t>(l)].domain == expect))
        throw DataError(h_.name + ": level " + std::to_string(l) + " domain " +
                        h_.levels[static_cast<std::size_t>(l)].domain.str() +
                        " is not level 0's domain refined by the ratios (expected " + expect.str() +
                        ")");
    }
  }

  void compute_fine_boxes() {
    fine_.resize(static_cast<std::size_t>(top_) + 1);
    for (int l = 0; l <= top_; ++l) {
      const auto& grids = h_.levels[static_cast<std::size_t>(l)].grids;
      auto& f = fine_[static_cast<std::size_t>(l)];
      f.reserve(grids.size());
      const Box& dom = h_.levels[static_cast<std::size_t>(l)].domain;
      for (std::size_t i = 0; i < grids.size(); ++i) {
        const Box& b = grids[i].box;
        if (b.empty() || !dom.contains(b))
          throw DataError(h_.name + ": " + level_grid(l, static_cast<int>(i)) + ": box " + b.str() +
                          (b.empty() ? " is empty" : " lies outside the level domain ") +
                          (b.empty() ? "" : dom.str()));
        f.push_back(b.refine(ratio_to_top_[static_cast<std::size_t>(l)]));
      }
    }
  }

  // Estimated final cost of each grid's region once the finer levels nested in it are inserted:
  // its own cells' cost, minus the cost of the cells finer grids cover, plus those grids'
  // estimates. Split planes balance these, so the tree is balanced in what renderers will pay.
  // (Exact when every grid lies inside one coarser grid; a grid across several is apportioned
  // by volume.)
  void compute_weights() {
    weight_.resize(static_cast<std::size_t>(top_) + 1);
    for (int l = top_; l >= 0; --l) {
      const auto& grids = h_.levels[static_cast<std::size_t>(l)].grids;
      auto& w = weight_[static_cast<std::size_t>(l)];
      w.resize(grids.size());
      const double cc = cell_cost(h_, l);
      for (std::size_t i = 0; i < grids.size(); ++i)
        w[i] = volume(grids[i].box) * cc;
      if (l == top_) continue;
      const int r = h_.levels[static_cast<std::size_t>(l)].ratio_to_next;
      const auto& fine_grids = h_.levels[static_cast<std::size_t>(l) + 1].grids;
      const auto& fw = weight_[static_cast<std::size_t>(l) + 1];
      const auto& boxes = fine_[static_cast<std::size_t>(l)];
      const auto& child_boxes = fine_[static_cast<std::size_t>(l) + 1];
      for (std::size_t c = 0; c < fine_grids.size(); ++c) {
        const Box& fb = child_boxes[c];
        const double covered_coarse_cost =
            volume(fine_grids[c].box) / (static_cast<double>(r) * r * r) * cc;
        const double gain = fw[c] - covered_coarse_cost;
        double covered = 0.0;
        for (int p : index_[static_cast<std::size_t>(l)]->intersecting(fb)) {
          const double frac = volume(boxes[static_cast<std::size_t>(p)].intersect(fb)) / volume(fb);
          w[static_cast<std::size_t>(p)] += frac * gain;
          covered += frac;
        }
        // A leaf-only hierarchy's fine grids lie in holes of the coarser level: what no coarser
        // grid carries still counts in the total.
        orphan_weight_ += std::max(0.0, 1.0 - covered) * fw[c];
      }
    }
  }

  void make_leaf(int n, int level, int grid) {
    Node& node = nodes_[static_cast<std::size_t>(n)];
    node.axis = -1;
    node.left = node.right = -1;
    node.level = level;
    node.grid = grid;
  }

  // Cost per fine cell (of level top_) of a level's cells.
  [[nodiscard]] double density(int level) const {
    const double r = ratio_to_top_[static_cast<std::size_t>(level)];
    return cell_cost(h_, level) / (r * r * r);
  }

  void insert_level(int l) {
    const auto& f = fine_[static_cast<std::size_t>(l)];
    if (f.empty()) return;
    std::vector<Work> stack;
    Work first{0, {}, {}};
    first.grids.reserve(f.size());
    for (std::size_t i = 0; i < f.size(); ++i)
      first.grids.push_back(static_cast<int>(i));
    if (l < top_) {
      const auto& ff = fine_[static_cast<std::size_t>(l) + 1];
      first.finer.reserve(ff.size());
      for (std::size_t i = 0; i < ff.size(); ++i)
        first.finer.push_back(static_cast<int>(i));
    }
    stack.push_back(std::move(first));
    while (!stack.empty()) {
      Work w = std::move(stack.back());
      stack.pop_back();
      const Box box = nodes_[static_cast<std::size_t>(w.node)].box;
      // Grids of one level are disjoint, so a grid containing the node is its only grid: the
      // node (leaf or interior with its whole subtree) becomes a leaf of that grid.
      if (f[static_cast<std::size_t>(w.grids.front())].contains(box)) {
        if (w.grids.size() > 1) throw_overlap(l, w.grids[0], w.grids[1]);
        make_leaf(w.node, l, w.grids.front());
        continue;
      }
      if (nodes_[static_cast<std::size_t>(w.node)].axis < 0) split_leaf(w.node, l, w);
      const Node& node = nodes_[static_cast<std::size_t>(w.node)];
      const int children[2] = {node.left, node.right};
      for (int c : children) {
        const Box cb = nodes_[static_cast<std::size_t>(c)].box;
        Work cw{c, {}, {}};
        for (int g : w.grids)
          if (f[static_cast<std::size_t>(g)].intersects(cb)) cw.grids.push_back(g);
        if (cw.grids.empty()) continue;
        for (int g : w.finer)
          if (fine_[static_cast<std::size_t>(l) + 1][static_cast<std::size_t>(g)].intersects(cb))
            cw.finer.push_back(g);
        stack.push_back(std::move(cw));
      }
    }
  }

  [[noreturn]] void throw_overlap(int l, int a, int b) const {
    const auto& g = h_.levels[static_cast<std::size_t>(l)].grids;
    throw DataError(h_.name + ": " + level_grid(l, a) + " and grid " + std::to_string(b) +
                    " overlap: " + g[static_cast<std::size_t>(a)].box.str() + " and " +
                    g[static_cast<std::size_t>(b)].box.str());
  }

  // Splits leaf n, partially covered by the level-l grids of `w`. Candidate planes: the faces of
  // those grids (the paper's splits), faces of the next level's grids and the cost median, the
  // last two only where they fall on cell boundaries of the leaf's level (any such plane is
  // legal, as finer levels align to it too). The estimated final cost of a region is the leaf's
  // current cost density plus, spread uniformly over each box, what each level-l grid adds and
  // what each level-(l+1) grid (with everything nested in it) adds on top of level l.
  void split_leaf(int n, int l, const Work& w) {
    const Node leaf = nodes_[static_cast<std::size_t>(n)];
    const Box& b = leaf.box;
    const auto& f = fine_[static_cast<std::size_t>(l)];
    const double bg = leaf.level >= 0 ? density(leaf.level) : 0.0;
    const double dl = density(l);
    // Both halves keep the leaf's grid, or get level l's where no grid was: planes must fall on
    // cell boundaries of that level.
    const int align = ratio_to_top_[static_cast<std::size_t>(leaf.level >= 0 ? leaf.level : l)];
    // How much this node's balance matters: fully for nodes holding 1/16 of the estimated total
    // or more (what domain-block decomposition into up to 16 subtrees splits), less below,
    // where avoiding cuts (more patches) wins.
    const auto& wt = weight_[static_cast<std::size_t>(l)];
    double estimate = bg * volume(b);
    for (int g : w.grids) {
      const Box& fb = f[static_cast<std::size_t>(g)];
      const double v = volume(fb.intersect(b));
      estimate += std::max(0.0, wt[static_cast<std::size_t>(g)] * v / volume(fb) - bg * v);
    }
    const double sig = std::min(1.0, 16.0 * estimate / estimated_total_);
    // Where balance matters, the cost estimate resolves level l + 1's grids (each with what is
    // nested in it); elsewhere each level-l grid carries its whole estimate, which is cheaper.
    const bool detailed = l < top_ && sig >= 1.0 / 16.0;
    std::vector<Item>& items = scratch_items_;
    items.clear();
    double total = bg * volume(b);
    for (int g : w.grids) {
      const Box& fb = f[static_cast<std::size_t>(g)];
      const Box c = fb.intersect(b);
      const double v = volume(c);
      const double add =
          detailed ? v * (dl - bg)
                   : std::max(0.0, wt[static_cast<std::size_t>(g)] * v / volume(fb) - bg * v);
      items.push_back({c, add, 1.0, true});
      total += add;
    }
    if (detailed) {
      const auto& ff = fine_[static_cast<std::size_t>(l) + 1];
      const auto& fw = weight_[static_cast<std::size_t>(l) + 1];
      for (int g : w.finer) {
        const Box& fb = ff[static_cast<std::size_t>(g)];
        const Box c = fb.intersect(b);
        const double add = fw[static_cast<std::size_t>(g)] / volume(fb) - dl;
        items.push_back({c, volume(c) * std::max(0.0, add), 1.0, false});
        total += items.back().w;
      }
    }
    // Near the root replication matters too, so every grid the plane would cut counts, not only
    // those of levels l and l + 1 (the finer ones add no cost of their own: it is in l + 1's).
    // Those are kept apart as bare boxes: they only count cuts, and there may be many.
    std::vector<Box>& cut_only = scratch_cut_only_;
    cut_only.clear();
    if (sig >= 1.0)
      for (int m = l + 2; m <= top_; ++m)
        for (int g : index_[static_cast<std::size_t>(m)]->intersecting(b))
          cut_only.push_back(
              fine_[static_cast<std::size_t>(m)][static_cast<std::size_t>(g)].intersect(b));
    auto& [by_lo, by_hi, a_lo, b_lo, c_lo, a_hi, b_hi, c_hi, w_hi, x_lo, x_hi, cand] = scratch_;
    double best_score = std::numeric_limits<double>::infinity();
    int best_axis = -1, best_p = 0;
    auto prefix = [](const std::vector<Event>& ev, std::vector<int>& x, std::vector<double>& pa,
                     std::vector<double>& pb, std::vector<double>& pc, std::vector<double>* pw) {
      const std::size_t m = ev.size();
      x.resize(m);
      pa.assign(m + 1, 0.0);
      pb.assign(m + 1, 0.0);
      pc.assign(m + 1, 0.0);
      if (pw) pw->assign(m + 1, 0.0);
      for (std::size_t i = 0; i < m; ++i) {
        x[i] = ev[i].x;
        pa[i + 1] = pa[i] + ev[i].a;
        pb[i + 1] = pb[i] + ev[i].bb;
        pc[i + 1] = pc[i] + ev[i].cut;
        if (pw) (*pw)[i + 1] = (*pw)[i] + ev[i].w;
      }
    };
    for (int a = 0; a < 3; ++a) {
      if (b.length(a) < 2) continue;
      by_lo.clear();
      by_hi.clear();
      cand.clear();
      for (const Item& it : items) {
        const int lo = it.c.lo[a], hi1 = it.c.hi[a] + 1;
        const double len = hi1 - lo;
        const Event e{lo, it.w / len, it.w * lo / len, it.cut, it.w};
        by_lo.push_back(e);
        by_hi.push_back(e);
        by_hi.back().x = hi1;
        for (int p : {lo, hi1})
          if (p > b.lo[a] && p <= b.hi[a] && (it.face || Box::floor_mod(p, align) == 0))
            cand.push_back(p);
      }
      auto& [co_lo, co_hi] = scratch_cut_faces_;
      co_lo.clear();
      co_hi.clear();
      for (const Box& c : cut_only) {
        co_lo.push_back(c.lo[a]);
        co_hi.push_back(c.hi[a] + 1);
      }
      std::sort(co_lo.begin(), co_lo.end());
      std::sort(co_hi.begin(), co_hi.end());
      // Boxes of cut_only straddling plane p: lo < p minus hi1 <= p.
      auto cut_only_at = [&](int p) {
        return static_cast<double>(
            (std::lower_bound(co_lo.begin(), co_lo.end(), p) - co_lo.begin()) -
            (std::upper_bound(co_hi.begin(), co_hi.end(), p) - co_hi.begin()));
      };
      // Few items (carving one or two grids out of a leaf, the common case) are summed
      // directly; many are swept with prefix sums over their sorted faces.
      const bool few = items.size() <= 12;
      if (!few) {
        auto by_x = [](const Event& u, const Event& v) { return u.x < v.x; };
        std::sort(by_lo.begin(), by_lo.end(), by_x);
        std::sort(by_hi.begin(), by_hi.end(), by_x);
        prefix(by_lo, x_lo, a_lo, b_lo, c_lo, nullptr);
        prefix(by_hi, x_hi, a_hi, b_hi, c_hi, &w_hi);
      }
      const double bg_per_plane = bg * volume(b) / b.length(a);
      // Estimated cost left of plane p (cells < p) and the cut penalty there.
      auto eval = [&](int p, double& cut) {
        if (few) {
          double left = bg_per_plane * (p - b.lo[a]);
          cut = 0.0;
          for (const Item& it : items) {
            const int lo = it.c.lo[a], hi1 = it.c.hi[a] + 1;
            if (hi1 <= p) {
              left += it.w;
            } else if (lo < p) {
              left += it.w * (p - lo) / (hi1 - lo);
              cut += it.cut;
            }
          }
          return left;
        }
        const auto i = static_cast<std::size_t>(std::lower_bound(x_lo.begin(), x_lo.end(), p) -
                                                x_lo.begin()); // lo < p
        const auto j = static_cast<std::size_t>(std::upper_bound(x_hi.begin(), x_hi.end(), p) -
                                                x_hi.begin()); // hi1 <= p
        cut = std::max(0.0, c_lo[i] - c_hi[j]);
        return w_hi[j] + p * (a_lo[i] - a_hi[j]) - (b_lo[i] - b_hi[j]) +
               bg_per_plane * (p - b.lo[a]);
      };
      // The cost median, rounded both ways onto the leaf level's cell boundaries.
      int lo = b.lo[a] + 1, hi = b.hi[a];
      while (lo < hi) {
        const int mid = lo + (hi - lo) / 2;
        double cut = 0.0;
        if (eval(mid, cut) >= 0.5 * total)
          hi = mid;
        else
          lo = mid + 1;
      }
      for (int p : {lo - 1, lo}) {
        const int down = Box::floor_div(p, align) * align;
        for (int q : {down, down + align})
          if (q > b.lo[a] && q <= b.hi[a]) cand.push_back(q);
      }
      std::sort(cand.begin(), cand.end());
      cand.erase(std::unique(cand.begin(), cand.end()), cand.end());
      for (int p : cand) {
        double cut = 0.0;
        const double left = eval(p, cut);
        if (!cut_only.empty()) cut += cut_only_at(p);
        const double balance = total > 0 ? std::max(left, total - left) / total : 0.0;
        const double score =
            (sig + 0.25 * (1.0 - sig)) * balance +
            cut * (sig * options_.cut_penalty / total_grids_ +
                   (1.0 - sig) / static_cast<double>(items.size() + cut_only.size()));
        if (score < best_score) {
          best_score = score;
          best_axis = a;
          best_p = p;
        }
      }
    }
    // No face inside the leaf: every grid covers it, and grids of one level do not overlap.
    if (best_axis < 0) throw_overlap(l, w.grids[0], w.grids.size() > 1 ? w.grids[1] : w.grids[0]);
    if (Box::floor_mod(best_p, align) != 0) {
      int culprit = w.grids[0];
      for (int g : w.grids) {
        const Box& fb = f[static_cast<std::size_t>(g)];
        if (fb.lo[best_axis] == best_p || fb.hi[best_axis] + 1 == best_p) culprit = g;
      }
      throw DataError(h_.name + ": " + level_grid(l, culprit) + " box " +
                      h_.levels[static_cast<std::size_t>(l)]
                          .grids[static_cast<std::size_t>(culprit)]
                          .box.str() +
                      " partially refines cells of level " + std::to_string(leaf.level) + " grid " +
                      std::to_string(leaf.grid) + " (not aligned to them, or not nested in level " +
                      std::to_string(l - 1) + ")");
    }
    split_node(n, best_axis, best_p);
  }

  void split_node(int n, int axis, int p) {
    Node lchild = nodes_[static_cast<std::size_t>(n)], rchild = lchild;
    lchild.box.hi[axis] = p - 1;
    rchild.box.lo[axis] = p;
    const int li = static_cast<int>(nodes_.size());
    nodes_.push_back(lchild);
    nodes_.push_back(rchild);
    Node& node = nodes_[static_cast<std::size_t>(n)];
    node.axis = axis;
    node.split = p;
    node.left = li;
    node.right = li + 1;
    node.level = node.grid = -1;
  }

  // Halves leaves costing more than `fraction` of the total (at the middle of their longest
  // axis, on a cell boundary of their level) while the halves keep at least kMinPatchCells.
  void split_costly_leaves(double fraction) {
    if (!(fraction > 0.0)) return;
    std::vector<int> leaves, stack{0};
    double total = 0.0;
    while (!stack.empty()) {
      const int n = stack.back();
      stack.pop_back();
      const Node& node = nodes_[static_cast<std::size_t>(n)];
      if (node.axis >= 0) {
        stack.push_back(node.left);
        stack.push_back(node.right);
      } else if (node.level >= 0) {
        leaves.push_back(n);
        total += volume(node.box) * density(node.level);
      }
    }
    const double limit = total * fraction;
    while (!leaves.empty()) {
      const int n = leaves.back();
      leaves.pop_back();
      const Node node = nodes_[static_cast<std::size_t>(n)];
      const int r = ratio_to_top_[static_cast<std::size_t>(node.level)];
      const Box cells = node.box.coarsen(r);
      if (volume(node.box) * density(node.level) <= limit || cells.num_cells() < 2 * kMinPatchCells)
        continue;
      int axis = 0;
      for (int a = 1; a < 3; ++a)
        if (cells.length(a) > cells.length(axis)) axis = a;
      split_node(n, axis, (cells.lo[axis] + cells.length(axis) / 2) * r);
      leaves.push_back(nodes_[static_cast<std::size_t>(n)].left);
      leaves.push_back(nodes_[static_cast<std::size_t>(n)].right);
    }
  }

  KdTree finish() {
    KdTree t;
    t.max_level_ = top_;
    // Pre-order renumbering (left before right) drops the subtrees replaced by leaves.
    std::vector<int> order;
    std::vector<int> depth_of;
    order.reserve(nodes_.size());
    depth_of.reserve(nodes_.size());
    t.patches_.reserve(nodes_.size() / 2 + 1);
    std::vector<int> remap(nodes_.size(), -1);
    std::vector<std::pair<int, int>> stack{{0, 0}};
    while (!stack.empty()) {
      auto [n, d] = stack.back();
      stack.pop_back();
      remap[static_cast<std::size_t>(n)] = static_cast<int>(order.size());
      order.push_back(n);
      depth_of.push_back(d);
      const Node& node = nodes_[static_cast<std::size_t>(n)];
      if (node.axis >= 0) {
        stack.emplace_back(node.right, d + 1);
        stack.emplace_back(node.left, d + 1);
      }
    }
    t.nodes_.resize(order.size());
    t.split_world_.assign(order.size(), 0.0);
    KdTreeStats& s = t.stats_;
    double leaf_depth_sum = 0.0;
    for (std::size_t i = 0; i < order.size(); ++i) {
      const Node& src = nodes_[static_cast<std::size_t>(order[i])];
      KdNode& dst = t.nodes_[i];
      dst.fine_box = src.box;
      if (src.axis >= 0) {
        dst.axis = src.axis;
        dst.split = src.split;
        dst.left = remap[static_cast<std::size_t>(src.left)];
        dst.right = remap[static_cast<std::size_t>(src.right)];
        Box plane = src.box;
        plane.lo[src.axis] = src.split;
        t.split_world_[i] = h_.world_bounds(top_, plane).first[static_cast<std::size_t>(src.axis)];
        continue;
      }
      ++s.leaves;
      leaf_depth_sum += depth_of[i];
      s.depth = std::max(s.depth, depth_of[i]);
      if (src.level < 0) {
        ++s.empty_leaves;
        continue;
      }
      Patch p;
      p.grid = {
          src.level,
          grid_ids_.empty()
              ? src.grid
              : grid_ids_[static_cast<std::size_t>(src.level)][static_cast<std::size_t>(src.grid)]};
      p.fine_box = src.box;
      p.box = src.box.coarsen(ratio_to_top_[static_cast<std::size_t>(src.level)]);
      AMRVR_ASSERT(p.box.refine(ratio_to_top_[static_cast<std::size_t>(src.level)]) == src.box);
      p.cost = patch_cost(h_, src.level, p.box);
      dst.patch = static_cast<int>(t.patches_.size());
      dst.cost = p.cost;
      t.patches_.push_back(p);
    }
    // Children follow their parent in pre-order, so a reverse sweep sums costs bottom-up.
    double bal_sum = 0.0, top_sum = 0.0;
    int bal_n = 0, top_n = 0;
    for (std::size_t i = order.size(); i-- > 0;) {
      KdNode& n = t.nodes_[i];
      if (n.axis < 0) continue;
      const double cl = t.nodes_[static_cast<std::size_t>(n.left)].cost;
      const double cr = t.nodes_[static_cast<std::size_t>(n.right)].cost;
      n.cost = cl + cr;
      if (n.cost > 0) {
        const double b = std::max(cl, cr) / n.cost;
        bal_sum += b;
        ++bal_n;
        if (depth_of[i] < 4) {
          top_sum += b;
          ++top_n;
        }
      }
    }
    t.root_ = 0;
    t.depth_ = s.depth;
    s.patches = static_cast<int>(t.patches_.size());
    s.mean_leaf_depth = s.leaves > 0 ? leaf_depth_sum / s.leaves : 0.0;
    s.log2_leaves = s.leaves > 0 ? std::log2(static_cast<double>(s.leaves)) : 0.0;
    s.balance = bal_n > 0 ? bal_sum / bal_n : 0.5;
    s.top_balance = top_n > 0 ? top_sum / top_n : 0.5;
    return t;
  }

  const Hierarchy& h_;
  KdTreeOptions options_;
  std::vector<std::vector<int>> grid_ids_;
  int top_ = 0;
  std::vector<std::unique_ptr<amr::BoxIndex>> index_; // per level, over fine_
  double total_grids_ = 0.0;                          // grids of levels 0..top_
  double estimated_total_ = 0.0;                      // estimated cost of the whole tree
  double orphan_weight_ = 0.0; // estimates of fine grids no coarser grid carries (leaf-only)
  Box fine_domain_;
  std::vector<int> ratio_to_top_;           // per level: ratio to level top_
  std::vector<std::vector<Box>> fine_;      // per level, per grid: box in top_'s space
  std::vector<std::vector<double>> weight_; // per level, per grid: estimated final cost
  std::vector<Node> nodes_;
  // split_leaf's buffers, kept to avoid reallocation (first-touch page faults are costly).
  std::vector<Item> scratch_items_;
  std::vector<Box> scratch_cut_only_;
  std::pair<std::vector<int>, std::vector<int>> scratch_cut_faces_;
  Scratch scratch_;
};

KdTree KdTree::build(const Hierarchy& h, int max_level) {
  return KdTreeBuilder(h, max_level, KdTreeOptions{}).run();
}

KdTree KdTree::build(const Hierarchy& h, int max_level, const KdTreeOptions& options) {
  return KdTreeBuilder(h, max_level, options).run();
}

KdTree KdTree::build(const Hierarchy& h, int max_level, const KdTreeOptions& options,
                     const GridMask& keep) {
  // The kept grids as a hierarchy of their own (structure only); its patches then name the
  // grids of `h` again.
  Hierarchy view;
  view.name = h.name;
  view.kind = h.kind;
  view.fields = h.fields;
  view.prob_lo = h.prob_lo;
  view.prob_hi = h.prob_hi;
  std::vector<std::vector<int>> ids(h.levels.size());
  for (std::size_t l = 0; l < h.levels.size(); ++l) {
    const amr::Level& src = h.levels[l];
    amr::Level lv{src.domain, src.ratio_to_next, {}};
    for (std::size_t i = 0; i < src.grids.size(); ++i) {
      if (l < keep.size() && i < keep[l].size() && keep[l][i] == 0) {
        if (h.kind == amr::HierarchyKind::LeafOnly)
          throw DataError(h.name + ": level " + std::to_string(l) + " grid " + std::to_string(i) +
                          " left out: a leaf-only hierarchy has no data under it (no level of "
                          "detail)");
        continue;
      }
      lv.grids.push_back(src.grids[i]);
      ids[l].push_back(static_cast<int>(i));
    }
    view.levels.push_back(std::move(lv));
  }
  KdTreeBuilder b(view, max_level, options);
  b.set_grid_ids(std::move(ids));
  return b.run();
}

bool KdTree::right_first(int node, const Viewpoint& view) const {
  const KdNode& n = nodes_[static_cast<std::size_t>(node)];
  AMRVR_ASSERT(n.axis >= 0);
  const double v = view.v[static_cast<std::size_t>(n.axis)];
  // Orthographic: the side the view direction points to is farther. Perspective: the side the
  // eye is not on is behind the plane.
  if (view.orthographic) return v > 0.0;
  return v < split_world_[static_cast<std::size_t>(node)];
}

std::vector<int> KdTree::back_to_front_nodes(const Viewpoint& view,
                                             const std::vector<char>& stop) const {
  std::vector<int> out;
  if (root_ < 0) return out;
  std::vector<int> stack{root_};
  while (!stack.empty()) {
    const int n = stack.back();
    stack.pop_back();
    const KdNode& node = nodes_[static_cast<std::size_t>(n)];
    if (node.axis < 0 || (!stop.empty() && stop[static_cast<std::size_t>(n)] != 0)) {
      out.push_back(n);
      continue;
    }
    // The stack is LIFO: push the near child first so the far one is visited first.
    if (right_first(n, view)) {
      stack.push_back(node.left);
      stack.push_back(node.right);
    } else {
      stack.push_back(node.right);
      stack.push_back(node.left);
    }
  }
  return out;
}

std::vector<int> KdTree::back_to_front_view(const Viewpoint& view) const {
  std::vector<int> out;
  out.reserve(patches_.size());
  for (int n : back_to_front_nodes(view, {})) {
    const int p = nodes_[static_cast<std::size_t>(n)].patch;
    if (p >= 0) out.push_back(p);
  }
  return out;
}

std::vector<int> KdTree::back_to_front(const amr::Vec3d& eye_world) const {
  return back_to_front_view(Viewpoint::eye(eye_world));
}

std::vector<int> KdTree::back_to_front_ortho(const amr::Vec3d& view_dir) const {
  return back_to_front_view(Viewpoint::direction(view_dir));
}

} // namespace amrvr::spatial
