#include "render/transfer_function.hpp"

#include "core/error.hpp"
#include "io/json_reader.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

namespace amrvr::render {

namespace {

std::string num(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

struct PresetColor {
  double u, r, g, b;
};

// Hand-typed anchor colours; the table interpolates linearly between them.
const std::vector<std::pair<std::string, std::vector<PresetColor>>>& preset_table() {
  static const std::vector<std::pair<std::string, std::vector<PresetColor>>> presets = {
      {"grey", {{0.0, 0.0, 0.0, 0.0}, {1.0, 1.0, 1.0, 1.0}}},
      {"viridis",
       {{0.0, 0.27, 0.00, 0.33},
        {0.25, 0.23, 0.32, 0.55},
        {0.5, 0.13, 0.57, 0.55},
        {0.75, 0.37, 0.79, 0.38},
        {1.0, 0.99, 0.91, 0.14}}},
      {"magma",
       {{0.0, 0.00, 0.00, 0.02},
        {0.25, 0.32, 0.07, 0.48},
        {0.5, 0.72, 0.21, 0.47},
        {0.75, 0.98, 0.54, 0.38},
        {1.0, 0.99, 0.99, 0.75}}},
      {"inferno",
       {{0.0, 0.00, 0.00, 0.02},
        {0.25, 0.34, 0.06, 0.43},
        {0.5, 0.73, 0.21, 0.33},
        {0.75, 0.98, 0.55, 0.04},
        {1.0, 0.99, 1.00, 0.64}}},
      {"coolwarm",
       {{0.0, 0.23, 0.30, 0.75},
        {0.25, 0.55, 0.69, 0.99},
        {0.5, 0.87, 0.87, 0.87},
        {0.75, 0.96, 0.60, 0.48},
        {1.0, 0.71, 0.02, 0.15}}},
  };
  return presets;
}

double scaled(double v, TfScale scale) {
  if (scale == TfScale::Linear) return v;
  return v > 0.0 ? std::log10(v) : -std::numeric_limits<double>::infinity();
}

void check_range(double vmin, double vmax, TfScale scale, const std::string& where) {
  if (!std::isfinite(vmin) || !std::isfinite(vmax))
    throw DataError(where + ": range must be finite, got [" + num(vmin) + ", " + num(vmax) + "]");
  if (vmax < vmin)
    throw DataError(where + ": range [" + num(vmin) + ", " + num(vmax) + "] has max < min");
  if (scale == TfScale::Log && vmin <= 0.0)
    throw DataError(where + ": a log scale needs a positive range, got [" + num(vmin) + ", " +
                    num(vmax) + "]");
}

} // namespace

TransferFunction::TransferFunction(std::vector<TfPoint> points, double vmin, double vmax,
                                   TfScale scale, int entries, std::string name)
    : points_(std::move(points)), vmin_(vmin), vmax_(vmax), scale_(scale), name_(std::move(name)) {
  check_range(vmin, vmax, scale, name_);
  if (points_.empty()) throw DataError(name_ + ": no control points");
  if (entries < 2 || entries > 65536)
    throw DataError(name_ + ": entries must be in [2, 65536], got " + std::to_string(entries));
  for (std::size_t k = 0; k < points_.size(); ++k) {
    const TfPoint& p = points_[k];
    if (!std::isfinite(p.u))
      throw DataError(name_ + ": point " + std::to_string(k) + " has a non-finite position");
    if (k > 0 && p.u < points_[k - 1].u)
      throw DataError(name_ + ": points must be in non-decreasing order of value; point " +
                      std::to_string(k) + " comes before point " + std::to_string(k - 1));
    for (int c = 0; c < 4; ++c)
      if (!(p.rgba[c] >= 0.0 && p.rgba[c] <= 1.0))
        throw DataError(name_ + ": point " + std::to_string(k) + " component " +
                        std::string(1, "rgba"[c]) + " must be in [0, 1], got " + num(p.rgba[c]));
  }
  lmin_ = scaled(vmin, scale);
  lmax_ = scaled(vmax, scale);
  build_table(entries);
}

void TransferFunction::build_table(int entries) {
  table_.assign(static_cast<std::size_t>(entries), Rgba{});
  for (int i = 0; i < entries; ++i) {
    const double u = (i + 0.5) / entries;
    Rgba out{};
    if (u <= points_.front().u) {
      out = points_.front().rgba;
    } else if (u >= points_.back().u) {
      out = points_.back().rgba;
    } else {
      std::size_t k = 1;
      while (points_[k].u < u)
        ++k; // points_[k-1].u < u <= points_[k].u
      const TfPoint& a = points_[k - 1];
      const TfPoint& b = points_[k];
      const double w = b.u > a.u ? (u - a.u) / (b.u - a.u) : 1.0;
      for (int c = 0; c < 4; ++c)
        out[c] = a.rgba[c] + w * (b.rgba[c] - a.rgba[c]);
    }
    table_[static_cast<std::size_t>(i)] = out;
  }
}

double TransferFunction::coordinate(double value) const {
  if (std::isnan(value)) return value;
  const double l = scaled(value, scale_);
  if (lmax_ == lmin_) {
    if (l < lmin_) return -std::numeric_limits<double>::infinity();
    if (l > lmax_) return std::numeric_limits<double>::infinity();
    return 0.5;
  }
  return (l - lmin_) / (lmax_ - lmin_);
}

Rgba TransferFunction::lookup(double value) const {
  AMRVR_ASSERT(!table_.empty());
  if (!std::isfinite(value)) return Rgba{};
  const double u = coordinate(value);
  const int n = static_cast<int>(table_.size());
  const double x = u * n - 0.5;
  if (!(x > 0.0)) return table_.front(); // also u = -inf
  if (!(x < n - 1)) return table_.back();
  const double fl = std::floor(x);
  const auto i0 = static_cast<std::size_t>(fl);
  const double w = x - fl;
  const Rgba& a = table_[i0];
  const Rgba& b = table_[i0 + 1];
  return {a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1]), a[2] + w * (b[2] - a[2]),
          a[3] + w * (b[3] - a[3])};
}

