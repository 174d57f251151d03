// Enzo outputs: the text hierarchy and parameter file parsed on their own (levels and parents from
// the pointer tree, and every kind of broken text refused), and a whole output written at test
// time by an independent writer (tests/support/write_enzo.py: Enzo's layout, grids with different
// parents, two .cpu files, float32 or float64, with or without ghost zones) read back cell by cell
// against the writer's analytic values, against yt's enzo frontend (grids, edges, sums, and an
// emission projection against ds.proj), through open_dataset and the command line; every broken
// variant refused naming the file, the object and what was expected; byte-mutated copies of the
// HDF5 files opened in child processes.
#include "core/error.hpp"
#include "gen/presets.hpp"
#include "io/dataset.hpp"
#include "io/enzo/enzo_hierarchy.hpp"
#include "io/enzo/enzo_reader.hpp"
#include "io/enzo/enzo_writer.hpp"
#include "render/cpu_renderer.hpp"
#include "spatial/kd_tree.hpp"
#include "support/hdf5_fixtures.hpp"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <numeric>
#include <random>
#include <string>

namespace fs = std::filesystem;
namespace amr = amrvr::amr;
namespace io = amrvr::io;
namespace render = amrvr::render;
namespace test = amrvr::test;

namespace {

// The fixture's parameter file: OUT/DD0007/data0007.
fs::path write_enzo_fixture(const fs::path& dir, const std::string& name, const std::string& args) {
  return test::write_h5py_fixture("write_enzo.py", dir / name, args) / "DD0007" / "data0007";
}

// The writer's fields at a world point.
double enzo_expected(int field, const amr::Vec3d& p) {
  return field == 0 ? 1 + p.x + 2 * p.y + 3 * p.z : p.x * p.y + p.z;
}

void check_enzo_cells(const amr::Hierarchy& h, double tolerance) {
  test::check_cells(h, 2, enzo_expected, tolerance);
}

const char* kEnzoTwoLevels = R"(
Grid = 1
GridRank = 3
GridDimension = 14 14 14
GridStartIndex = 3 3 3
GridEndIndex = 10 10 10
GridLeftEdge = 0 0 0
GridRightEdge = 0.5 1 1
Time = 1.5
NumberOfBaryonFields = 1
BaryonFileName = ./DD0001/data0001.cpu0000
Pointer: Grid[1]->NextGridThisLevel = 2

Grid = 2
GridRank = 3
GridDimension = 14 14 14
GridStartIndex = 3 3 3
GridEndIndex = 10 10 10
GridLeftEdge = 0.5 0 0
GridRightEdge = 1 1 1
NumberOfBaryonFields = 1
BaryonFileName = ./DD0001/data0001.cpu0001
Pointer: Grid[2]->NextGridThisLevel = 0
Pointer: Grid[2]->NextGridNextLevel = 3

Grid = 3
GridRank = 3
GridDimension = 4 4 4
GridStartIndex = 0 0 0
GridEndIndex = 3 3 3
GridLeftEdge = 0.5 0.25 0.25
GridRightEdge = 0.625 0.5 0.5
NumberOfBaryonFields = 1
BaryonFileName = ./DD0001/data0001.cpu0001
Pointer: Grid[3]->NextGridThisLevel = 0
Pointer: Grid[3]->NextGridNextLevel = 0
Pointer: Grid[1]->NextGridNextLevel = 0
)";

std::string enzo_replaced(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  REQUIRE_MESSAGE(at != std::string::npos, from);
  return s.replace(at, from.size(), to);
}

} // namespace

