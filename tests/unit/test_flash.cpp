// FLASH (PARAMESH) files: a fixture written at test time by an independent writer (h5py, FLASH's
// own layout: tests/support/write_flash.py) with parents and leaves on three refine levels,
// blocks of 4×4×2 cells, three variables and float32 or float64; read back cell by cell against
// the analytic values the writer used, against what yt's flash frontend sees (grids, cells, data
// and an emission projection), through open_dataset, --format and the command line; and every
// broken variant refused with an error naming the file, the object and what was expected.
#include "io/dataset.hpp"
#include "io/flash/flash_reader.hpp"
#include "io/flash/flash_writer.hpp"
#include "render/camera.hpp"
#include "render/cpu_renderer.hpp"
#include "spatial/kd_tree.hpp"
#include "support/hdf5_fixtures.hpp"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <string>

namespace fs = std::filesystem;
namespace amr = amrvr::amr;
namespace io = amrvr::io;
namespace render = amrvr::render;
namespace spatial = amrvr::spatial;
namespace test = amrvr::test;

namespace {

using test::kPython;

fs::path write_fixture(const fs::path& dir, const std::string& name, const std::string& args) {
  return test::write_h5py_fixture("write_flash.py", dir / name, args);
}

// The writer's variables at a world point.
double expected(int variable, double x, double y, double z) {
  if (variable == 0) return 1 + x + 2 * y + 3 * z;
  if (variable == 1) return x * y + z;
  return 2 - x * z;
}

void check_cells(const amr::Hierarchy& h, double tolerance) {
  test::check_cells(
      h, 3, [](int c, const amr::Vec3d& x) { return expected(c, x[0], x[1], x[2]); }, tolerance);
}

} // namespace

TEST_CASE("flash: the structure and every cell of a file with parents and leaves on three "
          "refine levels") {
  test::TempDir dir("amrvr-flash");
  SUBCASE("float64") {
    const amr::Hierarchy h = io::read_flash(write_fixture(dir.path(), "a_hdf5_plt_cnt_0001", ""));
    REQUIRE(h.num_levels() == 3);
    CHECK(h.levels[0].grids.size() == 2);
    CHECK(h.levels[1].grids.size() == 16);
    CHECK(h.levels[2].grids.size() == 8);
    CHECK(h.levels[0].ratio_to_next == 2);
    CHECK(h.levels[1].ratio_to_next == 2);
    CHECK(h.levels[2].ratio_to_next == 0);
    CHECK(h.levels[0].domain == amr::Box{{0, 0, 0}, {7, 3, 1}});
    CHECK(h.levels[2].domain == amr::Box{{0, 0, 0}, {31, 15, 7}});
    CHECK(h.fields == std::vector<std::string>{"dens", "pres", "velx"});
    CHECK(h.time == 0.75);
    CHECK(h.prob_lo == amr::Vec3d{-1, 0, 0});
    CHECK(h.prob_hi == amr::Vec3d{1, 1, 0.5});
    // Block 3 of the file (depth first from 0: root 0, then its children 1, 2, 3, ...) is level
    // 1's third grid: root 0's child at offset (0, 1, 0).
    CHECK(h.grid({1, 2}).box == amr::Box{{0, 4, 0}, {3, 7, 1}});
    // The refined child (offset 1, 0, 1 of root 0): its first child at the lower corner.
    CHECK(h.grid({2, 0}).box == amr::Box{{8, 0, 4}, {11, 3, 5}});
    check_cells(h, 1e-14);
  }
  SUBCASE("float32") {
    check_cells(io::read_flash(write_fixture(dir.path(), "b.h5", "--real float32")), 1e-6);
  }
}

