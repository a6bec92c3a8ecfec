// The coordinator node's run as one phase type and its transitions (coordinator_node.hpp says
// what the node does in each phase). A plain library: no DDS, no clock. The node tells it what
// happened (the deployment came up, START written, the collection's phase, the simulator lost
// or back, the operator's abort, a stop) and does what the phase then is; every transition is
// reported as one sentence (the node logs it at debug level).
//
// Phases (n = the episode in hand, 1-based; N = episode.episodes):
//   kDeploying    waiting for every agent and a frame writer (runtime.start_timeout_s)
//   kStarting     before n's START: the operator's START_EPISODE (REAL_TIME), agents that are
//                 down (runtime.rejoin_wait_s)
//   kRunning      n's START written; waiting for its final frame (runtime.frame_stall_timeout_s)
//   kCollecting   n's final frame in; waiting for the agents' contributions
//                 (runtime.collect_timeout_s)
//   kInterrupted  LOCKSTEP: the simulator was lost during n (ABORT written); waiting for one
//                 to come back (runtime.start_timeout_s)
//   kEnded        every episode recorded: END, the table, episodes.csv; exit 0
//   kFailed       a deadline the run cannot go on without passed; exit 1
//   kStopped      SIGINT/SIGTERM; exit 0
//
// What happens when X arrives in phase Y:
//
//   X \ Y                 kDeploying   kStarting   kRunning            kCollecting  kInterrupted
//   deployment up         kStarting    -           -                   -            -
//                         (n = first)
//   deployment missing    kFailed      -           -                   -            -
//   START n written       -            kRunning    -                   -            -
//   final frame           -            -           kCollecting         -            -
//   complete / timed out  -            -           -                   record n ->  -
//                                                                      kStarting
//                                                                      (n+1) or
//                                                                      kEnded
//   stalled               -            -           record n -> as      -            -
//                                                  above; kFailed if
//                                                  n-1 stalled and n
//                                                  had no frame
//   simulator lost        -            -           kInterrupted        -            -
//   operator ABORT        -            -           kStarting (n again) -            -
//   simulator back        -            -           -                   -            kStarting
//                                                                                   (n again)
//   no simulator in time  -            -           -                   -            kFailed
//   stop                  kStopped from any phase but kEnded and kFailed
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

#include "coordinator/episode_collection.hpp"

namespace brids::coordinator {

enum class CoordinatorPhase {
  kDeploying,
  kStarting,
  kRunning,
  kCollecting,
  kInterrupted,
  kEnded,
  kFailed,
  kStopped
};
std::string_view NameOf(CoordinatorPhase phase);

class CoordinatorPhaseMachine {
 public:
  // What the collection's phase after a wake calls for.
  enum class OnCollection {
    kWait,        // not settled yet
    kRecord,      // record n (complete, timed out, or stalled), then Recorded()
    kFramesGone,  // stalled before its first frame right after a stalled episode: kFailed
  };

  // 'episodes': N; 'report' gets one sentence per transition ("" callback: none).
  explicit CoordinatorPhaseMachine(std::uint32_t episodes,
                                   std::function<void(const std::string&)> report = {});

  [[nodiscard]] CoordinatorPhase phase() const { return phase_; }
  [[nodiscard]] std::uint32_t episode() const { return episode_; }  // n (0 while deploying)
  [[nodiscard]] std::uint32_t first() const { return first_; }      // the run's (or resumed) first
  // Attempts of n cut off by a lost simulator (for n's record).
  [[nodiscard]] std::uint32_t interrupted() const { return interrupted_; }
  [[nodiscard]] std::uint32_t aborted_attempts() const { return aborted_; }  // by the operator
  [[nodiscard]] bool stalled() const { return stalled_; }  // n stalled (while recording it)
  // 0 kEnded or kStopped, 1 kFailed, -1 still running.
  [[nodiscard]] int exit_code() const;

  // The deployment is on the bus; 'first' is the first episode to run (after a resumed
  // checkpoint's last; > N: nothing left).
  void DeploymentUp(std::uint32_t first);
  void DeploymentMissing();
  void Started();
  // EpisodeCollection's phase after a wake (kRunning or kCollecting); 'any_frame': a frame of
  // n arrived.
  OnCollection Collection(EpisodeCollection::Phase p, bool any_frame);
  // n recorded: the next episode, or kEnded after the last.
  void Recorded();
  void SimulatorLost();
  void SimulatorBack();
  void SimulatorMissing();
  void OperatorAbort();
  void Stop();

 private:
  void MoveTo(CoordinatorPhase to, const std::string& why);

  std::uint32_t episodes_;
  std::function<void(const std::string&)> report_;
  CoordinatorPhase phase_ = CoordinatorPhase::kDeploying;
  std::uint32_t episode_ = 0;
  std::uint32_t first_ = 1;
  std::uint32_t interrupted_ = 0;
  std::uint32_t aborted_ = 0;
  bool stalled_ = false;         // n stalled
  bool stalled_before_ = false;  // n-1 stalled
};

}  // namespace brids::coordinator
