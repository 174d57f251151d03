// The CPU reference renderer against analytic answers: a constant medium over a multi-level
// hierarchy, a two-cell hand computation, brute-force column sums, and thread-count invariance.
#include "support/render_oracles.hpp"

#include "core/error.hpp"
#include "gen/presets.hpp"
#include "render/cpu_renderer.hpp"
#include "spatial/kd_tree.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <string>

using namespace amrvr;
using amrvr::test::flat_tf;
using render::Camera;
using render::CameraFrame;
using render::CpuIntegration;
using render::CpuRenderOptions;
using render::FrameDescription;
using render::RenderMode;
using render::Sampling;
using render::TransferFunction;

namespace {

constexpr double constant_value = 1.7;

struct View {
  std::string name;
  Camera camera;
};

std::vector<View> constant_views() {
  return {
      {"perspective outside",
       Camera::perspective({3.0, 2.6, 4.1}, {0.0, 0.75, 1.5}, {0, 0, 1}, 40.0)},
      {"perspective inside",
       Camera::perspective({0.1, 0.7, 1.3}, {1.0, 1.5, 2.0}, {0, 0, 1}, 100.0)},
      // On the level-0 split plane x = 0 and on level-1/level-2 faces.
      {"perspective on split plane and patch corner",
       Camera::perspective({0.0, 0.75, 1.5}, {-0.6, 0.2, 2.4}, {0, 1, 0}, 90.0)},
      {"orthographic oblique",
       Camera::orthographic({0.0, 0.75, 1.5}, {-0.3, -1.0, 0.45}, {0, 0, 1}, 3.5)},
      {"orthographic along +z (rays on cell faces)",
       Camera::orthographic({0.0, 0.75, 1.5}, {0, 0, 1}, {0, 1, 0}, 2.5, 2.0)},
      {"orthographic centre inside, along -x",
       Camera::orthographic({0.3, 0.7, 1.1}, {-1, 0, 0}, {0, 0, 1}, 2.0)},
  };
}

void check_close(double got, double want, double rel, const std::string& what) {
  const double tol = rel * std::abs(want) + 1e-14;
  if (!(std::abs(got - want) <= tol)) {
    INFO(what << ": got " << got << ", want " << want << ", rel err "
              << std::abs(got - want) / std::max(std::abs(want), 1e-300));
    CHECK(std::abs(got - want) <= tol);
  }
}

} // namespace

TEST_CASE("CPU render: a constant medium gives value x path length (emission) and 1 - exp(-sigma "
          "L) (dvr)") {
  amr::Hierarchy h = test::multi_level_hierarchy();
  amr::fill_from_function(h, [](int, const amr::Vec3d&) { return constant_value; });
  const spatial::KdTree tree = spatial::KdTree::build(h);
  REQUIRE(tree.patches().size() > 7);
  const double alpha = 0.05;
  const double ref = 0.25; // one level-0 cell
  const double sigma = -std::log1p(-alpha) / ref;

  for (const auto& view : constant_views())
    for (const Sampling sampling : {Sampling::Nearest, Sampling::Linear}) {
      CAPTURE(view.name);
      CAPTURE(render::to_string(sampling));
      FrameDescription f;
      f.camera = view.camera;
      f.width = 23;
      f.height = 17;
      f.sampling = sampling;
      CpuRenderOptions opt;
      opt.threads = 2;

      f.mode = RenderMode::Emission; // raw field: R = ∫ f ds, A = ∫ ds
      const auto em = render::render_cpu(h, tree, f, opt);
      f.mode = RenderMode::Dvr;
      f.tf = flat_tf(alpha);
      const auto dvr = render::render_cpu(h, tree, f, opt);
      f.mode = RenderMode::Mip;
      const auto mip = render::render_cpu(h, tree, f, opt);

      const CameraFrame cam(view.camera, f.width, f.height);
      int hit = 0;
      for (int j = 0; j < f.height; ++j)
        for (int i = 0; i < f.width; ++i) {
          const double L = test::path_length(cam.ray(i + 0.5, j + 0.5), h.prob_lo, h.prob_hi);
          const std::string at = "pixel " + std::to_string(i) + "," + std::to_string(j);
          hit += L > 0.0;
          check_close(em.image.pixel(i, j)[0], constant_value * L, 1e-9, at + " emission R");
          check_close(em.image.pixel(i, j)[3], L, 1e-9, at + " emission A");
          const double a = -std::expm1(-sigma * L);
          check_close(dvr.image.pixel(i, j)[3], a, 1e-9, at + " dvr A");
          check_close(dvr.image.pixel(i, j)[2], 0.9 * a, 1e-9, at + " dvr B");
          check_close(mip.image.pixel(i, j)[3], L > 0.0 ? alpha : 0.0, 1e-12, at + " mip A");
        }
      CHECK(hit > f.width * f.height / 4);
    }
}

