#pragma once
// The viewer's window title as text, built from the values it shows, so its wording is tested
// without a window: the data set, then the last presented frame (time, level, resolution, patches,
// resident GPU memory, mode, sampling and the frame source's status), or "structure only" before
// the first frame, then the loading progress while levels stream in.
#include "render/frame.hpp"

#include <cstdint>
#include <optional>
#include <string>

namespace amrvr::view {

// The last presented frame, as the title shows it.
struct TitleFrame {
  double seconds = 0.0; // render and present time
  int level = 0;        // the frame's max level
  int finest_level = 0; // the data set's
  bool full_quality = false;
  double scale = 1.0; // fraction of the window resolution
  int window_width = 0, window_height = 0;
  int patches = 0;
  std::uint64_t resident_bytes = 0;
  render::RenderMode mode = render::RenderMode::Dvr;
  render::Sampling sampling = render::Sampling::Nearest;
  std::string source_status; // view::FrameSource::status()
};

// "amrvr view: NAME | 12 ms | level 1 of 2 | 50% of 800x600 | 40 patches | 3 MiB resident |
// dvr nearest rgba16f", "amrvr view: NAME | structure only" without a frame; " | LOADING" is
// appended where `loading` is not empty.
[[nodiscard]] std::string window_title(const std::string& dataset,
                                       const std::optional<TitleFrame>& last_frame,
                                       const std::string& loading);

} // namespace amrvr::view
