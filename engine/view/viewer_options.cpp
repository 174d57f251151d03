#include "view/viewer_options.hpp"

#include "core/error.hpp"
#include "render/frame.hpp"

#include <cmath>
#include <sstream>

namespace amrvr::view {

namespace {

std::string viewer_number_text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

} // namespace

void check_viewer_options(const ViewerOptions& o, const render::Scene& scene) {
  if (o.frames < 0)
    throw DataError("--frames: expected a number >= 0, got " + std::to_string(o.frames));
  if (o.load_delay_ms < 0)
    throw DataError("--load-delay-ms: expected a number >= 0, got " +
                    std::to_string(o.load_delay_ms));
  if (!o.screenshot.empty() && o.frames == 0 && o.camera_path.empty() && o.input_script.empty())
    throw DataError("--screenshot needs a scripted run that ends by itself: add --frames N or "
                    "--camera-path FILE");
  render::check_lod_pixels(o.moving_lod, "--moving-lod");
  if (o.jpeg_quality < 0 || o.jpeg_quality > 100)
    throw DataError("--jpeg-quality: expected 1..100 (0: the server's), got " +
                    std::to_string(o.jpeg_quality));
  // At most a day: the timeout becomes a count of milliseconds.
  if (!(o.remote_timeout_s > 0.0 && o.remote_timeout_s <= 86400.0))
    throw DataError("--remote-timeout: expected seconds in (0, 86400], got " +
                    viewer_number_text(o.remote_timeout_s));
  if (o.remote.empty()) return;
  if (scene.renderer.name != render::RendererKind::Vulkan)
    throw DataError("view --remote: the coordinator renders with its Vulkan nodes; --renderer "
                    "cpu is local only");
  if (scene.tf && !scene.tf->file.empty())
    throw DataError("view --remote: transfer-function files stay local; use a TF preset (--tf "
                    "NAME) or a scene with inline \"points\"");
}

RefinementSettings refinement_settings(const ViewerOptions& o, int still_level) {
  RefinementSettings rs;
  rs.still_level = still_level;
  rs.transient_level = o.transient_level;
  rs.moving_scale = o.moving_scale;
  rs.rest_seconds = o.rest_ms / 1000.0;
  rs.intermediate_stage = o.intermediate;
  return rs;
}

} // namespace amrvr::view