TEST_CASE("flash: yt's flash frontend sees the same grids, cells and data, and the same emission "
          "projection") {
  test::TempDir dir("amrvr-flash-yt");
  const fs::path file = write_fixture(dir.path(), "a_hdf5_plt_cnt_0000", "");
  const amr::Hierarchy h = io::read_flash(file);
  for (int v = 0; v < 3; ++v) {
    const std::string field = h.fields[static_cast<std::size_t>(v)];
    std::string out;
    const int rc = test::run_command(std::string(kPython) + " " + AMRVR_SOURCE_DIR +
                                         "/tests/support/yt_check.py " + file.string() + " " +
                                         field + " flash",
                                     &out);
    REQUIRE_MESSAGE(rc == 0, "yt_check.py failed (is python3-yt installed?):\n" << out);
    const auto yt = nlohmann::json::parse(out.substr(out.find('{')));
    const auto& grids = yt.at("grids");
    REQUIRE(static_cast<std::int64_t>(grids.size()) == h.num_grids());
    CHECK(yt.at("domain_dimensions") == nlohmann::json::array({8, 4, 2}));
    // yt lists the blocks in file order, all levels together: match each grid by level and
    // corner, then compare cells and data.
    std::size_t matched = 0;
    for (int l = 0; l < h.num_levels(); ++l)
      for (int g = 0; g < static_cast<int>(h.levels[static_cast<std::size_t>(l)].grids.size());
           ++g) {
        const auto [lo, hi] = h.world_bounds(l, h.grid({l, g}).box);
        for (const auto& y : grids) {
          if (y.at("level").get<int>() != l || y.at("left_edge")[0].get<double>() != lo[0] ||
              y.at("left_edge")[1].get<double>() != lo[1] ||
              y.at("left_edge")[2].get<double>() != lo[2])
            continue;
          ++matched;
          CAPTURE(l);
          CAPTURE(g);
          for (std::size_t d = 0; d < 3; ++d) {
            CHECK(y.at("right_edge")[d].get<double>() == hi[static_cast<int>(d)]);
            CHECK(y.at("active_dimensions")[d].get<int>() ==
                  h.grid({l, g}).box.length(static_cast<int>(d)));
          }
          const std::vector<double> data = h.source()->read({l, g}, v);
          CHECK(y.at("sum").get<double>() ==
                doctest::Approx(std::accumulate(data.begin(), data.end(), 0.0)).epsilon(1e-12));
        }
      }
    CHECK(matched == static_cast<std::size_t>(h.num_grids()));
  }

  // Emission along each axis over the whole domain, one pixel per finest cell: yt's ds.proj
  // pixelized at that resolution is the exact column integral, and so is the exact renderer's.
  const spatial::KdTree tree = spatial::KdTree::build(h);
  const amr::Vec3d centre = 0.5 * (h.prob_lo + h.prob_hi);
  const amr::Vec3d extent = h.prob_hi - h.prob_lo;
  const amr::IntVect cells = h.levels.back().domain.size();
  for (int axis = 0; axis < 3; ++axis) {
    std::string out;
    const std::string field = h.fields[1];
    // yt's image axes: (y, z) along x, (z, x) along y, (x, y) along z.
    const int xa = (axis + 1) % 3, ya = (axis + 2) % 3;
    REQUIRE(test::run_command(std::string(kPython) + " " + AMRVR_SOURCE_DIR +
                                  "/tests/support/yt_projection.py " + file.string() + " flash," +
                                  field + " " + std::to_string(axis) + " " +
                                  std::to_string(cells[xa]) + " " + std::to_string(cells[ya]),
                              &out) == 0);
    const auto yt = nlohmann::json::parse(out.substr(out.find('{')));
    REQUIRE(yt.at("x_axis").get<int>() == xa);
    REQUIRE(yt.at("y_axis").get<int>() == ya);
    render::FrameDescription f;
    amr::Vec3d view{0, 0, 0}, up{0, 0, 0};
    view[axis] = 1;
    up[ya] = 1;
    f.camera = render::Camera::orthographic(centre, view, up, extent[xa], extent[ya]);
    f.width = cells[xa];
    f.height = cells[ya];
    f.mode = render::RenderMode::Emission;
    f.sampling = render::Sampling::Nearest;
    f.field = field;
    const auto r = render::render_cpu(h, tree, f);
    const render::CameraFrame cam(*f.camera, f.width, f.height);
    double worst = 0.0;
    for (int j = 0; j < f.height; ++j)
      for (int i = 0; i < f.width; ++i) {
        const render::Ray ray = cam.ray(i + 0.5, j + 0.5);
        // yt's pixel (row, column) holding this ray's position across the axis.
        const auto col = static_cast<std::size_t>(
            std::floor((ray.origin[xa] - h.prob_lo[xa]) / extent[xa] * cells[xa]));
        const auto row = static_cast<std::size_t>(
            std::floor((ray.origin[ya] - h.prob_lo[ya]) / extent[ya] * cells[ya]));
        const double want = yt.at("image")[row][col].get<double>();
        worst = std::max(worst,
                         std::abs(r.image.pixel(i, j)[0] - want) / std::max(1.0, std::abs(want)));
      }
    CAPTURE(axis);
    CHECK(worst < 1e-12);
  }
}

