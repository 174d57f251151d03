// Time series (issue 18): which DATASET names a sequence, how its steps are found and ordered,
// what is refused, the bubble series generator, and `amrvr info` / `gen --steps` on the command
// line.
#include "gen/presets.hpp"
#include "io/plotfile.hpp"
#include "io/series.hpp"
#include "render/scene.hpp"
#include "support/temp_dir.hpp"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <fstream>

namespace io = amrvr::io;
namespace fs = std::filesystem;

namespace series_test {

// preset:small (one field, density) recorded at `time`; a `fields` list renames its fields.
void write_step(const fs::path& dir, double time, std::vector<std::string> fields = {}) {
  amrvr::amr::Hierarchy h = amrvr::gen::make_preset("small");
  h.time = time;
  if (!fields.empty()) h.fields = std::move(fields);
  io::write_plotfile(h, dir);
}

void put_text(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

std::vector<std::string> names(const io::Series& s) {
  std::vector<std::string> out;
  for (const auto& st : s.steps)
    out.push_back(fs::path(st.path).filename().string());
  return out;
}

std::string series_error(const std::string& spec) {
  try {
    (void)io::open_series(spec);
  } catch (const amrvr::DataError& e) {
    return e.what();
  }
  return "(no error)";
}

} // namespace series_test

using namespace series_test;

TEST_CASE("series: a directory of plotfiles is ordered by the time each records, not by name") {
  amrvr::test::TempDir d("series");
  write_step(d / "plt_a", 2.0);
  write_step(d / "plt_b", 0.5);
  write_step(d / "plt_c", 1.0);
  put_text(d / "notes.txt", "not a data set\n"); // other entries are not steps
  REQUIRE(io::names_series(d.path().string()));
  const io::Series s = io::open_series(d.path().string());
  CHECK(names(s) == std::vector<std::string>{"plt_b", "plt_c", "plt_a"});
  CHECK(s.steps[0].time == 0.5);
  CHECK(s.steps[2].time == 2.0);
  CHECK(s.steps[1].num_levels == 3);
  CHECK(s.steps[1].num_grids == amrvr::gen::make_preset("small").num_grids());
  CHECK(s.fields == std::vector<std::string>{"density"});
  CHECK(s.open(1).time == 1.0);
  CHECK(s.nearest_step(-5.0) == 0);
  CHECK(s.nearest_step(0.8) == 1);
  CHECK(s.nearest_step(0.75) == 0); // equally near 0.5 and 1.0: the earlier
  CHECK(s.nearest_step(99.0) == 2);
  CHECK(io::open_step(d.path().string(), 2).time == 2.0);
  CHECK_THROWS_WITH_AS(
      (void)s.open(3),
      doctest::Contains(
          ("expected a step of " + d.path().string() + " (0..2, 3 steps), got 3").c_str()),
      amrvr::DataError);
}

TEST_CASE("series: a glob may span folders, and a list file's relative paths are to its folder") {
  amrvr::test::TempDir d("series");
  write_step(d / "run1" / "plt0", 1.0);
  write_step(d / "run2" / "plt0", 3.0);
  write_step(d / "run2" / "plt1", 2.0);
  write_step(d / "other" / "plt9", 0.0);
  const io::Series g = io::open_series((d / "run*/plt*").string());
  REQUIRE(g.size() == 3);
  CHECK(g.steps[0].path == (d / "run1/plt0").string());
  CHECK(g.steps[1].path == (d / "run2/plt1").string());
  CHECK(g.steps[2].path == (d / "run2/plt0").string());

  put_text(d / "list.txt",
           "# steps\n\nrun2/plt1\n  run1/plt0  \n" + (d / "other/plt9").string() + "\n");
  REQUIRE(io::names_series((d / "list.txt").string()));
  const io::Series l = io::open_series((d / "list.txt").string());
  REQUIRE(l.size() == 3);
  CHECK(l.steps[0].path == (d / "other/plt9").string());
  CHECK(l.steps[1].path == (d / "run1/plt0").string());
  CHECK(l.steps[2].path == (d / "run2/plt1").string());
}

TEST_CASE("series: an Enzo output's companion files are not steps of their own") {
  amrvr::test::TempDir d("series");
  for (const char* n : {"DD0000/data0000", "DD0001/data0001"}) {
    put_text(d / n, "InitialTime = 0\n");
    for (const char* ext : {".hierarchy", ".cpu0000", ".boundary", ".boundary.hdf"})
      put_text(d / (std::string(n) + ext), "x\n");
  }
  CHECK(
      io::series_paths((d / "DD*/data*").string()) ==
      std::vector<std::string>{(d / "DD0000/data0000").string(), (d / "DD0001/data0001").string()});
}

TEST_CASE("series: one data set is not a sequence, and stays step 0 of one") {
  amrvr::test::TempDir d("series");
  write_step(d / "plt", 4.0);
  CHECK_FALSE(io::names_series((d / "plt").string()));
  CHECK_FALSE(io::names_series("preset:small"));
  CHECK_FALSE(io::names_series((d / "plt" / "Header").string())); // a text file, but no list
  CHECK(io::open_step((d / "plt").string(), 0).time == 4.0);
  CHECK_THROWS_WITH_AS((void)io::open_step((d / "plt").string(), 1),
                       doctest::Contains("is one data set, not a sequence"), amrvr::DataError);
}

TEST_CASE("series: bad sequences are refused, naming what is wrong") {
  amrvr::test::TempDir d("series");
  CHECK(series_error((d / "plt*").string()) ==
        (d / "plt*").string() +
            ": expected the glob to match data sets (plotfile directories, HDF5 files, Enzo "
            "parameter files), got none");
  fs::create_directories(d / "empty");
  CHECK(series_error((d / "empty").string()).find("got a directory with neither") !=
        std::string::npos);

  write_step(d / "a" / "plt0", 1.0);
  write_step(d / "a" / "plt1", 1.0);
  const std::string same = series_error((d / "a").string());
  CHECK(same.find((d / "a/plt0").string() + " and " + (d / "a/plt1").string() +
                  " both at time 1") != std::string::npos);

  write_step(d / "b" / "plt0", 1.0);
  write_step(d / "b" / "plt1", 2.0, {"pressure"});
  CHECK(series_error((d / "b").string()) ==
        (d / "b/plt1").string() + ": fields: expected the sequence's fields (density, as in " +
            (d / "b/plt0").string() + "), got (pressure)");

  put_text(d / "list.txt", (d / "a/plt0").string() + "\nmissing/plt7\n");
  CHECK(series_error((d / "list.txt").string()) ==
        (d / "list.txt").string() +
            ": line 2: expected a data set's path, got 'missing/plt7', "
            "which names nothing (looked for " +
            (d / "missing/plt7").string() + ")");

  std::vector<io::SeriesStep> steps{{"x", 1.0}, {"y", std::nan("")}};
  CHECK_THROWS_WITH_AS(io::order_steps("s", steps),
                       doctest::Contains("y: time: expected a finite number, got nan"),
                       amrvr::DataError);
}

TEST_CASE("series: --steps A..B[:STRIDE]") {
  CHECK(io::parse_step_range("0..4", 5) == std::vector<int>{0, 1, 2, 3, 4});
  CHECK(io::parse_step_range("1..7:3", 8) == std::vector<int>{1, 4, 7});
  CHECK(io::parse_step_range("2..2", 3) == std::vector<int>{2});
  for (const char* bad : {"3", "a..2", "0..", "3..1", "0..2:0", "0..2:x", "0..5", "-1..2", "0..2:"})
    CHECK_THROWS_WITH_AS(
        (void)io::parse_step_range(bad, 5),
        doctest::Contains((std::string("--steps ") + bad + ": expected A..B").c_str()),
        amrvr::DataError);
}

TEST_CASE("series: the bubble series moves the ring, and its finest level follows") {
  const auto first = amrvr::gen::make_bubble_step(1, 0, 5, 4);
  const auto last = amrvr::gen::make_bubble_step(1, 4, 5, 4);
  CHECK(first.time == 0.0);
  CHECK(last.time == doctest::Approx(4 * amrvr::gen::bubble_step_time));
  // The finest level's lowest and highest z: the whole refined region moves downstream.
  const auto z_extent = [](const amrvr::amr::Hierarchy& h) {
    int lo = 1 << 30, hi = -(1 << 30);
    for (const auto& g : h.levels.back().grids) {
      lo = std::min(lo, g.box.lo[2]);
      hi = std::max(hi, g.box.hi[2]);
    }
    return std::pair{lo, hi};
  };
  REQUIRE(first.num_levels() == 3);
  REQUIRE(last.num_levels() == 3);
  CHECK(z_extent(last).first > z_extent(first).first);
  CHECK(z_extent(last).second > z_extent(first).second);
  CHECK_THROWS_AS((void)amrvr::gen::make_bubble_step(1, 0, 5, 3), amrvr::DataError);
}

TEST_CASE("series: amrvr gen --steps writes a sequence that amrvr info lists") {
  amrvr::test::TempDir d("series");
  std::string out;
  REQUIRE_MESSAGE(amrvr::test::run_command(std::string(AMRVR_BINARY) +
                                               " gen --preset bubble --steps 3 --coarsen 4 --out " +
                                               (d / "s").string(),
                                           &out) == 0,
                  out);
  CHECK(out.find("step 3/3: time 0.02") != std::string::npos);
  REQUIRE(amrvr::test::run_command(std::string(AMRVR_BINARY) + " info --json " + (d / "s").string(),
                                   &out) == 0);
  const auto j = nlohmann::json::parse(out);
  REQUIRE(j["steps"].size() == 3);
  for (int i = 0; i < 3; ++i) {
    const auto h = amrvr::gen::make_bubble_step(1, i, 3, 4);
    CHECK(j["steps"][i]["time"].get<double>() == h.time);
    CHECK(j["steps"][i]["grids"].get<std::int64_t>() == h.num_grids());
    CHECK(j["steps"][i]["levels"].get<int>() == h.num_levels());
    CHECK(j["steps"][i]["path"] == (d / "s" / ("plt0000" + std::to_string(i))).string());
  }
  REQUIRE(amrvr::test::run_command(
              std::string(AMRVR_BINARY) + " info '" + (d / "s" / "plt*").string() + "'", &out) ==
          0);
  CHECK(out.find("3 steps, fields density, vorticity") != std::string::npos);
  CHECK(out.find("0.01") != std::string::npos);
  CHECK(amrvr::test::run_command(std::string(AMRVR_BINARY) +
                                     " gen --preset small --steps 3 --out " + (d / "t").string(),
                                 &out) == 1);
  CHECK(out.find("for the bubble preset only") != std::string::npos);
}

TEST_CASE("series: a scene file's step is read, written back and checked") {
  const auto s = amrvr::render::scene_from_json(R"({"dataset": "preset:small", "step": 3})", "s");
  CHECK(s.step == 3);
  CHECK(amrvr::render::scene_from_json(amrvr::render::scene_to_json(s), "t").step == 3);
  CHECK(amrvr::render::scene_from_json(R"({"dataset": "preset:small"})", "s").step == 0);
  CHECK_THROWS_WITH_AS(
      (void)amrvr::render::scene_from_json(R"({"dataset": "preset:small", "step": -1})", "s"),
      doctest::Contains("s: step:"), amrvr::DataError);
}
