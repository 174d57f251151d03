// Issue 17, part 1: the ghost layer that makes linear sampling continuous across grids and
// levels (amr/ghost_layer.hpp), and the CPU renderer that samples it. A linear field is
// reproduced exactly inside the domain, raw emission of it integrates exactly, the layer reads
// only the grids near its own, and a smooth non-linear field's jump at level boundaries is
// measured against the clamp-to-edge sampling it replaced.
#include "support/linear_field.hpp"
#include "support/render_oracles.hpp"

#include "amr/ghost_layer.hpp"
#include "amr/grid_cache.hpp"
#include "gen/presets.hpp"
#include "render/cpu_renderer.hpp"
#include "spatial/kd_tree.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace amr = amrvr::amr;
namespace render = amrvr::render;
namespace gen = amrvr::gen;
namespace test = amrvr::test;

namespace {

double linear_xyz(const amr::Vec3d& p) {
  return 1.0 + 0.5 * p[0] + 0.25 * p[1] - 0.3 * p[2];
}

// The world centre of a cell of level `l`.
amr::Vec3d centre(const amr::Hierarchy& h, int l, const amr::IntVect& c) {
  const amr::Vec3d dx = h.cell_size(l);
  const amr::Box& dom = h.levels[static_cast<std::size_t>(l)].domain;
  return {h.prob_lo[0] + (c[0] - dom.lo[0] + 0.5) * dx[0],
          h.prob_lo[1] + (c[1] - dom.lo[1] + 0.5) * dx[1],
          h.prob_lo[2] + (c[2] - dom.lo[2] + 0.5) * dx[2]};
}

struct GhostCheck {
  double max_err = 0.0; // ghost cells at least one level-0 cell inside the domain
  int checked = 0;
  int outside_wrong = 0; // ghost cells beyond the domain that differ from the cell they clamp to
};

GhostCheck check_linear_ghosts(amr::Hierarchy& h) {
  amr::fill_from_function(h, [](int, const amr::Vec3d& c) { return linear_xyz(c); });
  amr::GridCache cache(h);
  const amr::GhostFiller filler(h, 0, cache);
  const double margin = std::max({h.cell_size(0)[0], h.cell_size(0)[1], h.cell_size(0)[2]});
  GhostCheck e;
  for (int l = 0; l < h.num_levels(); ++l) {
    const amr::Level& lev = h.levels[static_cast<std::size_t>(l)];
    for (int gi = 0; gi < static_cast<int>(lev.grids.size()); ++gi) {
      const amr::Box& box = lev.grids[static_cast<std::size_t>(gi)].box;
      const amr::Box g = amr::ghosted_box(box);
      const std::vector<double> v = filler.fill({l, gi});
      REQUIRE(static_cast<std::int64_t>(v.size()) == g.num_cells());
      for (int z = g.lo[2]; z <= g.hi[2]; ++z)
        for (int y = g.lo[1]; y <= g.hi[1]; ++y)
          for (int x = g.lo[0]; x <= g.hi[0]; ++x) {
            const amr::IntVect c{x, y, z};
            if (box.contains(c)) continue; // the grid's own cells, copied
            const double got = v[static_cast<std::size_t>(g.offset(c))];
            if (!lev.domain.contains(c)) {
              amr::IntVect k{};
              for (int a = 0; a < 3; ++a)
                k[a] = std::clamp(c[a], lev.domain.lo[a], lev.domain.hi[a]);
              e.outside_wrong += got != v[static_cast<std::size_t>(g.offset(k))];
              continue;
            }
            const amr::Vec3d p = centre(h, l, c);
            bool inside = true;
            for (int a = 0; a < 3; ++a)
              inside = inside && p[a] >= h.prob_lo[a] + margin && p[a] <= h.prob_hi[a] - margin;
            if (!inside) continue;
            e.max_err = std::max(e.max_err, std::abs(got - linear_xyz(p)));
            ++e.checked;
          }
    }
  }
  return e;
}

} // namespace

