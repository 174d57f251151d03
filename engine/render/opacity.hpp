#pragma once
// Numerically stable opacity arithmetic (issue 7, docs/numerics.md), shared by the CPU renderer,
// the benchmarks and the tests that check the GPU's float32/float16 arithmetic against it.
//
// Opacity correction. A transfer-function opacity α is defined for a path of `reference_length`;
// a segment of length s has α' = 1 - (1 - α)^e with e = s / ref. The naive pow form loses
// everything where it matters: for α = 1e-7, 1 - α rounds (in float32 to 1 - 1.19e-7, a 19 %
// error in α; in double to 8 significant digits) and for e = 2^-20 the result 1 - pow(..) is a
// difference of two numbers within 1e-13 of 1. With log1p and expm1,
//     α' = -expm1(e · log1p(-α)),
// every step is relative-accurate: log1p(-α) has relative error ~1 ulp for any α in (0, 1),
// the product adds 1 ulp, and expm1 of a small or large argument is again ~1 ulp, so α' is
// accurate to a few ulps for all e in [2^-30, 2^30] and α in [1e-300, 1 - 1e-16]. (What is left
// is the rounding of α itself near 1: 1 - α in double is exact only to 1e-16 absolute.)
//
// float16 accumulation. A rgba16f target blends back to front, A ← h(a + (1 - a)·A) with h the
// rounding to binary16 (11 significant bits). Once a·(1 - A) is below half an ulp of A the sum
// rounds back to A and the pixel stops growing however many slices follow: the target
// "stagnates". With many thin slices (fine AMR levels, high samples per cell) this happens long
// before the true opacity is reached: slices of a = 1e-4 stall near A = 0.2 (round to nearest)
// or 0.1 (round toward zero, lavapipe). The predictor below
// simulates exactly that rounding for the runs of slices a ray meets (per level: slice opacity and
// count) and reports the deficit, so a renderer can switch that frame to rgba32f (or group slices)
// before drawing it.
#include "core/half.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>

