// Leaf-only hierarchies (issue 18): validation accepts holes in coarse levels where finer levels
// cover them and names gaps and overlaps; the kd-tree, the CPU renderer (exact and slice) and the
// decompositions give a leaf-only hierarchy exactly what they give its nested equivalent.
#include "support/image_compare.hpp"
#include "support/leaf_only_hierarchy.hpp"
#include "support/render_oracles.hpp"

#include "amr/summary.hpp"
#include "amr/validate.hpp"
#include "core/error.hpp"
#include "render/cpu_renderer.hpp"
#include "render/level_of_detail.hpp"
#include "spatial/decomposition.hpp"
#include "spatial/kd_tree.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <tuple>

namespace amr = amrvr::amr;
namespace render = amrvr::render;
namespace spatial = amrvr::spatial;
using amr::Box;
using amr::HierarchyKind;

namespace {

std::string leaf_joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& m : v)
    s += m + "\n";
  return s;
}

// A patch as (level, fine box): grid indices differ between the two kinds.
using LeafPatchKey = std::tuple<int, std::array<int, 6>>;
std::vector<LeafPatchKey> leaf_patch_keys(const spatial::KdTree& t) {
  std::vector<LeafPatchKey> k;
  for (const auto& p : t.patches())
    k.emplace_back(p.grid.level,
                   std::array<int, 6>{p.fine_box.lo[0], p.fine_box.lo[1], p.fine_box.lo[2],
                                      p.fine_box.hi[0], p.fine_box.hi[1], p.fine_box.hi[2]});
  return k;
}

std::vector<render::Camera> leaf_views() {
  return {render::Camera::perspective({3.0, 2.6, 4.1}, {0.0, 1.0, 1.5}, {0, 0, 1}, 40.0),
          render::Camera::perspective({-0.4, 0.6, 1.0}, {1.0, 1.5, 2.0}, {0, 0, 1}, 100.0),
          render::Camera::orthographic({0.0, 1.0, 1.5}, {-0.3, -1.0, 0.45}, {0, 0, 1}, 3.5),
          render::Camera::orthographic({0.0, 1.0, 1.5}, {0, 0, 1}, {0, 1, 0}, 2.5)};
}

} // namespace

TEST_CASE("leaf-only: validation accepts the holes and refuses the same boxes marked nested") {
  const amr::Hierarchy nested = amrvr::test::block_hierarchy(HierarchyKind::Nested);
  amr::Hierarchy leaf = amrvr::test::block_hierarchy(HierarchyKind::LeafOnly);
  CHECK(amr::find_violations(nested).empty());
  CHECK_MESSAGE(amr::find_violations(leaf).empty(), leaf_joined(amr::find_violations(leaf)));
  CHECK(leaf.num_grids() == nested.num_grids() - 3);
  leaf.kind = HierarchyKind::Nested;
  const auto v = amr::find_violations(leaf);
  CHECK_MESSAGE(leaf_joined(v).find("is not nested in level 0") != std::string::npos,
                leaf_joined(v));
  CHECK_MESSAGE(leaf_joined(v).find("is not nested in level 1") != std::string::npos,
                leaf_joined(v));
}

TEST_CASE("leaf-only: a level with no grids is fine when finer levels cover its domain") {
  amr::Hierarchy h;
  h.name = "all-refined";
  h.kind = HierarchyKind::LeafOnly;
  h.fields = {"f"};
  h.levels = {{{{0, 0, 0}, {1, 1, 1}}, 2, {}}, {{{0, 0, 0}, {3, 3, 3}}, 0, {}}};
  h.levels[1].grids = {{Box{{0, 0, 0}, {1, 3, 3}}, {}}, {Box{{2, 0, 0}, {3, 3, 3}}, {}}};
  CHECK_MESSAGE(amr::find_violations(h).empty(), leaf_joined(amr::find_violations(h)));
  const auto tree = spatial::KdTree::build(h);
  CHECK(tree.stats().empty_leaves == 0);
  CHECK(tree.patches().size() == 2);
}

