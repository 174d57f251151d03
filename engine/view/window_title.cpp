#include "view/window_title.hpp"

#include <cmath>
#include <cstdio>

namespace amrvr::view {

std::string window_title(const std::string& dataset, const std::optional<TitleFrame>& last_frame,
                         const std::string& loading) {
  std::string title;
  if (!last_frame) {
    title = "amrvr view: " + dataset + " | structure only";
  } else {
    const TitleFrame& f = *last_frame;
    const auto format = [&](char* out, std::size_t size) {
      return std::snprintf(
          out, size,
          "amrvr view: %s | %.0f ms | level %d of %d%s | %d%% of %dx%d | %d patches | %.0f MiB "
          "resident | %s %s %s",
          dataset.c_str(), f.seconds * 1000.0, f.level, f.finest_level,
          f.full_quality ? " (full)" : "", static_cast<int>(std::lround(f.scale * 100)),
          f.window_width, f.window_height, f.patches,
          static_cast<double>(f.resident_bytes) / 1048576.0, render::to_string(f.mode),
          render::to_string(f.sampling), f.source_status.c_str());
    };
    // Sized first, so a long data set name or status is never cut off.
    title.resize(static_cast<std::size_t>(format(nullptr, 0)) + 1);
    format(title.data(), title.size());
    title.pop_back();
  }
  if (!loading.empty()) title += " | " + loading;
  return title;
}

} // namespace amrvr::view