TEST_CASE("CPU render: slice-equivalent integration of a constant medium tiles every ray") {
  amr::Hierarchy h = test::multi_level_hierarchy();
  amr::fill_from_function(h, [](int, const amr::Vec3d&) { return constant_value; });
  const spatial::KdTree tree = spatial::KdTree::build(h);
  const double alpha = 0.05, sigma = -std::log1p(-alpha) / 0.25;
  for (const auto& view : constant_views()) {
    CAPTURE(view.name);
    FrameDescription f;
    f.camera = view.camera;
    f.width = 19;
    f.height = 13;
    f.samples_per_cell = 2.0;
    f.mode = RenderMode::Dvr;
    f.tf = flat_tf(alpha);
    CpuRenderOptions opt;
    opt.integration = CpuIntegration::Slice;
    const auto r = render::render_cpu(h, tree, f, opt);
    f.mode = RenderMode::Emission;
    f.tf.reset();
    const auto em = render::render_cpu(h, tree, f, opt);
    const CameraFrame cam(view.camera, f.width, f.height);
    // The slice samples tile every ray exactly: a crossing with no plane in it (a patch cut
    // short of one plane spacing) gets one midpoint sample standing for its whole length.
    double deficit = 0.0, total = 0.0;
    for (int j = 0; j < f.height; ++j)
      for (int i = 0; i < f.width; ++i) {
        const double L = test::path_length(cam.ray(i + 0.5, j + 0.5), h.prob_lo, h.prob_hi);
        const double got = em.image.pixel(i, j)[3];
        total += L;
        deficit += L - got;
        CHECK(got <= L * (1 + 1e-12) + 1e-14);
        check_close(r.image.pixel(i, j)[3], -std::expm1(-sigma * L), 1e-9, "slice dvr A");
        check_close(got, L, 1e-9, "slice emission A");
      }
    // Before plane-less crossings got their midpoint sample: deficits 0.55%–1.3% oblique.
    CHECK(std::abs(deficit) <= 1e-12 * total);
  }
}