TEST_CASE("leaf-only: validation names gaps, same-level overlaps and unaligned leaves") {
  SUBCASE("a missing level-2 leaf leaves a gap named in finest cells") {
    amr::Hierarchy h = amrvr::test::block_hierarchy(HierarchyKind::LeafOnly);
    auto& g = h.levels[2].grids;
    g.erase(g.begin() + 3); // lo (12, 12, 8)
    const auto v = amr::find_violations(h);
    REQUIRE(v.size() == 1);
    CHECK(v[0] == "level 2 cells ((12,12,8) (15,15,11)): no grid of any level covers them (a "
                  "leaf-only hierarchy must cover the domain)");
    CHECK_THROWS_WITH_AS(amr::validate(h),
                         doctest::Contains("blocks-leaf-only: invalid AMR hierarchy"),
                         amrvr::DataError);
  }
  SUBCASE("a missing level-0 leaf") {
    amr::Hierarchy h = amrvr::test::block_hierarchy(HierarchyKind::LeafOnly);
    h.levels[0].grids.pop_back(); // lo (4, 4, 4): level 2 cells (16..31)^3
    const auto v = amr::find_violations(h);
    REQUIRE(!v.empty());
    // The hole comes in pieces, each named, all inside the missing block.
    for (const auto& m : v) {
      CAPTURE(m);
      CHECK(m.find("no grid of any level covers them") != std::string::npos);
      int lo[3], hi[3];
      REQUIRE(std::sscanf(m.c_str(), "level 2 cells ((%d,%d,%d) (%d,%d,%d))", &lo[0], &lo[1],
                          &lo[2], &hi[0], &hi[1], &hi[2]) == 6);
      for (int d = 0; d < 3; ++d) {
        CHECK(lo[d] >= 16);
        CHECK(hi[d] <= 31);
      }
    }
  }
  SUBCASE("two leaves of one level overlap") {
    amr::Hierarchy h = amrvr::test::block_hierarchy(HierarchyKind::LeafOnly);
    h.levels[1].grids.push_back({Box{{2, 0, 0}, {5, 3, 3}}, {}});
    const auto v = amr::find_violations(h);
    CHECK_MESSAGE(leaf_joined(v).find("level 1: grids 0 and 15 overlap: ((0,0,0) (3,3,3)) and "
                                      "((2,0,0) (5,3,3))") != std::string::npos,
                  leaf_joined(v));
  }
  SUBCASE("a leaf that partially refines a coarse cell") {
    amr::Hierarchy h = amrvr::test::block_hierarchy(HierarchyKind::LeafOnly);
    h.levels[2].grids[0].box = Box{{9, 8, 8}, {11, 11, 11}};
    const auto v = amr::find_violations(h);
    CHECK_MESSAGE(leaf_joined(v).find("level 2 grid 0: box ((9,8,8) (11,11,11)) partially refines "
                                      "level 1 cells") != std::string::npos,
                  leaf_joined(v));
    CHECK_MESSAGE(leaf_joined(v).find("level 2 cells ((8,8,8) (8,11,11)): no grid") !=
                      std::string::npos,
                  leaf_joined(v));
  }
  SUBCASE("leaves of different levels may overlap: the finest wins") {
    amr::Hierarchy h = amrvr::test::block_hierarchy(HierarchyKind::LeafOnly);
    h.levels[0].grids.push_back({Box{{0, 0, 0}, {3, 3, 3}}, {}});
    amr::fill_from_function(h, [](int, const amr::Vec3d&) { return 1.0; });
    CHECK(amr::find_violations(h).empty());
  }
}

TEST_CASE("leaf-only: the kd-tree has the nested equivalent's patches and no empty leaf") {
  const amr::Hierarchy nested = amrvr::test::block_hierarchy(HierarchyKind::Nested);
  const amr::Hierarchy leaf = amrvr::test::block_hierarchy(HierarchyKind::LeafOnly);
  const auto tn = spatial::KdTree::build(nested);
  const auto tl = spatial::KdTree::build(leaf);
  CHECK(tl.stats().empty_leaves == 0);
  auto kn = leaf_patch_keys(tn), kl = leaf_patch_keys(tl);
  std::sort(kn.begin(), kn.end());
  std::sort(kl.begin(), kl.end());
  CHECK(kn == kl);
  // Each patch shows the leaf with the same box in the other hierarchy.
  for (const auto& p : tl.patches())
    CHECK(leaf.grid(p.grid).box.contains(p.box));
}

TEST_CASE("leaf-only: coarser views are refused by the kd-tree and widened by resolve()") {
  const amr::Hierarchy leaf = amrvr::test::block_hierarchy(HierarchyKind::LeafOnly);
  CHECK_THROWS_WITH_AS(static_cast<void>(spatial::KdTree::build(leaf, 1)),
                       doctest::Contains("max level 1 would leave holes"), amrvr::DataError);
  spatial::KdTree::GridMask keep{{}, {}, {1, 0}};
  CHECK_THROWS_WITH_AS(static_cast<void>(spatial::KdTree::build(leaf, -1, {}, keep)),
                       doctest::Contains("level 2 grid 1 left out"), amrvr::DataError);
  render::FrameDescription f;
  f.width = f.height = 8;
  f.max_level = 0;
  f.lod_pixels = 4.0;
  const auto rf = render::resolve(f, leaf);
  CHECK(rf.max_level == 2);
  CHECK(rf.desc.lod_pixels == 0.0);
  CHECK(render::frame_tree(leaf, rf).patches().size() ==
        spatial::KdTree::build(leaf).patches().size());
}

