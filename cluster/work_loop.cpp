#include "cluster/work_loop.hpp"

#include <algorithm>
#include <deque>
#include <future>
#include <map>
#include <optional>
#include <set>

namespace amrvr::cluster {

std::vector<std::pair<std::size_t, std::size_t>> split_evenly(std::size_t count,
                                                              std::size_t parts) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (std::size_t i = 0; i < parts; ++i)
    out.emplace_back(count * i / parts, count * (i + 1) / parts);
  return out;
}

void serve(NodeConnection& node, PartialRenderer& renderer, const std::atomic<bool>& stop,
           PixelFormat wire, std::chrono::milliseconds poll_interval) {
  // Rendering runs on a worker thread while this loop keeps polling: a frame that takes longer
  // than the heartbeat expiry must not get the node declared dead. WORK arriving meanwhile
  // queues; the renderer is never called concurrently.
  std::deque<Work> queue;
  std::optional<Work> current;
  std::future<PartialImage> rendering;
  while (!stop) {
    // While a frame renders, poll briefly so its result goes out as soon as it is ready.
    if (const auto m = node.poll(current ? std::chrono::milliseconds{2} : poll_interval))
      if (const auto* work = std::get_if<Work>(&*m)) queue.push_back(*work);
    if (current && rendering.wait_for(std::chrono::seconds{0}) == std::future_status::ready) {
      try {
        node.send(to_result(current->frame_id, current->part, rendering.get(), wire));
      } catch (const std::exception& e) {
        // Only main() and this loop catch: the coordinator learns why and reassigns the part.
        node.send(Error{ErrorCode::Internal, current->frame_id, e.what()});
      }
      current.reset();
    }
    if (!current && !queue.empty()) {
      current = std::move(queue.front());
      queue.pop_front();
      rendering = std::async(std::launch::async, [&renderer, w = &*current] {
        return renderer.render(w->patches, w->settings);
      });
    }
  }
  if (rendering.valid()) rendering.wait(); // the renderer outlives no call into it
}

void WorkLoop::idle(std::chrono::milliseconds duration) {
  const auto end = Clock::now() + duration;
  for (auto now = Clock::now(); now < end; now = Clock::now())
    (void)coordinator_.poll(std::chrono::duration_cast<std::chrono::milliseconds>(end - now));
}