TEST_CASE("enzo: the hierarchy parser takes levels and parents from the pointer tree") {
  const auto grids = io::parse_enzo_hierarchy(kEnzoTwoLevels, "h");
  REQUIRE(grids.size() == 3);
  CHECK(grids[0].level == 0);
  CHECK(grids[1].level == 0);
  CHECK(grids[2].level == 1);
  CHECK(grids[0].parent == 0);
  CHECK(grids[2].parent == 2);
  CHECK(grids[0].time == 1.5);
  CHECK(grids[1].baryon_file == "./DD0001/data0001.cpu0001");
  CHECK(grids[2].active_cells() == std::array<std::int64_t, 3>{4, 4, 4});
  CHECK(grids[0].active_cells() == std::array<std::int64_t, 3>{8, 8, 8});
  io::EnzoParameters p;
  p.top_grid_dimensions = {16, 8, 8};
  CHECK(io::enzo_grid_box(p, grids[2], "h") == amr::Box{{16, 4, 4}, {19, 7, 7}});
  CHECK(io::enzo_level_domain(p, 1) == amr::Box{{0, 0, 0}, {31, 15, 15}});
}

TEST_CASE("enzo: broken hierarchy text is refused naming the grid, the line and what was "
          "expected") {
  struct Case {
    std::string from, to, message;
  };
  const Case cases[] = {
      {"Pointer: Grid[2]->NextGridNextLevel = 3", "Pointer: Grid[2]->NextGridNextLevel = 9",
       "h: Pointer: Grid[2]->NextGridNextLevel (line 24): expected 0 (none) or a grid 1..3 of the "
       "file, got 9"},
      {"Pointer: Grid[3]->NextGridNextLevel = 0", "Pointer: Grid[3]->NextGridNextLevel = 2",
       "h: Pointer: Grid[3]->NextGridNextLevel (line 36): expected a grid no other pointer leads "
       "to (each grid has one place in the tree), got Grid 2, reached before (a cycle or a "
       "shared grid)"},
      {"Pointer: Grid[2]->NextGridNextLevel = 3", "Pointer: Grid[2]->NextGridNextLevel = 0",
       "h: Grid 3 (line 26): expected a place in the tree"},
      {"GridRank = 3\nGridDimension = 4", "GridRank = 2\nGridDimension = 4",
       "h: Grid 3 GridRank (line 27): expected 3 (1D and 2D data are not supported), got 2"},
      {"GridLeftEdge = 0.5 0 0\n", "",
       "h: Grid 2 (line 14): expected a 'GridLeftEdge = ...' line in its block, got none"},
      {"Grid = 3", "Grid = 4",
       "h: Grid (line 26): expected Grid = 3 (grids are numbered from 1 in file order), got "
       "Grid = 4"},
      {"GridEndIndex = 3 3 3", "GridEndIndex = 3 4 3",
       "h: Grid 3 GridStartIndex/GridEndIndex (line 26): expected 0 <= start <= end < "
       "GridDimension (4 4 4), got 0 0 0 .. 3 4 3"},
      {"GridDimension = 4 4 4", "GridDimension = 4 x 4",
       "h: Grid 3 GridDimension (line 28): expected an integer, got 'x'"},
      {"GridDimension = 4 4 4", "GridDimension = 4 4",
       "h: Grid 3 GridDimension (line 28): expected 3 values, got '4 4'"},
      {"GridDimension = 4 4 4", "GridDimension = 4 4000000 4000000",
       "h: Grid 3 GridDimension (line 26): expected at most 2^31 cells a grid"},
      {"GridRightEdge = 1 1 1", "GridRightEdge = 1 1 nan",
       "h: Grid 2 GridRightEdge (line 20): expected a finite number, got 'nan'"},
      {"Pointer: Grid[3]->NextGridThisLevel = 0",
       "Pointer: Grid[3]->NextGridThisLevel = 0\n"
       "Pointer: Grid[3]->NextGridThisLevel = 0",
       "h: Pointer: Grid[3]->NextGridThisLevel (line 36): expected one such line, got a second "
       "(the first on line 35)"},
      {"Pointer: Grid[1]->NextGridNextLevel = 0", "Pointer: Grid[5]->NextGridNextLevel = 0",
       "h: Pointer line Grid[i] (line 37): expected an integer in 1..3, got 5"},
      {"\nGrid = 1", "Task = 0\nGrid = 1",
       "h: first grid (line 1): expected 'Grid = 1', got 'Task = 0'"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.to);
    CHECK_THROWS_WITH_AS(
        (void)io::parse_enzo_hierarchy(enzo_replaced(kEnzoTwoLevels, c.from, c.to), "h"),
        doctest::Contains(c.message.c_str()), amrvr::DataError);
  }
  CHECK_THROWS_WITH_AS((void)io::parse_enzo_hierarchy("\n\n", "h"),
                       "h: first grid: expected 'Grid = 1', got no grid (an empty hierarchy)",
                       amrvr::DataError);
  // Edges off the level's lattice, outside the domain or disagreeing with the active cells.
  const auto grids = io::parse_enzo_hierarchy(kEnzoTwoLevels, "h");
  io::EnzoParameters p;
  p.top_grid_dimensions = {16, 8, 8};
  io::EnzoGrid g = grids[2];
  g.left_edge.y = 0.26;
  CHECK_THROWS_WITH_AS((void)io::enzo_grid_box(p, g, "h"),
                       doctest::Contains("h: Grid 3 GridLeftEdge/GridRightEdge y (line 26): "
                                         "expected edges on level 1's cell lattice"),
                       amrvr::DataError);
  g = grids[2];
  g.right_edge.x = 0.8125;
  CHECK_THROWS_WITH_AS((void)io::enzo_grid_box(p, g, "h"),
                       doctest::Contains("h: Grid 3 GridRightEdge x (line 26): expected "
                                         "GridLeftEdge + 4 active cells"),
                       amrvr::DataError);
  g = grids[2];
  g.right_edge.z = 1.25;
  CHECK_THROWS_WITH_AS((void)io::enzo_grid_box(p, g, "h"),
                       doctest::Contains("expected edges inside the domain 0 .. 1"),
                       amrvr::DataError);
  g = grids[2];
  g.level = 40;
  CHECK_THROWS_WITH_AS((void)io::enzo_grid_box(p, g, "h"),
                       doctest::Contains("expected at most 2^30 cells per axis"), amrvr::DataError);
}

