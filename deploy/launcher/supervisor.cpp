#include "deploy/launcher/supervisor.hpp"

#include "deploy/launcher/child_process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <optional>

namespace brids::launcher {
namespace {

using Clock = std::chrono::steady_clock;

std::atomic<Supervisor*> g_signal_target{nullptr};  // only for the signal handler

void OnSignal(int signal) {
  Supervisor* target = g_signal_target.load();
  if (target != nullptr) target->RequestStop(signal);
}

struct Stream {
  int fd = -1;
  std::string partial;
};

struct Child {
  ChildSpec spec;
  pid_t pid = -1;
  Stream out, err;
  std::uint32_t restarts = 0;
  std::optional<Clock::time_point> restart_at;
  Clock::time_point started;
  std::uint32_t race_restarts = 0;                // kHandshakeRace restarts
  bool race_stop = false;                         // stopped for one: start it again when it exits
  std::optional<Clock::time_point> race_kill_at;  // SIGKILL then, if still running
  bool race_reported = false;
  bool done = false;                  // exited and will not be restarted
  bool up = false;                    // wrote its spec.up_line
  bool held = false;                  // after_frame_path, not started yet
  std::string last_line, last_error;  // its last stderr line, and its last one naming an error
};

// A line that reports a failure (a node's "error"/"critical" log line, "cannot execute ...").
bool NamesAnError(std::string_view line) {
  std::string lower(line);
  for (auto& ch : lower) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  for (const char* word : {"error", "critical", "fatal", "cannot", "no such file"}) {
    if (lower.find(word) != std::string::npos) return true;
  }
  return false;
}

}  // namespace

struct Supervisor::Impl {
  std::vector<Child> children;
  SupervisorOptions options;
  int wake[2] = {-1, -1};  // self-pipe: signals, stop requests
  std::atomic<int> stop_signal{0};
  bool stopping = false;
  std::optional<Clock::time_point> kill_at;
  int result = kExitOk;
  bool result_set = false;
  bool gave_up = false;

  void Emit(const std::string& line, bool is_stderr) {
    if (options.sink) {
      options.sink(line, is_stderr);
    } else {
      (is_stderr ? std::cerr : std::cout) << line << '\n' << std::flush;
    }
  }
  void Log(const std::string& message) { Emit("[launch] " + message, true); }

  void Spawn(Child& c) {
    int out[2], err[2];
    if (pipe2(out, O_CLOEXEC) != 0 || pipe2(err, O_CLOEXEC) != 0) {
      Log(c.spec.label + ": pipe: " + std::strerror(errno));
      c.done = true;
      return;
    }
    const pid_t pid = fork();
    if (pid == 0) {
      dup2(out[1], STDOUT_FILENO);
      dup2(err[1], STDERR_FILENO);
      setenv("BRIDS_NODE_LABEL", c.spec.label.c_str(), 1);
      ExecChild(c.spec.argv);
    }
    close(out[1]);
    close(err[1]);
    if (pid < 0) {
      Log(c.spec.label + ": fork: " + std::strerror(errno));
      close(out[0]);
      close(err[0]);
      c.done = true;
      return;
    }
    fcntl(out[0], F_SETFL, O_NONBLOCK);
    fcntl(err[0], F_SETFL, O_NONBLOCK);
    c.pid = pid;
    c.out = {out[0], ""};
    c.err = {err[0], ""};
    c.restart_at.reset();
    c.started = Clock::now();
    Log(c.spec.label + ": started (pid " + std::to_string(pid) + ")");
  }

  // Reads what is available (the read ends are non-blocking); false when nothing was read.
  bool Drain(Child& c, Stream& s, bool is_stderr) {
    char buffer[4096];
    const ssize_t n = read(s.fd, buffer, sizeof buffer);
    if (n <= 0) {
      if (n < 0 && (errno == EINTR || errno == EAGAIN)) return false;
      if (!s.partial.empty()) {
        Emit("[" + c.spec.label + "] " + s.partial, is_stderr);
        if (is_stderr) Remember(c, s.partial);
      }
      s.partial.clear();
      close(s.fd);
      s.fd = -1;
      return false;
    }
    s.partial.append(buffer, static_cast<std::size_t>(n));
    std::size_t start = 0, nl;
    while ((nl = s.partial.find('\n', start)) != std::string::npos) {
      const std::string line = s.partial.substr(start, nl - start);
      Emit("[" + c.spec.label + "] " + line, is_stderr);
      if (is_stderr) Remember(c, line);
      if (line.find(kHandshakeRace) != std::string::npos) OnHandshakeRace(c);
      if (is_stderr && !c.up && !c.spec.up_line.empty() &&
          line.find(c.spec.up_line) != std::string::npos) {
        c.up = true;
      }
      start = nl + 1;
    }
    s.partial.erase(0, start);
    return true;
  }

