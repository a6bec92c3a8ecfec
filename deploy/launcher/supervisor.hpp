// Process supervision for brids_launch: spawns the children of a plan, forwards their
// output line by line with a "[label] " prefix, restarts them by policy, and stops them all.
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "deploy/launcher/launch_plan.hpp"

namespace brids::launcher {

// A Cyclone DDS 0.10 race in the DDS Security handshake (eclipse-cyclonedds#1895): when two
// participants discover each other at the same moment on a loaded machine, the initiator's
// request can carry another challenge than the one its peer announced; the peer rejects it
// ("... does not match future_challenge") and the initiator resends the same request until the
// handshake times out (100 s): the two never talk. A new participant gets a new handshake with
// everyone, so a child that reports it within kHandshakeRaceStartup of its start (usually
// still joining) is stopped (SIGTERM, SIGKILL after the grace period) and started again at
// once, at most kHandshakeRaceRestarts times, outside its restart policy; later it is only
// reported. A node restarted this way mid-run recovers as after a crash (an agent rejoins at
// the next episode, the coordinator resumes from its checkpoint, the simulator's episode runs
// again): the race is rare, a pair that never talks stalls the run.
inline constexpr std::string_view kHandshakeRace = "does not match future_challenge";
inline constexpr std::chrono::seconds kHandshakeRaceStartup{30};
inline constexpr std::uint32_t kHandshakeRaceRestarts = 3;

// Start order. Cyclone sends a sample to its matched readers' locators in locator order: on one
// host, by port, so by participant index, and a process takes the lowest free index when its
// domain starts. If the coordinator took a lower index than the agents, every frame the
// simulator writes reached the coordinator (and any observer) before the agents, on the
// simulator's thread: the frame's chain waited for those sends (tests/bench/README.md
// "2026-12-24: the frame's readers in order"). So a child with ChildSpec::after_frame_path is
// started only once every child with an up_line has written it on stderr, or has exited, or
// SupervisorOptions::frame_path_startup has passed since the run began (then it is started anyway, with a line
// naming the nodes not up). Restarts are not held back; nor is anything when no child has an
// up_line.
inline constexpr std::chrono::seconds kFramePathStartup{10};

// Exit codes of Supervisor::Run (and of brids_launch):
inline constexpr int kExitOk = 0;               // an exit_ends_run node exited 0, or all exited 0
inline constexpr int kExitEssentialFailed = 1;  // an essential node, or the last of a
                                                // ChildSpec::needed_group, was given up
inline constexpr int kExitUsage = 2;            // bad flags or config (brids_launch only)
inline constexpr int kExitNodeGaveUp = 3;       // the run ended but some node failed for good
// Stopped by signal N: 128 + N (130 for SIGINT, 143 for SIGTERM).

struct SupervisorOptions {
  std::chrono::milliseconds grace{5000};  // SIGTERM, then SIGKILL after this
  // Receives every output line: 'line' already carries the "[label] " prefix; 'is_stderr'
  // tells which stream of the child it came from. Defaults write to stdout / stderr.
  std::function<void(std::string_view line, bool is_stderr)> sink;
  // Called on every wake-up while the run goes on: a reason stops the run as an essential
  // node given up would (exit 1; brids_launch: its RouDi exited).
  std::function<std::optional<std::string>()> watch;
  // How long the children after_frame_path wait for those with an up_line ("Start order").
  std::chrono::milliseconds frame_path_startup = kFramePathStartup;
};

// A child is given up after its restart policy's last restart, or at once when it exits 2 (bad
// config or input) or 127 (cannot execute): it would fail the same way again.
class Supervisor {
 public:
  Supervisor(std::vector<ChildSpec> plan, SupervisorOptions options);
  ~Supervisor();
  Supervisor(const Supervisor&) = delete;
  Supervisor& operator=(const Supervisor&) = delete;

  // Runs until the run ends (see the exit codes above). Single-threaded; call once.
  int Run();
  // Async-signal-safe and thread-safe: begins a clean stop as if 'signal' arrived.
  void RequestStop(int signal);
  // Installs SIGINT/SIGTERM handlers that call RequestStop on this supervisor.
  void HandleSignals();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace brids::launcher
