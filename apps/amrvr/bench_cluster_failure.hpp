#pragma once
// The failure-detection tables of `amrvr bench cluster` (see bench_cluster_failure.cpp).

namespace amrvr::app {

// Prints both tables; `runs` per fast heartbeat setting and per deadline (the default setting
// runs once, a killed node only: each run costs its 3 s expiry).
void bench_cluster_failure(int runs);

} // namespace amrvr::app
