#include "amr/box_index.hpp"

#include <algorithm>
#include <cmath>

namespace amrvr::amr {

BoxIndex::BoxIndex(const std::vector<Box>& boxes) : boxes_(boxes) {
  Box hull;
  for (const auto& b : boxes_)
    hull = hull.hull(b);
  if (hull.empty()) return;
  origin_ = hull.lo;
  // Bin edge: the median box length per axis, so a typical box touches at most 8 bins, capped so
  // the bin count stays within a small multiple of the box count.
  for (int d = 0; d < 3; ++d) {
    std::vector<int> len;
    len.reserve(boxes_.size());
    for (const auto& b : boxes_)
      len.push_back(b.length(d));
    std::nth_element(len.begin(), len.begin() + static_cast<std::ptrdiff_t>(len.size() / 2),
                     len.end());
    bin_size_[d] = std::max(1, len[len.size() / 2]);
  }
  const double max_bins = 8.0 * static_cast<double>(boxes_.size()) + 64.0;
  for (;;) {
    double total = 1;
    for (int d = 0; d < 3; ++d) {
      bins_[d] = (hull.length(d) + bin_size_[d] - 1) / bin_size_[d];
      total *= bins_[d];
    }
    if (total <= max_bins) break;
    for (int d = 0; d < 3; ++d)
      bin_size_[d] *= 2;
  }
  bin_members_.resize(static_cast<std::size_t>(bins_[0]) * bins_[1] * bins_[2]);
  for (int i = 0; i < static_cast<int>(boxes_.size()); ++i) {
    if (boxes_[static_cast<std::size_t>(i)].empty()) continue;
    const Box r = bin_range(boxes_[static_cast<std::size_t>(i)]);
    for (int z = r.lo[2]; z <= r.hi[2]; ++z)
      for (int y = r.lo[1]; y <= r.hi[1]; ++y)
        for (int x = r.lo[0]; x <= r.hi[0]; ++x)
          bin_members_[static_cast<std::size_t>((z * bins_[1] + y) * bins_[0] + x)].push_back(i);
  }
}

Box BoxIndex::bin_range(const Box& b) const {
  Box r;
  for (int d = 0; d < 3; ++d) {
    r.lo[d] = std::clamp(Box::floor_div(b.lo[d] - origin_[d], bin_size_[d]), 0, bins_[d] - 1);
    r.hi[d] = std::clamp(Box::floor_div(b.hi[d] - origin_[d], bin_size_[d]), 0, bins_[d] - 1);
  }
  return r;
}

std::vector<int> BoxIndex::intersecting(const Box& query) const {
  std::vector<int> out;
  if (bin_members_.empty() || query.empty()) return out;
  const Box r = bin_range(query);
  for (int z = r.lo[2]; z <= r.hi[2]; ++z)
    for (int y = r.lo[1]; y <= r.hi[1]; ++y)
      for (int x = r.lo[0]; x <= r.hi[0]; ++x)
        for (int i : bin_members_[static_cast<std::size_t>((z * bins_[1] + y) * bins_[0] + x)])
          if (boxes_[static_cast<std::size_t>(i)].intersects(query)) out.push_back(i);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

std::int64_t BoxIndex::covered_cells(const Box& query) const {
  std::int64_t n = 0;
  for (int i : intersecting(query))
    n += boxes_[static_cast<std::size_t>(i)].intersect(query).num_cells();
  return n;
}

} // namespace amrvr::amr