TEST_CASE("CPU render: two cells with hand-computed dvr, emission and mip answers") {
  // One grid of 2x1x1 unit cells over [0,2]x[0,1]x[0,1]: value 1 (red, alpha 0.5) then 2 (blue,
  // alpha 0.75), a step transfer function, reference length 1.
  amr::Hierarchy h;
  h.name = "test:two-cells";
  h.fields = {"v"};
  h.prob_lo = {0, 0, 0};
  h.prob_hi = {2, 1, 1};
  amr::Level l0;
  l0.domain = {{0, 0, 0}, {1, 0, 0}};
  l0.grids = {{l0.domain, {}}};
  h.levels = {l0};
  amr::fill_from_function(h, [](int, const amr::Vec3d& p) { return p[0] < 1.0 ? 1.0 : 2.0; });
  const spatial::KdTree tree = spatial::KdTree::build(h);
  const TransferFunction step({{0.0, {1, 0, 0, 0.5}},
                               {0.5, {1, 0, 0, 0.5}},
                               {0.5, {0, 0, 1, 0.75}},
                               {1.0, {0, 0, 1, 0.75}}},
                              1.0, 2.0, render::TfScale::Linear);
  struct Case {
    RenderMode mode;
    bool tf;
    render::Vec3 dir;
    CpuIntegration integration;
    double spc;
    std::array<double, 4> want;
  };
  const std::vector<Case> cases = {
      {RenderMode::Dvr, true, {1, 0, 0}, CpuIntegration::Exact, 1, {0.5, 0, 0.375, 0.875}},
      {RenderMode::Dvr, true, {-1, 0, 0}, CpuIntegration::Exact, 1, {0.125, 0, 0.75, 0.875}},
      {RenderMode::Dvr, true, {1, 0, 0}, CpuIntegration::Slice, 1, {0.5, 0, 0.375, 0.875}},
      {RenderMode::Dvr, true, {1, 0, 0}, CpuIntegration::Slice, 4, {0.5, 0, 0.375, 0.875}},
      // Going -x, planes lie on the cell faces x = 0, 1, 2. A sample at the plane took the cell on
      // the face's high side for the half cell x in [0.5, 1) behind it (blue over 1.5, red over
      // 0.5: a left Riemann sum); sampled at the midpoints of the pieces between planes, each
      // piece lies in one cell and the answer is the exact one (issue 17).
      {RenderMode::Dvr, true, {-1, 0, 0}, CpuIntegration::Slice, 2, {0.125, 0, 0.75, 0.875}},
      {RenderMode::Emission, true, {1, 0, 0}, CpuIntegration::Exact, 1, {0.5, 0, 0.75, 1.25}},
      {RenderMode::Emission, false, {1, 0, 0}, CpuIntegration::Exact, 1, {3, 3, 3, 2}},
      {RenderMode::Emission, false, {-1, 0, 0}, CpuIntegration::Slice, 3, {3, 3, 3, 2}},
      {RenderMode::Emission, false, {1, 0, 0}, CpuIntegration::Slice, 3, {3, 3, 3, 2}},
      {RenderMode::Mip, true, {1, 0, 0}, CpuIntegration::Exact, 1, {0.5, 0, 0.75, 0.75}},
      {RenderMode::Mip, false, {-1, 0, 0}, CpuIntegration::Exact, 1, {2, 2, 2, 1}},
  };
  for (const auto& c : cases) {
    CAPTURE(render::to_string(c.mode));
    CAPTURE(c.dir[0]);
    CAPTURE(static_cast<int>(c.integration));
    CAPTURE(c.spc);
    FrameDescription f;
    f.camera = Camera::orthographic({1.0, 0.5, 0.5}, c.dir, {0, 0, 1}, 0.5);
    f.width = f.height = 1;
    f.mode = c.mode;
    f.samples_per_cell = c.spc;
    f.reference_length = 1.0;
    if (c.tf) f.tf = step;
    CpuRenderOptions opt;
    opt.integration = c.integration;
    const auto r = render::render_cpu(h, tree, f, opt);
    for (int ch = 0; ch < 4; ++ch)
      CHECK(r.image.rgba[static_cast<std::size_t>(ch)] ==
            doctest::Approx(c.want[ch]).epsilon(1e-14));
  }
  // An oblique ray: lengths s0 in cell 0 and s1 in cell 1 from the geometry.
  FrameDescription f;
  const render::Vec3 dir = glm::normalize(render::Vec3{1.0, 0.3, 0.2});
  f.camera =
      Camera::perspective(render::Vec3{1.0, 0.5, 0.5} - 1.0 * dir, {1.0, 0.5, 0.5}, {0, 0, 1}, 1.0);
  f.width = f.height = 1;
  f.tf = step;
  f.reference_length = 1.0;
  const auto r = render::render_cpu(h, tree, f);
  // The eye is inside cell 0 at x = 1 - dir.x; the ray leaves the domain through y = 1 or x = 2.
  const double s0 = 1.0; // from the eye to the face x = 1
  const double t_exit = std::min({(2.0 - (1.0 - dir[0])) / dir[0], (1.0 - (0.5 - dir[1])) / dir[1],
                                  (1.0 - (0.5 - dir[2])) / dir[2]});
  const double a0 = -std::expm1(s0 * std::log(0.5)),
               a1 = -std::expm1((t_exit - s0) * std::log(0.25));
  CHECK(r.image.rgba[0] == doctest::Approx(a0).epsilon(1e-13));
  CHECK(r.image.rgba[2] == doctest::Approx((1 - a0) * a1).epsilon(1e-13));
  CHECK(r.image.rgba[3] == doctest::Approx(a0 + (1 - a0) * a1).epsilon(1e-13));
}

