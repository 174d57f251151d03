// Screen-space level of detail (issue 15): which grids are kept, and that the reduced kd-tree
// still tiles the domain with patches of the hierarchy's own grids.
#include "gen/presets.hpp"
#include "render/cpu_renderer.hpp"
#include "render/level_of_detail.hpp"

#include <doctest/doctest.h>

#include <cmath>

using namespace amrvr;

namespace {

std::int64_t fine_cells(const spatial::KdTree& t) {
  std::int64_t n = 0;
  for (const auto& p : t.patches())
    n += p.fine_box.num_cells();
  return n;
}

} // namespace

TEST_CASE("level of detail: kept grids follow projected cell size, and the tree tiles the domain") {
  const auto h = gen::make_cluster(2, 6, 16);
  render::FrameDescription fd;
  fd.width = 200;
  fd.height = 150;
  const auto full = render::resolve(fd, h);
  const auto all = render::frame_tree(h, full);
  int previous_kept = 1 << 30;
  for (const double px : {0.25, 1.0, 4.0, 1e6}) {
    CAPTURE(px);
    render::ResolvedFrame rf = full;
    rf.desc.lod_pixels = px;
    const render::CameraFrame cam(*rf.desc.camera, rf.desc.width, rf.desc.height);
    const auto keep = render::lod_grids(h, cam, rf.desc.height, px, rf.max_level);
    int kept = 0;
    for (int l = 0; l < h.num_levels(); ++l)
      for (std::size_t i = 0; i < keep[static_cast<std::size_t>(l)].size(); ++i) {
        const bool k = keep[static_cast<std::size_t>(l)][i] != 0;
        kept += k ? 1 : 0;
        if (l == 0) CHECK(k);
        if (l == 0 || !k) continue;
        // A kept grid's coarser cells project to more than px pixels at its nearest depth, and
        // every coarser grid under it is kept too (nesting stays proper).
        const auto [lo, hi] = h.world_bounds(l, h.levels[static_cast<std::size_t>(l)].grids[i].box);
        double depth = 1e300;
        for (int c = 0; c < 8; ++c) {
          const render::Vec3 p{(c & 1) ? hi[0] : lo[0], (c & 2) ? hi[1] : lo[1],
                               (c & 4) ? hi[2] : lo[2]};
          depth =
              std::min(depth, glm::dot(render::Vec3{p[0] - cam.origin()[0], p[1] - cam.origin()[1],
                                                    p[2] - cam.origin()[2]},
                                       cam.forward()));
        }
        const double cell = h.cell_size(l - 1)[0];
        CHECK(cell * rf.desc.height / (2.0 * cam.half_h() * depth) > px);
        const auto coarse = h.levels[static_cast<std::size_t>(l)].grids[i].box.coarsen(
            h.levels[static_cast<std::size_t>(l) - 1].ratio_to_next);
        for (std::size_t j = 0; j < h.levels[static_cast<std::size_t>(l) - 1].grids.size(); ++j)
          if (h.levels[static_cast<std::size_t>(l) - 1].grids[j].box.intersects(coarse))
            CHECK(keep[static_cast<std::size_t>(l) - 1][j] != 0);
      }
    CHECK(kept <= previous_kept); // coarser with a larger pixel size
    previous_kept = kept;
    const auto t = render::frame_tree(h, rf);
    CHECK(fine_cells(t) == fine_cells(all)); // the patches still tile the whole domain
    for (const auto& p : t.patches()) {
      CHECK(keep[static_cast<std::size_t>(p.grid.level)][static_cast<std::size_t>(p.grid.index)] !=
            0);
      CHECK(h.grid(p.grid).box.contains(p.box));
    }
    if (px == 1e6) CHECK(kept == static_cast<int>(h.levels[0].grids.size()));
  }
  CHECK(previous_kept < 1 << 30);
  // Off: the full tree.
  CHECK(render::frame_tree(h, full).patches().size() == all.patches().size());
}

TEST_CASE("level of detail: a region drawn coarser shows the averaged-down values, close to the "
          "full image") {
  const auto h = gen::make_cluster(2, 5, 16);
  render::FrameDescription fd;
  fd.width = 48;
  fd.height = 36;
  fd.mode = render::RenderMode::Emission;
  const auto full = render::resolve(fd, h);
  render::ResolvedFrame lod = full;
  lod.desc.lod_pixels = 1.0;
  const auto a = render::render_cpu(h, render::frame_tree(h, full), full.desc, {.threads = 2});
  const auto b = render::render_cpu(h, render::frame_tree(h, lod), lod.desc, {.threads = 2});
  CHECK(b.stats.patches < a.stats.patches);
  // Emission integrates the field; averaged-down cells keep each coarse cell's integral, so
  // the column integrals agree closely wherever a pixel covers many fine cells.
  double peak = 0.0, sum_diff = 0.0, sum = 0.0;
  for (std::size_t i = 0; i < a.image.rgba.size(); i += 4) {
    peak = std::max(peak, a.image.rgba[i]);
    sum += a.image.rgba[i];
    sum_diff += std::abs(a.image.rgba[i] - b.image.rgba[i]);
  }
  CHECK(peak > 0.0);
  CHECK(sum_diff / sum < 0.05);
}