TEST_CASE("ghost layers reproduce a linear field exactly inside the domain and clamp beyond it: "
          "bubble, deep, the multi-level test hierarchy and split grids") {
  std::vector<std::pair<std::string, amr::Hierarchy>> cases;
  cases.emplace_back("bubble", gen::make_preset("bubble"));
  cases.emplace_back("deep", gen::make_preset("deep"));
  cases.emplace_back("multi-level", test::multi_level_hierarchy());
  cases.emplace_back("split", test::split_hierarchy());
  for (auto& [name, h] : cases) {
    CAPTURE(name);
    const GhostCheck e = check_linear_ghosts(h);
    std::printf("ghost layer, linear field, %s: %d ghost cells checked, max abs error %.2e\n",
                name.c_str(), e.checked, e.max_err);
    CHECK(e.checked > 100);
    CHECK(e.max_err <= 1e-12);
    CHECK(e.outside_wrong == 0);
  }
}

TEST_CASE("a ghost fill reads only the grids near its own: a bubble level-2 grid reads a few of "
          "its level's 630") {
  const amr::Hierarchy h = gen::make_preset("bubble");
  const int finest = h.finest_level();
  const auto n = static_cast<int>(h.levels[static_cast<std::size_t>(finest)].grids.size());
  REQUIRE(n > 300);
  for (const int gi : {0, n / 2, n - 1}) {
    amr::GridCache cache(h);
    const amr::GhostFiller filler(h, 0, cache);
    (void)filler.fill({finest, gi});
    CAPTURE(gi);
    // Its neighbours (at most 26 of similar size, a few more of smaller ones), the level-1 grids
    // beside it and no level-0 grid unless level 1 leaves a gap.
    CHECK(cache.loads() >= 2);
    CHECK(cache.loads() <= 40);
  }
}

TEST_CASE("CPU renderer, linear sampling: raw emission of a linear field within 1e-5 of its "
          "analytic integral on every pixel away from the domain's x and y faces (bubble, deep, "
          "split grids, along z and oblique)") {
  // Before ghost layers linear sampling clamped at every grid's edge and missed along every grid
  // boundary (issue 17's figures).
  std::vector<std::pair<std::string, amr::Hierarchy>> cases;
  cases.emplace_back("bubble", gen::make_preset("bubble"));
  cases.emplace_back("deep", gen::make_preset("deep"));
  cases.emplace_back("split", test::split_hierarchy());
  for (auto& [name, h] : cases) {
    test::set_linear_xy(h);
    const double margin = std::max(h.cell_size(0)[0], h.cell_size(0)[1]);
    const auto tree = amrvr::spatial::KdTree::build(h, h.finest_level());
    for (const auto& view : test::continuity_views(h)) {
      for (const auto integration :
           {render::CpuIntegration::Exact, render::CpuIntegration::Slice}) {
        CAPTURE(name);
        CAPTURE(view.name);
        CAPTURE(std::string(render::to_string(integration)));
        render::FrameDescription fd;
        fd.width = fd.height = 48;
        fd.camera = view.camera;
        fd.mode = render::RenderMode::Emission;
        fd.sampling = render::Sampling::Linear;
        fd.max_level = h.finest_level();
        const auto img =
            render::render_cpu(
                h, tree, fd, {.threads = 2, .integration = integration, .linear_steps_per_cell = 1})
                .image;
        const test::EmissionCheck e =
            test::check_linear_emission(h, view.camera, img, margin, 1e-5);
        std::printf("cpu %s linear, raw emission of 1 + x/2 + y/4, %s, %s: %d pixels, max rel "
                    "error %.2e\n",
                    render::to_string(integration), name.c_str(), view.name.c_str(), e.checked,
                    e.max_rel);
        CHECK(e.checked > 300);
        CHECK(e.over == 0);
      }
    }
  }
}

// The reconstruction's jumps across grid faces for a smooth non-linear field on bubble's
// structure: at every fine-grid face cell whose outer neighbour no grid of its level holds, the
// fine grid's value at the face centre against the coarse grid's there; and at faces between
// grids of one level, the two grids' values. `ghosts` false: the clamp-to-edge sampling before
// issue 17.
struct Jumps {
  double level_max = 0.0, level_rms = 0.0; // across level boundaries, relative to the range
  double same_max = 0.0;                   // across same-level grid faces
  long level_faces = 0, same_faces = 0;
};

