// The agent node's episode cycle as one phase type and its transitions (agent_node.hpp says
// what the node does around them). A plain library: no DDS, no clock. The node feeds it what
// arrives (START, ABORT, frames) and what it did (acted, finished, settled its table), and does
// what the answer says; every transition is reported as one sentence (the node logs it at debug
// level).
//
// Phases (of the current episode e; kIdle: none yet):
//   kIdle      this process has begun no episode yet
//   kRunning   in e: acting on its frames
//   kFinished  e's statistics and table published; e shares, and its merged table is not in
//   kSettled   e over and its end-of-episode table final: merged table adopted, own table kept
//              (e does not share, evaluation mode, recorded absent), or e sat out
//   kAborted   e aborted: the table is back to e's start; START e may come again
//
// What the agent does when X arrives in phase Y (S = the pending START's episode, n = a START's
// or ABORT's episode, f = a frame of e; anything else is ignored):
//
//   X \ Y          kIdle      kRunning                  kFinished     kSettled     kAborted
//   START n > e    pend       pend; lockstep: e went    pend          pend         pend
//                             on without it -> kSettled
//   START n = e    -          -                         -             -            pend
//   ABORT n = S    forget S   forget S                  forget S      forget S     forget S
//   ABORT n = e    -          roll back -> kAborted     roll back     roll back    -
//                                                       -> kAborted   -> kAborted
//   begin S        begin      (waits)                   waits if S =  begin        begin (real
//   -> kRunning    (lockstep                            e+1, else                  time: drop the
//                  training:                            begin                      attempt first)
//                  resume its
//                  checkpoint)
//   frame f        -          lockstep: sit out if f>0  -             -            -
//                             and no action yet in the
//                             run -> kSettled; act on
//                             f > last or first f = 0;
//                             write the action again on
//                             the frame acted on
//   final frame    -          finish -> kFinished (e shares, training) or kSettled
//   merged / absent -         -                         -> kSettled   -            -
// (ABORT of the pending START is checked before ABORT of e.)
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

namespace brids::agents {

enum class AgentPhase { kIdle, kRunning, kFinished, kSettled, kAborted };
std::string_view NameOf(AgentPhase phase);

class AgentPhaseMachine {
 public:
  struct Settings {
    std::int32_t agent_id = 0;
    bool lockstep = true;
    bool evaluating = false;         // no learning: no merged table is ever adopted
    std::uint32_t share_period = 1;  // sharing.period_episodes: e shares when e % period == 0
  };
  // What to do with a START.
  enum class OnStart {
    kIgnore,
    kPend,        // keep it until it can begin (Begin)
    kPendGoneOn,  // lockstep: the coordinator went on, e is over without this agent (now
                  // kSettled: no merged table comes for it); keep the START
  };
  // What to do with an ABORT.
  enum class OnAbort {
    kIgnore,
    kForgetStart,  // the pending START was never begun: forget it
    kRollBack,     // the table back to e's start, the attempt's poses and frames dropped
  };
  // What to do with a lockstep frame of the current episode.
  enum class OnFrame {
    kIgnore,       // not now (another episode, handled already, or not running): keep it
    kSitOut,       // e is under way without this process (it came up mid-episode): kSettled
    kHandle,       // act on it (or, the final frame, finish the episode on it)
    kActionAgain,  // the frame it acted on, published again: the same action again
  };
  // What Begin did beyond beginning S.
  struct Begun {
    bool resume = false;        // this process's first episode, lockstep training: its checkpoint
    bool drop_attempt = false;  // real time, a rerun of the aborted e: the attempt's poses go
  };

  // 'report' gets one sentence per transition ("" callback: none).
  explicit AgentPhaseMachine(Settings settings,
                             std::function<void(const std::string&)> report = {});

  [[nodiscard]] AgentPhase phase() const { return phase_; }
  [[nodiscard]] std::uint32_t episode() const { return episode_; }  // e (0: none)
  [[nodiscard]] bool running() const { return phase_ == AgentPhase::kRunning; }
  [[nodiscard]] std::uint32_t last_frame() const { return last_frame_; }
  [[nodiscard]] bool acted_in_episode() const { return acted_in_episode_; }
  [[nodiscard]] bool acted_in_run() const { return acted_in_run_; }

  OnStart Start(std::uint32_t n);
  // 'pending': the episode of the START not yet begun, if any.
  OnAbort Abort(std::uint32_t n, std::optional<std::uint32_t> pending);
  // Whether START 'n' can begin now: not while e runs, nor while e's merged table is due and
  // n follows e.
  [[nodiscard]] bool CanBegin(std::uint32_t n) const;
  // Begins episode 'n' (CanBegin(n) holds): kRunning.
  Begun Begin(std::uint32_t n);
  [[nodiscard]] OnFrame Frame(std::uint32_t episode, std::uint32_t number) const;
  // Real time: a decision on 'frame' is a new one (not a second on the frame acted on).
  [[nodiscard]] bool FreshFrame(std::uint32_t frame) const;
  // The agent acted on 'frame' of e.
  void Acted(std::uint32_t frame);
  // kSitOut answered: e is under way without this process.
  void SatOut(std::uint32_t frame);
  // The final frame handled, statistics and table published: kFinished or kSettled.
  void Finished(std::uint32_t frame);
  // kFinished: the merged table adopted, or the coordinator recorded this agent absent from e
  // ('why'): kSettled.
  void Settled(const std::string& why);

 private:
  void MoveTo(AgentPhase to, const std::string& why);
  [[nodiscard]] bool Shares(std::uint32_t episode) const;

  Settings settings_;
  std::function<void(const std::string&)> report_;
  AgentPhase phase_ = AgentPhase::kIdle;
  std::uint32_t episode_ = 0;
  std::uint32_t last_frame_ = 0;
  bool acted_in_episode_ = false;
  bool acted_in_run_ = false;
};

}  // namespace brids::agents