  static void Remember(Child& c, const std::string& line) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) return;
    c.last_line = line;
    if (NamesAnError(line)) c.last_error = line;
  }

  // "its last error: <line>" (or its last stderr line), for the line that ends the run.
  static std::string LastError(const Child& c) {
    if (!c.last_error.empty()) return "its last error: " + c.last_error;
    if (!c.last_line.empty()) return "its last line: " + c.last_line;
    return "it wrote nothing on stderr";
  }

  // True when no child of 'group' is running or due to restart.
  bool GroupGone(const std::string& group) const {
    return std::none_of(children.begin(), children.end(),
                        [&](const Child& c) { return c.spec.needed_group == group && !c.done; });
  }

  void OnHandshakeRace(Child& c) {
    if (stopping || c.race_stop || c.pid <= 0) return;
    const std::string what =
        ": DDS Security handshake with a peer rejected (the Cyclone DDS 0.10 handshake race, "
        "eclipse-cyclonedds#1895)";
    const bool joining = Clock::now() - c.started <= kHandshakeRaceStartup;
    if (joining && c.race_restarts < kHandshakeRaceRestarts) {
      Log(c.spec.label + what + ": starting it again with a new participant");
      c.race_stop = true;
      c.race_kill_at = Clock::now() + options.grace;
      kill(c.pid, SIGTERM);
    } else if (!c.race_reported) {
      c.race_reported = true;
      Log(c.spec.label + what + "; if it and a peer never talk, restart one of them");
    }
  }

  // Starts the held children once the frame's path is up (supervisor.hpp "Start order").
  void Release(Clock::time_point began) {
    if (stopping || std::none_of(children.begin(), children.end(),
                                 [](const Child& c) { return c.held; })) {
      return;
    }
    std::string waiting;
    for (const auto& c : children) {
      if (!c.spec.up_line.empty() && !c.up && !c.done && c.pid > 0) {
        waiting += (waiting.empty() ? "" : ", ") + c.spec.label;
      }
    }
    const bool late = Clock::now() - began >= options.frame_path_startup;
    if (!waiting.empty() && !late) return;
    for (auto& c : children) {
      if (!c.held) continue;
      c.held = false;
      if (!waiting.empty()) {
        Log(c.spec.label + ": starting it although " + waiting + " did not say it is up within " +
            std::to_string(options.frame_path_startup.count()) + " ms");
      }
      Spawn(c);
    }
  }

  void BeginStop(int code, const std::string& why) {
    if (!result_set) {
      result = code;
      result_set = true;
    }
    if (stopping) return;
    stopping = true;
    Log("stopping: " + why);
    for (auto& c : children) {
      c.held = false;  // never started: nothing to stop
      c.restart_at.reset();
      if (c.pid > 0) kill(c.pid, SIGTERM);
    }
    kill_at = Clock::now() + options.grace;
  }

  void OnExit(Child& c, int status) {
    c.pid = -1;  // reaped: its pid may be another process's by now (no signal to it)
    // Forward whatever is still in the pipes.
    while (c.out.fd >= 0 && Drain(c, c.out, false)) {
    }
    while (c.err.fd >= 0 && Drain(c, c.err, true)) {
    }
    const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
    Log(c.spec.label + ": " + DescribeStatus(status));
    if (stopping) {
      c.done = true;
      return;
    }
    if (c.race_stop) {
      c.race_stop = false;
      c.race_kill_at.reset();
      ++c.race_restarts;
      c.restart_at = Clock::now();
      return;
    }
    if (ok) {
      c.done = true;
      if (c.spec.exit_ends_run) BeginStop(kExitOk, c.spec.label + " finished the run");
      return;
    }
    const auto& policy = c.spec.restart;
    // Exit 2 (bad config or input) and 127 (cannot execute) would come back the same way.
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    if ((code == kExitUsage || code == 127) && policy.mode() == config::RestartPolicy::ON_FAILURE) {
      Log(c.spec.label + ": not restarted: " +
          (code == kExitUsage ? "exit status 2 is a bad config or input"
                              : "exit status 127: the program cannot be executed") +
          ", it would fail the same way again");
    } else if (policy.mode() == config::RestartPolicy::ON_FAILURE &&
               c.restarts < policy.max_restarts()) {
      const double delay =
          std::min(policy.backoff_s() * std::pow(2.0, c.restarts), policy.backoff_max_s());
      ++c.restarts;
      c.restart_at = Clock::now() + std::chrono::milliseconds(std::llround(delay * 1000));
      Log(c.spec.label + ": restart " + std::to_string(c.restarts) + "/" +
          std::to_string(policy.max_restarts()) + " in " + std::to_string(delay) + " s");
      return;
    }
    c.done = true;
    Log(c.spec.label + ": given up" +
        (c.restarts > 0 ? " after " + std::to_string(c.restarts) + " restarts" : std::string()));
    if (c.spec.essential) {
      BeginStop(kExitEssentialFailed, "essential node " + c.spec.label + " given up (" +
                                          DescribeStatus(status) + "); " + LastError(c));
    } else if (!c.spec.needed_group.empty() && GroupGone(c.spec.needed_group)) {
      BeginStop(kExitEssentialFailed, c.spec.label + " given up (" + DescribeStatus(status) +
                                          ") and no " + c.spec.needed_group +
                                          " is left (the run needs at least one); " + LastError(c));
    } else {
      gave_up = true;
    }
  }

  // Waits for its own children only: a process the caller started itself (brids_launch's
  // RouDi) stays the caller's to reap.
  void Reap() {
    for (auto& c : children) {
      int status = 0;
      if (c.pid > 0 && waitpid(c.pid, &status, WNOHANG) == c.pid) OnExit(c, status);
    }
  }

  int Run() {
    const auto began = Clock::now();
    for (auto& c : children) {
      c.held = c.spec.after_frame_path;
      if (!c.held) Spawn(c);
    }
    while (true) {
      const int sig = stop_signal.exchange(0);
      if (sig != 0) BeginStop(128 + sig, std::string("signal ") + strsignal(sig));
      if (!stopping && options.watch) {
        if (const auto why = options.watch()) BeginStop(kExitEssentialFailed, *why);
      }
      Reap();
      Release(began);
      const auto now = Clock::now();
      for (auto& c : children) {
        if (!stopping && c.restart_at && *c.restart_at <= now) Spawn(c);
        if (c.race_kill_at && *c.race_kill_at <= now && c.pid > 0) {
          Log(c.spec.label + ": still running after the grace period, SIGKILL");
          kill(c.pid, SIGKILL);
          c.race_kill_at.reset();
        }
      }
      if (stopping && kill_at && now >= *kill_at) {
        for (auto& c : children) {
          if (c.pid > 0) {
            Log(c.spec.label + ": still running after the grace period, SIGKILL");
            kill(c.pid, SIGKILL);
          }
        }
        kill_at.reset();
      }
      const bool all_done = std::all_of(children.begin(), children.end(),
                                        [](const Child& c) {
                                          return c.pid <= 0 && !c.restart_at && !c.held;
                                        });
      if (all_done) break;

      std::vector<pollfd> fds{{wake[0], POLLIN, 0}};
      std::vector<std::pair<Child*, bool>> owners{{nullptr, false}};
      for (auto& c : children) {
        if (c.out.fd >= 0) {
          fds.push_back({c.out.fd, POLLIN, 0});
          owners.emplace_back(&c, false);
        }
        if (c.err.fd >= 0) {
          fds.push_back({c.err.fd, POLLIN, 0});
          owners.emplace_back(&c, true);
        }
      }
      // Children are reaped on every wake-up; SIGCHLD is not caught, so wake at least
      // every 20 ms to reap and to run restart / kill timers.
      poll(fds.data(), fds.size(), 20);
      if (fds[0].revents & POLLIN) {
        char drain[64];
        (void)!read(wake[0], drain, sizeof drain);
      }
      for (std::size_t i = 1; i < fds.size(); ++i) {
        if (fds[i].revents & (POLLIN | POLLHUP | POLLERR)) {
          Child& c = *owners[i].first;
          Drain(c, owners[i].second ? c.err : c.out, owners[i].second);
        }
      }
    }
    if (!result_set && gave_up) return kExitNodeGaveUp;
    if (result == kExitOk && gave_up) return kExitNodeGaveUp;
    return result;
  }
};

