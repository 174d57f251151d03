// Athena++ files (.athdf): a fixture written at test time by an independent writer (h5py,
// Athena++'s own layout: tests/support/write_athena.py) with leaves on three levels, non-cubic
// blocks, two data arrays and float32 or float64; read back cell by cell against the analytic
// values the writer used, against what yt's athena_pp frontend sees (grids, cell sums and ds.proj,
// exact with pixels on finest cells), through open_dataset and the command line; every broken
// variant refused with an error naming the file, the object and what was expected; byte-mutated
// copies never crash.
#include "amr/validate.hpp"
#include "core/error.hpp"
#include "gen/block_tree.hpp"
#include "io/athena/athena_reader.hpp"
#include "io/athena/athena_writer.hpp"
#include "io/dataset.hpp"
#include "render/cpu_renderer.hpp"
#include "spatial/kd_tree.hpp"
#include "support/hdf5_fixtures.hpp"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <numeric>
#include <string>

namespace fs = std::filesystem;
namespace amr = amrvr::amr;
namespace io = amrvr::io;
namespace render = amrvr::render;
namespace test = amrvr::test;

namespace {

fs::path write_athena(const fs::path& dir, const std::string& name, const std::string& args) {
  return test::write_h5py_fixture("write_athena.py", dir / name, args);
}

// The writer's variables at a world point.
double athena_expected(int variable, const amr::Vec3d& p) {
  const double x = p[0], y = p[1], z = p[2];
  return variable == 0 ? 1 + x + 2 * y + 3 * z : variable == 1 ? x * y + z : 2 - x * z;
}

void check_athena_cells(const amr::Hierarchy& h, double tolerance) {
  test::check_cells(h, 3, athena_expected, tolerance);
}

} // namespace

TEST_CASE("athena: the structure and every cell of a file with leaves on three levels") {
  test::TempDir dir("amrvr-athena");
  for (const std::string real : {"float64", "float32"}) {
    CAPTURE(real);
    const amr::Hierarchy h =
        io::read_athena(write_athena(dir.path(), real + ".athdf", "--real " + real));
    CHECK(h.kind == amr::HierarchyKind::LeafOnly);
    REQUIRE(h.num_levels() == 3);
    CHECK(h.levels[0].grids.size() == 6);
    CHECK(h.levels[1].grids.size() == 15);
    CHECK(h.levels[2].grids.size() == 8);
    CHECK(h.levels[0].ratio_to_next == 2);
    CHECK(h.levels[1].ratio_to_next == 2);
    CHECK(h.levels[2].domain == amr::Box{{0, 0, 0}, {63, 31, 31}});
    CHECK(h.fields == std::vector<std::string>{"rho", "press", "Bcc1"});
    CHECK(h.time == 0.75);
    CHECK(h.prob_lo == amr::Vec3d{-1, 0, 0.5});
    CHECK(h.prob_hi == amr::Vec3d{1, 1, 1.5});
    // The tenth block of the file: level 2 at LogicalLocations (3, 2, 2), the second level-2 one.
    CHECK(h.grid({2, 1}).box == amr::Box{{24, 8, 8}, {31, 11, 11}});
    check_athena_cells(h, real == "float64" ? 1e-14 : 1e-6);
  }
}

