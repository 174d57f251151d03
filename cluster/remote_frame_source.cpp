// Remote frames for the viewer (see remote_frame_source.hpp).
#include "cluster/remote_frame_source.hpp"

#include <chrono>
#include <cstdio>
#include <stdexcept>

namespace amrvr::cluster {

RemoteFrameSource::RemoteFrameSource(const std::string& endpoint,
                                     const RemoteClientOptions& options,
                                     std::function<void()> while_waiting)
    : client_(endpoint, options), while_waiting_(std::move(while_waiting)) {}

view::SourceFrame RemoteFrameSource::render(const view::FrameInput& in) {
  render::Scene s = in.scene;
  s.grid_overlay = false; // not drawn remotely
  const std::uint64_t id = client_.request(s, in.moving);
  const int w = in.frame.desc.width, h = in.frame.desc.height;
  for (;;) {
    auto fr = client_.poll(std::chrono::milliseconds(50));
    if (!fr || fr->request_id < id) {
      if (while_waiting_) while_waiting_();
      continue;
    }
    if (fr->width != w || fr->height != h)
      throw std::runtime_error("--remote " + client_.endpoint() + ": frame of " +
                               std::to_string(fr->width) + "x" + std::to_string(fr->height) +
                               " for a request of " + std::to_string(w) + "x" + std::to_string(h));
    // The frame arrives for display; the image is the same pixels, opaque.
    view::SourceFrame f;
    f.image.width = fr->width;
    f.image.height = fr->height;
    f.image.rgba.resize(fr->rgba.size());
    for (std::size_t i = 0; i < fr->rgba.size(); ++i)
      f.image.rgba[i] = fr->rgba[i] / 255.0;
    f.display = std::move(fr->rgba);
    last_ = *fr;
    last_.rgba.clear();
    return f;
  }
}

std::string RemoteFrameSource::status() const {
  char s[160];
  std::snprintf(s, sizeof s, "remote | %s %zu KiB, render %.0f ms, round trip %.0f ms",
                last_.encoding == remote::Encoding::Jpeg ? "JPEG" : "PNG",
                last_.encoded_bytes / 1024, last_.render_seconds * 1000.0,
                last_.round_trip_seconds * 1000.0);
  return s;
}

std::string RemoteFrameSource::summary() const {
  return std::to_string(client_.requests_sent()) + " requests sent to " + client_.endpoint() +
         ", " + std::to_string(client_.requests_superseded()) + " superseded before sending";
}

} // namespace amrvr::cluster
