#pragma once
// The viewer's transfer function as its keys change it (view without a window, so it is tested
// here): a preset that T / shift+T cycle through, its range and scale, and an opacity that [ and ]
// scale; or the scene's own table (a TF file or inline points), which only a preset key replaces.
// A dvr frame always has a TF: without one it gets the current preset.
#include "amr/hierarchy.hpp"
#include "render/scene.hpp"
#include "render/transfer_function.hpp"

#include <optional>
#include <string>

namespace amrvr::view {

class TfState {
public:
  // `resolved`: the frame's TF as resolve() built it (none: emission or mip of the raw field);
  // `spec`: how the scene named it (none: the mode's default); `field`: the field's range, for
  // presets where the frame has no TF.
  TfState(const std::optional<render::TransferFunction>& resolved,
          const std::optional<render::TfSpec>& spec, amr::FieldRange field);

  // T (+1) and shift+T (-1): the next preset, wrapping; from the scene's own table, the first.
  void cycle_preset(int step);
  // ] (factor > 1) and [ (< 1), clamped to [1e-4, 1]; false (nothing changes) where the TF is the
  // scene's own table, whose opacities are its points'.
  bool scale_opacity(double factor);

  // What frames use; none: the raw field (until a preset key).
  [[nodiscard]] const std::optional<render::TransferFunction>& tf() const { return tf_; }
  // The TF a dvr frame gets where tf() is none.
  [[nodiscard]] render::TransferFunction dvr_tf() const;
  // How a scene names it (`C`, --remote): the preset with its range, scale and opacity; none where
  // it is the scene's own table (kept as the scene says).
  [[nodiscard]] std::optional<render::TfSpec> spec() const;
  // "transfer function: viridis, opacity 0.2".
  [[nodiscard]] std::string describe() const;

  [[nodiscard]] int preset() const {
    return preset_;
  } // index into preset_names(); -1: the scene's own
  [[nodiscard]] double opacity() const { return opacity_; }

private:
  std::optional<render::TransferFunction> tf_;
  double lo_ = 0.0, hi_ = 1.0;
  render::TfScale scale_ = render::TfScale::Linear;
  double opacity_ = 0.2;
  int preset_ = -1;
};

} // namespace amrvr::view