TEST_CASE("athena: yt's athena_pp frontend sees the same grids, cells and projection") {
  test::TempDir dir("amrvr-athena-yt");
  for (const std::string real : {"float64", "float32"}) {
    CAPTURE(real);
    const fs::path file = write_athena(dir.path(), real + ".athdf", "--real " + real);
    const amr::Hierarchy h = io::read_athena(file);
    // Pixels on the finest cells: 64 × 32 columns along z.
    const int nx = 64, ny = 32;
    std::string out;
    const int rc = test::run_command(std::string(test::kPython) + " " + AMRVR_SOURCE_DIR +
                                         "/tests/support/yt_athena.py " + file.string() + " rho " +
                                         std::to_string(nx) + " " + std::to_string(ny),
                                     &out);
    REQUIRE_MESSAGE(rc == 0, "yt_athena.py failed (is python3-yt installed?):\n" << out);
    const auto yt = nlohmann::json::parse(out.substr(out.find('{')));
    CHECK(yt.at("domain_dimensions") == nlohmann::json::array({16, 8, 8}));
    CHECK(yt.at("max_level") == 2);
    const auto& grids = yt.at("grids");
    REQUIRE(static_cast<std::int64_t>(grids.size()) == h.num_grids());
    // yt lists the blocks in file order, the reader level by level: match them by level and box.
    std::int64_t matched = 0, cells = 0;
    for (const auto& y : grids) {
      const int l = y.at("level").get<int>();
      REQUIRE(l >= 0);
      REQUIRE(l < h.num_levels());
      for (int g = 0; g < static_cast<int>(h.levels[static_cast<std::size_t>(l)].grids.size());
           ++g) {
        const auto [lo, hi] = h.world_bounds(l, h.grid({l, g}).box);
        bool same = true;
        for (std::size_t d = 0; d < 3; ++d)
          same = same &&
                 std::abs(y.at("left_edge")[d].get<double>() - lo[static_cast<int>(d)]) < 1e-9 &&
                 std::abs(y.at("right_edge")[d].get<double>() - hi[static_cast<int>(d)]) < 1e-9;
        if (!same) continue;
        ++matched;
        const amr::IntVect n = h.grid({l, g}).box.size();
        CHECK(y.at("active_dimensions") == nlohmann::json::array({n[0], n[1], n[2]}));
        cells += h.grid({l, g}).box.num_cells();
        const std::vector<double> v = h.source()->read({l, g}, 0);
        CHECK(y.at("sum").get<double>() ==
              doctest::Approx(std::accumulate(v.begin(), v.end(), 0.0)).epsilon(1e-12));
      }
    }
    CHECK(matched == h.num_grids());
    CHECK(cells == h.num_cells());

    // amrvr's exact emission image along +z (R = ∫ rho dz) against yt's projection.
    render::FrameDescription f;
    f.camera = render::Camera::orthographic({0.0, 0.5, 1.0}, {0, 0, 1}, {0, 1, 0}, 2.0, 1.0);
    f.width = nx;
    f.height = ny;
    f.mode = render::RenderMode::Emission;
    f.field = "rho";
    const auto tree = amrvr::spatial::KdTree::build(h);
    const auto img = render::render_cpu(h, tree, f, {.threads = 2});
    const render::CameraFrame cam(*f.camera, nx, ny);
    const auto& values = yt.at("proj").at("values");
    REQUIRE(values.size() == static_cast<std::size_t>(nx * ny));
    double worst = 0.0;
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const render::Ray ray = cam.ray(i + 0.5, j + 0.5);
        const int ix = static_cast<int>(std::floor((ray.origin[0] + 1.0) * nx / 2.0));
        const int iy = static_cast<int>(std::floor(ray.origin[1] * ny));
        REQUIRE(ix >= 0);
        REQUIRE(ix < nx);
        REQUIRE(iy >= 0);
        REQUIRE(iy < ny);
        const double want = values[static_cast<std::size_t>(iy * nx + ix)].get<double>();
        const double got = img.image.pixel(i, j)[0];
        worst = std::max(worst, std::abs(got - want) / std::abs(want));
      }
    CHECK(worst <= 1e-12);
  }
}

TEST_CASE("athena: open_dataset and the command line detect the format") {
  test::TempDir dir("amrvr-athena-cli");
  const fs::path file = write_athena(dir.path(), "a.athdf", "");
  CHECK(io::is_athena_path(file));
  CHECK(!io::is_athena_path(dir.path() / "a.hdf5"));
  CHECK(io::open_dataset(file.string()).num_grids() == 29);
  std::string out;
  REQUIRE(test::run_command(std::string(AMRVR_BINARY) + " info " + file.string() + " 2>&1", &out) ==
          0);
  CHECK(out.find("3 levels, 29 grids, 3,712 cells") != std::string::npos);
  CHECK(out.find("hierarchy: leaf-only") != std::string::npos);
  INFO(out);
  REQUIRE(test::run_command(std::string(AMRVR_BINARY) + " render " + file.string() +
                                " --renderer cpu --mode emission --size 24 --quiet --out " +
                                (dir / "e.png").string() + " 2>&1",
                            &out) == 0);
  CHECK(fs::file_size(dir / "e.png") > 100);
  // An .athdf that is not HDF5 is named as such.
  const fs::path text = dir / "text.athdf";
  std::ofstream(text) << "not hdf5\n";
  REQUIRE(test::run_command(std::string(AMRVR_BINARY) + " info " + text.string() + " 2>&1", &out) ==
          1);
  CHECK(out.find("error: " + text.string() + ": ") != std::string::npos);
}

