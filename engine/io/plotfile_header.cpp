#include "io/plotfile_header.hpp"

#include "core/error.hpp"
#include "io/fab.hpp"
#include "io/text_reader.hpp"

#include <array>
#include <charconv>
#include <cmath>

namespace amrvr::io {

std::string format_real(double v) {
  std::array<char, 64> buf{};
  const auto [ptr, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  AMRVR_ASSERT(ec == std::errc{});
  return std::string(buf.data(), ptr);
}

PlotfileHeader parse_plotfile_header(std::string_view text, const std::string& file) {
  TextReader in(text, file);
  PlotfileHeader h;
  if (in.at_end()) in.fail("version line", "HyperCLaw-V1.1", "an empty file");
  h.version = in.rest_of_line("version line");
  if (h.version != "HyperCLaw-V1.1" && h.version != "CartGrid-V2.0")
    in.fail("version line", "'HyperCLaw-V1.1' or 'CartGrid-V2.0'", quote_for_message(h.version));
  const int nvars = in.int_in("number of variables", 1, kMaxFields);
  in.skip_line();
  for (int i = 0; i < nvars; ++i) {
    if (in.at_end())
      in.fail("variable name " + std::to_string(i + 1) + " of " + std::to_string(nvars), "a name",
              "end of file");
    std::string name = in.rest_of_line("variable name");
    in.skip_line();
    if (name.empty()) in.fail("variable name " + std::to_string(i + 1), "a name", "an empty line");
    h.fields.push_back(std::move(name));
  }
  // A variable count that disagrees with the names shows up here, so say both.
  const std::string dim_what = "space dimension after " + std::to_string(nvars) +
                               " variable names (does the variable count match the names?)";
  const std::int64_t dim = in.integer(dim_what, INT64_MIN, INT64_MAX);
  if (dim != 3) in.fail(dim_what + "; only 3-D plotfiles are supported", "3", std::to_string(dim));
  h.time = in.real("time");
  const int finest = in.int_in("finest level", 0, kMaxLevels - 1);
  const int nlev = finest + 1;
  for (int d = 0; d < 3; ++d)
    h.prob_lo[static_cast<std::size_t>(d)] = in.real("prob_lo");
  for (int d = 0; d < 3; ++d)
    h.prob_hi[static_cast<std::size_t>(d)] = in.real("prob_hi");
  for (int d = 0; d < 3; ++d)
    if (!std::isfinite(h.prob_lo[static_cast<std::size_t>(d)]) ||
        !std::isfinite(h.prob_hi[static_cast<std::size_t>(d)]) ||
        !(h.prob_hi[static_cast<std::size_t>(d)] > h.prob_lo[static_cast<std::size_t>(d)]))
      in.fail("prob_lo/prob_hi", "finite prob_hi > prob_lo in every dimension",
              "dimension " + std::to_string(d) + ": " +
                  format_real(h.prob_lo[static_cast<std::size_t>(d)]) + " .. " +
                  format_real(h.prob_hi[static_cast<std::size_t>(d)]));
  for (int l = 0; l < finest; ++l) {
    const std::string what = "refinement ratio of level " + std::to_string(l);
    if (in.next_is('(')) {
      // Some writers give the ratio as an IntVect; only isotropic ratios are meaningful here.
      const amr::IntVect r = in.int_vect(what, 1, kMaxRatio);
      if (r[0] != r[1] || r[0] != r[2]) in.fail(what, "an isotropic ratio", "an anisotropic one");
      h.ratios.push_back(r[0]);
    } else {
      h.ratios.push_back(in.int_in(what, 1, kMaxRatio));
    }
  }
  for (int l = 0; l < nlev; ++l)
    h.domains.push_back(in.box("domain box of level " + std::to_string(l), kMaxIndex));
  for (int l = 0; l < nlev; ++l)
    h.steps.push_back(in.int_in("step of level " + std::to_string(l), 0, INT32_MAX));
  for (int l = 0; l < nlev; ++l) {
    amr::Vec3d dx{};
    for (int d = 0; d < 3; ++d)
      dx[static_cast<std::size_t>(d)] = in.real("cell size of level " + std::to_string(l));
    h.dx.push_back(dx);
  }
  h.coord_sys = in.int_in("coordinate system", 0, 2);
  (void)in.int_in("boundary width", 0, INT32_MAX);
  for (int l = 0; l < nlev; ++l) {
    PlotfileHeader::LevelEntry e;
    const std::string L = "level " + std::to_string(l);
    if (in.at_end())
      in.fail(L + " grid list", "'" + std::to_string(l) + " ngrids time'", "end of file");
    e.line = in.line();
    e.level = in.int_in(L + " number", l, l);
    const std::int64_t ngrids = in.integer(L + " grid count", 1, kMaxGridsPerLevel);
    e.time = in.real(L + " time");
    e.step = in.int_in(L + " step", 0, INT32_MAX);
    for (std::int64_t g = 0; g < ngrids; ++g) {
      std::pair<amr::Vec3d, amr::Vec3d> b;
      for (int d = 0; d < 3; ++d) {
        const std::string what = L + " grid " + std::to_string(g) + " of " +
                                 std::to_string(ngrids) + " physical bounds in dimension " +
                                 std::to_string(d);
        b.first[static_cast<std::size_t>(d)] = in.real(what);
        b.second[static_cast<std::size_t>(d)] = in.real(what);
      }
      e.grid_bounds.push_back(b);
    }
    e.cell_path = in.word(L + " MultiFab path");
    const std::string expected = "Level_" + std::to_string(l) + "/";
    if (e.cell_path.rfind(expected, 0) != 0 || e.cell_path.size() == expected.size() ||
        e.cell_path.find("..") != std::string::npos ||
        e.cell_path.find_first_of("/\\", expected.size()) != std::string::npos)
      in.fail(L + " MultiFab path (or more grid lines than the " + std::to_string(ngrids) +
                  " declared)",
              "'" + expected + "Cell'", quote_for_message(e.cell_path));
    h.levels.push_back(std::move(e));
  }
  return h;
}

std::string format_plotfile_header(const PlotfileHeader& h) {
  std::string s = h.version + "\n" + std::to_string(h.fields.size()) + "\n";
  for (const auto& f : h.fields)
    s += f + "\n";
  s += "3\n" + format_real(h.time) + "\n" + std::to_string(h.levels.size() - 1) + "\n";
  for (const amr::Vec3d& corner : {h.prob_lo, h.prob_hi}) {
    for (int d = 0; d < 3; ++d)
      s += format_real(corner[d]) + " ";
    s += "\n";
  }
  for (int r : h.ratios)
    s += std::to_string(r) + " ";
  s += "\n";
  for (const auto& b : h.domains)
    s += "((" + std::to_string(b.lo[0]) + "," + std::to_string(b.lo[1]) + "," +
         std::to_string(b.lo[2]) + ") (" + std::to_string(b.hi[0]) + "," + std::to_string(b.hi[1]) +
         "," + std::to_string(b.hi[2]) + ") (0,0,0)) ";
  s += "\n";
  for (int st : h.steps)
    s += std::to_string(st) + " ";
  s += "\n";
  for (const auto& dx : h.dx) {
    for (int d = 0; d < 3; ++d)
      s += format_real(dx[d]) + " ";
    s += "\n";
  }
  s += std::to_string(h.coord_sys) + "\n0\n";
  for (const auto& e : h.levels) {
    s += std::to_string(e.level) + " " + std::to_string(e.grid_bounds.size()) + " " +
         format_real(e.time) + "\n" + std::to_string(e.step) + "\n";
    for (const auto& [lo, hi] : e.grid_bounds)
      for (int d = 0; d < 3; ++d)
        s += format_real(lo[static_cast<std::size_t>(d)]) + " " +
             format_real(hi[static_cast<std::size_t>(d)]) + "\n";
    s += e.cell_path + "\n";
  }
  return s;
}

} // namespace amrvr::io
