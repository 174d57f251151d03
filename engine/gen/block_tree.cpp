#include "gen/block_tree.hpp"

#include "amr/memory_source.hpp"

#include <glm/geometric.hpp>

#include <cmath>

namespace amrvr::gen {

amr::Hierarchy make_block_tree(const BlockTreeOptions& o) {
  amr::Hierarchy h;
  h.name = "block tree";
  h.kind = amr::HierarchyKind::LeafOnly;
  h.fields = {"density"};
  const int n = o.block_cells;
  const int levels = static_cast<int>(o.radius.size()) + 1;
  for (int l = 0; l < levels; ++l) {
    amr::Level level;
    for (int d = 0; d < 3; ++d)
      level.domain.hi[d] = (o.root_blocks[d] * n << l) - 1;
    level.ratio_to_next = l + 1 < levels ? 2 : 0;
    h.levels.push_back(level);
  }
  // Depth first from each root block, children in place of their parent.
  struct Node {
    int level;
    amr::IntVect loc;
  };
  std::vector<Node> stack;
  for (int z = o.root_blocks[2] - 1; z >= 0; --z)
    for (int y = o.root_blocks[1] - 1; y >= 0; --y)
      for (int x = o.root_blocks[0] - 1; x >= 0; --x)
        stack.push_back({0, {x, y, z}});
  while (!stack.empty()) {
    const Node b = stack.back();
    stack.pop_back();
    double r2 = 0.0;
    for (int d = 0; d < 3; ++d) {
      const double c = (b.loc[d] + 0.5) / (o.root_blocks[d] << b.level) - 0.5;
      r2 += c * c;
    }
    if (b.level + 1 < levels && r2 < o.radius[static_cast<std::size_t>(b.level)] *
                                         o.radius[static_cast<std::size_t>(b.level)]) {
      for (int k = 7; k >= 0; --k)
        stack.push_back({b.level + 1,
                         {2 * b.loc[0] + (k & 1), 2 * b.loc[1] + ((k >> 1) & 1),
                          2 * b.loc[2] + ((k >> 2) & 1)}});
      continue;
    }
    const amr::IntVect lo{b.loc[0] * n, b.loc[1] * n, b.loc[2] * n};
    h.levels[static_cast<std::size_t>(b.level)].grids.push_back(
        {amr::Box{lo, {lo[0] + n - 1, lo[1] + n - 1, lo[2] + n - 1}}, {}});
  }
  amr::fill_from_function(h, [](int, const amr::Vec3d& p) {
    const amr::Vec3d c = p - amr::Vec3d{0.5, 0.5, 0.5};
    return 1.0 + std::exp(-20.0 * glm::dot(c, c));
  });
  return h;
}

} // namespace amrvr::gen
