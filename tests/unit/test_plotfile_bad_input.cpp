// One test per class of bad plotfile input: each error names the file and the problem, and
// `amrvr info` on it exits 1 with "error:" (never a crash or a hang).
#include "core/error.hpp"
#include "io/plotfile.hpp"
#include "support/temp_dir.hpp"
#include "unit/test_plotfile_support.hpp"

#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <random>

namespace fs = std::filesystem;
using namespace amrvr;

#define CHECK_HAS(text, part) CHECK_MESSAGE((text).find(part) != std::string::npos, (text))

namespace {

void put(const fs::path& p, const std::string& s) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f << s;
}

// Replaces the first occurrence of `from` in file `p`; the test fails if it is not there.
void edit(const fs::path& p, const std::string& from, const std::string& to) {
  std::string s = amrvr::test::file_bytes(p);
  const auto at = s.find(from);
  REQUIRE_MESSAGE(at != std::string::npos, "'" << from << "' not in " << p);
  s.replace(at, from.size(), to);
  put(p, s);
}

// A valid plotfile of the mixed-ratio test hierarchy.
struct Plotfile {
  test::TempDir dir{"amrvr-bad"};
  fs::path path = dir / "plt";
  explicit Plotfile(int version = 1) {
    io::write_plotfile(test::mixed_ratio_hierarchy(), path,
                       {version, io::RealType::Float64, io::ByteOrder::Little, 64});
  }
  fs::path operator/(const std::string& s) const { return path / s; }
};

// The message read_plotfile throws; fails the test when it loads.
std::string load_error(const fs::path& p) {
  try {
    (void)io::read_plotfile(p);
  } catch (const DataError& e) {
    return e.what();
  }
  FAIL("read_plotfile(" << p << ") did not throw");
  return {};
}

// The message reading every grid throws.
std::string scan_error(const fs::path& p) {
  const amr::Hierarchy h = io::read_plotfile(p);
  try {
    for (int l = 0; l < h.num_levels(); ++l)
      for (int g = 0; g < static_cast<int>(h.levels[static_cast<std::size_t>(l)].grids.size()); ++g)
        for (int c = 0; c < static_cast<int>(h.fields.size()); ++c)
          (void)h.source()->read({l, g}, c);
  } catch (const DataError& e) {
    return e.what();
  }
  FAIL("reading every grid of " << p << " did not throw");
  return {};
}

// `amrvr info [--scan]` exits 1 with "error:" and the same message.
void check_cli_fails(const fs::path& p, const std::string& must_contain, bool scan = false) {
  std::string out;
  const int rc = test::run_command(std::string(AMRVR_BINARY) + " info " + (scan ? "--scan " : "") +
                                       "'" + p.string() + "'",
                                   &out);
  CHECK(rc == 1);
  CHECK_HAS(out, "error: ");
  CHECK_MESSAGE(out.find(must_contain) != std::string::npos, out);
}

} // namespace

TEST_CASE("bad plotfile: truncated Header") {
  Plotfile p;
  const std::string h = amrvr::test::file_bytes(p / "Header");
  put(p / "Header", h.substr(0, h.find("Level_0/Cell") - 20));
  const std::string e = load_error(p.path);
  CHECK_HAS(e, (p / "Header").string() + " line ");
  CHECK_HAS(e, "end of file");
  check_cli_fails(p.path, "end of file");
  put(p / "Header", "");
  CHECK_HAS(load_error(p.path), "version line (expected HyperCLaw-V1.1, got an empty file)");
}

TEST_CASE("bad plotfile: Header variable count disagrees with the names") {
  Plotfile p;
  edit(p / "Header", "HyperCLaw-V1.1\n2\n", "HyperCLaw-V1.1\n3\n");
  const std::string e = load_error(p.path);
  CHECK_HAS(e, "Header line 6: space dimension after 3 variable names");
  CHECK_HAS(e, "(expected an integer, got '1.25')"); // the time read as the dimension
  check_cli_fails(p.path, "variable names");
}

