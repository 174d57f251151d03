#include "render/preintegration.hpp"

#include <algorithm>
#include <cmath>

namespace amrvr::render {
namespace {

Rgba extinction_integrand(const Rgba& c) {
  const double l = -std::log1p(-std::min(c[3], kPreintegrationMaxAlpha));
  return {c[0] * l, c[1] * l, c[2] * l, l};
}

Rgba emission_integrand(const Rgba& c) {
  return {c[0] * c[3], c[1] * c[3], c[2] * c[3], c[3]};
}

// The model both tables and their readers share: the integrand linear in u between two entries
// (exact for α itself; for λ(α) and rgb·α of second order in the entry spacing), so F is the
// trapezoid sum at the entries and quadratic between them, and continuous everywhere.
template <class Integrand>
std::vector<Rgba> running_integral(const std::vector<Rgba>& table, Integrand f) {
  const double h = 1.0 / static_cast<double>(table.size());
  std::vector<Rgba> out(table.size(), Rgba{});
  for (std::size_t i = 0; i + 1 < table.size(); ++i) {
    const Rgba a = f(table[i]), b = f(table[i + 1]);
    for (int c = 0; c < 4; ++c)
      out[i + 1][c] = out[i][c] + 0.5 * h * (a[c] + b[c]);
  }
  return out;
}

// F(u) as the shader reads it: between entries i and i + 1 at w = x - i,
// F_i + (w·f_i + w²/2·(f_{i+1} - f_i)) / N; beyond the ends the end's integrand times the
// distance (the lookup is constant there).
template <class Integrand>
Rgba running_at(const std::vector<Rgba>& F, const std::vector<Rgba>& table, Integrand f, double u) {
  const auto n = static_cast<double>(F.size());
  const double x = std::clamp(u * n - 0.5, -1e30, 1e30);
  Rgba r{};
  if (!(x > 0.0)) {
    const Rgba e = f(table.front());
    for (int c = 0; c < 4; ++c)
      r[c] = F.front()[c] + x / n * e[c];
    return r;
  }
  if (!(x < n - 1)) {
    const Rgba e = f(table.back());
    for (int c = 0; c < 4; ++c)
      r[c] = F.back()[c] + (x - (n - 1)) / n * e[c];
    return r;
  }
  const double fl = std::floor(x);
  const auto i = static_cast<std::size_t>(fl);
  const double w = x - fl;
  const Rgba a = f(table[i]), b = f(table[i + 1]);
  for (int c = 0; c < 4; ++c)
    r[c] = F[i][c] + (w * a[c] + 0.5 * w * w * (b[c] - a[c])) / n;
  return r;
}

// The TF's mean integrand over the segment's coordinates, or nothing (midpoint case) when its
// ends lie less than one entry apart.
template <class Integrand>
bool mean_over(const TransferFunction& tf, const std::vector<Rgba>& F, Integrand f, double front,
               double back, Rgba& mean) {
  const double uf = tf.coordinate(front), ub = tf.coordinate(back);
  const auto n = static_cast<double>(F.size());
  if (!(std::abs(ub - uf) * n >= 1.0)) return false;
  const Rgba a = running_at(F, tf.table(), f, uf);
  const Rgba b = running_at(F, tf.table(), f, ub);
  const double du = std::clamp(ub * n - 0.5, -1e30, 1e30) - std::clamp(uf * n - 0.5, -1e30, 1e30);
  for (int c = 0; c < 4; ++c)
    mean[c] = (b[c] - a[c]) * n / du;
  return true;
}

} // namespace

PreintegrationTables preintegrate(const TransferFunction& tf) {
  return {running_integral(tf.table(), extinction_integrand),
          running_integral(tf.table(), emission_integrand)};
}

Rgba preintegrated_dvr(const TransferFunction& tf, const PreintegrationTables& t, double front,
                       double back, double s, double reference_length) {
  if (!std::isfinite(front) || !std::isfinite(back) || !(s > 0.0)) return Rgba{};
  Rgba m{};
  if (!mean_over(tf, t.extinction, extinction_integrand, front, back, m)) {
    const Rgba c = tf.lookup(0.5 * (front + back));
    const double a = segment_opacity(c[3], s, reference_length);
    return {c[0] * a, c[1] * a, c[2] * a, a};
  }
  const double a = -std::expm1(-m[3] * s / reference_length);
  const double k = m[3] > 0.0 ? a / m[3] : 0.0;
  return {m[0] * k, m[1] * k, m[2] * k, a};
}

Rgba preintegrated_emission(const TransferFunction& tf, const PreintegrationTables& t, double front,
                            double back, double s, double reference_length) {
  if (!std::isfinite(front) || !std::isfinite(back) || !(s > 0.0)) return Rgba{};
  Rgba m{};
  if (!mean_over(tf, t.emission, emission_integrand, front, back, m))
    m = emission_integrand(tf.lookup(0.5 * (front + back)));
  const double k = s / reference_length;
  return {m[0] * k, m[1] * k, m[2] * k, m[3] * k};
}

} // namespace amrvr::render
