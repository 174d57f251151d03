#include "amr/box_index.hpp"
#include "core/error.hpp"
#include "io/fab.hpp"
#include "io/plotfile.hpp"
#include "io/plotfile_cell_h.hpp"
#include "io/plotfile_header.hpp"
#include "support/temp_dir.hpp"
#include "unit/test_plotfile_support.hpp"

#include <doctest/doctest.h>

#include <bit>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>

namespace fs = std::filesystem;
using namespace amrvr;

namespace {

std::uint64_t bits(double v) {
  return std::bit_cast<std::uint64_t>(v);
}

void check_same_structure(const amr::Hierarchy& a, const amr::Hierarchy& b) {
  REQUIRE(a.num_levels() == b.num_levels());
  CHECK(a.fields == b.fields);
  CHECK(a.time == b.time);
  CHECK(a.prob_lo == b.prob_lo);
  CHECK(a.prob_hi == b.prob_hi);
  for (int l = 0; l < a.num_levels(); ++l) {
    const auto& la = a.levels[static_cast<std::size_t>(l)];
    const auto& lb = b.levels[static_cast<std::size_t>(l)];
    CHECK(la.domain == lb.domain);
    CHECK(la.ratio_to_next == lb.ratio_to_next);
    REQUIRE(la.grids.size() == lb.grids.size());
    for (std::size_t g = 0; g < la.grids.size(); ++g)
      CHECK(la.grids[g].box == lb.grids[g].box);
  }
}

// Reads grid g's component c back from r, checks it is bit for bit what h holds as stored in
// format f, and returns it.
std::vector<double> check_read_back(const amr::Hierarchy& h, const amr::Hierarchy& r,
                                    amr::GridRef g, int c, const io::RealFormat& f) {
  const auto want = h.source()->read(g, c);
  auto got = r.source()->read(g, c);
  REQUIRE(want.size() == got.size());
  std::size_t mismatches = 0;
  for (std::size_t i = 0; i < want.size(); ++i)
    mismatches += bits(io::stored_value(want[i], f)) != bits(got[i]);
  CHECK(mismatches == 0);
  return got;
}

} // namespace

TEST_CASE("plotfile round trip: same structure and data for every writer option") {
  const amr::Hierarchy h = test::mixed_ratio_hierarchy();
  for (int version : {1, 3})
    for (auto type : {io::RealType::Float64, io::RealType::Float32})
      for (auto order : {io::ByteOrder::Little, io::ByteOrder::Big})
        for (int per_file : {1, 3, 64}) {
          CAPTURE(version);
          CAPTURE(static_cast<int>(type));
          CAPTURE(static_cast<int>(order));
          CAPTURE(per_file);
          test::TempDir dir("amrvr-plt");
          const fs::path plt = dir / "plt";
          io::write_plotfile(h, plt, {version, type, order, per_file});
          const amr::Hierarchy r = io::read_plotfile(plt);
          CHECK(r.name == plt.string());
          check_same_structure(h, r);
          // Several data files exactly when fewer grids per file than grids per level.
          CHECK(fs::exists(plt / "Level_0" / "Cell_D_00001") == (per_file < 2));
          const io::RealFormat f{type, order};
          for (int l = 0; l < h.num_levels(); ++l)
            for (int g = 0; g < 2; ++g)
              for (int c = 0; c < 2; ++c) {
                const auto got = check_read_back(h, r, {l, g}, c, f);
                // The min/max tables bound exactly what was stored.
                const auto& range = r.grid({l, g}).ranges.at(static_cast<std::size_t>(c));
                CHECK(range.min == *std::min_element(got.begin(), got.end()));
                CHECK(range.max == *std::max_element(got.begin(), got.end()));
              }
        }
}

TEST_CASE("plotfile reader extracts the valid region of FABs with ghost cells") {
  const amr::Hierarchy h = test::mixed_ratio_hierarchy();
  for (int version : {1, 3})
    for (bool as_vector : {false, true}) {
      CAPTURE(version);
      CAPTURE(as_vector);
      test::TempDir dir("amrvr-plt");
      const fs::path plt = dir / "plt";
      io::PlotfileGhostOptions ghosts;
      ghosts.ngrow = as_vector ? amr::IntVect{1, 2, 0} : amr::IntVect{2, 2, 2};
      ghosts.ngrow_as_vector = as_vector;
      ghosts.ghost_value = std::numeric_limits<double>::quiet_NaN();
      io::write_plotfile(h, plt, {version, io::RealType::Float64, io::ByteOrder::Little, 2},
                         ghosts);
      const std::string cell_h = amrvr::test::file_bytes(plt / "Level_1" / "Cell_H");
      CHECK(cell_h.find(as_vector ? "\n(1,2,0)\n" : "\n2\n") != std::string::npos);
      if (version == 1) {
        // The FAB box on disk is the grown box.
        const std::string d = amrvr::test::file_bytes(plt / "Level_1" / "Cell_D_00000");
        CHECK(d.find(as_vector ? "((1,0,2) (6,11,9) (0,0,0)) 2\n"
                               : "((0,0,0) (7,11,11) (0,0,0)) 2\n") != std::string::npos);
      }
      const amr::Hierarchy r = io::read_plotfile(plt);
      check_same_structure(h, r);
      for (int l = 0; l < h.num_levels(); ++l)
        for (int g = 0; g < 2; ++g)
          for (int c = 0; c < 2; ++c) // float64: bit for bit, so no NaN ghost value leaks in
            (void)check_read_back(h, r, {l, g}, c, {io::RealType::Float64, io::ByteOrder::Little});
    }
}

