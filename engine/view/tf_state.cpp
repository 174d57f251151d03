// The viewer's transfer-function state (see tf_state.hpp).
#include "view/tf_state.hpp"

#include <algorithm>
#include <cstdio>

namespace amrvr::view {

TfState::TfState(const std::optional<render::TransferFunction>& resolved,
                 const std::optional<render::TfSpec>& spec, amr::FieldRange field)
    : tf_(resolved) {
  if (!resolved) {
    lo_ = field.min;
    hi_ = field.max;
    return;
  }
  lo_ = resolved->vmin();
  hi_ = resolved->vmax();
  scale_ = resolved->scale();
  const auto& names = render::TransferFunction::preset_names();
  const auto it = std::find_if(names.begin(), names.end(), [&](const std::string& n) {
    return "preset " + n == resolved->name();
  });
  // A preset, or the default a dvr frame gets (viridis, opacity 0.2): keys can rescale it and a
  // scene names it with its range, so `render --scene` gets exactly this table.
  if (it != names.end() && (!spec || !spec->preset.empty())) {
    preset_ = static_cast<int>(it - names.begin());
    opacity_ = spec ? spec->opacity : 0.2;
  }
}

void TfState::cycle_preset(int step) {
  const int n = static_cast<int>(render::TransferFunction::preset_names().size());
  preset_ = (((preset_ + step) % n) + n) % n;
  tf_ = dvr_tf();
}

bool TfState::scale_opacity(double factor) {
  if (preset_ < 0 && tf_) return false;
  opacity_ = std::clamp(opacity_ * factor, 1e-4, 1.0);
  preset_ = std::max(preset_, 0);
  tf_ = dvr_tf();
  return true;
}

render::TransferFunction TfState::dvr_tf() const {
  const auto& names = render::TransferFunction::preset_names();
  return render::TransferFunction::preset(
      names[static_cast<std::size_t>(std::max(preset_, 0)) % names.size()], lo_, hi_, scale_,
      opacity_);
}

std::optional<render::TfSpec> TfState::spec() const {
  if (preset_ < 0) return std::nullopt;
  render::TfSpec s;
  s.preset = render::TransferFunction::preset_names()[static_cast<std::size_t>(preset_)];
  s.range = std::array<double, 2>{lo_, hi_};
  s.scale = scale_;
  s.opacity = opacity_;
  return s;
}

std::string TfState::describe() const {
  const auto& names = render::TransferFunction::preset_names();
  char buf[160];
  std::snprintf(buf, sizeof buf, "transfer function: %s, opacity %.3g",
                preset_ < 0 ? (tf_ ? tf_->name().c_str() : "none (raw field)")
                            : names[static_cast<std::size_t>(preset_)].c_str(),
                opacity_);
  return buf;
}

} // namespace amrvr::view