TEST_CASE("enzo: the parameter file gives the domain, ratio, time and field names") {
  const std::string text = "InitialTime = 0.25\n"
                           "TopGridRank = 3 # a comment\n"
                           "TopGridDimensions = 32 16 16\n"
                           "DomainLeftEdge = -1 0 0.5\n"
                           "DomainRightEdge = 1 1 1.5\n"
                           "NumberOfParticles = 0 (do not modify)\n"
                           "RefineBy = 4\n"
                           "DataLabel[1] = TotalEnergy\n"
                           "DataLabel[0] = Density\n";
  const io::EnzoParameters p = io::parse_enzo_parameters(text, "p");
  CHECK(p.top_grid_dimensions == std::array<std::int64_t, 3>{32, 16, 16});
  CHECK(p.domain_left == amr::Vec3d{-1, 0, 0.5});
  CHECK(p.domain_right == amr::Vec3d{1, 1, 1.5});
  CHECK(p.refine_by == 4);
  CHECK(p.time == 0.25);
  CHECK(p.fields == std::vector<std::string>{"Density", "TotalEnergy"});
  struct Case {
    std::string from, to, message;
  };
  const Case cases[] = {
      {"RefineBy = 4\n", "", "p: RefineBy: expected a line 'RefineBy = 2', got none"},
      {"TopGridRank = 3", "TopGridRank = 2",
       "p: TopGridRank (line 2): expected 3 (1D and 2D data are not supported), got 2"},
      {"DomainRightEdge = 1 1 1.5", "DomainRightEdge = 1 1 0.5",
       "p: DomainRightEdge (line 5): expected more than DomainLeftEdge on every axis, got 0.5 <= "
       "0.5 on axis 2"},
      {"RefineBy = 4", "RefineBy = 1", "p: RefineBy (line 7): expected an integer in 2..1024"},
      {"DataLabel[0] = Density\n", "", "p: DataLabel[0]: expected a line for every field"},
      {"DataLabel[0] = Density", "DataLabel[0] = Den sity",
       "p: DataLabel[0] (line 9): expected a field name of printable ASCII without blanks or "
       "'/', got 'Den sity'"},
      {"InitialTime = 0.25", "Internal:",
       "p: first line (line 1): expected an Enzo 2 parameter "
       "file of 'Key = value' lines, got Enzo 3's libconfig"},
      {"TopGridDimensions = 32 16 16", "TopGridDimensions = 32 16 0",
       "p: TopGridDimensions (line 3): expected an integer in 1..1073741824, got 0"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.to);
    CHECK_THROWS_WITH_AS((void)io::parse_enzo_parameters(enzo_replaced(text, c.from, c.to), "p"),
                         doctest::Contains(c.message.c_str()), amrvr::DataError);
  }
}