TEST_CASE("CPU render: axis-aligned emission equals a brute-force column sum of the finest cells") {
  amr::Hierarchy h = test::multi_level_hierarchy();
  amr::fill_from_function(h, [](int, const amr::Vec3d& p) {
    return 1.0 + std::sin(3.1 * p[0]) * std::cos(2.3 * p[1]) + 0.5 * p[2] * p[2];
  });
  const spatial::KdTree tree = spatial::KdTree::build(h);
  FrameDescription f;
  f.camera = Camera::orthographic({0.0, 0.75, 1.5}, {0, 0, 1}, {0, 1, 0}, 2.0, 1.5);
  f.width = 32;
  f.height = 24;
  f.mode = RenderMode::Emission;
  const auto r = render::render_cpu(h, tree, f);
  const CameraFrame cam(*f.camera, f.width, f.height);
  const double dz = 2.0 / 256; // finest cells along z
  for (int j = 0; j < f.height; j += 3)
    for (int i = 0; i < f.width; i += 3) {
      const render::Ray ray = cam.ray(i + 0.5, j + 0.5);
      double sum = 0.0;
      for (int k = 0; k < 256; ++k)
        sum += test::finest_value(h, {ray.origin[0], ray.origin[1], 0.5 + (k + 0.5) * dz}) * dz;
      check_close(r.image.pixel(i, j)[0], sum, 1e-12, "column sum");
    }
}

TEST_CASE("CPU render: along an axis, slice integration samples segment midpoints and equals the "
          "exact integral") {
  // Every slice plane lies on a cell face here; a sample at the plane took the cell before its
  // segment (issue 17), the midpoint takes the segment's own cell.
  const amr::Hierarchy h = gen::make_preset("small");
  const spatial::KdTree tree = spatial::KdTree::build(h);
  for (const auto& [dir, up] : {std::pair{amr::Vec3d{0, 0, -1}, amr::Vec3d{0, 1, 0}},
                                std::pair{amr::Vec3d{1, 0, 0}, amr::Vec3d{0, 0, 1}}}) {
    FrameDescription f;
    // Pixel centres off every cell face: (i + 0.8) / 40 and (j + 0.7) / 40.
    const amr::Vec3d shift = (0.3 / 40.0) * glm::cross(dir, up) + (0.2 / 40.0) * up;
    f.camera = Camera::orthographic(amr::Vec3d{0.5, 0.5, 0.5} + shift, dir, up, 1.0, 1.0);
    f.width = f.height = 40;
    f.mode = RenderMode::Emission;
    const auto exact = render::render_cpu(h, tree, f);
    const auto slice = render::render_cpu(h, tree, f, {.integration = CpuIntegration::Slice});
    for (std::size_t i = 0; i < exact.image.rgba.size(); ++i)
      check_close(slice.image.rgba[i], exact.image.rgba[i], 1e-12, "slice vs exact");
  }
}