TEST_CASE("flash: open_dataset detects the format, --format forces one, and the command line "
          "reads the file") {
  test::TempDir dir("amrvr-flash-cli");
  const fs::path file = write_fixture(dir.path(), "sod_hdf5_chk_0003", "");
  CHECK(io::is_flash_file(file));
  CHECK(io::detect_format(file) == io::Format::Flash);
  CHECK(io::open_dataset(file.string()).num_grids() == 26);
  CHECK(io::open_dataset("flash:" + file.string()).num_grids() == 26);
  std::string out;
  REQUIRE(test::run_command(std::string(AMRVR_BINARY) + " info " + file.string() + " 2>&1", &out) ==
          0);
  CHECK(out.find("3 levels, 26 grids, 832 cells") != std::string::npos);
  REQUIRE(test::run_command(std::string(AMRVR_BINARY) + " info --format flash " + file.string() +
                                " 2>&1",
                            &out) == 0);
  CHECK(out.find("26 grids") != std::string::npos);
  REQUIRE(test::run_command(std::string(AMRVR_BINARY) + " render " + file.string() +
                                " --format flash --renderer cpu --mode emission --size 24 --quiet "
                                "--field pres --out " +
                                (dir / "e.png").string() + " 2>&1",
                            &out) == 0);
  CHECK(fs::file_size(dir / "e.png") > 100);

  // A forced format is the one read: the FLASH file as Chombo names what Chombo lacks.
  CHECK(test::run_command(
            std::string(AMRVR_BINARY) + " info --format chombo " + file.string() + " 2>&1", &out) ==
        1);
  CHECK(out.find("Chombo_global: expected the group of a Chombo file") != std::string::npos);
  // So are the others: each reader names what the FLASH file lacks for its format.
  for (const auto& [f, lacks] :
       {std::pair{"enzo", "TopGridRank"}, {"athena", "attribute Coordinates"}}) {
    CHECK(test::run_command(std::string(AMRVR_BINARY) + " info --format " + f + " " +
                                file.string() + " 2>&1",
                            &out) == 1);
    CHECK_MESSAGE(out.find(lacks) != std::string::npos, out);
  }
  CHECK(test::run_command(
            std::string(AMRVR_BINARY) + " info --format fits " + file.string() + " 2>&1", &out) ==
        1);
  CHECK(out.find("--format: expected amrex, chombo, flash, enzo or athena, got 'fits'") !=
        std::string::npos);
  CHECK(test::run_command(std::string(AMRVR_BINARY) + " info --format flash preset:small 2>&1",
                          &out) == 1);
  CHECK(out.find("a preset is generated, not read") != std::string::npos);

  // Files that are none of the formats: everything looked for is listed.
  const fs::path other = dir / "other.h5";
  REQUIRE(test::run_command(std::string(kPython) + " -c \"import h5py; h5py.File('" +
                            other.string() +
                            "', 'w').create_dataset('unknown names', data=[1])\"") == 0);
  CHECK(!io::is_flash_file(other));
  const fs::path text = dir / "notes.txt";
  std::ofstream(text) << "not a data set\n";
  for (const auto& [path, found] : {std::pair{other, "got an HDF5 file with none of these"},
                                    std::pair{text, "got a file that is not HDF5"}}) {
    CHECK(test::run_command(std::string(AMRVR_BINARY) + " info " + path.string() + " 2>&1", &out) ==
          1);
    CHECK(out.find("error: " + path.string() +
                   ": expected a data set amrvr reads (an AMReX "
                   "plotfile directory with a Header, a Chombo .hdf5/.h5 file with a "
                   "Chombo_global group, a FLASH HDF5 file with the datasets `unknown names` "
                   "and `refine level`, an Enzo parameter file next to its .hierarchy, or an "
                   "Athena++ .athdf file), " +
                   found) != std::string::npos);
    INFO(out);
  }
  // A scene saved with a forced format keeps it, its path made absolute.
  CHECK(io::absolute_dataset("flash:a/b", "/data") == "flash:/data/a/b");
  CHECK(io::absolute_dataset("a/b", "/data") == "/data/a/b");
  CHECK(io::absolute_dataset("preset:small", "/data") == "preset:small");
}

