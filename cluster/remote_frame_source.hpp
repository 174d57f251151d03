#pragma once
// The viewer's frames from a coordinator (`view --remote`, view/frame_source.hpp): each frame's
// scene goes to `coordinator --serve`, JPEG while moving, PNG at rest, and the frame comes back
// for display. One request is in flight; cameras that changed meanwhile are never sent.
#include "cluster/remote_client.hpp"
#include "view/frame_source.hpp"

#include <functional>
#include <memory>
#include <string>

namespace amrvr::cluster {

class RemoteFrameSource final : public view::FrameSource {
public:
  // `while_waiting` runs between polls while a frame is awaited (the window stays responsive);
  // it may throw to give the frame up.
  RemoteFrameSource(const std::string& endpoint, const RemoteClientOptions& options,
                    std::function<void()> while_waiting);
  [[nodiscard]] view::SourceFrame render(const view::FrameInput& in) override;
  [[nodiscard]] std::string name() const override { return "remote"; }
  // "remote | JPEG 12 KiB, render 30 ms, round trip 41 ms".
  [[nodiscard]] std::string status() const override;
  // "12 requests sent to tcp://…, 3 superseded before sending".
  [[nodiscard]] std::string summary() const;

private:
  RemoteClient client_;
  std::function<void()> while_waiting_;
  RemoteFrame last_; // without its pixels
};

} // namespace amrvr::cluster
