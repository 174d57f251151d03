#pragma once
// What the HDF5 readers' tests share (issue 18): fixtures written at test time by an independent
// writer (a script of tests/support run by Debian's python3 with h5py), the command line's refusal
// of a broken file, byte-mutated copies opened in child processes, and every cell of a hierarchy
// against the analytic field the writer used.
#include "amr/hierarchy.hpp"
#include "support/temp_dir.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <random>
#include <string>
#include <vector>

namespace amrvr::test {

inline constexpr const char* kPython = "/usr/bin/python3";

// Runs `tests/support/<script> <out> <args>`; fails the test with the script's output if it fails.
inline std::filesystem::path write_h5py_fixture(const std::string& script,
                                                const std::filesystem::path& out,
                                                const std::string& args) {
  std::string log;
  const int rc = run_command(std::string(kPython) + " " + AMRVR_SOURCE_DIR + "/tests/support/" +
                                 script + " " + out.string() + " " + args + " 2>&1",
                             &log);
  REQUIRE_MESSAGE(rc == 0, script << " failed (is python3-h5py installed?):\n" << log);
  return out;
}

// `amrvr info FILE` exits 1 with "error: FILE: " and `message` in its output.
inline void check_cli_refuses(const std::filesystem::path& file, const std::string& message) {
  std::string out;
  const int rc = run_command(std::string(AMRVR_BINARY) + " info " + file.string() + " 2>&1", &out);
  INFO(out);
  CHECK(rc == 1);
  CHECK(out.find("error: " + file.string() + ": ") != std::string::npos);
  CHECK(out.find(message) != std::string::npos);
}

// `count` copies of `fixture` with 1 to 8 bytes changed (mostly in the first `header_bytes`, where
// the superblock, the root group and its attributes are), each named `mutated_K` + `suffix` (the
// fixture's extension when empty) and opened by `amrvr ARGS COPY` in a child process that must
// end with a result or an error (exit 0 or 1), never a crash or a hang; the mutated file is named
// on failure. Returns how many were refused.
inline int check_mutated_copies(const std::filesystem::path& fixture,
                                const std::filesystem::path& dir, std::uint32_t seed,
                                std::size_t header_bytes, int count, std::string suffix = {},
                                const std::string& args = "info --scan") {
  if (suffix.empty()) suffix = fixture.extension().string();
  std::string bytes;
  {
    std::ifstream in(fixture, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  REQUIRE(bytes.size() > header_bytes);
  std::mt19937 rng(seed); // fixed: a failing copy is made again by its number
  int refused = 0;
  for (int k = 0; k < count; ++k) {
    std::string copy = bytes;
    const int flips = 1 + static_cast<int>(rng() % 8);
    for (int i = 0; i < flips; ++i) {
      const std::size_t span = rng() % 10 < 7 ? header_bytes : copy.size();
      copy[rng() % span] = static_cast<char>(rng() & 0xff);
    }
    const std::filesystem::path file = dir / ("mutated_" + std::to_string(k) + suffix);
    std::ofstream(file, std::ios::binary) << copy;
    std::string out;
    // `timeout` turns a hang into exit 124.
    const int rc = run_command("timeout 60 " + std::string(AMRVR_BINARY) + " " + args + " " +
                                   file.string() + " 2>&1",
                               &out);
    refused += rc == 1 ? 1 : 0;
    CHECK_MESSAGE((rc == 0 || rc == 1), "mutated copy " << k << " (" << file.string() << "): exit "
                                                        << rc << "\n"
                                                        << out);
  }
  return refused;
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
