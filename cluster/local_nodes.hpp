#pragma once
// Local render-node processes for `amrvr cluster --local N` and the tests: each is
// `amrvr node --connect ENDPOINT --name NAME --exit-with-parent` started with posix_spawn, with
// LP_NUM_THREADS=1 in its environment (lavapipe: one thread per node, so N nodes share the cores
// the way N GPUs would not compete). The destructor stops every child it started (SIGTERM, then
// SIGKILL after a grace period) and waits for each, so no run leaves orphans; --exit-with-parent
// makes a node also go when this process dies without running destructors (SIGKILL).
#include <atomic>
#include <chrono>
#include <string>
#include <sys/types.h>
#include <vector>

namespace amrvr::cluster {

struct LocalNodeOptions {
  std::string executable = "/proc/self/exe"; // the amrvr binary
  std::vector<std::string> extra_args;       // e.g. CURVE key options
  std::vector<std::string> extra_env;        // NAME=VALUE, after LP_NUM_THREADS=1
  int lp_num_threads = 1;
};

class LocalNodes {
public:
  LocalNodes() = default;
  ~LocalNodes();
  LocalNodes(const LocalNodes&) = delete;
  LocalNodes& operator=(const LocalNodes&) = delete;

  // Starts one node named `name`; throws std::runtime_error when posix_spawn fails.
  pid_t start(const std::string& endpoint, const std::string& name,
              const LocalNodeOptions& options = {});
  // SIGKILL, then waitpid (tests: a node dying without a word).
  void kill_hard(pid_t pid);
  // SIGTERM all, wait up to `grace`, SIGKILL the rest; reaps every child.
  void stop_all(std::chrono::milliseconds grace = std::chrono::milliseconds{3000});
  // Children that exited on their own (reaped; their pid and exit status text).
  [[nodiscard]] std::vector<std::string> reap_exited();
  [[nodiscard]] const std::vector<pid_t>& pids() const { return pids_; }

private:
  std::vector<pid_t> pids_;
};

// SIGINT/SIGTERM set the returned flag (no SA_RESTART, so blocking waits wake with EINTR).
// Installing twice is harmless; the flag is process-wide.
const std::atomic<bool>& install_stop_signals();

} // namespace amrvr::cluster