TEST_CASE("bad plotfile: Header grid count disagrees with the grid lines") {
  Plotfile p;
  edit(p / "Header", "\n0 2 1.25\n", "\n0 3 1.25\n");
  std::string e = load_error(p.path);
  CHECK_HAS(e, "level 0 grid 2 of 3 physical bounds");
  CHECK_HAS(e, "got 'Level_0/Cell'");
  check_cli_fails(p.path, "grid 2 of 3");

  Plotfile q;
  edit(q / "Header", "\n0 2 1.25\n", "\n0 1 1.25\n");
  e = load_error(q.path);
  CHECK_HAS(e, "level 0 MultiFab path (or more grid lines than the 1 declared)");
}

TEST_CASE("bad plotfile: truncated or inconsistent Cell_H") {
  Plotfile p;
  const fs::path ch = p / "Level_1/Cell_H";
  const std::string full = amrvr::test::file_bytes(ch);
  put(ch, full.substr(0, full.find("FabOnDisk: Cell_D_00000", full.find("FabOnDisk:") + 1)));
  std::string e = load_error(p.path);
  CHECK_HAS(e, ch.string() + " line ");
  CHECK_HAS(e, "2 boxes declared, 1 FabOnDisk entries");
  check_cli_fails(p.path, "2 boxes declared, 1 FabOnDisk entries");

  put(ch, full);
  edit(ch, ")\n2\nFabOnDisk", ")\n1\nFabOnDisk");
  CHECK_HAS(load_error(p.path), "2 boxes declared, 1 FabOnDisk entries");

  put(ch, full);
  edit(ch, "(2 0\n", "(3 0\n");
  e = load_error(p.path);
  CHECK_HAS(e, "declares 3 boxes, found 2");

  put(ch, full);
  edit(ch, "\n2,2\n", "\n2,3\n");
  e = load_error(p.path);
  CHECK_HAS(e, "minimum table size");
  CHECK_HAS(e, "(expected 2,2 (boxes,components), got 2,3)");

  // A well-formed Cell_H of one component under a Header of two.
  {
    amr::Hierarchy one = test::mixed_ratio_hierarchy();
    one.fields = {"density"};
    amr::fill_from_function(one, [](int, const amr::Vec3d&) { return 1.0; });
    test::TempDir other("amrvr-bad");
    io::write_plotfile(one, other / "plt");
    put(ch, amrvr::test::file_bytes(other / "plt/Level_1/Cell_H"));
  }
  e = load_error(p.path);
  CHECK_HAS(e, ch.string() + ": field component count (expected 2");
}

TEST_CASE("bad plotfile: FAB shorter than its header says") {
  Plotfile p;
  const fs::path d = p / "Level_2/Cell_D_00000";
  const auto size = fs::file_size(d);
  fs::resize_file(d, size - 8);
  const std::string e = scan_error(p.path);
  CHECK(e.find(d.string()) != std::string::npos);
  CHECK(e.find("(level 2 grid 1)") != std::string::npos);
  CHECK_HAS(e,
            "FAB is shorter than its header says (expected 8283 bytes from the offset, got 8275)");
  check_cli_fails(p.path, "shorter than its header says", true);
  // The structure alone still loads: only the data is short.
  CHECK_NOTHROW((void)io::read_plotfile(p.path));

  Plotfile v3(3);
  fs::resize_file(v3 / "Level_0/Cell_D_00000", 100);
  CHECK(scan_error(v3.path).find("(level 0 grid 0): FAB is shorter than its header says") !=
        std::string::npos);
}

