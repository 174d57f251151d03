#include "gen/fields.hpp"

#include "gen/rng.hpp"

#include <cmath>
#include <numbers>

namespace amrvr::gen {
namespace {

double lattice_value(std::int64_t i, std::int64_t j, std::int64_t k, std::uint64_t seed) {
  std::uint64_t h = mix64(seed);
  h = mix64(h ^ static_cast<std::uint64_t>(i));
  h = mix64(h ^ static_cast<std::uint64_t>(j));
  h = mix64(h ^ static_cast<std::uint64_t>(k));
  return static_cast<double>(h >> 11) * 0x1.0p-52 - 1.0;
}

double smoothstep(double t) {
  return t * t * (3.0 - 2.0 * t);
}

} // namespace

double value_noise(const amr::Vec3d& p, double frequency, std::uint64_t seed) {
  std::int64_t base[3];
  double w[3];
  for (int d = 0; d < 3; ++d) {
    const double x = p[static_cast<std::size_t>(d)] * frequency;
    const double f = std::floor(x);
    base[d] = static_cast<std::int64_t>(f);
    w[d] = smoothstep(x - f);
  }
  double sum = 0.0;
  for (int c = 0; c < 8; ++c) {
    double weight = 1.0;
    std::int64_t idx[3];
    for (int d = 0; d < 3; ++d) {
      const int bit = (c >> d) & 1;
      idx[d] = base[d] + bit;
      weight *= bit ? w[d] : 1.0 - w[d];
    }
    sum += weight * lattice_value(idx[0], idx[1], idx[2], seed);
  }
  return sum;
}

ShockBubble ShockBubble::from_seed(std::uint64_t seed) {
  Rng rng(seed);
  ShockBubble s;
  s.z_shock = rng.uniform(1.70, 1.80);
  s.ring_center = {rng.uniform(0.48, 0.52), rng.uniform(0.48, 0.52), rng.uniform(0.95, 1.05)};
  s.ring_radius = rng.uniform(0.24, 0.26);
  s.tube_radius = rng.uniform(0.085, 0.095);
  s.noise_seed = rng.next();
  return s;
}

double ShockBubble::ring_distance(const amr::Vec3d& p) const {
  const double x = p[0] - ring_center[0], y = p[1] - ring_center[1], z = p[2] - ring_center[2];
  const double rho = std::sqrt(x * x + y * y) - ring_radius;
  return std::sqrt(rho * rho + z * z);
}

double ShockBubble::density(const amr::Vec3d& p) const {
  const double behind = 0.5 * (1.0 - std::tanh((p[2] - z_shock) / shock_width));
  const double gas = rho_ahead + (rho_behind - rho_ahead) * behind;
  const double inside = 0.5 * (1.0 - std::tanh((ring_distance(p) - tube_radius) / interface_width));
  return gas + rho_ring * inside + noise_amplitude * value_noise(p, noise_frequency, noise_seed);
}

double ShockBubble::vorticity(const amr::Vec3d& p) const {
  const double d = ring_distance(p) / core_radius;
  return circulation / (std::numbers::pi * core_radius * core_radius) * std::exp(-d * d);
}

double PeakSet::density(const amr::Vec3d& p) const {
  double rho = background;
  for (const Peak& k : peaks) {
    const double x = p[0] - k.center[0], y = p[1] - k.center[1], z = p[2] - k.center[2];
    const double q = 1.0 + (x * x + y * y + z * z) / (k.core * k.core);
    rho += k.amplitude / (q * std::sqrt(q));
  }
  return rho;
}

} // namespace amrvr::gen
