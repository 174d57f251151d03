#pragma once
// Procedural fields the presets sample at cell centres. Each is a plain function of position
// whose parameters are drawn from a seed, so a hierarchy is reproducible from (preset, seed).
#include "amr/hierarchy.hpp"

#include <cstdint>
#include <vector>

namespace amrvr::gen {

// Smooth value noise in [-1, 1]: hashed lattice values (lattice spacing 1/frequency) blended
// with smoothstep weights. Integer hashing only, so identical everywhere.
[[nodiscard]] double value_noise(const amr::Vec3d& p, double frequency, std::uint64_t seed);

// A shock–bubble interaction after the shock has passed (the paper's Argon Bubble): a planar
// shock at z = z_shock moving towards +z (denser gas behind it) and the bubble rolled up into a
// ring vortex, a torus of dense gas with a sharp but smooth interface, plus mild noise.
struct ShockBubble {
  double z_shock = 1.75;
  double shock_width = 0.01; // a captured shock spans a few finest cells
  double rho_ahead = 1.0;
  double rho_behind = 1.6;
  amr::Vec3d ring_center{0.5, 0.5, 1.0};
  double ring_radius = 0.25; // torus major radius
  double tube_radius = 0.09; // torus minor radius (dense-gas interface)
  double interface_width = 0.004;
  double rho_ring = 2.6;     // density excess of the rolled-up argon
  double core_radius = 0.03; // vortex core (vorticity Gaussian)
  double circulation = 1.0;
  double noise_amplitude = 0.01;
  double noise_frequency = 12.0;
  std::uint64_t noise_seed = 1;

  [[nodiscard]] static ShockBubble from_seed(std::uint64_t seed);
  // Distance from p to the torus's core circle.
  [[nodiscard]] double ring_distance(const amr::Vec3d& p) const;
  [[nodiscard]] double density(const amr::Vec3d& p) const;
  [[nodiscard]] double vorticity(const amr::Vec3d& p) const;
};

// Dense, centrally peaked clumps (the paper's X-Ray Cluster): density
// background + sum_i amplitude_i / (1 + (r_i / core_i)^2)^(3/2), so rho ~ r^-3 outside the cores.
struct PeakSet {
  struct Peak {
    amr::Vec3d center;
    double amplitude = 1.0;
    double core = 0.01;
  };
  std::vector<Peak> peaks;
  double background = 1.0;
  [[nodiscard]] double density(const amr::Vec3d& p) const;
};

} // namespace amrvr::gen