TEST_CASE("CPU render: one thread equals many threads bit for bit (every mode and integration)") {
  amr::Hierarchy h = test::multi_level_hierarchy();
  amr::fill_from_function(h, [](int, const amr::Vec3d& p) {
    return std::exp(
        -((p[0] - 0.1) * (p[0] - 0.1) + (p[1] - 0.7) * (p[1] - 0.7) + (p[2] - 1.4) * (p[2] - 1.4)) *
        3.0);
  });
  const spatial::KdTree tree = spatial::KdTree::build(h);
  for (const RenderMode mode : {RenderMode::Dvr, RenderMode::Emission, RenderMode::Mip})
    for (const Sampling sampling : {Sampling::Nearest, Sampling::Linear})
      for (const CpuIntegration integ : {CpuIntegration::Exact, CpuIntegration::Slice}) {
        FrameDescription f;
        f.width = 37;
        f.height = 29;
        f.mode = mode;
        f.sampling = sampling;
        f.tf = TransferFunction::preset("magma", 0.0, 1.0, render::TfScale::Linear, 0.6);
        CpuRenderOptions opt;
        opt.integration = integ;
        opt.tile_size = 8;
        opt.threads = 1;
        const auto one = render::render_cpu(h, tree, f, opt);
        opt.threads = 5;
        const auto many = render::render_cpu(h, tree, f, opt);
        REQUIRE(one.image.rgba.size() == many.image.rgba.size());
        CHECK(std::memcmp(one.image.rgba.data(), many.image.rgba.data(),
                          one.image.rgba.size() * sizeof(double)) == 0);
        CHECK(one.stats.segments == many.stats.segments);
        double total = 0.0;
        for (double v : one.image.rgba)
          total += v;
        CHECK(total > 0.0);
      }
}

TEST_CASE("CPU render: linear sampling reproduces a linear field inside a single grid") {
  // One 8^3 grid, f = 1 + x + 2y + 3z; away from the clamped half cell at the faces the trilinear
  // value is exact, so a ray through the interior integrates exactly (midpoint rule).
  amr::Hierarchy h;
  h.name = "test:linear";
  h.fields = {"f"};
  amr::Level l0;
  l0.domain = {{0, 0, 0}, {7, 7, 7}};
  l0.grids = {{l0.domain, {}}};
  h.levels = {l0};
  amr::fill_from_function(h,
                          [](int, const amr::Vec3d& p) { return 1 + p[0] + 2 * p[1] + 3 * p[2]; });
  const spatial::KdTree tree = spatial::KdTree::build(h);
  // Orthographic along x through y = z = 0.5, restricted to... the whole line; the clamped ends
  // are [0, 1/16) and (15/16, 1] where the value is that at x = 1/16 and 15/16.
  FrameDescription f;
  f.camera = Camera::orthographic({0.5, 0.5, 0.5}, {1, 0, 0}, {0, 0, 1}, 0.01);
  f.width = f.height = 1;
  f.mode = RenderMode::Emission;
  f.sampling = Sampling::Linear;
  const auto r = render::render_cpu(h, tree, f);
  const double base = 1 + 2 * 0.5 + 3 * 0.5;
  // ∫_0^1 f(clamp(x, 1/16, 15/16)) dx
  const double a = 1.0 / 16, b = 15.0 / 16;
  const double want =
      a * (base + a) + ((b * b - a * a) / 2 + base * (b - a)) + (1 - b) * (base + b);
  CHECK(r.image.rgba[0] == doctest::Approx(want).epsilon(1e-12));
}