TEST_CASE("enzo: the structure and every cell of an output with grids under different parents, "
          "two .cpu files, float32 and float64, with and without ghost zones") {
  test::TempDir dir("amrvr-enzo");
  SUBCASE("float64, active cells only, Enzo's ./DD0007/ file names") {
    const amr::Hierarchy h = io::read_enzo(write_enzo_fixture(dir.path(), "a", "--real float64"));
    REQUIRE(h.num_levels() == 3);
    CHECK(h.levels[0].grids.size() == 2);
    CHECK(h.levels[1].grids.size() == 3);
    CHECK(h.levels[2].grids.size() == 3);
    CHECK(h.levels[0].ratio_to_next == 2);
    CHECK(h.levels[1].ratio_to_next == 2);
    CHECK(h.levels[2].ratio_to_next == 0);
    CHECK(h.levels[2].domain == amr::Box{{0, 0, 0}, {127, 63, 63}});
    CHECK(h.fields == std::vector<std::string>{"Density", "TotalEnergy"});
    CHECK(h.time == 0.25);
    CHECK(h.prob_lo == amr::Vec3d{-1, 0, 0.5});
    CHECK(h.prob_hi == amr::Vec3d{1, 1, 1.5});
    // Level 1 in grid-number order: Grid 3 (under top grid 2), Grids 6 and 7 (under top grid 1).
    CHECK(h.grid({1, 0}).box == amr::Box{{36, 4, 12}, {51, 19, 27}});
    CHECK(h.grid({1, 1}).box == amr::Box{{8, 8, 8}, {23, 15, 19}});
    CHECK(h.grid({1, 2}).box == amr::Box{{4, 20, 4}, {11, 27, 11}});
    CHECK(h.grid({2, 2}).box == amr::Box{{20, 18, 20}, {35, 29, 31}});
    check_enzo_cells(h, 1e-14);
  }
  SUBCASE("float32, ghost zones written") {
    check_enzo_cells(io::read_enzo(write_enzo_fixture(dir.path(), "b", "--real float32 --ghosts")),
                     1e-6);
  }
  SUBCASE("bare file names, opened through the .hierarchy path") {
    const fs::path p = write_enzo_fixture(dir.path(), "c", "--plain-names --ghosts");
    check_enzo_cells(io::read_enzo(p.string() + ".hierarchy"), 1e-14);
  }
}