namespace amrvr::render {

// α' = 1 - (1 - α)^e for e = s / ref >= 0, as -expm1(e · log1p(-α)). 0 for e <= 0 or α <= 0,
// 1 for α >= 1 and e > 0. NaN α gives 0 (transparent, as for NaN cells).
[[nodiscard]] inline double corrected_opacity(double alpha, double e) {
  if (!(e > 0.0) || !(alpha > 0.0)) return 0.0;
  if (alpha >= 1.0) return 1.0;
  return -std::expm1(e * std::log1p(-alpha));
}

// Opacity of a segment of length s for opacity α per reference length `ref`.
[[nodiscard]] inline double segment_opacity_stable(double alpha, double s, double ref) {
  return corrected_opacity(alpha, s / ref);
}

// Extinction coefficient σ = -ln(1 - α) / ref (per world unit); +inf for α >= 1.
[[nodiscard]] inline double extinction(double alpha, double ref) {
  if (!(alpha > 0.0)) return 0.0;
  if (alpha >= 1.0) return std::numeric_limits<double>::infinity();
  return -std::log1p(-alpha) / ref;
}

// ---- float32: shaders/include/opacity.glsl transcribed -------------------------------------
// The slicer's dvr opacity in C++ float with the shader's branches and constants, so the CPU can
// reason about (and tests can bound) what the GPU computes; tests/gpu/test_opacity_mirror.cpp
// runs the shader's functions on the device and holds the two to 1 ulp where only the series
// runs (where log or exp run, to what Vulkan allows those). Keep them in step: a change to
// opacity.glsl is a change here. The constants are written as the GLSL writes them
// (glslang folds 1.0 / 3.0 to the nearest float, as C++ folds 1.0F / 3.0F). The transcription
// assumes float arithmetic without contraction into fused multiply-adds (x86-64's baseline has
// none); std::log and std::exp are accurate to about 1 ulp, a GPU's need not be (Vulkan bounds
// them loosely, docs/numerics.md).

// opacity.glsl's log1p_: a Taylor series for |x| < 1/16 (where log(1 + x) would inherit log's
// absolute error bound near 1), log(1 + x) above.
[[nodiscard]] inline float log1p_f32(float x) {
  if (std::abs(x) < 0.0625F) {
    return x * (1.0F +
                x * (-1.0F / 2.0F +
                     x * (1.0F / 3.0F +
                          x * (-1.0F / 4.0F + x * (1.0F / 5.0F + x * (-1.0F / 6.0F + x / 7.0F))))));
  }
  return std::log(1.0F + x);
}
// opacity.glsl's expm1_: the same split.
[[nodiscard]] inline float expm1_f32(float x) {
  if (std::abs(x) < 0.0625F) {
    return x *
           (1.0F + x * (1.0F / 2.0F +
                        x * (1.0F / 6.0F + x * (1.0F / 24.0F + x * (1.0F / 120.0F + x / 720.0F)))));
  }
  return std::exp(x) - 1.0F;
}
// opacity.glsl's slice_dvr_opacity: a segment of length s for opacity α per reference length
// ref, -expm1_(s · log1p_(-α) / ref) evaluated left to right as the shader does (s / ref is not
// formed first).
[[nodiscard]] inline float slice_dvr_opacity_f32(float alpha, float s, float ref) {
  return alpha >= 1.0F ? (s > 0.0F ? 1.0F : 0.0F) : -expm1_f32(s * log1p_f32(-alpha) / ref);
}
// The naive form many slicers use, for comparison: 1 - pow(1 - α, e) in float.
[[nodiscard]] inline float corrected_opacity_naive_f32(float alpha, float e) {
  return 1.0F - std::pow(1.0F - alpha, e);
}

// ---- float16 accumulation ------------------------------------------------------------------

// How a target's float -> binary16 conversion rounds. Vulkan lets an implementation round
// either to nearest even or toward zero; lavapipe (llvmpipe) rounds blended rgba16f results
// toward zero (measured by tests/gpu/test_hard_cases.cpp), which stalls at twice the alpha.
enum class HalfRounding { NearestEven, TowardZero };

// Rounds v in [-65504, 65504] to a binary16 value, through float as the GPU does.
[[nodiscard]] inline double round_to_half(double v, HalfRounding mode = HalfRounding::NearestEven) {
  const auto f = static_cast<float>(v);
  std::uint16_t h = float_to_half(f);
  if (mode == HalfRounding::TowardZero) {
    const float back = half_to_float(h);
    if (std::abs(back) > std::abs(f) && (h & 0x7FFFU) != 0) --h; // one step toward zero (same sign)
  }
  return static_cast<double>(half_to_float(h));
}

// A run of `count` consecutive slices of opacity `alpha` each, in drawing order (back to front).
struct SliceRun {
  double alpha = 0.0;
  std::int64_t count = 0;
};

struct Float16Accumulation {
  double exact_alpha = 0.0;   // 1 - Π (1 - a)^count, in double
  double float16_alpha = 0.0; // what an rgba16f target holds after blending every slice
  double deficit = 0.0;       // exact - float16 (>= 0 when stagnation dominates)
  int stalled_run = -1;       // first run in which the target stopped growing, -1 if none
  double stall_alpha = 0.0;   // the target's alpha when it stalled
};

// Simulates back-to-front premultiplied-over blending of the runs into a float16 alpha channel:
// A ← h(a + (1 - a)·A) per slice, the blend in float and its result rounded to binary16 by
// `mode`. A run stops being simulated slice by slice once A stops changing (it cannot change
// again within the run), so the cost is at most the number of binary16 values in [0, 1] per run,
// whatever the counts.
[[nodiscard]] inline Float16Accumulation
simulate_float16_alpha(std::span<const SliceRun> runs,
                       HalfRounding mode = HalfRounding::NearestEven) {
  Float16Accumulation r;
  double log_transmit = 0.0;
  double a16 = 0.0;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const SliceRun& run = runs[k];
    if (run.count <= 0 || !(run.alpha > 0.0)) continue;
    const double a = std::min(run.alpha, 1.0);
    log_transmit += a >= 1.0 ? -std::numeric_limits<double>::infinity()
                             : static_cast<double>(run.count) * std::log1p(-a);
    const double ah = static_cast<double>(static_cast<float>(a));
    for (std::int64_t i = 0; i < run.count; ++i) {
      const double next = round_to_half(ah + (1.0 - ah) * a16, mode);
      if (next == a16) {
        if (r.stalled_run < 0 && a16 < 1.0) {
          r.stalled_run = static_cast<int>(k);
          r.stall_alpha = a16;
        }
        break;
      }
      a16 = next;
    }
  }
  r.exact_alpha = -std::expm1(log_transmit);
  r.float16_alpha = a16;
  r.deficit = r.exact_alpha - a16;
  return r;
}