double TransferFunction::max_opacity_in(double lo, double hi) const {
  AMRVR_ASSERT(!table_.empty());
  if (std::isnan(lo) || std::isnan(hi)) return 1.0; // unknown range: assume visible
  const int n = static_cast<int>(table_.size());
  auto index = [&](double v) {
    const double x = coordinate(v) * n - 0.5;
    if (!(x > 0.0)) return 0;
    if (!(x < n - 1)) return n - 1;
    return static_cast<int>(std::floor(x));
  };
  const int i0 = index(lo);
  const int i1 = std::min(n - 1, index(hi) + 1); // linear filtering reaches the next entry
  double m = 0.0;
  for (int i = i0; i <= i1; ++i)
    m = std::max(m, table_[static_cast<std::size_t>(i)][3]);
  return m;
}

TransferFunction TransferFunction::with_range(double vmin, double vmax, TfScale scale) const {
  return TransferFunction(points_, vmin, vmax, scale, entries(), name_);
}

const std::vector<std::string>& TransferFunction::preset_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const auto& p : preset_table())
      n.push_back(p.first);
    return n;
  }();
  return names;
}

bool TransferFunction::is_preset(const std::string& name) {
  const auto& n = preset_names();
  return std::find(n.begin(), n.end(), name) != n.end();
}

TransferFunction TransferFunction::preset(const std::string& name, double vmin, double vmax,
                                          TfScale scale, double max_opacity, int entries) {
  for (const auto& [pname, colors] : preset_table()) {
    if (pname != name) continue;
    if (!(max_opacity >= 0.0 && max_opacity <= 1.0))
      throw DataError("transfer function preset '" + name + "': opacity must be in [0, 1], got " +
                      num(max_opacity));
    std::vector<TfPoint> pts;
    for (const auto& c : colors)
      pts.push_back({c.u, {c.r, c.g, c.b, c.u * max_opacity}});
    return TransferFunction(std::move(pts), vmin, vmax, scale, entries, "preset " + name);
  }
  std::string names;
  for (const auto& n : preset_names())
    names += (names.empty() ? "" : ", ") + n;
  throw DataError("unknown transfer function preset '" + name + "' (presets: " + names +
                  "; or give a .json file)");
}

TransferFunction TransferFunction::from_json(const std::string& text, const std::string& source) {
  const io::Json j = io::parse_json(text, source);
  const io::JsonReader r(j, source);
  if (!j.is_object()) r.fail("", "expected a JSON object at the top level");
  r.only({"range", "scale", "entries", "points"});

  TfScale scale = TfScale::Linear;
  if (r.has("scale")) {
    const std::string s = r.string("scale");
    if (s == "linear")
      scale = TfScale::Linear;
    else if (s == "log")
      scale = TfScale::Log;
    else
      r.fail("scale", "expected \"linear\" or \"log\", got \"" + s + "\"");
  }
  const int entries = r.has("entries") ? r.integer("entries", 2, 65536) : default_entries;

  std::vector<double> values;
  std::vector<Rgba> colors;
  for (const io::JsonReader& p : r.array("points", true)) {
    p.only({"value", "r", "g", "b", "a"});
    Rgba c{};
    for (int ch = 0; ch < 4; ++ch) {
      const char key[2] = {"rgba"[ch], '\0'};
      c[ch] = p.number(key);
      if (!(c[ch] >= 0.0 && c[ch] <= 1.0))
        p.fail(key, "expected a value in [0, 1], got " + num(c[ch]));
    }
    const double v = p.number("value");
    if (scale == TfScale::Log && v <= 0.0)
      p.fail("value", "a log scale needs values > 0, got " + num(v));
    if (!values.empty() && v < values.back())
      p.fail("value", "values must not decrease, got " + num(v) + " after " + num(values.back()));
    values.push_back(v);
    colors.push_back(c);
  }

  double vmin = values.front(), vmax = values.back();
  if (r.has("range")) {
    const auto range = r.numbers("range", 2);
    vmin = range[0];
    vmax = range[1];
  }
  check_range(vmin, vmax, scale, r.where("range"));
  const double l0 = scaled(vmin, scale), l1 = scaled(vmax, scale);
  std::vector<TfPoint> pts;
  for (std::size_t k = 0; k < values.size(); ++k) {
    const double l = scaled(values[k], scale);
    // A zero range puts every point at the middle, where the zero-range lookup lands.
    const double u = l1 > l0 ? (l - l0) / (l1 - l0) : 0.5;
    pts.push_back({u, colors[k]});
  }
  return TransferFunction(std::move(pts), vmin, vmax, scale, entries, source);
}

TransferFunction TransferFunction::from_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(path.string() + ": cannot open transfer function file");
  std::ostringstream s;
  s << in.rdbuf();
  return from_json(s.str(), path.string());
}

double segment_opacity(double alpha, double s, double reference_length) {
  if (!(s > 0.0) || !(alpha > 0.0)) return 0.0;
  if (alpha >= 1.0) return 1.0;
  return -std::expm1(s * std::log1p(-alpha) / reference_length);
}

} // namespace amrvr::render