TEST_CASE("CPU render: NaN cells are transparent and counted, bad settings throw DataError") {
  amr::Hierarchy h = test::multi_level_hierarchy();
  amr::fill_from_function(h, [](int, const amr::Vec3d& p) {
    return p[0] > 0.5 ? std::numeric_limits<double>::quiet_NaN() : 1.0;
  });
  const spatial::KdTree tree = spatial::KdTree::build(h);
  FrameDescription f;
  f.width = f.height = 16;
  f.mode = RenderMode::Emission;
  f.camera = Camera::orthographic({0.0, 0.75, 1.5}, {0, 0, 1}, {0, 1, 0}, 2.0, 1.5);
  const auto r = render::render_cpu(h, tree, f);
  CHECK(r.stats.nonfinite_samples > 0);
  for (double v : r.image.rgba)
    CHECK(std::isfinite(v));
  // Looking along +z with up +y, right = -x: columns 0..3 are x > 0.5 and saw only NaN.
  CHECK(r.image.pixel(1, 5)[0] == 0.0);
  CHECK(r.image.pixel(12, 5)[0] == doctest::Approx(2.0));

  f.field = "nope";
  CHECK_THROWS_AS((void)render::render_cpu(h, tree, f), DataError);
  f.field.clear();
  f.max_level = 7;
  CHECK_THROWS_AS((void)render::render_cpu(h, tree, f), DataError);
  f.max_level = 1; // tree holds level-2 patches
  CHECK_THROWS_AS((void)render::render_cpu(h, tree, f), DataError);
  f.max_level = -1;
  f.samples_per_cell = 0.0;
  CHECK_THROWS_AS((void)render::render_cpu(h, tree, f), DataError);
}

TEST_CASE("CPU render: a max-level tree renders the coarse approximation") {
  amr::Hierarchy h = test::multi_level_hierarchy();
  amr::fill_from_function(h, [](int, const amr::Vec3d& p) { return p[0] + p[1] * p[2]; });
  const spatial::KdTree tree0 = spatial::KdTree::build(h, 0);
  FrameDescription f;
  f.camera = Camera::orthographic({0.0, 0.75, 1.5}, {0, 0, 1}, {0, 1, 0}, 2.0, 1.5);
  f.width = 16;
  f.height = 12;
  f.mode = RenderMode::Emission;
  f.max_level = 0;
  const auto r = render::render_cpu(h, tree0, f);
  const CameraFrame cam(*f.camera, f.width, f.height);
  for (int j = 0; j < f.height; j += 2)
    for (int i = 0; i < f.width; i += 2) {
      const auto ray = cam.ray(i + 0.5, j + 0.5);
      double sum = 0.0;
      for (int k = 0; k < 8; ++k)
        sum +=
            test::finest_value(h, {ray.origin[0], ray.origin[1], 0.5 + (k + 0.5) * 0.25}, 0) * 0.25;
      check_close(r.image.pixel(i, j)[0], sum, 1e-12, "level-0 column");
    }
}

TEST_CASE(
    "CPU render: the constant preset (4 levels, many grids) is analytic from outside and inside") {
  const amr::Hierarchy h = gen::make_preset("constant");
  const spatial::KdTree tree = spatial::KdTree::build(h);
  const render::Vec3 lo = h.prob_lo, hi = h.prob_hi, c = 0.5 * (lo + hi), size = hi - lo;
  const double ref = render::base_cell_size(h);
  const double alpha = 0.02, sigma = -std::log1p(-alpha) / ref;
  const std::vector<Camera> cams = {
      Camera::perspective(c + 1.7 * size, c, {0, 0, 1}, 35.0),
      Camera::perspective(c + 0.23 * size, c - 0.3 * size, {0, 0, 1}, 110.0),
      Camera::orthographic(c, {0.4, -0.7, -0.2}, {0, 0, 1}, 2.0 * glm::length(size)),
      Camera::orthographic(c, {1, 0, 0}, {0, 0, 1}, 1.2 * size[1]),
  };
  for (std::size_t k = 0; k < cams.size(); ++k) {
    CAPTURE(k);
    FrameDescription f;
    f.camera = cams[k];
    f.width = 21;
    f.height = 15;
    f.mode = RenderMode::Emission;
    const auto em = render::render_cpu(h, tree, f);
    f.mode = RenderMode::Dvr;
    f.tf = flat_tf(alpha);
    const auto dvr = render::render_cpu(h, tree, f);
    const CameraFrame cam(*f.camera, f.width, f.height);
    for (int j = 0; j < f.height; ++j)
      for (int i = 0; i < f.width; ++i) {
        const double L = test::path_length(cam.ray(i + 0.5, j + 0.5), lo, hi);
        check_close(em.image.pixel(i, j)[0], gen::constant_value * L, 1e-9, "constant emission");
        check_close(dvr.image.pixel(i, j)[3], -std::expm1(-sigma * L), 1e-9, "constant dvr");
      }
  }
}

