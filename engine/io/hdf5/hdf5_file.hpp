#pragma once
// A read-only HDF5 file through libhdf5's C API, for the readers of codes that write HDF5
// (Chombo, FLASH, Enzo, Athena++). HDF5's own error printing is off: every failure is a
// DataError "<file>: <object>: expected <what>, got <what was there>", and each call holds one
// process-wide lock, because Debian's libhdf5 is built without thread safety and grids are read
// on the viewer's loader thread while the main thread opens other files.
#include "amr/box.hpp"

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace amrvr::io::hdf5 {

// The HDF5 signature at the start of a file (the superblock at offset 0, the usual place).
[[nodiscard]] bool has_hdf5_signature(const std::filesystem::path& path);

class File {
public:
  // DataError naming the file when it cannot be opened as HDF5.
  explicit File(const std::filesystem::path& path);
  ~File();
  File(const File&) = delete;
  File& operator=(const File&) = delete;

  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  [[noreturn]] void fail(const std::string& object, const std::string& what) const;

  // Whether a group or dataset exists at `object` ("level_0", "level_0/boxes"), and whether the
  // object (a group or dataset, "/" for the root) has an attribute.
  [[nodiscard]] bool has(const std::string& object) const;
  [[nodiscard]] bool has_attribute(const std::string& object, const std::string& name) const;

  // Scalar attributes, converted from any integer (or any float) type; a string attribute of
  // fixed or variable length.
  [[nodiscard]] std::int64_t attribute_int(const std::string& object,
                                           const std::string& name) const;
  [[nodiscard]] double attribute_double(const std::string& object, const std::string& name) const;
  [[nodiscard]] std::string attribute_string(const std::string& object,
                                             const std::string& name) const;
  // An integer attribute of `count` elements (an array attribute, or a compound of integers).
  [[nodiscard]] std::vector<std::int64_t>
  attribute_ints(const std::string& object, const std::string& name, std::size_t count) const;
  // `count` numbers (an array attribute of any integer or float type), and an array of strings
  // (fixed or variable length; one string reads as one element).
  [[nodiscard]] std::vector<double>
  attribute_doubles(const std::string& object, const std::string& name, std::size_t count) const;
  [[nodiscard]] std::vector<std::string> attribute_strings(const std::string& object,
                                                           const std::string& name) const;
  // A box as Chombo writes one: a compound {lo_i, lo_j, lo_k, hi_i, hi_j, hi_k}, inclusive.
  [[nodiscard]] amr::Box attribute_box(const std::string& object, const std::string& name) const;

  // Datasets of one dimension: their length; every element as an integer; boxes (a compound as
  // above per element); `count` elements from `start`, converted to double (any float type).
  [[nodiscard]] std::int64_t length(const std::string& dataset) const;
  [[nodiscard]] std::vector<std::int64_t> read_ints(const std::string& dataset) const;
  [[nodiscard]] std::vector<amr::Box> read_boxes(const std::string& dataset) const;
  [[nodiscard]] std::vector<double> read_doubles(const std::string& dataset, std::int64_t start,
                                                 std::int64_t count) const;
  // Whether a dataset's elements are floats (any precision); any rank.
  [[nodiscard]] bool is_float(const std::string& dataset) const;

  // Datasets of any rank. Their dimensions, slowest first (C order, as HDF5 stores them).
  [[nodiscard]] std::vector<std::int64_t> shape(const std::string& dataset) const;
  // Every element in C order, of a dataset whose dimensions are `expected` (-1: any extent);
  // metadata only (at most 2^27 elements). A wrong rank or extent fails naming both shapes.
  [[nodiscard]] std::vector<std::int64_t>
  read_int_array(const std::string& dataset, const std::vector<std::int64_t>& expected) const;
  [[nodiscard]] std::vector<double>
  read_double_array(const std::string& dataset, const std::vector<std::int64_t>& expected) const;
  // The block `count` from `start` (one entry per dimension) of a float dataset, in C order,
  // converted to double: one grid's cells of a [block][z][y][x] or [var][block][z][y][x] array.
  [[nodiscard]] std::vector<double> read_block(const std::string& dataset,
                                               const std::vector<std::int64_t>& start,
                                               const std::vector<std::int64_t>& count) const;
  // Fixed- or variable-length strings of a dataset of any rank, in C order, trailing blanks and
  // NULs removed (FLASH's `unknown names`, [nvar][1] of 4 characters).
  [[nodiscard]] std::vector<std::string> read_strings(const std::string& dataset) const;
  // A one-dimensional compound of {name: string, value: number} records (FLASH's `integer
  // scalars`, `real runtime parameters`, …), names with trailing blanks removed.
  [[nodiscard]] std::vector<std::pair<std::string, double>>
  read_name_values(const std::string& dataset) const;
  // The same with string values (FLASH's `string runtime parameters`), both trimmed.
  [[nodiscard]] std::vector<std::pair<std::string, std::string>>
  read_name_strings(const std::string& dataset) const;
  // Fails naming both shapes unless the dataset's dimensions are `expected` (-1: any extent);
  // for datasets of any size (cell data), read later by read_block.
  void require_shape(const std::string& dataset, const std::vector<std::int64_t>& expected) const;

private:
  std::filesystem::path path_;
  std::int64_t id_ = -1; // hid_t
};

// A new HDF5 file being written (Chombo and Athena++ files for `gen` and the benches). Object names
// are paths from the root; parents are created first by the caller. Fails with DataError naming the
// file and the object.
class Writer {
public:
  explicit Writer(const std::filesystem::path& path); // truncates
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  void group(const std::string& name);
  void attribute(const std::string& object, const std::string& name, std::int64_t v);
  void attribute(const std::string& object, const std::string& name, double v);
  void attribute(const std::string& object, const std::string& name, const std::string& v);
  // Arrays of one dimension: int32 numbers, float64 numbers, fixed-length null-padded strings.
  void attribute(const std::string& object, const std::string& name,
                 const std::vector<std::int64_t>& v);
  void attribute(const std::string& object, const std::string& name, const std::vector<double>& v);
  void attribute(const std::string& object, const std::string& name,
                 const std::vector<std::string>& v);
  // A compound of int32 members with these names (a Chombo box or IntVect).
  void attribute_ints(const std::string& object, const std::string& name,
                      const std::vector<std::string>& members, const std::vector<int>& values);
  void boxes(const std::string& dataset, const std::vector<amr::Box>& boxes);
  // Datasets of `shape` (C order, slowest first; empty: one dimension of all the values).
  void ints(const std::string& dataset, const std::vector<std::int64_t>& values,
            const std::vector<std::int64_t>& shape = {});
  // float64 or, with `as_float32`, float32 elements.
  void reals(const std::string& dataset, const std::vector<double>& values, bool as_float32,
             const std::vector<std::int64_t>& shape = {});
  // Fixed-length strings as long as the longest, null-padded.
  void strings(const std::string& dataset, const std::vector<std::string>& values,
               const std::vector<std::int64_t>& shape = {});
  // One-dimensional {name: 80 characters, value} tables, as FLASH writes its parameters: int32
  // values with `as_integers`, else float64; and string values of 80 characters.
  void name_values(const std::string& dataset,
                   const std::vector<std::pair<std::string, double>>& values, bool as_integers);
  void name_strings(const std::string& dataset,
                    const std::vector<std::pair<std::string, std::string>>& values);

private:
  std::filesystem::path path_;
  std::int64_t id_ = -1; // hid_t
};

} // namespace amrvr::io::hdf5