TEST_CASE("enzo: yt's enzo frontend sees the same grids, cells, data and projection") {
  test::TempDir dir("amrvr-enzo-yt");
  // Without ghost zones: yt 4.1.4 aborts (a double free) reading WriteGhostZones = 1 data.
  const fs::path file = write_enzo_fixture(dir.path(), "a", "");
  const amr::Hierarchy h = io::read_enzo(file);
  // Along z at the finest resolution, so every pixel covers whole finest cells.
  const int nx = 128, ny = 64;
  std::string out;
  const int rc = test::run_command(
      std::string(test::kPython) + " " + AMRVR_SOURCE_DIR + "/tests/support/yt_check.py " +
          file.string() + " Density enzo --proj 2 " + std::to_string(nx) + " " + std::to_string(ny),
      &out);
  REQUIRE_MESSAGE(rc == 0, "yt_check.py failed (is python3-yt installed?):\n" << out);
  const auto yt = nlohmann::json::parse(out.substr(out.find('{')));
  const auto& grids = yt.at("grids");
  REQUIRE(static_cast<std::int64_t>(grids.size()) == h.num_grids());
  CHECK(yt.at("domain_dimensions") == nlohmann::json::array({32, 16, 16}));
  // yt numbers grids as Enzo does; the reader keeps that order within each level.
  std::vector<std::size_t> order(grids.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return grids[a].at("level").get<int>() < grids[b].at("level").get<int>();
  });
  std::size_t i = 0;
  for (int l = 0; l < h.num_levels(); ++l)
    for (int g = 0; g < static_cast<int>(h.levels[static_cast<std::size_t>(l)].grids.size());
         ++g, ++i) {
      const auto& y = grids[order[i]];
      const auto [lo, hi] = h.world_bounds(l, h.grid({l, g}).box);
      CAPTURE(i);
      CHECK(y.at("level").get<int>() == l);
      for (std::size_t d = 0; d < 3; ++d) {
        CHECK(y.at("left_edge")[d].get<double>() == doctest::Approx(lo[static_cast<int>(d)]));
        CHECK(y.at("right_edge")[d].get<double>() == doctest::Approx(hi[static_cast<int>(d)]));
        CHECK(y.at("active_dimensions")[d].get<int>() ==
              h.grid({l, g}).box.length(static_cast<int>(d)));
      }
      const std::vector<double> v = h.source()->read({l, g}, 0);
      CHECK(y.at("sum").get<double>() ==
            doctest::Approx(std::accumulate(v.begin(), v.end(), 0.0)).epsilon(1e-12));
    }
  // The exact renderer's raw emission along -z: R = ∫ Density dz, as yt's ds.proj.
  render::FrameDescription f;
  f.camera = render::Camera::orthographic((h.prob_lo + h.prob_hi) * 0.5, {0, 0, -1}, {0, 1, 0},
                                          h.prob_hi.x - h.prob_lo.x);
  f.width = nx;
  f.height = ny;
  f.mode = render::RenderMode::Emission;
  render::CpuRenderOptions opt;
  opt.threads = 2;
  const auto image = render::render_cpu(h, amrvr::spatial::KdTree::build(h), f, opt).image;
  const auto& proj = yt.at("projection");
  REQUIRE(proj.size() == static_cast<std::size_t>(ny));
  double worst = 0.0;
  for (int j = 0; j < ny; ++j)
    for (int x = 0; x < nx; ++x) {
      // yt's rows go up in y; the image's row 0 is the top.
      const double want = proj[static_cast<std::size_t>(ny - 1 - j)][static_cast<std::size_t>(x)];
      worst = std::max(worst, std::abs(image.pixel(x, j)[0] - want) / std::abs(want));
    }
  CHECK(worst < 1e-12);
}

TEST_CASE("enzo: open_dataset and the command line detect the format") {
  test::TempDir dir("amrvr-enzo-cli");
  const fs::path file = write_enzo_fixture(dir.path(), "a", "");
  CHECK(io::is_enzo_output(file));
  CHECK(io::is_enzo_output(file.string() + ".hierarchy"));
  CHECK(!io::is_enzo_output(file.string() + ".cpu0000"));
  CHECK(io::open_dataset(file.string()).num_grids() == 8);
  CHECK(io::open_dataset(file.string() + ".hierarchy").num_grids() == 8);
  std::string out;
  REQUIRE(test::run_command(std::string(AMRVR_BINARY) + " info " + file.string() + " 2>&1", &out) ==
          0);
  CHECK(out.find("3 levels, 8 grids, 21,248 cells") != std::string::npos);
  REQUIRE(test::run_command(std::string(AMRVR_BINARY) + " render " + file.string() +
                                " --renderer cpu --mode emission --size 24 --quiet --out " +
                                (dir / "e.png").string() + " 2>&1",
                            &out) == 0);
  CHECK(fs::file_size(dir / "e.png") > 100);
}

