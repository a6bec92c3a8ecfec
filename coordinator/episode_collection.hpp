// Collecting one episode's inputs — its final frame (the outcome) and every taking-part
// learner's statistics and Q-table — with a deadline, and deciding who is absent and why.
// A plain library (no DDS, no clock: the caller passes the time); the coordinator node feeds
// it what arrives on the bus and asks it, after every wake-up, which phase the episode is in.
//
// Phases and transitions (all in Update):
//   kRunning     -> kCollecting   the final frame is in
//   kRunning     -> kStalled      no new frame for frame_stall_timeout while no e-stop is
//                                 engaged (FrameStallClock): the frame writer is stalled
//   kCollecting  -> kComplete     every taking-part learner contributed (statistics and table)
//                                 or is gone (its statistics writer lost liveliness)
//   kCollecting  -> kTimedOut     collect_timeout after the final frame, some still missing
// kComplete, kTimedOut and kStalled are final (what arrives later is not taken): Absent() then
// names every learner of the deployment that is not scored, each with one sentence saying why.
// A stalled episode scores no one (the node writes ABORT: every learner puts its table back to
// the episode's start), so every taking-part learner is absent with the stall as its reason.
//
// A learner whose statistics say it never observed anything (iterations 0 and
// unobserved_frames > 0: its robot or the insect was never seen during the episode) is not
// scored and not merged: it is absent with the reason "no observation" and its remark. Its
// table did not change in the episode, so giving it a weight would only pull the merge toward
// the initial values.
//
// Partial sums (sharing.partial_sums, Partial): a host's sum of several learners' tables stands
// for each of its sources' tables. The rule when its sources and the learners scored this
// episode do not match: a sum cannot be split, so a partial is used only when EVERY source is
// scored (takes part, its statistics in, it observed something); otherwise it is dropped and
// each of its sources that has no table of its own is absent, with a reason naming the source
// that broke it. A host killed mid-episode sends no partial: its learners' statistics writers
// go, so they are gone (not waited for); one that published nothing in time times out as any
// missing table does. So a partial never makes the collection wait longer than
// collect_timeout. A newer partial replaces any earlier one that shares a source.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "agents/node/partial_sum.hpp"
#include "coordinator/coordinator.hpp"
#include "coordinator/frame_stall.hpp"

namespace brids::coordinator {

// What the final frame of an episode says about it.
struct EpisodeOutcome {
  std::optional<std::uint32_t> arrival_iteration;
  std::uint32_t iterations = 0;
  double mean_goal_distance_mm = 0.0;
};

struct AbsentAgent {
  std::uint32_t agent_id = 0;
  std::string reason;  // one sentence fragment: "no statistics within 10.0 s of the final frame"
  friend bool operator==(const AbsentAgent&, const AbsentAgent&) = default;
};

class EpisodeCollection {
 public:
  using TimePoint = std::chrono::steady_clock::time_point;
  enum class Phase { kRunning, kCollecting, kComplete, kTimedOut, kStalled };
  struct Timeouts {
    std::chrono::duration<double> collect;      // runtime.collect_timeout_s
    std::chrono::duration<double> frame_stall;  // runtime.frame_stall_timeout_s
  };

  // 'agents': the deployment's learners 1..agents; 'taking_part': those listed in START
  // (the others are absent: down when it started); 'started': when START was written (the
  // stall clock runs from there).
  EpisodeCollection(std::uint32_t episode, std::uint32_t agents,
                    std::vector<std::uint32_t> taking_part, Timeouts timeouts, TimePoint started);

  // A frame of this episode numbered 'number' (the final one included): the stall clock.
  void Frame(std::uint32_t number, TimePoint now);
  // The e-stop as of 'now' (call after every wake): engaged, the stall clock does not run.
  void EStop(bool engaged, TimePoint now);
  void FinalFrame(const EpisodeOutcome& outcome, TimePoint now);
  // The newest statistics / table of 'agent' for this episode replace earlier ones.
  // 'unobserved_frames' and 'remark' as the learner sent them (wire::EpisodeStats).
  void Statistics(std::uint32_t agent, const agents::EpisodeStats& stats,
                  std::uint32_t unobserved_frames = 0, const std::string& remark = "");
  void Table(std::uint32_t agent, agents::QTable table);
  // A host's partial sum of its sources' tables (checked by the caller: sources in the
  // deployment, this episode).
  void Partial(agents::PartialSum partial);
  // Its statistics writer lost liveliness (the process is gone): not waited for.
  void Gone(std::uint32_t agent);

