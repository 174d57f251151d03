// The slicer's dvr opacity, in one file so that slice.frag and the test shader
// opacity_check.comp run the same function; engine/render/opacity.hpp transcribes it for the CPU
// (slice_dvr_opacity_f32) and tests/gpu/test_opacity_mirror.cpp compares the two.
#ifndef AMRVR_SHADERS_OPACITY_GLSL
#define AMRVR_SHADERS_OPACITY_GLSL

// log1p and expm1 accurate near 0 (GLSL has neither). Not Goldberg's log(u)·x/(u−1): Vulkan
// only bounds log's ABSOLUTE error (2^-21) on [0.5, 2], so log(u) for u near 1 may be wrong in
// every digit (an opacity of 1e-6 came out 40% off on lavapipe). Small arguments take a Taylor
// series (relative error below 1e-8 for |x| < 1/16); larger ones log and exp directly, whose
// results are then large enough for their error bounds.
float log1p_(float x) {
  if (abs(x) < 0.0625) {
    return x * (1.0 + x * (-1.0 / 2.0 + x * (1.0 / 3.0 + x * (-1.0 / 4.0 + x * (1.0 / 5.0 + x * (-1.0 / 6.0 + x / 7.0))))));
  }
  return log(1.0 + x);
}
float expm1_(float x) {
  if (abs(x) < 0.0625) {
    return x * (1.0 + x * (1.0 / 2.0 + x * (1.0 / 6.0 + x * (1.0 / 24.0 + x * (1.0 / 120.0 + x / 720.0)))));
  }
  return exp(x) - 1.0;
}

// Opacity of a segment of length s for a transfer-function opacity alpha per reference length
// ref: 1 - (1 - alpha)^(s / ref), written so that tiny alphas and tiny segments keep their
// digits. alpha >= 1 is opaque wherever the segment has length.
float slice_dvr_opacity(float alpha, float s, float ref) {
  return alpha >= 1.0 ? (s > 0.0 ? 1.0 : 0.0) : -expm1_(s * log1p_(-alpha) / ref);
}

#endif