FrameOutcome WorkLoop::render_frame(const FrameRequest& request,
                                    std::chrono::milliseconds deadline) {
  const auto start = Clock::now();
  const auto end = start + deadline;
  FrameOutcome out;
  const std::vector<NodeId> nodes = coordinator_.live_nodes();
  out.nodes_used = nodes.size();
  if (request.patches.empty() && request.parts.empty()) {
    out.complete = true;
    return out;
  }
  if (nodes.empty()) {
    out.missing.emplace_back("no live nodes");
    return out;
  }
  std::map<NodeId, std::string> names;
  for (const auto& id : nodes)
    names[id] = coordinator_.find(id)->hello.name;

  struct Part {
    std::size_t begin = 0, end = 0;
    std::optional<NodeId> owner;
    std::set<NodeId> failed_on;
    std::string last_error;
    bool done = false;
  };
  // Explicit parts are laid end to end in one list so that a part is always a range of it.
  std::vector<std::uint32_t> flat;
  std::vector<std::pair<std::size_t, std::size_t>> ranges;
  if (!request.parts.empty()) {
    AMRVR_ASSERT_MSG(request.parts.size() <= nodes.size(), "more parts than live nodes");
    for (const auto& part : request.parts) {
      AMRVR_ASSERT_MSG(!part.empty(), "an explicit part without patches");
      ranges.emplace_back(flat.size(), flat.size() + part.size());
      flat.insert(flat.end(), part.begin(), part.end());
    }
  } else {
    flat = request.patches;
    ranges = split_evenly(flat.size(), std::min(nodes.size(), flat.size()));
  }
  const std::size_t n_parts = ranges.size();
  out.parts = n_parts;
  out.partials.resize(n_parts);
  out.part_seconds.assign(n_parts, 0.0);
  out.part_bytes.assign(n_parts, 0);
  std::vector<Part> parts;
  for (const auto& [b, e] : ranges) {
    Part p;
    p.begin = b;
    p.end = e;
    parts.push_back(std::move(p));
  }

  const auto assign = [&](std::size_t i, const NodeId& node) {
    parts[i].owner = node;
    Work w;
    w.frame_id = request.frame_id;
    w.part = static_cast<std::uint32_t>(i);
    w.patches.assign(flat.begin() + static_cast<std::ptrdiff_t>(parts[i].begin),
                     flat.begin() + static_cast<std::ptrdiff_t>(parts[i].end));
    w.settings = request.settings;
    coordinator_.send(node, w);
  };
  // The least loaded live node that has not failed part i; nodes that joined during the frame
  // count too (a part orphaned by a death is better done by a newcomer than not at all).
  const auto pick = [&](std::size_t i) -> std::optional<NodeId> {
    std::optional<NodeId> best;
    std::size_t best_load = 0;
    for (const auto& id : coordinator_.live_nodes()) {
      if (parts[i].failed_on.count(id) != 0) continue;
      if (names.count(id) == 0) names[id] = coordinator_.find(id)->hello.name;
      const auto load = static_cast<std::size_t>(std::count_if(
          parts.begin(), parts.end(), [&](const Part& p) { return !p.done && p.owner == id; }));
      if (!best || load < best_load) {
        best = id;
        best_load = load;
      }
    }
    return best;
  };
  const auto take_from = [&](const NodeId& node, bool failed, const std::string& why) {
    for (std::size_t i = 0; i < parts.size(); ++i) {
      if (parts[i].done || parts[i].owner != node) continue;
      parts[i].owner.reset();
      if (failed) {
        parts[i].failed_on.insert(node);
        parts[i].last_error = why;
      }
      if (const auto next = pick(i)) {
        assign(i, *next);
        ++out.reassigned;
      }
    }
  };

  for (std::size_t i = 0; i < n_parts; ++i)
    assign(i, nodes[i]);
  std::size_t remaining = n_parts;
  for (auto now = Clock::now(); remaining > 0 && now < end; now = Clock::now()) {
    if (cancel_ != nullptr && *cancel_) break;
    // Bounded waits so that `cancel` is seen even while nothing arrives.
    const auto wait = std::min(std::chrono::duration_cast<std::chrono::milliseconds>(end - now),
                               std::chrono::milliseconds{100});
    for (auto& e : coordinator_.poll(wait)) {
      switch (e.kind) {
      case CoordinatorEvent::Kind::Died:
      case CoordinatorEvent::Kind::Left:
        take_from(e.node, false, {});
        break;
      case CoordinatorEvent::Kind::Received:
        if (const auto* r = std::get_if<Result>(&*e.message)) {
          if (r->frame_id != request.frame_id || r->part >= n_parts || parts[r->part].done ||
              parts[r->part].owner != e.node) {
            ++out.stale_dropped;
            break;
          }
          try {
            out.partials[r->part] = from_result(*r);
          } catch (const ProtocolError& err) {
            take_from(e.node, true, err.what());
            break;
          }
          out.part_seconds[r->part] = std::chrono::duration<double>(Clock::now() - start).count();
          out.part_bytes[r->part] = r->pixels.size();
          parts[r->part].done = true;
          --remaining;
        } else if (const auto* err = std::get_if<Error>(&*e.message);
                   err != nullptr && err->frame_id == request.frame_id) {
          take_from(e.node, true, err->message);
        }
        break;
      case CoordinatorEvent::Kind::Joined: // takes work from the next frame, or orphaned parts
        for (std::size_t i = 0; i < parts.size(); ++i)
          if (!parts[i].done && !parts[i].owner && parts[i].failed_on.count(e.node) == 0) {
            assign(i, e.node);
            ++out.reassigned;
          }
        break;
      case CoordinatorEvent::Kind::Rejected: // answered by the transport already
        break;
      }
    }
    // Nobody left to ask for any missing part: waiting for the deadline would change nothing.
    if (std::none_of(parts.begin(), parts.end(),
                     [](const Part& p) { return !p.done && p.owner.has_value(); }))
      break;
  }
  out.complete = remaining == 0;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (parts[i].done) continue;
    const std::string part = "part " + std::to_string(i);
    if (parts[i].owner) {
      const auto it = names.find(*parts[i].owner);
      out.missing.push_back("node " +
                            (it != names.end() ? it->second : printable(*parts[i].owner)) + " (" +
                            part + ")");
    } else if (!parts[i].failed_on.empty()) {
      out.missing.push_back(part + " (failed on every node: " + parts[i].last_error + ")");
    } else {
      out.missing.push_back(part + " (no live node)");
    }
  }
  return out;
}

} // namespace amrvr::cluster