// The alpha at which slices of opacity `alpha` stop changing an rgba16f target that starts at 0
// (1 if they reach full opacity first).
[[nodiscard]] inline double float16_stall_alpha(double alpha,
                                                HalfRounding mode = HalfRounding::NearestEven) {
  const SliceRun run{alpha, std::int64_t{1} << 40};
  const auto r = simulate_float16_alpha(std::span<const SliceRun>(&run, 1), mode);
  return r.float16_alpha;
}

struct StagnationPrediction {
  bool stagnates = false; // deficit > tolerance: render this frame in rgba32f / group slices
  Float16Accumulation accumulation;
};

// Predicts whether a float16 target stagnates for a ray that meets `runs` (per level: the slice
// opacity of that level and the number of its slices along the ray, back to front), i.e. ends
// more than `tolerance` below the exact opacity. The default rounding is toward zero, the worse of
// the two Vulkan allows (and what lavapipe does), so the prediction holds on any device.
[[nodiscard]] inline StagnationPrediction
predict_float16_stagnation(std::span<const SliceRun> runs, double tolerance = 2e-3,
                           HalfRounding mode = HalfRounding::TowardZero) {
  StagnationPrediction p;
  p.accumulation = simulate_float16_alpha(runs, mode);
  p.stagnates = p.accumulation.deficit > tolerance;
  return p;
}

// ---- value range of reduced-precision volumes ----------------------------------------------

// Cells whose value a float32 or float16 volume cannot hold: finite doubles that become ±Inf
// (|v| beyond the format's largest finite value after rounding) or flush to zero (non-zero but
// below half the smallest subnormal). NaN/Inf inputs are counted separately: renderers treat
// them as transparent anyway.
struct PrecisionClip {
  std::int64_t values = 0;
  std::int64_t overflow = 0;  // finite -> ±Inf
  std::int64_t underflow = 0; // non-zero -> 0
  std::int64_t nonfinite = 0; // NaN or ±Inf already in the data
  [[nodiscard]] double overflow_fraction() const {
    return values > 0 ? static_cast<double>(overflow) / static_cast<double>(values) : 0.0;
  }
  void add(const PrecisionClip& o) {
    values += o.values;
    overflow += o.overflow;
    underflow += o.underflow;
    nonfinite += o.nonfinite;
  }
};

// half = true: binary16 (largest finite 65504, values >= 65520 round to Inf); else binary32.
[[nodiscard]] inline PrecisionClip count_precision_clip(std::span<const double> values, bool half) {
  PrecisionClip c;
  c.values = static_cast<std::int64_t>(values.size());
  for (const double v : values) {
    if (!std::isfinite(v)) {
      ++c.nonfinite;
      continue;
    }
    // Doubles at or beyond FLT_MAX + half an ulp round to Inf; converting them with a cast would
    // be undefined behaviour, so they are counted before any cast.
    if (std::abs(v) >= 0x1.ffffffp127) {
      ++c.overflow;
      continue;
    }
    const float f = static_cast<float>(v);
    const double back =
        half ? static_cast<double>(half_to_float(float_to_half(f))) : static_cast<double>(f);
    if (std::isinf(back))
      ++c.overflow;
    else if (back == 0.0 && v != 0.0)
      ++c.underflow;
  }
  return c;
}

} // namespace amrvr::render
