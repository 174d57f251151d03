#include "spatial/decomposition.hpp"

#include "core/error.hpp"

#include <algorithm>
#include <queue>

namespace amrvr::spatial {

std::string to_string(DecompositionMethod m) {
  return m == DecompositionMethod::CostRange ? "cost-range" : "domain-block";
}

DecompositionMethod parse_decomposition_method(const std::string& s) {
  if (s == "cost-range") return DecompositionMethod::CostRange;
  if (s == "domain-block") return DecompositionMethod::DomainBlock;
  throw DataError("unknown decomposition method '" + s + "' (expected cost-range or domain-block)");
}

namespace {

bool grid_less(const amr::GridRef& a, const amr::GridRef& b) {
  return a.level != b.level ? a.level < b.level : a.index < b.index;
}

void finish_metrics(const KdTree& tree, Decomposition& d) {
  const auto& patches = tree.patches();
  const auto n = static_cast<std::size_t>(d.num_nodes);
  d.node_cost.assign(n, 0.0);
  d.node_grids.assign(n, {});
  std::vector<amr::GridRef> all;
  for (std::size_t i = 0; i < n; ++i) {
    auto& grids = d.node_grids[i];
    for (int p : d.node_patches[i]) {
      d.node_cost[i] += patches[static_cast<std::size_t>(p)].cost;
      grids.push_back(patches[static_cast<std::size_t>(p)].grid);
    }
    std::sort(grids.begin(), grids.end(), grid_less);
    grids.erase(std::unique(grids.begin(), grids.end()), grids.end());
    d.grid_loads += static_cast<int>(grids.size());
    all.insert(all.end(), grids.begin(), grids.end());
  }
  std::sort(all.begin(), all.end(), grid_less);
  all.erase(std::unique(all.begin(), all.end()), all.end());
  d.distinct_grids = static_cast<int>(all.size());
  d.total_cost = 0.0;
  double max_cost = 0.0;
  for (double c : d.node_cost) {
    d.total_cost += c;
    max_cost = std::max(max_cost, c);
  }
  const double mean = d.total_cost / static_cast<double>(d.num_nodes);
  d.imbalance = mean > 0 ? max_cost / mean : 1.0;
  d.replication = d.distinct_grids > 0 ? static_cast<double>(d.grid_loads) / d.distinct_grids : 1.0;
}

} // namespace

Decomposition decompose_cost_range(const KdTree& tree, int n, const Viewpoint& view) {
  AMRVR_ASSERT(n >= 1);
  Decomposition d;
  d.method = DecompositionMethod::CostRange;
  d.num_nodes = n;
  d.node_patches.assign(static_cast<std::size_t>(n), {});
  const auto order = tree.back_to_front_view(view);
  const auto& patches = tree.patches();
  double total = 0.0;
  for (int p : order)
    total += patches[static_cast<std::size_t>(p)].cost;
  const double share = total / n;
  double start = 0.0;
  for (int p : order) {
    const double c = patches[static_cast<std::size_t>(p)].cost;
    const double mid = start + 0.5 * c;
    start += c;
    const int node = share > 0 ? std::clamp(static_cast<int>(mid / share), 0, n - 1) : 0;
    d.node_patches[static_cast<std::size_t>(node)].push_back(p);
  }
  d.compositing_order.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i)
    d.compositing_order[static_cast<std::size_t>(i)] = i;
  finish_metrics(tree, d);
  return d;
}

std::vector<int> domain_block_subtrees(const KdTree& tree, int n) {
  AMRVR_ASSERT(n >= 1);
  const auto& nodes = tree.nodes();
  // Most expensive first; among equal costs the lower index, so the split is deterministic.
  auto cheaper = [&](int a, int b) {
    const double ca = nodes[static_cast<std::size_t>(a)].cost;
    const double cb = nodes[static_cast<std::size_t>(b)].cost;
    return ca != cb ? ca < cb : a > b;
  };
  std::priority_queue<int, std::vector<int>, decltype(cheaper)> queue(cheaper);
  std::vector<int> done; // leaves taken out of the queue: they cannot be split further
  queue.push(tree.root());
  while (!queue.empty() && static_cast<int>(queue.size() + done.size()) < n) {
    const int top = queue.top();
    queue.pop();
    const KdNode& node = nodes[static_cast<std::size_t>(top)];
    if (node.axis < 0) {
      done.push_back(top);
      continue;
    }
    queue.push(node.left);
    queue.push(node.right);
  }
  while (!queue.empty()) {
    done.push_back(queue.top());
    queue.pop();
  }
  // nodes() is in left-first pre-order, so sorting by index gives the pre-order.
  std::sort(done.begin(), done.end());
  return done;
}

Decomposition decompose_domain_block(const KdTree& tree, int n, const Viewpoint& view) {
  AMRVR_ASSERT(n >= 1);
  Decomposition d;
  d.method = DecompositionMethod::DomainBlock;
  d.num_nodes = n;
  d.node_patches.assign(static_cast<std::size_t>(n), {});
  d.node_subtree.assign(static_cast<std::size_t>(n), -1);
  const auto subtrees = domain_block_subtrees(tree, n);
  std::vector<char> stop(tree.nodes().size(), 0);
  std::vector<int> owner(tree.nodes().size(), -1);
  for (std::size_t i = 0; i < subtrees.size(); ++i) {
    stop[static_cast<std::size_t>(subtrees[i])] = 1;
    owner[static_cast<std::size_t>(subtrees[i])] = static_cast<int>(i);
    d.node_subtree[i] = subtrees[i];
  }
  for (int s : tree.back_to_front_nodes(view, stop)) {
    const int node = owner[static_cast<std::size_t>(s)];
    AMRVR_ASSERT(node >= 0);
    d.compositing_order.push_back(node);
  }
  // Idle nodes (fewer subtrees than nodes) composite nothing; put them last.
  for (int i = static_cast<int>(subtrees.size()); i < n; ++i)
    d.compositing_order.push_back(i);
  // Each node's patches back to front: the whole-tree order restricted to its subtree.
  const auto& nodes = tree.nodes();
  std::vector<int> patch_owner(tree.patches().size(), -1);
  for (std::size_t i = 0; i < subtrees.size(); ++i) {
    std::vector<int> stack{subtrees[i]};
    while (!stack.empty()) {
      const int k = stack.back();
      stack.pop_back();
      const KdNode& node = nodes[static_cast<std::size_t>(k)];
      if (node.axis >= 0) {
        stack.push_back(node.left);
        stack.push_back(node.right);
      } else if (node.patch >= 0) {
        patch_owner[static_cast<std::size_t>(node.patch)] = static_cast<int>(i);
      }
    }
  }
  for (int p : tree.back_to_front_view(view)) {
    const int node = patch_owner[static_cast<std::size_t>(p)];
    AMRVR_ASSERT(node >= 0);
    d.node_patches[static_cast<std::size_t>(node)].push_back(p);
  }
  finish_metrics(tree, d);
  return d;
}

Decomposition decompose(const KdTree& tree, DecompositionMethod method, int n,
                        const Viewpoint& view) {
  return method == DecompositionMethod::CostRange ? decompose_cost_range(tree, n, view)
                                                  : decompose_domain_block(tree, n, view);
}

} // namespace amrvr::spatial