TEST_CASE("bad plotfile: FAB box or component count disagrees with Cell_H") {
  Plotfile p;
  edit(p / "Level_0/Cell_D_00000", "((4,0,0) (7,7,7) (0,0,0)) 2\n",
       "((4,0,0) (7,7,6) (0,0,0)) 2\n");
  std::string e = scan_error(p.path);
  CHECK(e.find("Cell_D_00000 offset ") != std::string::npos);
  CHECK(
      e.find("(level 0 grid 1): field FAB box (expected ((4,0,0) (7,7,7)) from Level_0/Cell_H, got "
             "((4,0,0) (7,7,6)))") != std::string::npos);
  check_cli_fails(p.path, "field FAB box", true);

  Plotfile q;
  edit(q / "Level_1/Cell_D_00000", "(0,0,0)) 2\n", "(0,0,0)) 3\n");
  e = scan_error(q.path);
  CHECK_HAS(e,
            "(level 1 grid 0): field FAB component count (expected 2 from Level_1/Cell_H, got 3)");
}

TEST_CASE("bad plotfile: absurd sizes are rejected before anything is allocated") {
  Plotfile p;
  const std::string header = amrvr::test::file_bytes(p / "Header");
  edit(p / "Header", "HyperCLaw-V1.1\n2\n", "HyperCLaw-V1.1\n1000000000\n");
  CHECK_HAS(
      load_error(p.path),
      "Header line 2: number of variables (expected an integer in [1, 100000], got 1000000000)");
  check_cli_fails(p.path, "number of variables");

  put(p / "Header", header);
  edit(p / "Header", "\n0 2 1.25\n", "\n0 1000000000000 1.25\n");
  CHECK_HAS(load_error(p.path),
            "level 0 grid count (expected an integer in [1, 50000000], got 1000000000000)");

  put(p / "Header", header);
  edit(p / "Header", "\n2\n-1 0 0.5", "\n64\n-1 0 0.5");
  CHECK_HAS(load_error(p.path), "finest level (expected an integer in [0, 63], got 64)");

  put(p / "Header", header);
  edit(p / "Header", "((0,0,0) (7,7,7) (0,0,0))", "((0,0,0) (7,7,99999999) (0,0,0))");
  CHECK(load_error(p.path).find("domain box of level 0 hi component 2 (expected an integer in") !=
        std::string::npos);

  put(p / "Header", header);
  const fs::path ch = p / "Level_0/Cell_H";
  edit(ch, "((4,0,0) (7,7,7) (0,0,0))", "((0,0,0) (99999,99999,99999) (0,0,0))");
  CHECK(
      load_error(p.path).find(
          "box 1 ((0,0,0) (99999,99999,99999)) has 1000000000000000 cells, more than the limit") !=
      std::string::npos);
  check_cli_fails(p.path, "1000000000000000 cells");

  // A FAB header claiming a huge box.
  Plotfile q;
  edit(q / "Level_0/Cell_D_00000", "((0,0,0) (3,7,7) (0,0,0)) 2\n",
       "((0,0,0) (9999999,9999999,7) (0,0,0)) 2\n");
  CHECK(scan_error(q.path).find("more than the limit") != std::string::npos);
}

TEST_CASE("bad plotfile: non-integer refinement ratio") {
  Plotfile p;
  edit(p / "Header", "\n2 4 \n", "\n2.5 4 \n");
  const std::string e = load_error(p.path);
  CHECK_HAS(e, (p / "Header").string() +
                   " line 10: refinement ratio of level 0 (expected an integer, got '2.5')");
  check_cli_fails(p.path, "got '2.5'");
}

