// The HDF5 reader's shapes of data beyond Chombo's one-dimensional datasets, as FLASH, Enzo and
// Athena++ store them: multi-dimensional arrays and blocks of them, fixed-length strings padded the
// way numpy and Fortran pad them, {name, value} tables and string-array attributes. The file is
// written by an independent writer (h5py) with values the test knows.
#include "core/error.hpp"
#include "io/hdf5/hdf5_file.hpp"
#include "support/temp_dir.hpp"

#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
namespace hdf5 = amrvr::io::hdf5;
namespace test = amrvr::test;

namespace {

fs::path write_file(const fs::path& dir) {
  const fs::path script = dir / "write.py";
  const fs::path out = dir / "shapes.h5";
  {
    std::ofstream py(script);
    py << R"(import sys, h5py, numpy as np
with h5py.File(sys.argv[1], "w") as f:
    f.create_dataset("cube", data=np.arange(2 * 3 * 4 * 5, dtype="<f4").reshape(2, 3, 4, 5))
    f.create_dataset("ints", data=np.arange(12, dtype=">i4").reshape(4, 3))
    f.create_dataset("names", data=np.array([[b"dens"], [b"pres"], [b"t"]], dtype="S4"))
    rec = np.dtype([("name", "S80"), ("value", "<i4")])
    f.create_dataset("integer scalars", data=np.array([(b"nxb".ljust(80), 8), (b"nyb", 4)], dtype=rec))
    real = np.dtype([("name", "S80"), ("value", "<f8")])
    f.create_dataset("real scalars", data=np.array([(b"time", 0.25)], dtype=real))
    f.attrs["VariableNames"] = np.array([b"rho", b"press", b"vel1"], dtype="S5")
    f.attrs["RootGridX1"] = np.array([-1.0, 1.0, 1.0], dtype="<f4")
    f.attrs["Label"] = "one"
)";
  }
  std::string log;
  const int rc =
      test::run_command("/usr/bin/python3 " + script.string() + " " + out.string() + " 2>&1", &log);
  REQUIRE_MESSAGE(rc == 0, "h5py failed (is python3-h5py installed?):\n" << log);
  return out;
}

} // namespace

TEST_CASE("hdf5: arrays of any rank, blocks of them, strings, name-value tables") {
  test::TempDir dir;
  const hdf5::File f(write_file(dir.path()));

  CHECK(f.shape("cube") == std::vector<std::int64_t>{2, 3, 4, 5});
  CHECK(f.is_float("cube"));
  CHECK_FALSE(f.is_float("ints"));

  // One [1][3][4][5] block at the second index of the slowest dimension, in C order.
  const std::vector<double> block = f.read_block("cube", {1, 0, 0, 0}, {1, 3, 4, 5});
  REQUIRE(block.size() == 60);
  for (std::size_t i = 0; i < block.size(); ++i)
    CHECK(block[i] == 60.0 + static_cast<double>(i));
  const std::vector<double> corner = f.read_block("cube", {0, 2, 3, 1}, {2, 1, 1, 2});
  CHECK(corner == std::vector<double>{56, 57, 116, 117});
  CHECK_THROWS_WITH_AS(f.read_block("cube", {1, 0, 0, 1}, {1, 3, 4, 5}),
                       doctest::Contains("cube: expected a block [1, 3, 4, 5] at [1, 0, 0, 1]"),
                       amrvr::DataError);
  CHECK_THROWS_WITH_AS(f.read_block("ints", {0, 0}, {1, 1}),
                       doctest::Contains("ints: expected floats, got an integer"),
                       amrvr::DataError);

  // Big-endian int32 converted; the shape checked, with "any" extents.
  const std::vector<std::int64_t> ints = f.read_int_array("ints", {-1, 3});
  REQUIRE(ints.size() == 12);
  CHECK(ints[11] == 11);
  CHECK_THROWS_WITH_AS(f.read_int_array("ints", {4, 15}),
                       doctest::Contains("ints: expected shape [4, 15], got [4, 3]"),
                       amrvr::DataError);
  CHECK(f.read_double_array("cube", {2, 3, 4, 5}).back() == 119.0);
  CHECK_THROWS_WITH_AS(f.read_ints("ints"), doctest::Contains("expected shape [any], got [4, 3]"),
                       amrvr::DataError);

  // Null-padded strings that fill their 4 bytes keep their last character.
  CHECK(f.read_strings("names") == std::vector<std::string>{"dens", "pres", "t"});

  const auto scalars = f.read_name_values("integer scalars");
  REQUIRE(scalars.size() == 2);
  CHECK(scalars[0] == std::pair<std::string, double>{"nxb", 8.0});
  CHECK(scalars[1] == std::pair<std::string, double>{"nyb", 4.0});
  CHECK(f.read_name_values("real scalars")[0].second == 0.25);
  CHECK_THROWS_WITH_AS(f.read_name_values("cube"), doctest::Contains("expected one dimension"),
                       amrvr::DataError);
  CHECK_THROWS_WITH_AS(f.read_name_values("names"),
                       doctest::Contains("expected one dimension, got 2"), amrvr::DataError);

  CHECK(f.attribute_strings("/", "VariableNames") ==
        std::vector<std::string>{"rho", "press", "vel1"});
  CHECK(f.attribute_strings("/", "Label") == std::vector<std::string>{"one"});
  CHECK(f.attribute_string("/", "Label") == "one");
  CHECK(f.attribute_doubles("/", "RootGridX1", 3) == std::vector<double>{-1.0, 1.0, 1.0});
  CHECK_THROWS_WITH_AS(f.attribute_doubles("/", "RootGridX1", 2),
                       doctest::Contains("expected 2 numbers, got a float of 3"), amrvr::DataError);
}
