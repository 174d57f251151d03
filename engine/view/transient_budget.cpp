#include "view/transient_budget.hpp"

#include "core/error.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace amrvr::view {

namespace {

int scaled(int pixels, double scale) {
  return std::max(1, static_cast<int>(std::lround(pixels * scale)));
}

} // namespace

std::optional<TransientChoice> choose_transient(const std::vector<render::FrontPoint>& front,
                                                const TransientRequest& r) {
  if (!(r.budget_ms > 0.0) || !std::isfinite(r.budget_ms))
    throw DataError("--budget-ms: expected a positive number of milliseconds");
  if (!(r.preferred_scale > 0.0 && r.preferred_scale <= 1.0))
    throw DataError("--moving-scale: expected a number in (0, 1]");
  if (r.width <= 0 || r.height <= 0) throw DataError("budget: the window has no pixels");
  const double min_scale = std::min(r.min_scale, r.preferred_scale);

  std::vector<render::FrontPoint> usable;
  for (const render::FrontPoint& p : front) {
    if (p.renderer != r.renderer) continue;
    if (r.renderer == "vulkan" && p.device != r.device) continue;
    if (p.max_level > r.still_level) continue;
    usable.push_back(p);
  }
  if (usable.empty()) return std::nullopt;

  const auto at = [&](double scale) {
    return render::choose_for_budget(usable, r.device, scaled(r.width, scale),
                                     scaled(r.height, scale), r.budget_ms);
  };
  // Down from the preferred scale until something fits.
  double scale = r.preferred_scale;
  std::optional<render::BudgetChoice> c = at(scale);
  while (c && !c->fits && scale > min_scale) {
    scale = std::max(min_scale, scale / std::sqrt(2.0));
    c = at(scale);
  }
  if (!c) return std::nullopt;
  TransientChoice out{c->point, scale, c->predicted_ms, c->fits};
  if (!c->fits) return out;
  // Up while the chosen point still fits: spare budget buys resolution.
  const double area = static_cast<double>(c->point.size) * static_cast<double>(c->point.size);
  while (out.scale < 1.0) {
    const double up = std::min(1.0, out.scale * std::sqrt(2.0));
    const double ms =
        c->point.frame_ms * scaled(r.width, up) * static_cast<double>(scaled(r.height, up)) / area;
    if (ms > r.budget_ms) break;
    out.scale = up;
    out.predicted_ms = ms;
  }
  return out;
}

std::string describe(const TransientChoice& c, double budget_ms) {
  char spc[64] = "";
  if (c.point.renderer == "vulkan")
    std::snprintf(spc, sizeof spc, "%g samples per cell, ", c.point.samples_per_cell);
  char text[320];
  std::snprintf(
      text, sizeof text,
      "budget %.0f ms while moving: level %d, %.0f %% resolution, %s%s sampling; predicted "
      "%.0f ms, RMSE %.2g against the full-hierarchy image%s",
      budget_ms, c.point.max_level, c.scale * 100.0, spc, c.point.sampling.c_str(), c.predicted_ms,
      c.point.rmse_vs_full,
      c.fits ? ""
             : " (nothing fits the budget: the fastest measured setting at the smallest scale)");
  return text;
}

} // namespace amrvr::view