Supervisor::Supervisor(std::vector<ChildSpec> plan, SupervisorOptions options)
    : impl_(std::make_unique<Impl>()) {
  for (auto& spec : plan) {
    Child child;
    child.spec = std::move(spec);
    impl_->children.push_back(std::move(child));
  }
  impl_->options = std::move(options);
  if (pipe2(impl_->wake, O_CLOEXEC | O_NONBLOCK) != 0) {
    throw std::runtime_error(std::string("brids_launch: pipe: ") + std::strerror(errno));
  }
}

Supervisor::~Supervisor() {
  Supervisor* self = this;
  g_signal_target.compare_exchange_strong(self, nullptr);
  for (auto& c : impl_->children) {
    if (c.pid > 0) {
      kill(c.pid, SIGKILL);
      waitpid(c.pid, nullptr, 0);
    }
    if (c.out.fd >= 0) close(c.out.fd);
    if (c.err.fd >= 0) close(c.err.fd);
  }
  close(impl_->wake[0]);
  close(impl_->wake[1]);
}

int Supervisor::Run() { return impl_->Run(); }

void Supervisor::RequestStop(int signal) {
  impl_->stop_signal.store(signal);
  const char byte = 1;
  (void)!write(impl_->wake[1], &byte, 1);
}

void Supervisor::HandleSignals() {
  g_signal_target.store(this);
  struct sigaction action {};
  action.sa_handler = OnSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  signal(SIGPIPE, SIG_IGN);
}

}  // namespace brids::launcher