TEST_CASE("athena: bad input is refused naming the file, the object and what was expected") {
  test::TempDir dir("amrvr-athena-bad");
  struct Case {
    const char* broken;
    const char* message;
  };
  const Case cases[] = {
      {"no-num-blocks", "attribute NumMeshBlocks: expected it to exist, got none"},
      {"no-levels", "Levels: expected"},
      {"prim-shape", "prim: expected shape [2, 29, 4, 4, 8] ([NumVariables][NumMeshBlocks][nx3]"
                     "[nx2][nx1]), got [2, 28, 4, 4, 8]"},
      {"prim-ints", "prim: expected floats"},
      {"levels-float", "Levels: expected integers, got a float"},
      {"truncate", "expected an HDF5 file, got one libhdf5 cannot open"},
      {"absurd-blocks", "attribute NumMeshBlocks: expected 1..16777216 blocks, got 1099511627776"},
      {"absurd-size", "attribute MeshBlockSize: expected at most 2^27 cells per block, got "
                      "(67108864, 4, 4)"},
      {"location-range", "LogicalLocations[5]: expected 0..3 along x2 for a block of level 1, got "
                         "99"},
      {"overlap", "LogicalLocations[0]: expected leaf blocks that do not overlap, got block 0 "
                  "(level 1 at (1, 0, 0)) overlapping block 1 (level 1 at (1, 0, 0))"},
      {"gap", "LogicalLocations: expected leaf blocks that cover the root grid, got level 2 cells "
              "((24,12,0) (31,15,7)): no grid of any level covers them"},
      {"log-spacing", "attribute RootGridX2: expected ratio 1 (uniform spacing; logarithmic and "
                      "other non-uniform spacings are not supported), got 1.05"},
      {"spherical", "attribute Coordinates: expected cartesian (curvilinear and relativistic "
                    "coordinates are not supported), got 'spherical_polar'"},
      {"two-d", "attribute MeshBlockSize: expected a 3D file (more than one cell along x2 and x3; "
                "1D and 2D files are not supported), got (8, 4, 1)"},
      {"bad-faces", "x2f[7][0]: expected the face at"},
      {"bad-name", "attribute VariableNames[1]: expected a name of printable ASCII, got a byte 1 "
                   "at position 2"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.broken);
    test::check_cli_refuses(write_athena(dir.path(), std::string(c.broken) + ".athdf",
                                         std::string("--break ") + c.broken),
                            c.message);
  }
}

TEST_CASE("athena: byte-mutated copies of the fixture end with an error or a result, never a "
          "crash or a hang (each in a child process)") {
  test::TempDir dir("amrvr-athena-mutated");
  const fs::path fixture = write_athena(dir.path(), "a.athdf", "--real float32");
  // The copies must reach the reader's errors, not only data no check reads.
  CHECK(test::check_mutated_copies(fixture, dir.path(), 20261222, 8192, 40) > 5);
}

TEST_CASE("athena: write_athena and read_athena round-trip a block tree, and yt reads what amrvr "
          "wrote") {
  test::TempDir dir("amrvr-athena-write");
  amrvr::gen::BlockTreeOptions o;
  o.root_blocks = {4, 3, 2};
  o.block_cells = 4;
  o.radius = {0.3, 0.2};
  const amr::Hierarchy h = amrvr::gen::make_block_tree(o);
  CHECK(amr::find_violations(h).empty());
  REQUIRE(h.num_levels() == 3);
  REQUIRE(!h.levels[2].grids.empty());
  const fs::path file = dir / "tree.athdf";
  io::write_athena(h, file, false);
  const amr::Hierarchy r = io::read_athena(file);
  CHECK(r.fields == h.fields);
  CHECK(r.prob_lo == h.prob_lo);
  CHECK(r.prob_hi == h.prob_hi);
  REQUIRE(r.num_levels() == h.num_levels());
  for (int l = 0; l < h.num_levels(); ++l) {
    const auto& a = h.levels[static_cast<std::size_t>(l)];
    const auto& b = r.levels[static_cast<std::size_t>(l)];
    CHECK(a.domain == b.domain);
    REQUIRE(a.grids.size() == b.grids.size());
    for (int g = 0; g < static_cast<int>(a.grids.size()); ++g) {
      CHECK(a.grids[static_cast<std::size_t>(g)].box == b.grids[static_cast<std::size_t>(g)].box);
      CHECK(h.source()->read({l, g}, 0) == r.source()->read({l, g}, 0)); // float64: exact
    }
  }
  std::string out;
  REQUIRE(test::run_command(std::string(test::kPython) + " " + AMRVR_SOURCE_DIR +
                                "/tests/support/yt_athena.py " + file.string() + " density 16 12",
                            &out) == 0);
  const auto yt = nlohmann::json::parse(out.substr(out.find('{')));
  CHECK(static_cast<std::int64_t>(yt.at("grids").size()) == h.num_grids());
  // What an Athena++ file cannot hold is refused, not written wrong.
  amr::Hierarchy nested = h;
  nested.kind = amr::HierarchyKind::Nested;
  CHECK_THROWS_WITH_AS(io::write_athena(nested, dir / "x.athdf"),
                       doctest::Contains("an Athena++ file holds leaves only"), amrvr::DataError);
  amr::Hierarchy odd = h;
  odd.levels[2].grids.back().box.hi[0] += 1;
  CHECK_THROWS_WITH_AS(io::write_athena(odd, dir / "y.athdf"),
                       doctest::Contains("Athena++ blocks are all"), amrvr::DataError);
}