TEST_CASE(
    "CPU render: display conversion composites over the background, raw fields are normalized") {
  render::Image img;
  img.width = 3;
  img.height = 1;
  img.rgba = {0.5, 0.25, 0.0, 0.5, /**/ 0.0, 0.0, 0.0, 0.0, /**/ 2.0, -1.0, 0.1, 1.0};
  const auto px = render::to_display_rgba8(img, false, {0.2, 0.4, 1.0});
  const std::vector<std::uint8_t> want = {153, 115, 128, 255, 51, 102, 255, 255, 255, 0, 26, 255};
  CHECK(px == want);
  // Raw field: grey (R - min) / (max - min) over hit pixels (A > 0), background elsewhere.
  img.rgba = {3.0, 3.0, 3.0, 1.0, /**/ 0.0, 0.0, 0.0, 0.0, /**/ 1.0, 1.0, 1.0, 2.0};
  const auto raw = render::to_display_rgba8(img, true, {0.0, 0.0, 1.0});
  CHECK(raw == std::vector<std::uint8_t>{255, 255, 255, 255, 0, 0, 255, 255, 0, 0, 0, 255});
}

TEST_CASE("CPU render: data at 1e6 with 1e-3 cells renders like the same data at the origin") {
  auto make = [](const render::Vec3& origin) {
    amr::Hierarchy h = test::multi_level_hierarchy();
    const render::Vec3 size = 1e-3 * (h.prob_hi - h.prob_lo);
    h.prob_lo = origin;
    h.prob_hi = origin + size;
    amr::fill_from_function(h, [origin](int, const amr::Vec3d& p) {
      const render::Vec3 q = 1e3 * (p - origin);
      return std::exp(-(q[0] - 1.0) * (q[0] - 1.0) - (q[1] - 0.7) * (q[1] - 0.7) -
                      (q[2] - 1.0) * (q[2] - 1.0));
    });
    return h;
  };
  const render::Vec3 far{1e6, -2e6, 1e6}, zero{0, 0, 0};
  const amr::Hierarchy a = make(zero), b = make(far);
  const spatial::KdTree ta = spatial::KdTree::build(a), tb = spatial::KdTree::build(b);
  for (const Sampling sampling : {Sampling::Nearest, Sampling::Linear}) {
    FrameDescription f;
    f.width = 24;
    f.height = 18;
    f.sampling = sampling;
    f.tf = TransferFunction::preset("coolwarm", 0.0, 1.0, render::TfScale::Linear, 0.5);
    const render::Vec3 eye{3e-3, 2.4e-3, 2.9e-3}, look{1e-3, 0.7e-3, 1e-3};
    f.camera = Camera::perspective(eye, look, {0, 0, 1}, 45.0);
    const auto ra = render::render_cpu(a, ta, f);
    f.camera = Camera::perspective(far + eye, far + look, {0, 0, 1}, 45.0);
    const auto rb = render::render_cpu(b, tb, f);
    double max_diff = 0.0, total = 0.0;
    for (std::size_t i = 0; i < ra.image.rgba.size(); ++i) {
      max_diff = std::max(max_diff, std::abs(ra.image.rgba[i] - rb.image.rgba[i]));
      total += ra.image.rgba[i];
    }
    CHECK(total > 1.0);
    CHECK(max_diff <= 1e-4);
  }
}
