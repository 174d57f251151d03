#pragma once
// Byte-mutated copies of a fixture file, each opened by the command line in a child process: a
// crash inside a reader or a library it calls fails the test, naming the copy, where an
// in-process test would die with it.
#include "support/temp_dir.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>

namespace amrvr::test {

// Writes `count` copies of `fixture` into `dir` (name `mutated_K` + `suffix`), each with 1..8
// random bytes changed, mostly in the first `head_bytes` (where HDF5 keeps the superblock and the
// small objects' headers), and runs `amrvr ARGS COPY` (`args` such as "info --scan") on each
// under `timeout 60`. Every run must end with exit status 0 or 1; returns how many ended with 1.
inline int run_mutated_copies(const std::filesystem::path& fixture,
                              const std::filesystem::path& dir, const std::string& suffix,
                              const std::string& args, std::uint32_t seed,
                              std::size_t head_bytes = 4096, int count = 40) {
  std::string bytes;
  {
    std::ifstream in(fixture, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  REQUIRE(bytes.size() > 1000);
  std::mt19937 rng(seed); // fixed: a failing copy is made again by its number
  int refused = 0;
  for (int k = 0; k < count; ++k) {
    std::string copy = bytes;
    const int flips = 1 + static_cast<int>(rng() % 8);
    for (int i = 0; i < flips; ++i) {
      const std::size_t span = rng() % 10 < 7 ? std::min(head_bytes, copy.size()) : copy.size();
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

} // namespace amrvr::test
