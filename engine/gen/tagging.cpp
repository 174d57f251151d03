#include "gen/tagging.hpp"

#include "core/error.hpp"

#include <algorithm>
#include <cmath>

namespace amrvr::gen {
namespace {

using amr::Box;

std::vector<double> sample(const ScalarField& f, const LevelGeometry& g, const Box& b) {
  std::vector<double> v;
  v.reserve(static_cast<std::size_t>(b.num_cells()));
  for (int k = b.lo[2]; k <= b.hi[2]; ++k)
    for (int j = b.lo[1]; j <= b.hi[1]; ++j)
      for (int i = b.lo[0]; i <= b.hi[0]; ++i)
        v.push_back(f(g.center(i, j, k)));
  return v;
}

} // namespace

void morph_axis(Flags& f, const amr::IntVect& size, int d, int n, Morph op) {
  const std::int64_t stride = d == 0 ? 1 : d == 1 ? size[0] : std::int64_t{size[0]} * size[1];
  const int len = size[d];
  const std::int64_t lines = static_cast<std::int64_t>(f.size()) / len;
  const std::uint8_t identity = op == Morph::Dilate ? 0 : 1; // what cells beyond the array count as
  std::vector<std::uint8_t> line(static_cast<std::size_t>(len));
  for (std::int64_t l = 0; l < lines; ++l) {
    // Line l starts at the l-th cell of the plane perpendicular to d.
    std::int64_t start = 0;
    if (d == 0)
      start = l * len;
    else if (d == 1)
      start = (l / size[0]) * size[0] * len + l % size[0];
    else
      start = l;
    for (int i = 0; i < len; ++i)
      line[static_cast<std::size_t>(i)] = f[static_cast<std::size_t>(start + i * stride)] ? 1 : 0;
    for (int i = 0; i < len; ++i) {
      std::uint8_t m = identity;
      for (int j = std::max(0, i - n); j <= std::min(len - 1, i + n) && m == identity; ++j)
        m = line[static_cast<std::size_t>(j)];
      f[static_cast<std::size_t>(start + i * stride)] = m;
    }
  }
}

Flags tag_by_value(const ScalarField& f, double threshold, const LevelGeometry& g,
                   const Box& region) {
  const std::vector<double> v = sample(f, g, region);
  Flags out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i)
    out[i] = v[i] > threshold ? 1 : 0;
  return out;
}

Flags tag_by_gradient(const ScalarField& f, double threshold, const LevelGeometry& g,
                      const Box& region) {
  const Box wide = region.grow(1);
  const std::vector<double> v = sample(f, g, wide);
  const amr::IntVect n = wide.size();
  const std::int64_t sx = 1, sy = n[0], sz = std::int64_t{n[0]} * n[1];
  Flags out;
  out.reserve(static_cast<std::size_t>(region.num_cells()));
  for (int k = region.lo[2]; k <= region.hi[2]; ++k)
    for (int j = region.lo[1]; j <= region.hi[1]; ++j)
      for (int i = region.lo[0]; i <= region.hi[0]; ++i) {
        const std::int64_t c = wide.offset({i, j, k});
        auto at = [&](std::int64_t o) { return v[static_cast<std::size_t>(o)]; };
        const double dmax =
            std::max({std::abs(at(c + sx) - at(c - sx)), std::abs(at(c + sy) - at(c - sy)),
                      std::abs(at(c + sz) - at(c - sz))});
        out.push_back(0.5 * dmax > threshold ? 1 : 0);
      }
  return out;
}

Flags buffer_flags(const Flags& flags, const Box& region, int n) {
  AMRVR_ASSERT(static_cast<std::int64_t>(flags.size()) == region.num_cells());
  AMRVR_ASSERT(n >= 0);
  Flags out = flags;
  if (n == 0 || out.empty()) return out;
  // A cube is the product of three intervals, so three 1-D passes give the exact dilation.
  for (int d = 0; d < 3; ++d)
    morph_axis(out, region.size(), d, n, Morph::Dilate);
  return out;
}

} // namespace amrvr::gen
