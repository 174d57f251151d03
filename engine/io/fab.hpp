#pragma once
// FArrayBox files as AMReX writes them: a one-line text header
//   FAB ((8, (64 11 52 0 1 12 0 1023)),(8, (8 7 6 5 4 3 2 1)))((0,0,0) (7,7,7) (0,0,0)) 2
// (a RealDescriptor: IEEE format and byte order; the box; the component count) followed by
// ncomp x cells reals, component-major, x fastest. Cell_H version 2-4 files drop the header and
// give the RealDescriptor once in Cell_H.
#include "amr/box.hpp"
#include "io/plotfile.hpp"
#include "io/text_reader.hpp"

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace amrvr::io {

struct RealFormat {
  RealType type = RealType::Float64;
  ByteOrder order = ByteOrder::Little;
  [[nodiscard]] int bytes() const { return type == RealType::Float64 ? 8 : 4; }
  friend bool operator==(const RealFormat&, const RealFormat&) = default;
};

// "((8, (64 11 52 0 1 12 0 1023)),(8, (8 7 6 5 4 3 2 1)))"
[[nodiscard]] RealFormat parse_real_descriptor(TextReader& in);
[[nodiscard]] std::string format_real_descriptor(const RealFormat& f);

// Largest grid box (cells, ghost cells included) a FAB may hold; larger is treated as corrupt.
inline constexpr std::int64_t kMaxFabCells = std::int64_t{1} << 31;
// Largest |index| accepted in any box, so refinement and cell counts cannot overflow.
inline constexpr int kMaxIndex = 1 << 24;

// Cells of `b`, or -1 when more than 2^62 (Box::num_cells would overflow on boxes near kMaxIndex).
[[nodiscard]] inline std::int64_t checked_num_cells(const amr::Box& b) {
  if (b.empty()) return 0;
  double n = 1;
  for (int d = 0; d < 3; ++d)
    n *= static_cast<double>(b.hi[d]) - static_cast<double>(b.lo[d]) + 1.0;
  return n > 4.6e18 ? -1 : b.num_cells();
}

struct FabHeader {
  RealFormat format;
  amr::Box box;
  int ncomp = 0;
  std::size_t header_bytes = 0; // bytes of the text line including its '\n'
  [[nodiscard]] std::uint64_t data_bytes() const {
    return static_cast<std::uint64_t>(box.num_cells()) * static_cast<std::uint64_t>(ncomp) *
           static_cast<std::uint64_t>(format.bytes());
  }
};

// Parses the header line at the start of `bytes` (only the first line is looked at). `file`
// names the place in messages, e.g. "Level_0/Cell_D_00000 offset 4096".
[[nodiscard]] FabHeader parse_fab_header(std::string_view bytes, const std::string& file);
[[nodiscard]] std::string format_fab_header(const RealFormat& f, const amr::Box& box, int ncomp);

// Converts `count` reals stored in `f` to doubles.
void decode_reals(const char* bytes, std::size_t count, const RealFormat& f, double* out);
// Appends `values` stored in `f` to `out`.
void encode_reals(const std::vector<double>& values, const RealFormat& f, std::string& out);
// The value `v` becomes once stored in `f` (rounded to float for Float32).
[[nodiscard]] double stored_value(double v, const RealFormat& f);

} // namespace amrvr::io