TEST_CASE("enzo: bad input is refused naming the file, the object and what was expected") {
  test::TempDir dir("amrvr-enzo-bad");
  struct Case {
    const char* broken;
    const char* file; // the file the message names, under DD0007/
    const char* message;
  };
  const Case cases[] = {
      {"no-refine-by", "data0007", "RefineBy: expected a line 'RefineBy = 2', got none"},
      {"bad-label", "data0007",
       "DataLabel[1] (line 30): expected a field name of printable ASCII without blanks or '/', "
       "got 'Total/Energy'"},
      {"missing-pointer-target", "data0007.hierarchy",
       "Pointer: Grid[2]->NextGridThisLevel (line 36): expected 0 (none) or a grid 1..8 of the "
       "file, got 42"},
      {"cycle", "data0007.hierarchy",
       "Pointer: Grid[7]->NextGridNextLevel (line 132): expected a grid no other pointer leads to"},
      {"no-left-edge", "data0007.hierarchy",
       "Grid 5 (line 76): expected a 'GridLeftEdge = ...' line in its block, got none"},
      {"rank-2", "data0007.hierarchy",
       "Grid 3 GridRank (line 41): expected 3 (1D and 2D data are "
       "not supported), got 2"},
      {"off-lattice", "data0007.hierarchy",
       "Grid 6 GridLeftEdge/GridRightEdge y (line 97): expected edges on level 1's cell lattice"},
      {"absurd-dimension", "data0007.hierarchy",
       "Grid 4 GridDimension (line 58): expected at most 2^31 cells a grid, got 22 3000000 "
       "3000000"},
      {"no-cpu-file", "data0007.hierarchy",
       "Grid 2 BaryonFileName (line 20): expected a file, got none at"},
      {"no-dataset", "data0007.cpu0001", "/Grid00000004/TotalEnergy: expected a dataset, got none"},
      {"wrong-shape", "data0007.cpu0000",
       "/Grid00000003/Density: expected shape [16, 16, 16] (the active cells, z slowest) or "
       "[22, 22, 22] (GridDimension, with ghost zones), got [16, 16, 15]"},
      {"int-data", "data0007.cpu0000", "/Grid00000001/Density: expected floats, got an integer"},
      {"truncate", "data0007.cpu0001", "expected an HDF5 file, got one libhdf5 cannot open"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.broken);
    const fs::path file =
        write_enzo_fixture(dir.path(), c.broken, std::string("--break ") + c.broken);
    std::string out;
    // --scan reads every grid's fields: the data errors show only then.
    const int rc = test::run_command(
        std::string(AMRVR_BINARY) + " info --scan " + file.string() + " 2>&1", &out);
    INFO(out);
    CHECK(rc == 1);
    CHECK(out.find("error: " + (file.parent_path() / c.file).string() + ": ") != std::string::npos);
    CHECK(out.find(c.message) != std::string::npos);
  }
}

