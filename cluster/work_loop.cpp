#include "cluster/work_loop.hpp"

#include <algorithm>
#include <deque>
#include <future>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>

namespace amrvr::cluster {

std::vector<std::pair<std::size_t, std::size_t>> split_evenly(std::size_t count,
                                                              std::size_t parts) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (std::size_t i = 0; i < parts; ++i)
    out.emplace_back(count * i / parts, count * (i + 1) / parts);
  return out;
}

namespace {

double seconds_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}
std::uint32_t micros(double seconds) {
  return static_cast<std::uint32_t>(std::clamp(seconds * 1e6, 0.0, 4.0e9));
}

// One WORK on the worker thread: render, then the exchange if the WORK has a plan.
Message do_work(const Work& w, PartialRenderer& renderer, PeerLink* peers,
                std::vector<Piece>& pending, Clock::time_point received,
                const std::atomic<bool>* cancel) {
  const auto t0 = Clock::now();
  PartialImage image = renderer.render(w.patches, w.settings);
  const double render_s = seconds_between(t0, Clock::now());
  if (!w.exchange) {
    Result r = to_result(w.frame_id, w.part, image, w.format);
    r.render_us = micros(render_s);
    return r;
  }
  if (peers == nullptr)
    throw std::runtime_error("WORK of frame " + std::to_string(w.frame_id) +
                             " has an exchange plan, but this node has no peer socket");
  const ExchangePlan& plan = *w.exchange;
  ExchangeStats st;
  const PartialImage piece =
      run_exchange(*peers, w.frame_id, plan, std::move(image), pending,
                   received + std::chrono::milliseconds{plan.deadline_ms}, cancel, &st);
  Result r = to_result(w.frame_id, w.part, piece, w.format);
  r.render_us = micros(render_s);
  r.exchange_us = micros(st.seconds);
  r.peer_bytes_sent = st.bytes_sent;
  return r;
}

} // namespace

PartialImage run_exchange(PeerLink& peers, std::uint64_t frame_id, const ExchangePlan& plan,
                          PartialImage mine, std::vector<Piece>& pending,
                          Clock::time_point deadline, const std::atomic<bool>* cancel,
                          ExchangeStats* stats) {
  const auto t0 = Clock::now();
  ExchangeStats st;
  // Pieces of earlier frames are stale: that frame was given up or is done.
  const auto before = pending.size();
  std::erase_if(pending, [&](const Piece& p) { return p.frame_id < frame_id; });
  st.stale_dropped += before - pending.size();
  std::vector<std::string> keys;
  for (const auto& peer : plan.peers)
    if (!peer.public_key.empty()) keys.push_back(peer.public_key);
  peers.allow(keys);
  const auto rank = static_cast<int>(plan.rank);
  for (std::uint32_t k = 0; k < plan.rounds.size(); ++k) {
    const PlanRound& round = plan.rounds[k];
    for (const auto& t : round.sends) {
      const PartialImage part = crop(mine, t.region);
      Piece piece;
      piece.frame_id = frame_id;
      piece.round = k;
      piece.from = plan.rank;
      piece.rect = part.rect.empty() ? Rect{part.rect.x, part.rect.y, 0, 0} : part.rect;
      piece.format = plan.format;
      piece.pixels = pack_pixels(part, plan.format);
      st.bytes_sent += piece.pixels.size();
      if (!peers.send(plan.peers[t.to], piece))
        throw std::runtime_error("exchange of frame " + std::to_string(frame_id) +
                                 ": cannot send " + "round " + std::to_string(k) + " to rank " +
                                 std::to_string(t.to) + " at " + plan.peers[t.to].endpoint);
    }
    std::set<std::uint32_t> missing(round.receives.begin(), round.receives.end());
    std::vector<std::pair<int, PartialImage>> received;
    const auto take = [&](const Piece& p) {
      missing.erase(p.from);
      // Cropped to what this rank keeps: a piece can never grow the image beyond the plan.
      received.emplace_back(static_cast<int>(p.from),
                            crop(unpack_pixels(p.rect, p.format, p.pixels), round.keep));
    };
    for (auto it = pending.begin(); it != pending.end();) {
      if (it->frame_id == frame_id && it->round == k && missing.count(it->from) != 0) {
        take(*it);
        it = pending.erase(it);
      } else {
        ++it;
      }
    }
    while (!missing.empty()) {
      if (cancel != nullptr && *cancel) throw ExchangeCancelled();
      const auto now = Clock::now();
      if (now >= deadline)
        throw std::runtime_error("exchange of frame " + std::to_string(frame_id) +
                                 ": no piece from rank " + std::to_string(*missing.begin()) +
                                 " in round " + std::to_string(k) + " by the deadline (" +
                                 std::to_string(plan.deadline_ms) + " ms)");
      const auto m = peers.receive(std::min(deadline, now + std::chrono::milliseconds{20}));
      const auto* p = m ? std::get_if<Piece>(&*m) : nullptr;
      if (p == nullptr) continue; // nothing, or not a piece: peers send only pieces
      if (p->frame_id < frame_id) {
        ++st.stale_dropped;
      } else if (p->frame_id == frame_id && p->round == k && missing.count(p->from) != 0) {
        take(*p);
      } else if (p->frame_id >= frame_id && pending.size() < 4096) {
        pending.push_back(*p); // a later round or frame
      }
    }
    mine = combine(rank, round.keep, mine, std::move(received), plan.op);
  }
  st.seconds = seconds_between(t0, Clock::now());
  if (stats != nullptr) *stats = st;
  // After the last round the image lies within the last kept region; without rounds (one rank)
  // it is the whole partial image.
  return mine;
}