TEST_CASE("bad plotfile: overlapping, partially refining and non-nested grids") {
  auto write_with = [](const fs::path& dir, auto modify) {
    amr::Hierarchy h = test::mixed_ratio_hierarchy();
    modify(h);
    amr::fill_from_function(h, [](int, const amr::Vec3d&) { return 1.0; });
    io::write_plotfile(h, dir);
  };
  test::TempDir dir("amrvr-bad");
  write_with(dir / "overlap", [](amr::Hierarchy& h) { h.levels[0].grids[1].box.lo[0] = 3; });
  std::string e = load_error(dir / "overlap");
  CHECK(e.find((dir / "overlap").string() + ": invalid AMR hierarchy") != std::string::npos);
  CHECK(e.find("level 0: grids 0 and 1 overlap: ((0,0,0) (3,7,7)) and ((3,0,0) (7,7,7))") !=
        std::string::npos);
  check_cli_fails(dir / "overlap", "overlap");

  write_with(dir / "partial", [](amr::Hierarchy& h) { h.levels[2].grids[1].box.hi[0] = 29; });
  e = load_error(dir / "partial");
  CHECK(e.find("level 2 grid 1: box ((24,8,12) (29,15,19)) partially refines level 1 cells") !=
        std::string::npos);
  check_cli_fails(dir / "partial", "partially refines");

  write_with(dir / "nest", [](amr::Hierarchy& h) {
    h.levels[2].grids[1].box = amr::Box{{40, 40, 40}, {43, 43, 43}};
  });
  e = load_error(dir / "nest");
  CHECK(e.find("level 2 grid 1: box ((40,40,40) (43,43,43)) is not nested in level 1") !=
        std::string::npos);
  check_cli_fails(dir / "nest", "not nested");
}

TEST_CASE("bad plotfile: missing files") {
  test::TempDir dir("amrvr-bad");
  CHECK(load_error(dir / "nothing")
            .find((dir / "nothing").string() + ": no such plotfile directory") !=
        std::string::npos);
  check_cli_fails(dir / "nothing", "no such plotfile directory");

  Plotfile p;
  fs::remove(p / "Header");
  CHECK(load_error(p.path).find((p / "Header").string() + ": file not found") != std::string::npos);
  check_cli_fails(p.path, "Header: file not found");

  Plotfile q;
  fs::remove(q / "Level_1/Cell_H");
  CHECK(load_error(q.path).find("Level_1/Cell_H: file not found") != std::string::npos);

  Plotfile r;
  fs::remove(r / "Level_2/Cell_D_00000");
  CHECK(load_error(r.path).find("Level_2/Cell_D_00000: file not found (named by ") !=
        std::string::npos);
  check_cli_fails(r.path, "Cell_D_00000: file not found");
}

TEST_CASE("bad plotfile: unreadable files") {
  // Tests run as root, for whom chmod 000 changes nothing; a directory where a file belongs is
  // unreadable as a file for everyone.
  Plotfile p;
  fs::remove(p / "Header");
  fs::create_directory(p / "Header");
  CHECK(load_error(p.path).find((p / "Header").string() + ": is a directory, expected a file") !=
        std::string::npos);
  check_cli_fails(p.path, "is a directory");

  Plotfile q;
  fs::remove(q / "Level_0/Cell_D_00000");
  fs::create_directory(q / "Level_0/Cell_D_00000");
  CHECK(load_error(q.path).find("Cell_D_00000: not a regular file") != std::string::npos);

  // A plain file given where the plotfile directory belongs.
  CHECK(load_error(q / "Header").find("not a directory") != std::string::npos);
}

TEST_CASE("bad plotfile: binary garbage") {
  std::mt19937 rng(11);
  std::string garbage(4096, '\0');
  for (auto& c : garbage)
    c = static_cast<char>(rng());
  Plotfile p;
  put(p / "Header", garbage);
  std::string e = load_error(p.path);
  CHECK(e.find((p / "Header").string() + " line 1: version line") != std::string::npos);
  check_cli_fails(p.path, "version line");

  Plotfile q;
  put(q / "Level_0/Cell_H", garbage);
  CHECK(load_error(q.path).find("Level_0/Cell_H line ") != std::string::npos);

  Plotfile r;
  const fs::path d = r / "Level_1/Cell_D_00000";
  const auto size = fs::file_size(d);
  put(d, garbage + std::string(size, 'x'));
  e = scan_error(r.path);
  CHECK(e.find("Cell_D_00000 offset 0 (level 1 grid 0)") != std::string::npos);
  check_cli_fails(r.path, "FAB header", true);
}
