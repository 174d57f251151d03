#pragma once
// Transport options for tests against node threads: 50 ms heartbeats, a peer declared dead after
// `liveness` missed ones (so death tests finish in a fraction of a second), and a silent log.
#include "cluster/transport.hpp"

#include <chrono>
#include <string_view>

namespace amrvr::test {

inline cluster::TransportOptions fast_heartbeat(int liveness) {
  cluster::TransportOptions o;
  o.heartbeat.interval = std::chrono::milliseconds(50);
  o.heartbeat.liveness = liveness;
  o.log = [](std::string_view) {};
  return o;
}

} // namespace amrvr::test