TEST_CASE("enzo: byte-mutated copies of the .cpu files end with an error or a result, never a "
          "crash or a hang (each in a child process)") {
  test::TempDir dir("amrvr-enzo-mutated");
  const fs::path fixture = write_enzo_fixture(dir.path(), "a", "--ghosts");
  const fs::path dd = fixture.parent_path();
  std::string cpu[2];
  for (int i = 0; i < 2; ++i) {
    cpu[i] = test::file_bytes(dd / ("data0007.cpu000" + std::to_string(i)));
    REQUIRE(cpu[i].size() > 1000);
  }
  std::mt19937 rng(20261222); // fixed: a failing copy is made again by its number
  int refused = 0;
  for (int k = 0; k < 40; ++k) {
    const fs::path copy = dir / ("mutated_" + std::to_string(k));
    fs::create_directories(copy);
    fs::copy_file(fixture, copy / "data0007");
    fs::copy_file(fixture.string() + ".hierarchy", copy / "data0007.hierarchy");
    const int which = k % 2;
    std::string bytes = cpu[which];
    const int flips = 1 + static_cast<int>(rng() % 8);
    // Mostly in the first 4 KiB: the superblock, the root group and the first grid's objects.
    for (int i = 0; i < flips; ++i) {
      const std::size_t span = rng() % 10 < 7 ? std::size_t{4096} : bytes.size();
      bytes[rng() % span] = static_cast<char>(rng() & 0xff);
    }
    for (int i = 0; i < 2; ++i)
      std::ofstream(copy / ("data0007.cpu000" + std::to_string(i)), std::ios::binary)
          << (i == which ? bytes : cpu[i]);
    std::string out;
    const int rc = test::run_command("timeout 60 " + std::string(AMRVR_BINARY) + " info --scan " +
                                         (copy / "data0007").string() + " 2>&1",
                                     &out);
    refused += rc == 1 ? 1 : 0;
    CHECK_MESSAGE((rc == 0 || rc == 1), "mutated copy " << k << " (" << copy.string() << "): exit "
                                                        << rc << "\n"
                                                        << out);
  }
  CHECK(refused > 5);
}

TEST_CASE(
    "enzo: write_enzo and read_enzo round-trip a generated hierarchy, and yt reads what amrvr "
    "wrote") {
  test::TempDir dir("amrvr-enzo-write");
  const amr::Hierarchy h = amrvr::gen::make_preset("small");
  io::write_enzo(h, dir.path(), "data0000", false, 3);
  const amr::Hierarchy r = io::read_enzo(dir / "data0000");
  REQUIRE(r.num_levels() == h.num_levels());
  CHECK(r.fields == h.fields);
  CHECK(r.prob_lo == h.prob_lo);
  CHECK(r.prob_hi == h.prob_hi);
  for (int l = 0; l < h.num_levels(); ++l) {
    const auto& a = h.levels[static_cast<std::size_t>(l)];
    const auto& b = r.levels[static_cast<std::size_t>(l)];
    CHECK(a.domain == b.domain);
    CHECK(a.ratio_to_next == b.ratio_to_next);
    REQUIRE(a.grids.size() == b.grids.size());
    // Enzo numbers grids depth first, so a level's grids come back in another order.
    std::map<std::array<int, 6>, int> index;
    for (int g = 0; g < static_cast<int>(b.grids.size()); ++g) {
      const amr::Box& x = b.grids[static_cast<std::size_t>(g)].box;
      index[{x.lo[0], x.lo[1], x.lo[2], x.hi[0], x.hi[1], x.hi[2]}] = g;
    }
    for (int g = 0; g < static_cast<int>(a.grids.size()); ++g) {
      const amr::Box& x = a.grids[static_cast<std::size_t>(g)].box;
      const auto it = index.find({x.lo[0], x.lo[1], x.lo[2], x.hi[0], x.hi[1], x.hi[2]});
      REQUIRE(it != index.end());
      for (int c = 0; c < static_cast<int>(h.fields.size()); ++c)
        CHECK(h.source()->read({l, g}, c) == r.source()->read({l, it->second}, c)); // exact
    }
  }
  CHECK(fs::exists(dir / "data0000.cpu0002"));
  std::string out;
  REQUIRE(test::run_command(std::string(test::kPython) + " " + AMRVR_SOURCE_DIR +
                                "/tests/support/yt_check.py " + (dir / "data0000").string() + " " +
                                h.fields[0] + " enzo",
                            &out) == 0);
  const auto yt = nlohmann::json::parse(out.substr(out.find('{')));
  CHECK(static_cast<std::int64_t>(yt.at("grids").size()) == h.num_grids());
  // One RefineBy for every level: a hierarchy with two ratios is refused, not written wrong.
  amr::Hierarchy mixed = h;
  mixed.levels[1].ratio_to_next = 4;
  CHECK_THROWS_WITH_AS(io::write_enzo(mixed, dir / "x", "data0000"),
                       doctest::Contains("an Enzo output has one RefineBy"), amrvr::DataError);
}