Jumps face_jumps(const amr::Hierarchy& h, bool ghosts) {
  amr::GridCache cache(h);
  const amr::GhostFiller filler(h, 0, cache);
  std::map<std::pair<int, int>, std::vector<double>> data;
  auto values = [&](int l, int g) -> const std::vector<double>& {
    auto& v = data[{l, g}];
    if (v.empty()) v = ghosts ? filler.fill({l, g}) : *cache.get({l, g}, 0);
    return v;
  };
  auto value_at = [&](int l, int g, const amr::Vec3d& x) {
    const amr::Box& box = h.grid({l, g}).box;
    return amr::trilinear(ghosts ? amr::ghosted_box(box) : box, values(l, g), x);
  };
  auto owner = [&](int l, const amr::IntVect& c) {
    const auto& grids = h.levels[static_cast<std::size_t>(l)].grids;
    for (std::size_t g = 0; g < grids.size(); ++g)
      if (grids[g].box.contains(c)) return static_cast<int>(g);
    return -1;
  };
  double lo = 1e300, hi = -1e300;
  for (const auto& lev : h.levels)
    for (const auto& g : lev.grids) {
      lo = std::min(lo, g.ranges[0].min);
      hi = std::max(hi, g.ranges[0].max);
    }
  Jumps j;
  double sum2 = 0.0;
  for (int l = 1; l < h.num_levels(); ++l) {
    const amr::Level& lev = h.levels[static_cast<std::size_t>(l)];
    const int r = h.levels[static_cast<std::size_t>(l) - 1].ratio_to_next;
    for (int gi = 0; gi < static_cast<int>(lev.grids.size()); ++gi) {
      const amr::Box& b = lev.grids[static_cast<std::size_t>(gi)].box;
      for (int a = 0; a < 3; ++a)
        for (const int side : {-1, 1}) {
          const int face_cell = side < 0 ? b.lo[a] : b.hi[a];
          const int out = face_cell + side;
          if (out < lev.domain.lo[a] || out > lev.domain.hi[a]) continue;
          const int u = (a + 1) % 3, w = (a + 2) % 3;
          for (int cu = b.lo[u]; cu <= b.hi[u]; ++cu)
            for (int cw = b.lo[w]; cw <= b.hi[w]; ++cw) {
              amr::IntVect c{};
              c[a] = out;
              c[u] = cu;
              c[w] = cw;
              amr::Vec3d x{};
              x[a] = side < 0 ? b.lo[a] : b.hi[a] + 1.0;
              x[u] = cu + 0.5;
              x[w] = cw + 0.5;
              const double mine = value_at(l, gi, x);
              const int same = owner(l, c);
              if (same >= 0) {
                if (same < gi) continue; // each shared face once
                j.same_max =
                    std::max(j.same_max, std::abs(mine - value_at(l, same, x)) / (hi - lo));
                ++j.same_faces;
                continue;
              }
              amr::IntVect cc{};
              for (int k = 0; k < 3; ++k)
                cc[k] = amr::Box::floor_div(c[k], r);
              const int coarse = owner(l - 1, cc);
              if (coarse < 0) continue;
              const double d = std::abs(mine - value_at(l - 1, coarse, x / double(r))) / (hi - lo);
              j.level_max = std::max(j.level_max, d);
              sum2 += d * d;
              ++j.level_faces;
            }
        }
    }
  }
  j.level_rms = j.level_faces > 0 ? std::sqrt(sum2 / j.level_faces) : 0.0;
  return j;
}

TEST_CASE("the jump a smooth non-linear field keeps at level boundaries, with ghost layers and "
          "with the clamp-to-edge sampling before them (bubble's structure)") {
  amr::Hierarchy h = gen::make_preset("bubble");
  // Smooth, a few cells of level 0 per wavelength in x and y.
  amr::fill_from_function(h, [](int, const amr::Vec3d& p) {
    return 1.0 + 0.5 * std::sin(6.0 * p[0]) * std::cos(5.0 * p[1]) + 0.2 * std::sin(2.0 * p[2]);
  });
  const Jumps before = face_jumps(h, false);
  const Jumps after = face_jumps(h, true);
  for (const auto& [name, jj] :
       {std::pair{"clamp to edge (before)", before}, std::pair{"ghost layers", after}})
    std::printf("jumps of sin(6x)cos(5y)/2 + sin(2z)/5 on bubble, %s: across level boundaries "
                "max %.2e rms %.2e of the range (%ld face cells), across same-level faces max "
                "%.2e (%ld)\n",
                name, jj.level_max, jj.level_rms, jj.level_faces, jj.same_max, jj.same_faces);
  CHECK(after.level_faces > 1000);
  CHECK(after.same_faces > 1000);
  CHECK(after.same_max <= 1e-12); // one function over each level
  CHECK(after.level_max < 0.5 * before.level_max);
  CHECK(after.level_rms < 0.5 * before.level_rms);
}
