#pragma once
// Assigning the patches of a homogenizing kd-tree to n rendering nodes (§3.3), with the order in
// which their partial images composite (back to front, `over`).
//
//  cost-range   (§3.3.1, view-dependent): the back-to-front patch order laid out as a cost
//               interval, cut into n equal sub-intervals; a patch goes to the node whose
//               sub-interval holds its midpoint (so at least half of it). Node i's patches all
//               lie behind node i+1's, so partial images composite in node index order.
//  domain-block (§3.3.2, view-independent): a priority queue starting with the root repeatedly
//               replaces its most expensive splittable subtree by its two children until it
//               holds n subtrees (or only leaves remain: then fewer than n nodes get work);
//               rendering node i gets the i-th subtree in left-first pre-order. The compositing
//               order is the subtrees' back-to-front order for the given viewpoint.
//
// Metrics: imbalance = max node cost / mean node cost (mean over all n nodes, so an idle node
// counts); each node loads the distinct grids its patches show; replication = sum over nodes of
// grids loaded / distinct grids shown by any patch (1 = no grid loaded twice).
#include "spatial/kd_tree.hpp"

#include <string>
#include <vector>

namespace amrvr::spatial {

enum class DecompositionMethod { CostRange, DomainBlock };

// "cost-range" / "domain-block"; parse throws DataError naming the valid names.
[[nodiscard]] std::string to_string(DecompositionMethod m);
[[nodiscard]] DecompositionMethod parse_decomposition_method(const std::string& s);

struct Decomposition {
  DecompositionMethod method = DecompositionMethod::CostRange;
  int num_nodes = 0;
  // Per rendering node: its patches (indices into tree.patches()) in back-to-front order for
  // the viewpoint the decomposition was made for.
  std::vector<std::vector<int>> node_patches;
  // Domain-block only: per rendering node its subtree root (kd node index), -1 for idle nodes.
  std::vector<int> node_subtree;
  // Rendering node indices back to front: composite their images in this order.
  std::vector<int> compositing_order;
  std::vector<double> node_cost;
  std::vector<std::vector<amr::GridRef>> node_grids; // distinct, sorted by (level, index)

  double total_cost = 0.0;
  double imbalance = 0.0;   // max / mean node cost
  int distinct_grids = 0;   // grids shown by at least one patch
  int grid_loads = 0;       // sum over nodes of node_grids sizes
  double replication = 0.0; // grid_loads / distinct_grids
};

// n >= 1 (AMRVR_ASSERT). Both are deterministic for a given tree and viewpoint.
[[nodiscard]] Decomposition decompose_cost_range(const KdTree& tree, int n, const Viewpoint& view);
[[nodiscard]] Decomposition decompose_domain_block(const KdTree& tree, int n,
                                                   const Viewpoint& view);
[[nodiscard]] Decomposition decompose(const KdTree& tree, DecompositionMethod method, int n,
                                      const Viewpoint& view);

// Domain-block's view-independent subtree roots, in left-first pre-order (the node assignment).
[[nodiscard]] std::vector<int> domain_block_subtrees(const KdTree& tree, int n);

} // namespace amrvr::spatial
