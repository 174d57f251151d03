// Chombo HDF5 files: a fixture written at test time by an independent writer (h5py, Chombo's own
// layout: tests/support/write_chombo.py) with ghost cells, two components, ratios 2 and 4 and
// float32 or float64; read back cell by cell against the analytic values the writer used, against
// what yt's chombo frontend sees, through open_dataset and the command line; and every broken
// variant refused with an error naming the file, the object and what was expected.
#include "gen/presets.hpp"
#include "io/chombo/chombo_reader.hpp"
#include "io/chombo/chombo_writer.hpp"
#include "io/dataset.hpp"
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
namespace test = amrvr::test;

namespace {

fs::path write_fixture(const fs::path& dir, const std::string& name, const std::string& args) {
  return test::write_h5py_fixture("write_chombo.py", dir / name, args);
}

// The writer's fields at a world point.
double expected(int component, double x, double y, double z) {
  return component == 0 ? 1 + x + 2 * y + 3 * z : x * y + z;
}

void check_cells(const amr::Hierarchy& h, double tolerance) {
  test::check_cells(
      h, 2, [](int c, const amr::Vec3d& x) { return expected(c, x[0], x[1], x[2]); }, tolerance);
}

} // namespace

TEST_CASE("chombo: the structure and every cell of a file with ghosts, two components and "
          "ratios 2 and 4") {
  test::TempDir dir("amrvr-chombo");
  SUBCASE("float64, one ghost cell, offsets stored") {
    const amr::Hierarchy h = io::read_chombo(write_fixture(dir.path(), "a.hdf5", "--real float64"));
    REQUIRE(h.num_levels() == 3);
    CHECK(h.levels[0].grids.size() == 3);
    CHECK(h.levels[1].grids.size() == 2);
    CHECK(h.levels[2].grids.size() == 2);
    CHECK(h.levels[0].ratio_to_next == 2);
    CHECK(h.levels[1].ratio_to_next == 4);
    CHECK(h.levels[2].ratio_to_next == 0);
    CHECK(h.fields == std::vector<std::string>{"density", "energy"});
    CHECK(h.time == 0.25);
    CHECK(h.prob_lo == amr::Vec3d{0, 0, 0});
    CHECK(h.prob_hi == amr::Vec3d{1, 1, 1});
    CHECK(h.grid({2, 1}).box == amr::Box{{64, 32, 36}, {71, 47, 51}});
    check_cells(h, 1e-14);
  }
  SUBCASE("float32, two ghost cells, offsets computed from the boxes") {
    check_cells(
        io::read_chombo(write_fixture(dir.path(), "b.h5", "--real float32 --ghost 2 --no-offsets")),
        1e-6);
  }
  SUBCASE("no ghost cells") {
    check_cells(io::read_chombo(write_fixture(dir.path(), "c.hdf5", "--ghost 0")), 1e-14);
  }
}

TEST_CASE("chombo: yt's chombo frontend sees the same grids, cells and data") {
  test::TempDir dir("amrvr-chombo-yt");
  const fs::path file = write_fixture(dir.path(), "a.hdf5", "--ghost 1");
  const amr::Hierarchy h = io::read_chombo(file);
  std::string out;
  const int rc =
      test::run_command(std::string(test::kPython) + " " + AMRVR_SOURCE_DIR +
                            "/tests/support/yt_check.py " + file.string() + " density chombo",
                        &out);
  REQUIRE_MESSAGE(rc == 0, "yt_check.py failed (is python3-yt installed?):\n" << out);
  const auto yt = nlohmann::json::parse(out.substr(out.find('{')));
  const auto& grids = yt.at("grids");
  REQUIRE(static_cast<std::int64_t>(grids.size()) == h.num_grids());
  CHECK(yt.at("domain_dimensions") == nlohmann::json::array({16, 16, 16}));
  // yt lists the grids level by level in file order, as the reader numbers them.
  std::size_t i = 0;
  for (int l = 0; l < h.num_levels(); ++l)
    for (int g = 0; g < static_cast<int>(h.levels[static_cast<std::size_t>(l)].grids.size());
         ++g, ++i) {
      const auto& y = grids[i];
      const auto [lo, hi] = h.world_bounds(l, h.grid({l, g}).box);
      CAPTURE(i);
      CHECK(y.at("level").get<int>() == l);
      for (std::size_t d = 0; d < 3; ++d) {
        CHECK(y.at("left_edge")[d].get<double>() == doctest::Approx(lo[static_cast<int>(d)]));
        CHECK(y.at("right_edge")[d].get<double>() == doctest::Approx(hi[static_cast<int>(d)]));
      }
      const std::vector<double> v = h.source()->read({l, g}, 0);
      CHECK(y.at("sum").get<double>() ==
            doctest::Approx(std::accumulate(v.begin(), v.end(), 0.0)).epsilon(1e-12));
    }
}