void serve(NodeConnection& node, PartialRenderer& renderer, const std::atomic<bool>& stop,
           std::chrono::milliseconds poll_interval, PeerLink* peers) {
  // Rendering (and the exchange) run on a worker thread while this loop keeps polling: a frame
  // that takes longer than the heartbeat expiry must not get the node declared dead. WORK
  // arriving meanwhile queues; the renderer is never called concurrently.
  std::deque<std::pair<Work, Clock::time_point>> queue;
  std::optional<Work> current;
  std::future<Message> working;
  std::atomic<bool> cancel{false};
  std::vector<Piece> pending; // used by the worker only, one call at a time
  while (!stop) {
    // While a frame renders, poll briefly so its result goes out as soon as it is ready.
    if (const auto m = node.poll(current ? std::chrono::milliseconds{2} : poll_interval))
      if (const auto* work = std::get_if<Work>(&*m)) {
        // CURVE: admit the frame's peers now, before they finish rendering and connect.
        if (peers != nullptr && work->exchange) {
          std::vector<std::string> keys;
          for (const auto& peer : work->exchange->peers)
            if (!peer.public_key.empty()) keys.push_back(peer.public_key);
          peers->allow(keys);
        }
        // A newer frame: the coordinator gave up the older ones (it renders a frame at a time).
        if (current && work->frame_id > current->frame_id) cancel = true;
        std::erase_if(queue, [&](const auto& q) { return q.first.frame_id < work->frame_id; });
        queue.emplace_back(*work, Clock::now());
      }
    if (current && working.wait_for(std::chrono::seconds{0}) == std::future_status::ready) {
      try {
        Message reply = working.get();
        if (!cancel) node.send(reply);
      } catch (const ExchangeCancelled&) {
        // Given up by the coordinator: nothing to say.
      } catch (const std::exception& e) {
        // Only main() and this loop catch: the coordinator learns why and reassigns the part.
        if (!cancel) node.send(Error{ErrorCode::Internal, current->frame_id, e.what()});
      }
      current.reset();
    }
    if (!current && !queue.empty()) {
      current = std::move(queue.front().first);
      const auto received = queue.front().second;
      queue.pop_front();
      cancel = false;
      working = std::async(std::launch::async, [&, w = &*current, received] {
        return do_work(*w, renderer, peers, pending, received, &cancel);
      });
    }
  }
  cancel = true;
  if (working.valid()) working.wait(); // the renderer outlives no call into it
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
  out.render_seconds.assign(n_parts, 0.0);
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
    w.format = request.format;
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
          out.render_seconds[r->part] = r->render_us * 1e-6;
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

ExchangeOutcome WorkLoop::exchange_frame(const ExchangeRequest& request,
                                         std::chrono::milliseconds deadline) {
  const auto start = Clock::now();
  const auto end = start + deadline;
  const std::size_t n = request.nodes.size();
  AMRVR_ASSERT(request.parts.size() == n && request.plans.size() == n && n >= 1);
  ExchangeOutcome out;
  out.pieces.resize(n);
  out.rank_seconds.assign(n, 0.0);
  out.rank_bytes.assign(n, 0);
  out.render_seconds.assign(n, 0.0);
  out.exchange_seconds.assign(n, 0.0);
  std::vector<bool> done(n, false);
  std::map<NodeId, std::size_t> rank_of;
  const auto name_of = [&](const NodeId& id) {
    const NodeInfo* info = coordinator_.find(id);
    return info != nullptr ? info->hello.name : printable(id);
  };
  std::vector<std::string> names(n);
  for (std::size_t r = 0; r < n; ++r) {
    rank_of[request.nodes[r]] = r;
    names[r] = name_of(request.nodes[r]);
    Work w;
    w.frame_id = request.frame_id;
    w.part = static_cast<std::uint32_t>(r);
    w.patches = request.parts[r];
    w.settings = request.settings;
    w.format = request.plans[r].format;
    w.exchange = request.plans[r];
    coordinator_.send(request.nodes[r], w);
  }
  std::size_t remaining = n;
  const auto fail = [&](std::string why) {
    out.failure = std::move(why);
    return out;
  };
  for (auto now = Clock::now(); remaining > 0; now = Clock::now()) {
    if (cancel_ != nullptr && *cancel_) return fail("interrupted");
    if (now >= end) {
      std::string who;
      for (std::size_t r = 0; r < n; ++r)
        if (!done[r])
          who += (who.empty() ? "" : ", ") + names[r] + " (rank " + std::to_string(r) + ")";
      return fail("no final piece by the deadline from " + who);
    }
    const auto wait = std::min(std::chrono::duration_cast<std::chrono::milliseconds>(end - now),
                               std::chrono::milliseconds{100});
    std::string failure;
    for (auto& e : coordinator_.poll(wait)) {
      const auto it = rank_of.find(e.node);
      if (e.kind == CoordinatorEvent::Kind::Died || e.kind == CoordinatorEvent::Kind::Left) {
        if (it == rank_of.end()) continue;
        out.lost.push_back(e.node);
        if (!done[it->second] && failure.empty())
          failure = "node " + names[it->second] + " (rank " + std::to_string(it->second) + ") " +
                    (e.kind == CoordinatorEvent::Kind::Died ? "died" : "left") +
                    " before its final piece";
        continue;
      }
      if (e.kind != CoordinatorEvent::Kind::Received || !e.message) continue;
      if (const auto* r = std::get_if<Result>(&*e.message)) {
        if (r->frame_id != request.frame_id || it == rank_of.end() || r->part != it->second ||
            done[it->second]) {
          ++out.stale_dropped;
          continue;
        }
        const std::size_t rank = it->second;
        try {
          out.pieces[rank] = from_result(*r);
        } catch (const ProtocolError& err) {
          if (failure.empty()) failure = "node " + names[rank] + ": " + err.what();
          continue;
        }
        done[rank] = true;
        --remaining;
        out.rank_seconds[rank] = std::chrono::duration<double>(Clock::now() - start).count();
        out.rank_bytes[rank] = r->pixels.size();
        out.render_seconds[rank] = r->render_us * 1e-6;
        out.exchange_seconds[rank] = r->exchange_us * 1e-6;
        out.peer_bytes += r->peer_bytes_sent;
      } else if (const auto* err = std::get_if<Error>(&*e.message);
                 err != nullptr && err->frame_id == request.frame_id && it != rank_of.end()) {
        if (failure.empty()) failure = "node " + names[it->second] + ": " + err->message;
      }
    }
    if (!failure.empty()) return fail(failure);
  }
  out.complete = true;
  return out;
}

} // namespace amrvr::cluster
