#pragma once
// Pre-integrated transfer functions (Engel, Kraus and Ertl 2001) for segments whose field varies
// linearly from a front value to a back value: what the slicer's `--segments preintegrated`
// integrates. Instead of Engel's 2D table over (front, back) at one segment length, two 1D tables
// of running integrals over the TF's coordinate u serve every segment length (the slicer's
// segments have many): a segment from u_f to u_b of length s takes the TF's averages over
// [u_f, u_b], F(u_b) - F(u_f) over u_b - u_f, for
//   extinction:  σ̄ = λ̄ / ref with λ = -ln(1 - α), and the colour K̄ / λ̄ with K = rgb·λ, so that
//                the segment's opacity is 1 - exp(-σ̄ s) exactly and its colour the
//                extinction-weighted mean (attenuation inside the segment is not modelled: its
//                error is of second order in the segment's opacity);
//   emission:    the mean of rgb·α and of α, times s / ref.
// A narrow peak of the TF between two samples, which point sampling misses or hits by chance
// (slicing rings), is then counted by the part of it that the segment's values cross.
//
// Tables: entry i sits at u_i = (i + 0.5) / N like the TF's own (transfer_function.hpp), holding
// the integral from u_0 to u_i with the integrand taken as linear between entries (the trapezoid
// sum: exact for α, of second order in the entry spacing for λ(α) and rgb·α), computed in double
// and stored as float; between entries F is the matching quadratic, beyond the ends it grows with
// the end entry's integrand (the lookup is constant there). Segments whose ends lie less than one
// entry
// apart in u use the TF at their midpoint instead: the tables' float differences lose digits
// there, and the piecewise-linear TF is nearly linear over one entry.
#include "render/transfer_function.hpp"

#include <vector>

namespace amrvr::render {

// The largest α the extinction table takes: λ = -ln(1 - α) is infinite at α = 1.
inline constexpr double kPreintegrationMaxAlpha = 1.0 - 1.0 / (1 << 20);

struct PreintegrationTables {
  std::vector<Rgba> extinction; // running ∫ {r·λ, g·λ, b·λ, λ} du
  std::vector<Rgba> emission;   // running ∫ {r·α, g·α, b·α, α} du
};

[[nodiscard]] PreintegrationTables preintegrate(const TransferFunction& tf);

// One segment of length s whose value goes linearly from `front` to `back`, as the slicer adds
// it: dvr {premultiplied rgb, opacity}, emission {Σ rgb·α·s/ref, Σ α·s/ref}. The reference the
// shader is tested against; the exact CPU renderer integrates by sub-steps instead.
[[nodiscard]] Rgba preintegrated_dvr(const TransferFunction& tf, const PreintegrationTables& t,
                                     double front, double back, double s, double reference_length);
[[nodiscard]] Rgba preintegrated_emission(const TransferFunction& tf, const PreintegrationTables& t,
                                          double front, double back, double s,
                                          double reference_length);

} // namespace amrvr::render
