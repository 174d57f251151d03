#pragma once
// A 1D transfer function: a table of N RGBA entries over a value range [vmin, vmax] on a linear
// or log10 scale. Every renderer uses the meaning stated here.
//
// Table and lookup (exactly what a GPU 1D texture with linear filtering and clamp-to-edge does
// with the same table uploaded as N texels):
//   u = (v - vmin) / (vmax - vmin)                       (scale linear)
//   u = (log10 v - log10 vmin) / (log10 vmax - log10 vmin) (scale log; v <= 0 gives u = -inf)
//   x = u·N - 0.5; entry i0 = floor(x), weight w = x - i0; result = lerp(T[clamp(i0)],
//   T[clamp(i0 + 1)], w) with clamp to [0, N-1]. Entry i therefore sits at u = (i + 0.5) / N;
//   values below the range give the first entry, above it the last. A zero range (vmin == vmax)
//   maps v < vmin to the first entry, v > vmax to the last and v == vmin to u = 0.5.
//   NaN and ±Inf values are transparent (0,0,0,0); renderers count them.
// Colour: r, g, b are straight (not premultiplied) in [0, 1].
// Opacity: α in [0, 1] is the opacity of a path of length `reference_length` through material of
// that value. The reference length is a property of the frame (FrameDescription), by default one
// level-0 cell edge (the smallest of its three edges) in world units. Extinction is
// σ = -ln(1 - α) / reference_length, so a segment of length s has opacity
// 1 - exp(-σ s) = -expm1(s · log1p(-α) / reference_length).
//
// Table construction: control points (u_k, rgba_k) with non-decreasing u_k; entry i takes the
// piecewise-linear interpolation of the points at u = (i + 0.5) / N, constant beyond the first and
// last point.
//
// File format (JSON; see tests/data/tf/*.json):
//   {
//     "range":   [vmin, vmax],          optional; default: first and last point's value
//     "scale":   "linear" | "log",      optional; default "linear"
//     "entries": 256,                   optional; table size, 2 .. 65536
//     "points":  [ {"value": v, "r": .., "g": .., "b": .., "a": ..}, ... ]   at least one point
//   }
// "value" is a data value (> 0 for a log scale), values non-decreasing; r, g, b, a in [0, 1].
// Unknown keys are rejected, so a typo does not silently change a picture.
//
// Presets (control points typed for amrvr, not copied from any table): grey, viridis, magma,
// inferno, coolwarm. Colours follow the names; opacity ramps linearly from 0 at the bottom of the
// range to `max_opacity` at the top.
#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace amrvr::render {

enum class TfScale { Linear, Log };

using Rgba = std::array<double, 4>; // r, g, b straight; a = opacity per reference length

struct TfPoint {
  double u = 0.0; // position in [0, 1] of the scaled range
  Rgba rgba{};
};

class TransferFunction {
public:
  static constexpr int default_entries = 256;

  TransferFunction() = default; // empty: not usable until built
  // Points in normalized coordinates u (non-decreasing). Throws DataError on a bad range.
  TransferFunction(std::vector<TfPoint> points, double vmin, double vmax, TfScale scale,
                   int entries = default_entries, std::string name = "transfer function");

  // Parses the documented JSON format; errors name `source` and the field.
  static TransferFunction from_json(const std::string& text, const std::string& source);
  static TransferFunction from_file(const std::filesystem::path& path);
  // A preset over [vmin, vmax]; throws DataError listing the names for an unknown one.
  static TransferFunction preset(const std::string& name, double vmin, double vmax,
                                 TfScale scale = TfScale::Linear, double max_opacity = 0.2,
                                 int entries = default_entries);
  [[nodiscard]] static const std::vector<std::string>& preset_names();
  [[nodiscard]] static bool is_preset(const std::string& name);

  // The same control points over a new range / scale (the table is rebuilt).
  [[nodiscard]] TransferFunction with_range(double vmin, double vmax, TfScale scale) const;
  [[nodiscard]] TransferFunction with_range(double vmin, double vmax) const {
    return with_range(vmin, vmax, scale_);
  }

  // Normalized coordinate u of a value (see above); NaN for NaN.
  [[nodiscard]] double coordinate(double value) const;
  // Linear between entries, clamp to edge; non-finite values give {0,0,0,0}.
  [[nodiscard]] Rgba lookup(double value) const;
  // Largest opacity any value in [lo, hi] can map to (for skipping invisible patches).
  [[nodiscard]] double max_opacity_in(double lo, double hi) const;

  [[nodiscard]] bool empty() const { return table_.empty(); }
  [[nodiscard]] double vmin() const { return vmin_; }
  [[nodiscard]] double vmax() const { return vmax_; }
  [[nodiscard]] TfScale scale() const { return scale_; }
  [[nodiscard]] int entries() const { return static_cast<int>(table_.size()); }
  [[nodiscard]] const std::vector<Rgba>& table() const { return table_; }
  [[nodiscard]] const std::vector<TfPoint>& points() const { return points_; }
  [[nodiscard]] const std::string& name() const { return name_; }

private:
  void build_table(int entries);

  std::vector<TfPoint> points_;
  std::vector<Rgba> table_;
  double vmin_ = 0.0, vmax_ = 1.0;
  double lmin_ = 0.0, lmax_ = 0.0; // scaled range ends (log10 for Log)
  TfScale scale_ = TfScale::Linear;
  std::string name_;
};

// Opacity of a segment of length `s` for opacity `alpha` per `reference_length`:
// 1 - (1 - α)^(s / ref) computed as -expm1(s · log1p(-α) / ref); 1 for α = 1 and s > 0,
// 0 for s <= 0.
[[nodiscard]] double segment_opacity(double alpha, double s, double reference_length);

} // namespace amrvr::render