TEST_CASE("flash: bad input is refused naming the file, the object and what was expected") {
  test::TempDir dir("amrvr-flash-bad");
  struct Case {
    const char* broken;
    const char* message;
  };
  const Case cases[] = {
      {"no-refine-level", "refine level: expected the dataset of a FLASH file, got none"},
      {"no-gid", "gid: expected the dataset of a FLASH file, got none"},
      {"gid-shape", "gid: expected shape [26, 15], got [26, 9]"},
      {"bbox-shape", "bounding box: expected shape [26, 3, 2], got [26, 3, 1]"},
      {"child-out-of-range", "gid[0][9]: expected a block number 1..26 or -1 (none), got 31"},
      {"bad-level", "refine level[3]: expected the level of a block 0.5 wide along axis 0 "
                    "(bounding box[3]; root blocks are 1), which is 2, got 3"},
      {"var-ints", "pres: expected floats (float32 or float64)"},
      {"var-shape", "velx: expected shape [26, 2, 4, 4], got [26, 2, 4, 2]"},
      {"nxb-huge", "integer scalars nxb: expected an even number of cells 2..4096, got 1073741824"},
      {"no-nxb", "integer scalars nxb: expected the cells per block"},
      {"truncate", "expected an HDF5 file, got one libhdf5 cannot open"},
      {"leaf-only", "(files of leaf blocks only, without their parents, are not read yet)"},
      {"two-d", "integer scalars dimensionality: expected 3 (1D and 2D files are not "
                "supported), got 2"},
      {"cylindrical", "string runtime parameters geometry: expected cartesian (curvilinear "
                      "coordinates are not supported), got cylindrical"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.broken);
    const fs::path file = write_fixture(dir.path(), std::string(c.broken) + "_hdf5_plt_cnt_0000",
                                        std::string("--break ") + c.broken);
    std::string out;
    // Forced: a file broken where detection looks (no refine level) is still FLASH's to refuse.
    const int rc = test::run_command(
        std::string(AMRVR_BINARY) + " info --format flash " + file.string() + " 2>&1", &out);
    CHECK(rc == 1);
    CHECK(out.find("error: " + file.string() + ": ") != std::string::npos);
    CHECK(out.find(c.message) != std::string::npos);
    INFO(out);
  }
}

TEST_CASE("flash: byte-mutated copies of the fixture end with an error or a result, never a "
          "crash or a hang (each in a child process)") {
  test::TempDir dir("amrvr-flash-mutated");
  const fs::path fixture = write_fixture(dir.path(), "a_hdf5_plt_cnt_0000", "--real float32");
  // Forced, so that a copy whose detection datasets are hit still reaches the FLASH reader;
  // --scan reads every block's data too. 8 KiB: the small datasets' headers lie further in.
  const int refused = test::check_mutated_copies(
      fixture, dir.path(), 20261222, 8192, 40, "_hdf5_plt_cnt_0000", "info --format flash --scan");
  CHECK(refused > 5); // the copies reach the reader's errors, not only data no check reads
}

TEST_CASE("flash: write_flash writes what read_flash and yt read back") {
  test::TempDir dir("amrvr-flash-write");
  io::FlashOctree t;
  t.root_blocks = {2, 1, 1};
  t.block_cells = {4, 2, 2};
  t.lo = {0, 0, 0};
  t.hi = {2, 1, 1};
  t.max_level = 2;
  t.refine = [](int, const amr::Vec3d& lo, const amr::Vec3d&) {
    return lo[0] < 0.4 && lo[1] < 0.4 && lo[2] < 0.4;
  };
  t.variables = {"dens", "temp"};
  t.value = [](int v, const amr::Vec3d& p) { return v == 0 ? 1 + p[0] : p[1] * p[2]; };
  t.time = 2.5;
  const fs::path file = dir / "w_hdf5_plt_cnt_0000";
  io::write_flash(t, file, false);
  const amr::Hierarchy h = io::read_flash(file);
  REQUIRE(h.num_levels() == 3);
  CHECK(h.levels[0].grids.size() == 2);
  CHECK(h.levels[1].grids.size() == 8);
  CHECK(h.levels[2].grids.size() == 8); // only the child at the lower corner is refined again
  CHECK(h.fields == std::vector<std::string>{"dens", "temp"});
  CHECK(h.time == 2.5);
  for (int l = 0; l < h.num_levels(); ++l) {
    const amr::Vec3d dx = h.cell_size(l);
    for (int g = 0; g < static_cast<int>(h.levels[static_cast<std::size_t>(l)].grids.size()); ++g) {
      const amr::Box& b = h.grid({l, g}).box;
      const std::vector<double> v = h.source()->read({l, g}, 0);
      std::size_t k = 0;
      for (int z = b.lo[2]; z <= b.hi[2]; ++z)
        for (int y = b.lo[1]; y <= b.hi[1]; ++y)
          for (int x = b.lo[0]; x <= b.hi[0]; ++x)
            CHECK(v[k++] == 1 + (x + 0.5) * dx[0]);
    }
  }
  std::string out;
  REQUIRE(test::run_command(std::string(kPython) + " " + AMRVR_SOURCE_DIR +
                                "/tests/support/yt_check.py " + file.string() + " temp flash",
                            &out) == 0);
  const auto yt = nlohmann::json::parse(out.substr(out.find('{')));
  CHECK(static_cast<std::int64_t>(yt.at("grids").size()) == h.num_grids());
}
