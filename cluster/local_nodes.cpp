#include "cluster/local_nodes.hpp"

#include <cerrno>
#include <csignal>
#include <cstring>
#include <spawn.h>
#include <stdexcept>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

extern char** environ;

namespace amrvr::cluster {
namespace {

std::atomic<bool> g_stop{false};

extern "C" void on_stop_signal(int) {
  g_stop.store(true);
}

std::string describe(int status) {
  if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status))
    return std::string("killed by signal ") + std::to_string(WTERMSIG(status));
  return "stopped";
}

} // namespace

const std::atomic<bool>& install_stop_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0; // no SA_RESTART: zmq_poll returns EINTR at once
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  return g_stop;
}

LocalNodes::~LocalNodes() {
  stop_all();
}

pid_t LocalNodes::start(const std::string& endpoint, const std::string& name,
                        const LocalNodeOptions& options) {
  std::vector<std::string> args{"amrvr",  "node", "--connect",         endpoint,
                                "--name", name,   "--exit-with-parent"};
  args.insert(args.end(), options.extra_args.begin(), options.extra_args.end());
  std::vector<std::string> env;
  const std::string lp = "LP_NUM_THREADS=" + std::to_string(options.lp_num_threads);
  for (char** e = environ; *e != nullptr; ++e)
    if (std::strncmp(*e, "LP_NUM_THREADS=", 15) != 0) env.emplace_back(*e);
  env.push_back(lp);
  env.insert(env.end(), options.extra_env.begin(), options.extra_env.end());
  std::vector<char*> argv, envp;
  for (auto& a : args)
    argv.push_back(a.data());
  argv.push_back(nullptr);
  for (auto& e : env)
    envp.push_back(e.data());
  envp.push_back(nullptr);

  // The child starts with default SIGINT/SIGTERM handling and nothing blocked, whatever we did.
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t def, none;
  sigemptyset(&def);
  sigaddset(&def, SIGINT);
  sigaddset(&def, SIGTERM);
  sigaddset(&def, SIGPIPE);
  sigemptyset(&none);
  posix_spawnattr_setsigdefault(&attr, &def);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETSIGMASK);
  pid_t pid = 0;
  const int rc =
      posix_spawn(&pid, options.executable.c_str(), nullptr, &attr, argv.data(), envp.data());
  posix_spawnattr_destroy(&attr);
  if (rc != 0)
    throw std::runtime_error("cannot start render node '" + name + "' (" + options.executable +
                             "): " + std::strerror(rc));
  pids_.push_back(pid);
  return pid;
}

void LocalNodes::kill_hard(pid_t pid) {
  for (auto it = pids_.begin(); it != pids_.end(); ++it) {
    if (*it != pid) continue;
    ::kill(pid, SIGKILL);
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    pids_.erase(it);
    return;
  }
}

std::vector<std::string> LocalNodes::reap_exited() {
  std::vector<std::string> out;
  for (auto it = pids_.begin(); it != pids_.end();) {
    int status = 0;
    if (waitpid(*it, &status, WNOHANG) == *it) {
      out.push_back("node process " + std::to_string(*it) + " " + describe(status));
      it = pids_.erase(it);
    } else {
      ++it;
    }
  }
  return out;
}

void LocalNodes::stop_all(std::chrono::milliseconds grace) {
  for (const pid_t pid : pids_)
    ::kill(pid, SIGTERM);
  const auto end = std::chrono::steady_clock::now() + grace;
  while (!pids_.empty() && std::chrono::steady_clock::now() < end) {
    (void)reap_exited();
    if (!pids_.empty()) std::this_thread::sleep_for(std::chrono::milliseconds{10});
  }
  for (const pid_t pid : pids_) {
    ::kill(pid, SIGKILL);
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
  }
  pids_.clear();
}

} // namespace amrvr::cluster