  // The phase at 'now' (the transitions above).
  Phase Update(TimePoint now);
  [[nodiscard]] Phase phase() const { return phase_; }
  [[nodiscard]] std::uint32_t episode() const { return episode_; }
  // Those listed in START, in the order given.
  [[nodiscard]] const std::vector<std::uint32_t>& taking_part() const { return taking_part_; }
  [[nodiscard]] const std::optional<EpisodeOutcome>& outcome() const { return outcome_; }
  [[nodiscard]] const FrameStallClock& stall() const { return stall_; }
  // When the phase changes if nothing arrives: kRunning, the stall deadline (nullopt while an
  // e-stop is engaged); kCollecting, when the collection gives up on the missing learners.
  [[nodiscard]] std::optional<TimePoint> deadline() const;

  // kComplete, kTimedOut or kStalled: the scored learners' contributions in agent-id order
  // (pointing into this object's tables), and every other learner of the deployment with its
  // reason.
  // A contribution whose table is in a partial sum has table nullptr; Partials() are those
  // partials (each of whose sources is scored).
  [[nodiscard]] std::vector<Contribution> Contributions() const;
  [[nodiscard]] std::vector<agents::PartialSum> Partials() const;
  [[nodiscard]] std::vector<AbsentAgent> Absent() const;

  // The episode's record from its outcome, the coordinator's scores and merge and Absent().
  [[nodiscard]] EpisodeRecord Record(std::uint64_t seed, const std::string& strategy,
                                     const EpisodeCoordinator::Outcome& out,
                                     std::uint32_t interrupted_attempts) const;

  // One sentence for the periodic progress line while it waits, e.g. "Episode 2 is waiting
  // for its final frame (frame 9 is its newest; 21.0 s left of runtime.frame_stall_timeout_s
  // 30.0 s)." or "Episode 2 has its final frame and waits for agent 3's
  // statistics and Q-table (4.0 s left of runtime.collect_timeout_s 10.0 s)."
  [[nodiscard]] std::string Waiting(TimePoint now) const;

 private:
  [[nodiscard]] bool Settled() const;  // a final phase: nothing more is taken
  [[nodiscard]] bool Scored(std::uint32_t agent) const;
  [[nodiscard]] bool TakesPart(std::uint32_t agent) const;
  [[nodiscard]] std::string Missing(std::uint32_t agent) const;  // "" when it contributed
  // The partial sum holding 'agent''s table (nullptr: none).
  [[nodiscard]] const agents::PartialSum* PartialOf(std::uint32_t agent) const;
  // A source of 'p' that is not scored on its own terms ("" when every one is): takes part,
  // statistics in, observed something.
  [[nodiscard]] std::string Breaks(const agents::PartialSum& p) const;
  // Scored on its own terms, not counting partials: takes part, has statistics, observed.
  [[nodiscard]] bool Eligible(std::uint32_t agent) const;
  // It has a usable table: in a partial sum none of whose sources breaks it, or its own.
  [[nodiscard]] bool HasTable(std::uint32_t agent) const;

  std::uint32_t episode_;
  std::uint32_t agents_;
  std::vector<std::uint32_t> taking_part_;
  std::chrono::duration<double> timeout_;  // collect
  FrameStallClock stall_;
  Phase phase_ = Phase::kRunning;
  std::optional<EpisodeOutcome> outcome_;
  TimePoint final_at_{};
  struct Stats {
    agents::EpisodeStats stats;
    std::uint32_t unobserved_frames = 0;
    std::string remark;
  };
  std::map<std::uint32_t, Stats> stats_;
  std::map<std::uint32_t, agents::QTable> tables_;
  std::map<std::uint32_t, agents::PartialSum> partials_;  // by first source
  std::set<std::uint32_t> gone_;
};

// "no observation" applies: the learner saw nothing in the episode.
[[nodiscard]] bool NeverObserved(const agents::EpisodeStats& s, std::uint32_t unobserved_frames);

}  // namespace brids::coordinator