TEST_CASE("plotfile writer output matches the AMReX text layout") {
  const amr::Hierarchy h = test::mixed_ratio_hierarchy();
  test::TempDir dir("amrvr-plt");
  io::write_plotfile(h, dir / "plt", {1, io::RealType::Float32, io::ByteOrder::Big, 64});
  const std::string header = amrvr::test::file_bytes(dir / "plt" / "Header");
  CHECK(header.rfind("HyperCLaw-V1.1\n2\ndensity\ntemp\n3\n1.25\n2\n-1 0 0.5 \n1 4 2.5 \n2 4 \n"
                     "((0,0,0) (7,7,7) (0,0,0)) ((0,0,0) (15,15,15) (0,0,0)) "
                     "((0,0,0) (63,63,63) (0,0,0)) \n0 0 0 \n0.25 0.5 0.25 \n",
                     0) == 0);
  // Level 1 grid 0 ((2,2,2) (5,9,9)) at dx 0.125, 0.25, 0.125: physical bounds from the integers.
  CHECK(header.find("1 2 1.25\n0\n-0.75 -0.25\n0.5 2.5\n0.75 1.75\n") != std::string::npos);
  CHECK(header.find("Level_2/Cell\n") != std::string::npos);
  const std::string cell_h = amrvr::test::file_bytes(dir / "plt" / "Level_0" / "Cell_H");
  CHECK(
      cell_h.rfind("1\n0\n2\n0\n(2 0\n((0,0,0) (3,7,7) (0,0,0))\n((4,0,0) (7,7,7) (0,0,0))\n)\n2\n"
                   "FabOnDisk: Cell_D_00000 0\nFabOnDisk: Cell_D_00000 ",
                   0) == 0);
  CHECK(cell_h.find("\n2,2\n") != std::string::npos);
  const std::string d = amrvr::test::file_bytes(dir / "plt" / "Level_0" / "Cell_D_00000");
  CHECK(d.rfind("FAB ((4, (32 8 23 0 1 9 0 127)),(4, (1 2 3 4)))((0,0,0) (3,7,7) (0,0,0)) 2\n",
                0) == 0);
  // Big-endian float32: the first density value's bytes in network order.
  const double first = h.source()->read({0, 0}, 0)[0];
  const auto u = std::bit_cast<std::uint32_t>(static_cast<float>(first));
  const std::size_t at = d.find('\n') + 1;
  CHECK(static_cast<unsigned char>(d[at]) == (u >> 24));
  CHECK(static_cast<unsigned char>(d[at + 3]) == (u & 0xff));
}

TEST_CASE("plotfile reader accepts what other writers produce") {
  // A hand-written plotfile in the style of older BoxLib codes: CartGrid-V2.0, IntVect ratio,
  // Cell_H version 3 with a big-endian float64 RealDescriptor.
  const fs::path plt = fs::path(AMRVR_TEST_DATA_DIR) / "plotfiles" / "handmade_v3";
  const amr::Hierarchy h = io::read_plotfile(plt);
  REQUIRE(h.num_levels() == 2);
  CHECK(h.levels[0].ratio_to_next == 2);
  CHECK(h.levels[1].grids.at(0).box == amr::Box{{2, 2, 2}, {3, 3, 3}});
  CHECK(h.fields == std::vector<std::string>{"rho"});
  const auto v0 = h.source()->read({0, 0}, 0);
  REQUIRE(v0.size() == 8);
  for (std::size_t i = 0; i < 8; ++i)
    CHECK(v0[i] == static_cast<double>(i));
  const auto v1 = h.source()->read({1, 0}, 0);
  REQUIRE(v1.size() == 8);
  CHECK(v1[0] == 0.5);
  CHECK(v1[7] == 7.5);
  CHECK(h.grid({1, 0}).ranges.at(0).max == 7.5);
}

TEST_CASE("plotfile text parsers round-trip their own output") {
  io::CellHeader c;
  c.version = 3;
  c.ncomp = 2;
  c.ngrow = {1, 1, 2};
  c.ngrow_as_vector = true;
  c.boxes = {amr::Box{{0, 0, 0}, {1, 1, 1}}, amr::Box{{-4, 2, 0}, {-1, 3, 7}}};
  c.fabs = {{"Cell_D_00000", 0}, {"Cell_D_00003", 123456789012}};
  c.min = {{0.5, -std::numeric_limits<double>::infinity()}, {1e-300, 2}};
  c.max = {{1.5, 7}, {3, 4}};
  c.real_format = io::RealFormat{io::RealType::Float32, io::ByteOrder::Big};
  const io::CellHeader r = io::parse_cell_header(io::format_cell_header(c), "Cell_H");
  CHECK(r.version == 3);
  CHECK(r.ngrow == c.ngrow);
  CHECK(r.boxes == c.boxes);
  CHECK(r.fabs.at(1).offset == 123456789012u);
  CHECK(r.fabs.at(1).file == "Cell_D_00003");
  CHECK(r.min == c.min);
  CHECK(r.max == c.max);
  CHECK(r.real_format == c.real_format);

  const auto fh = io::parse_fab_header(
      io::format_fab_header({io::RealType::Float64, io::ByteOrder::Little}, c.boxes[1], 5) + "xyz",
      "fab");
  CHECK(fh.box == c.boxes[1]);
  CHECK(fh.ncomp == 5);
  CHECK(fh.format == io::RealFormat{io::RealType::Float64, io::ByteOrder::Little});
  CHECK(fh.data_bytes() == 4u * 2 * 8 * 5 * 8);
}