namespace {

// Every leaf_views() camera, both CPU integrations, emission and dvr: the leaf-only image against
// the nested one's, within 1e-12 of the peak.
void check_leaf_only_images(render::Sampling sampling) {
  const amr::Hierarchy nested = amrvr::test::block_hierarchy(HierarchyKind::Nested);
  const amr::Hierarchy leaf = amrvr::test::block_hierarchy(HierarchyKind::LeafOnly);
  const auto tn = spatial::KdTree::build(nested);
  const auto tl = spatial::KdTree::build(leaf);
  int n = 0;
  for (const auto& cam : leaf_views())
    for (const auto integration : {render::CpuIntegration::Exact, render::CpuIntegration::Slice})
      for (const auto mode : {render::RenderMode::Emission, render::RenderMode::Dvr}) {
        CAPTURE(n++);
        render::FrameDescription f;
        f.camera = cam;
        f.width = 21;
        f.height = 15;
        f.mode = mode;
        f.sampling = sampling;
        f.samples_per_cell = 2.0;
        if (mode == render::RenderMode::Dvr)
          f.tf = render::TransferFunction::preset("viridis", 0.0, 2.0);
        const render::CpuRenderOptions opt{.threads = 2, .integration = integration};
        const auto a = render::render_cpu(nested, tn, f, opt);
        const auto b = render::render_cpu(leaf, tl, f, opt);
        double peak = 0.0;
        for (double v : a.image.rgba)
          peak = std::max(peak, v);
        CHECK(peak > 0.05);
        CHECK(amrvr::test::image_max_abs_diff(a.image, b.image) <= 1e-12 * peak);
      }
}

} // namespace

TEST_CASE("leaf-only: CPU exact and slice images equal the nested equivalent's, nearest") {
  check_leaf_only_images(render::Sampling::Nearest);
}

// Known to fail (README, #18's row): linear sampling reads ghost layers (amr::GhostFiller),
// interpolated at level boundaries from the coarser level, whose cells under the fine blocks hold
// the field at their centres in the nested hierarchy and nothing in the leaf-only one. Filling
// those holes by averaging down, and averaging the nested fixture down, would make it pass.
TEST_CASE("leaf-only: CPU exact and slice images equal the nested equivalent's, linear" *
          doctest::may_fail()) {
  check_leaf_only_images(render::Sampling::Linear);
}

TEST_CASE("leaf-only: decompositions assign every patch once, as for the nested equivalent") {
  const amr::Hierarchy nested = amrvr::test::block_hierarchy(HierarchyKind::Nested);
  const amr::Hierarchy leaf = amrvr::test::block_hierarchy(HierarchyKind::LeafOnly);
  const auto tn = spatial::KdTree::build(nested);
  const auto tl = spatial::KdTree::build(leaf);
  const auto view = spatial::Viewpoint::eye({3.0, 2.6, 4.1});
  for (const auto method :
       {spatial::DecompositionMethod::CostRange, spatial::DecompositionMethod::DomainBlock})
    for (int nodes = 2; nodes <= 4; ++nodes) {
      CAPTURE(nodes);
      const auto dl = spatial::decompose(tl, method, nodes, view);
      const auto dn = spatial::decompose(tn, method, nodes, view);
      std::vector<int> seen(tl.patches().size(), 0);
      double cost = 0.0;
      for (const auto& list : dl.node_patches)
        for (int p : list) {
          ++seen[static_cast<std::size_t>(p)];
          cost += tl.patches()[static_cast<std::size_t>(p)].cost;
        }
      CHECK(std::all_of(seen.begin(), seen.end(), [](int s) { return s == 1; }));
      double cost_n = 0.0;
      for (const auto& p : tn.patches())
        cost_n += p.cost;
      CHECK(cost == doctest::Approx(cost_n).epsilon(1e-12));
      CHECK(dl.node_patches.size() == dn.node_patches.size());
    }
}

TEST_CASE("leaf-only: info names the kind") {
  const amr::Hierarchy leaf = amrvr::test::block_hierarchy(HierarchyKind::LeafOnly);
  const amr::Summary s = amr::summarize(leaf);
  CHECK(amr::to_json(s)["kind"] == "leaf-only");
  CHECK(amr::to_text(s).find("hierarchy: leaf-only") != std::string::npos);
  CHECK(amr::to_json(amr::summarize(amrvr::test::block_hierarchy(HierarchyKind::Nested)))["kind"] ==
        "nested");
}