TEST_CASE("chombo: open_dataset and the command line detect the format") {
  test::TempDir dir("amrvr-chombo-cli");
  const fs::path file = write_fixture(dir.path(), "a.hdf5", "");
  CHECK(io::is_chombo_file(file));
  CHECK(io::open_dataset(file.string()).num_grids() == 7);
  std::string out;
  REQUIRE(test::run_command(std::string(AMRVR_BINARY) + " info " + file.string() + " 2>&1", &out) ==
          0);
  CHECK(out.find("3 levels, 7 grids, 11,776 cells") != std::string::npos);
  // An image of the file from the exact renderer: something is drawn.
  REQUIRE(test::run_command(std::string(AMRVR_BINARY) + " render " + file.string() +
                                " --renderer cpu --mode emission --size 24 --quiet --out " +
                                (dir / "e.png").string() + " 2>&1",
                            &out) == 0);
  CHECK(fs::file_size(dir / "e.png") > 100);
  // An HDF5 file of another layout is named as such.
  const fs::path other = dir / "other.h5";
  REQUIRE(test::run_command(std::string(test::kPython) + " -c \"import h5py; h5py.File('" +
                            other.string() + "', 'w').create_group('x')\"") == 0);
  CHECK(!io::is_chombo_file(other));
  CHECK_THROWS_WITH_AS((void)io::open_dataset(other.string()),
                       doctest::Contains("expected a data set amrvr reads"), amrvr::DataError);
}

TEST_CASE("chombo: bad input is refused naming the file, the object and what was expected") {
  test::TempDir dir("amrvr-chombo-bad");
  struct Case {
    const char* broken;
    const char* message;
  };
  const Case cases[] = {
      {"no-num-levels", "attribute num_levels: expected it to exist, got none"},
      {"space-dim-2", "Chombo_global attribute SpaceDim: expected 3 (1D and 2D files are not "
                      "supported), got 2"},
      {"short-offsets", "level_1/data:offsets=0: expected 3 entries (boxes + 1), got 2"},
      {"box-outside", "level_1/boxes[1]: expected a non-empty box inside prob_domain"},
      {"data-short", "level_2/data:datatype=0: expected at least"},
      {"truncate", "expected an HDF5 file, got one libhdf5 cannot open"},
      {"data-ints", "level_0/data:datatype=0: expected floats"},
      {"bad-name", "attribute component_1: expected a name of printable ASCII, got a byte 1 at "
                   "position 4"},
      {"bad-ratio", "level_1 attribute prob_domain: expected ((0,0,0) (47,47,47))"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.broken);
    test::check_cli_refuses(write_fixture(dir.path(), std::string(c.broken) + ".hdf5",
                                          std::string("--break ") + c.broken),
                            c.message);
  }
}

TEST_CASE("chombo: byte-mutated copies of the fixture end with an error or a result, never a "
          "crash or a hang (each in a child process)") {
  test::TempDir dir("amrvr-chombo-mutated");
  const fs::path fixture = write_fixture(dir.path(), "a.hdf5", "--ghost 1");
  // The copies must reach the reader's errors, not only data no check reads.
  CHECK(test::check_mutated_copies(fixture, dir.path(), 20261221, 4096, 40) > 5);
}

TEST_CASE("chombo: write_chombo and read_chombo round-trip a generated hierarchy, and yt reads "
          "what amrvr wrote") {
  test::TempDir dir("amrvr-chombo-write");
  const amr::Hierarchy h = amrvr::gen::make_preset("small");
  const fs::path file = dir / "small.hdf5";
  io::write_chombo(h, file);
  const amr::Hierarchy r = io::read_chombo(file);
  REQUIRE(r.num_levels() == h.num_levels());
  CHECK(r.fields == h.fields);
  CHECK(r.prob_hi == h.prob_hi);
  for (int l = 0; l < h.num_levels(); ++l) {
    const auto& a = h.levels[static_cast<std::size_t>(l)];
    const auto& b = r.levels[static_cast<std::size_t>(l)];
    CHECK(a.domain == b.domain);
    CHECK(a.ratio_to_next == b.ratio_to_next);
    REQUIRE(a.grids.size() == b.grids.size());
    for (int g = 0; g < static_cast<int>(a.grids.size()); ++g) {
      CHECK(a.grids[static_cast<std::size_t>(g)].box == b.grids[static_cast<std::size_t>(g)].box);
      for (int c = 0; c < static_cast<int>(h.fields.size()); ++c)
        CHECK(h.source()->read({l, g}, c) == r.source()->read({l, g}, c)); // float64: exact
    }
  }
  std::string out;
  REQUIRE(test::run_command(std::string(test::kPython) + " " + AMRVR_SOURCE_DIR +
                                "/tests/support/yt_check.py " + file.string() + " " + h.fields[0] +
                                " chombo",
                            &out) == 0);
  const auto yt = nlohmann::json::parse(out.substr(out.find('{')));
  CHECK(static_cast<std::int64_t>(yt.at("grids").size()) == h.num_grids());
  // A hierarchy a Chombo file cannot hold is refused, not written wrong.
  amr::Hierarchy shifted = h;
  shifted.prob_lo = {0.5, 0, 0};
  shifted.prob_hi = {1.5, 1, 1};
  CHECK_THROWS_WITH_AS(io::write_chombo(shifted, dir / "x.hdf5"),
                       doctest::Contains("a Chombo file's origin is 0"), amrvr::DataError);
}
