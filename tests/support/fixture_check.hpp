#pragma once
// Helpers for the readers' tests: fixtures written at test time by an independent writer (h5py
// scripts in tests/support), and every cell of a hierarchy compared with the analytic field the
// writer used.
#include "amr/hierarchy.hpp"
#include "support/temp_dir.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace amrvr::test {

inline constexpr const char* kPython = "/usr/bin/python3";

// Runs tests/support/SCRIPT OUT ARGS with Debian's python3 and returns OUT (dir / name).
inline std::filesystem::path write_python_fixture(const std::string& script,
                                                  const std::filesystem::path& dir,
                                                  const std::string& name,
                                                  const std::string& args) {
  const std::filesystem::path out = dir / name;
  std::string log;
  const int rc = run_command(std::string(kPython) + " " + AMRVR_SOURCE_DIR + "/tests/support/" +
                                 script + " " + out.string() + " " + args + " 2>&1",
                             &log);
  REQUIRE_MESSAGE(rc == 0, script << " failed (is python3-h5py installed?):\n" << log);
  return out;
}

// Every cell of components 0..components-1 against field(component, cell centre in world
// coordinates), relative to max(1, |value|): the worst of each grid and component must be within
// `tolerance`.
inline void check_cells(const amr::Hierarchy& h, int components,
                        const std::function<double(int, const amr::Vec3d&)>& field,
                        double tolerance) {
  for (int l = 0; l < h.num_levels(); ++l) {
    const amr::Vec3d dx = h.cell_size(l);
    for (int g = 0; g < static_cast<int>(h.levels[static_cast<std::size_t>(l)].grids.size()); ++g) {
      const amr::Box& b = h.grid({l, g}).box;
      for (int c = 0; c < components; ++c) {
        const std::vector<double> v = h.source()->read({l, g}, c);
        REQUIRE(static_cast<std::int64_t>(v.size()) == b.num_cells());
        double worst = 0.0;
        std::size_t k = 0;
        for (int z = b.lo[2]; z <= b.hi[2]; ++z)
          for (int y = b.lo[1]; y <= b.hi[1]; ++y)
            for (int x = b.lo[0]; x <= b.hi[0]; ++x) {
              const double e = field(c, h.prob_lo + amr::Vec3d(x + 0.5, y + 0.5, z + 0.5) * dx);
              worst = std::max(worst, std::abs(v[k++] - e) / std::max(1.0, std::abs(e)));
            }
        CAPTURE(l);
        CAPTURE(g);
        CAPTURE(c);
        CHECK(worst <= tolerance); // a shifted, transposed or misplaced grid fails by far
      }
    }
  }
}

} // namespace amrvr::test
