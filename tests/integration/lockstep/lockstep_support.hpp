// Support for the lockstep scenario tests: child processes with their output in a file,
// waiting on log lines, collecting a run's results from the bus, and the comparison with the
// in-process run of the same configuration and seed.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "idl/dds/entities.hpp"
#include "idl/dds/messages.hpp"

namespace brids::lockstep {

// A child process; stdout and stderr go to 'log_file', the working directory is 'cwd'.
// Destruction sends SIGTERM, waits up to 10 s, then SIGKILL.
class Process {
 public:
  Process(std::vector<std::string> argv, const std::filesystem::path& log_file,
          const std::filesystem::path& cwd);
  ~Process();
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  [[nodiscard]] pid_t pid() const { return pid_; }
  [[nodiscard]] const std::filesystem::path& log_file() const { return log_; }
  // The wait status once exited; nullopt at 'deadline'.
  std::optional<int> Wait(dds::Deadline deadline);
  // SIGTERM, then the exit code (128+N for signal N); -1 if still running at 'deadline'.
  int Stop(dds::Deadline deadline);
  // The whole log so far.
  [[nodiscard]] std::string Log() const;
  // Waits until the log contains 'text'; false at 'deadline'.
  bool WaitForLog(const std::string& text, dds::Deadline deadline) const;

 private:
  pid_t pid_ = -1;
  std::filesystem::path log_;
  std::optional<int> status_;
};

// PROGRAM --config CONFIG --set o... extra...: a node or tool started as a user would start it.
std::vector<std::string> CommandLine(const std::filesystem::path& program,
                                     const std::filesystem::path& config,
                                     const std::vector<std::string>& overrides,
                                     const std::vector<std::string>& extra = {});
// The same for <build>/bin/<program>.
std::vector<std::string> NodeArgv(const std::string& program, const std::filesystem::path& config,
                                  const std::vector<std::string>& overrides,
                                  const std::vector<std::string>& extra = {});

// The whole file ("" if it cannot be read).
std::string ReadFile(const std::filesystem::path& path);

// The exit code of a wait status (128+N for signal N); -1 for none.
int ExitCode(const std::optional<int>& status);

// How many times 'text' occurs in 'log'.
std::size_t Count(const std::string& log, const std::string& text);

// The pid in the launcher's n-th (1-based) "<label>: started (pid N)" line of 'log'; 0 if not
// there ("agent:1" is not "agent:1-3").
pid_t StartedPid(const std::string& log, const std::string& label, int nth);

// Takes 'actions' until one of 'agent' for 'episode' at frame 'frame' or later; false at
// 'deadline'.
bool WaitForAction(dds::Reader<wire::Action>& actions, std::int32_t agent, std::uint32_t episode,
                   std::uint32_t frame, dds::Deadline deadline);

// A stand-in tracker's pose of 'entity' (robot N standing at (400 + 150 N, 400), the insect at
// (700, 600)) for 'frame' of 'episode', stamped now: what a test that is the pose source writes.
wire::Pose StandInPose(int entity, std::uint32_t episode, std::uint32_t frame);

// The overrides of a real-time run that such a test drives: domain 'domain', 'episodes' episodes
// that only the pose source ends (1000 iterations, no end on arrival), started automatically, a
// decision every 50 ms, results in 'out'; then 'more'.
std::vector<std::string> StandInRunOverrides(int domain, int episodes,
                                             const std::filesystem::path& out,
                                             const std::vector<std::string>& more);

// A fresh directory for one test's files under BRIDS_BINARY_DIR/test-out/lockstep.
std::filesystem::path TestDir(const std::string& name);

// What a run published: every episode record, and every merged table by (learner, episode).
struct Collected {
  std::map<std::uint32_t, wire::EpisodeRecord> records;
  std::map<std::pair<std::int32_t, std::uint32_t>, wire::MergedQTable> merged;
  // Files 'table' under every learner it is for: its target, or each of its sources when it
  // is the shared table (wire::kSharedMergeTarget).
  void Add(const wire::MergedQTable& table);
  // Episodes 1..episodes recorded, and the merged table of the last one for every agent.
  [[nodiscard]] bool Complete(std::uint32_t episodes, std::uint32_t agents) const;
};

// Text form with exact (hex-float) numbers, for a collector running in another process.
std::string Serialize(const Collected& c);
Collected Deserialize(const std::string& text);

// A test's reader options: keep-last 'history_depth', and the longest liveliness lease a
// deployment may offer (a reader matches writers whose lease is at most its own), so it reads
// a run whatever its runtime.liveliness_lease_s; it does not watch liveliness.
dds::QosOptions ObserverQos(std::int32_t history_depth);

// A participant reading brids/episode_record and brids/qtable_merged with a deep history
// (nothing a fast run publishes is replaced before it is taken).
class Collector {
 public:
  explicit Collector(const dds::Participant& participant);
  void Poll();
  // Polls until Complete(episodes, agents); false at 'deadline'.
  bool WaitComplete(std::uint32_t episodes, std::uint32_t agents, dds::Deadline deadline);
  [[nodiscard]] const Collected& collected() const { return collected_; }

 private:
  dds::Reader<wire::EpisodeRecord> records_;
  dds::Reader<wire::MergedQTable> merged_;
  Collected collected_;
};

// Runs the in-process runner on 'config_file' with 'overrides' and compares: every episode's
// arrival, iterations, mean distance, seed, strategy, agent ids, scores and weights, and each
// agent's final table against the last merged table. "" when exactly equal, else the
// differences (one per line, the first few).
std::string CompareWithInProcess(const Collected& got, const std::filesystem::path& config_file,
                                 const std::vector<std::string>& overrides);

// A whole run: brids_launch on 'config' with 'overrides' (its log in dir/launch.log, working
// directory 'dir'), observed by a participant of this process (the nodes' Cyclone XML) until
// 'episodes' records and every one of 'agents' last merged tables are in or 'timeout' passes,
// then the launcher's exit (30 s at most).
struct LaunchedRun {
  Collected collected;
  bool complete = false;
  int exit_code = -1;
  std::string log;
};
LaunchedRun RunLaunched(const std::filesystem::path& config,
                        const std::vector<std::string>& overrides,
                        const std::filesystem::path& dir, std::uint32_t episodes,
                        std::uint32_t agents, std::chrono::seconds timeout);

}  // namespace brids::lockstep
