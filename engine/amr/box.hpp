#pragma once
// Integer index boxes, AMReX style: lo and hi are both inclusive cell indices in one level's
// index space. All topology (nesting, homogenization, ownership) is decided on these integers,
// never on floating-point bounds.
#include <algorithm>
#include <array>
#include <cstdint>
#include <string>

namespace amrvr::amr {

using IntVect = std::array<int, 3>;

struct Box {
  IntVect lo{0, 0, 0};
  IntVect hi{-1, -1, -1}; // default box is empty

  static Box from_size(const IntVect& lo, const IntVect& size) {
    return {lo, {lo[0] + size[0] - 1, lo[1] + size[1] - 1, lo[2] + size[2] - 1}};
  }

  [[nodiscard]] bool empty() const { return hi[0] < lo[0] || hi[1] < lo[1] || hi[2] < lo[2]; }
  [[nodiscard]] int length(int d) const { return hi[d] - lo[d] + 1; }
  [[nodiscard]] IntVect size() const { return {length(0), length(1), length(2)}; }
  [[nodiscard]] std::int64_t num_cells() const {
    if (empty()) return 0;
    return std::int64_t{length(0)} * length(1) * length(2);
  }
  [[nodiscard]] bool contains(const IntVect& p) const {
    for (int d = 0; d < 3; ++d)
      if (p[d] < lo[d] || p[d] > hi[d]) return false;
    return true;
  }
  [[nodiscard]] bool contains(const Box& b) const {
    if (b.empty()) return true;
    for (int d = 0; d < 3; ++d)
      if (b.lo[d] < lo[d] || b.hi[d] > hi[d]) return false;
    return true;
  }
  [[nodiscard]] bool intersects(const Box& b) const {
    for (int d = 0; d < 3; ++d)
      if (b.hi[d] < lo[d] || b.lo[d] > hi[d]) return false;
    return !empty() && !b.empty();
  }
  [[nodiscard]] Box intersect(const Box& b) const {
    Box r;
    for (int d = 0; d < 3; ++d) {
      r.lo[d] = std::max(lo[d], b.lo[d]);
      r.hi[d] = std::min(hi[d], b.hi[d]);
    }
    return r;
  }
  // Smallest box containing both.
  [[nodiscard]] Box hull(const Box& b) const {
    if (empty()) return b;
    if (b.empty()) return *this;
    Box r;
    for (int d = 0; d < 3; ++d) {
      r.lo[d] = std::min(lo[d], b.lo[d]);
      r.hi[d] = std::max(hi[d], b.hi[d]);
    }
    return r;
  }
  // Cells of a level `ratio` times finer covering the same region.
  [[nodiscard]] Box refine(const IntVect& ratio) const {
    Box r;
    for (int d = 0; d < 3; ++d) {
      r.lo[d] = lo[d] * ratio[d];
      r.hi[d] = (hi[d] + 1) * ratio[d] - 1;
    }
    return r;
  }
  [[nodiscard]] Box refine(int ratio) const { return refine(IntVect{ratio, ratio, ratio}); }
  // Coarse cells touched by this box (floor division, correct for negative indices).
  [[nodiscard]] Box coarsen(const IntVect& ratio) const {
    Box r;
    for (int d = 0; d < 3; ++d) {
      r.lo[d] = floor_div(lo[d], ratio[d]);
      r.hi[d] = floor_div(hi[d], ratio[d]);
    }
    return r;
  }
  [[nodiscard]] Box coarsen(int ratio) const { return coarsen(IntVect{ratio, ratio, ratio}); }
  // True when the box is a union of whole cells of a level `ratio` times coarser.
  [[nodiscard]] bool aligned_to(const IntVect& ratio) const {
    for (int d = 0; d < 3; ++d)
      if (floor_mod(lo[d], ratio[d]) != 0 || floor_mod(hi[d] + 1, ratio[d]) != 0) return false;
    return true;
  }
  [[nodiscard]] Box grow(int n) const {
    return {{lo[0] - n, lo[1] - n, lo[2] - n}, {hi[0] + n, hi[1] + n, hi[2] + n}};
  }
  [[nodiscard]] Box shift(const IntVect& by) const {
    return {{lo[0] + by[0], lo[1] + by[1], lo[2] + by[2]},
            {hi[0] + by[0], hi[1] + by[1], hi[2] + by[2]}};
  }
  // Linear index of cell p inside this box, x fastest (FAB order).
  [[nodiscard]] std::int64_t offset(const IntVect& p) const {
    return (std::int64_t{p[2] - lo[2]} * length(1) + (p[1] - lo[1])) * length(0) + (p[0] - lo[0]);
  }
  // "((lo0,lo1,lo2) (hi0,hi1,hi2))", the notation AMReX files and our error messages use.
  [[nodiscard]] std::string str() const;

  friend bool operator==(const Box&, const Box&) = default;

  static int floor_div(int a, int b) { return a / b - ((a % b != 0) && ((a < 0) != (b < 0))); }
  static int floor_mod(int a, int b) { return a - floor_div(a, b) * b; }
};

} // namespace amrvr::amr
