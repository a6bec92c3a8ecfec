// One robot's learner across frames and episodes (thesis table 3.3, steps 2.2(1)-(5)).
//
// Per frame k of an episode the learner is given its observation; for k > 0 it first scores
// its previous action (reward of the insect's move from frame k-1 to k, with the configured
// credit), updates Q(s_{k-1}, a_{k-1}) toward s_k, then picks an epsilon-greedy action for
// frame k. The in-process runner and the distributed agent node drive this same class, which
// is what makes a lockstep distributed run reproduce the in-process numbers exactly.
//
// Heterogeneous agents (config world.agent, the profile with this agent's id): with a pose
// error the learner perceives its own position as true + bias + N(0, pose_noise^2) per axis
// (drawn every frame from RandomStream(episode_seed, "pose", id)); its state and its credit
// use the perceived position, its move is the chosen displacement from the true position (the
// robot executes the step, it only mislocates itself). With fresh_from_episode = K the Q-table
// and visit counts are reset to initial Q when episode K begins (a newcomer).
//
// Beyond the thesis (issue 20; learning.q, defaults = the thesis's one-step Q-learning):
// - Watkins Q(lambda) (trace_lambda > 0): the TD error of step k,
//   delta = r + gamma * max_a Q(s_k, a) - Q(s_{k-1}, a_{k-1}), updates every pair with a trace,
//   Q += alpha * delta * e, after e(s_{k-1}, a_{k-1}) = 1 (replacing traces); then, once a_k is
//   chosen, every trace is multiplied by gamma * lambda when a_k is greedy (Q(s_k, a_k) is the
//   row's maximum) and all are cut when it is not. Traces below 1e-6 are dropped; a terminal
//   step uses delta = r - Q. Only the pair taken counts a visit.
// - Dyna-style replay (replay_sweeps = n > 0): EndEpisode replays the episode's transitions
//   (s, a, r, s') n times with eq. 2.1 (backward: last first, or forward), after the last
//   real update and so before the table is published or merged; replay counts no visits.
//   ReplayEpisodeSoFar does the same mid-episode, before a merge within it.
// - Replay memory (replay_memory_episodes = m > 0): every replay sweep first replays the
//   transitions of the last m completed episodes (oldest episode first, each in replay_order),
//   then the current episode's.
// - Replay after the merge (replay_sweeps_after_merge = n > 0): BeginEpisode of the episode
//   after a completed one replays that episode's transitions and its memory (the last m + 1
//   completed episodes, oldest first) n times on the table the learner then holds: the merged
//   table, since both the in-process runner and the agent node adopt it before BeginEpisode.
//   Once per completed episode (an aborted episode's rerun does not replay again). A
//   newcomer's reset (fresh_from_episode) empties the memory, so nothing is replayed.
// - The teammate dimension of the state (learning.state.teammate_bearings) reads
//   Observation::teammates; see state_space.hpp.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <vector>

#include "agents/learning/q_table.hpp"
#include "agents/learning/reward.hpp"
#include "agents/learning/state_space.hpp"
#include "idl/config/config_loader.hpp"
#include "idl/core/random_stream.hpp"

namespace brids::agents {

// Expertise inputs of one episode (eq. 3.1-3.3) plus the sums WSS's expertness measures need
// (table 2.1).
struct EpisodeStats {
  std::uint32_t iterations = 0;
  double sum_reward = 0.0;
  double sum_abs_reward = 0.0;
  double sum_positive = 0.0;      // sum of r > 0
  double sum_negative = 0.0;      // sum of -r for r < 0
  std::uint32_t nonnegative = 0;  // count of r >= 0 (eq. 3.2 counts 0 as positive)

  void Add(double r);
  [[nodiscard]] double average_reward() const;      // eq. 3.1
  [[nodiscard]] double positive_fraction() const;   // eq. 3.2
  [[nodiscard]] double abs_average_reward() const;  // eq. 3.3
};

struct Decision {
  std::uint32_t action;
  Vec2 target;  // where the action sends the robot
  bool hold;    // the "stay" action
};

// In lockstep (and in-process) runs a robot moves at most its max wheel speed x
// world.iteration_period_s per iteration, so a compass step longer than that would be clipped
// to it and the step taken would not be the step configured: refused, with a ConfigError
// naming the file, learning.actions.step_mm, the step and the limit (32.2 mm for the e-puck at
// 0.25 s). Per-robot handicaps (world.agent speed_factor) clip by design and are not checked.
// REAL_TIME actions are targets driven to over several frames, so the Learner checks only in
// LOCKSTEP.
void CheckStepReachable(const config::LoadedConfig& cfg);

// One replayed step: (s, a, r, s'), s' none when terminal.
struct Transition {
  std::uint32_t state, action;
  double reward;
  std::optional<std::uint32_t> next;  // none: terminal
};

// What a learner holds besides its table between two episodes, and a checkpoint must keep so
// that a learner resumed from it continues exactly as the one that wrote it: the replay memory
// (completed episodes' transitions, oldest first) and whether a replay after the merge is due.
struct ReplayMemory {
  std::deque<std::vector<Transition>> episodes;
  bool replay_after_merge_due = false;
};

class Learner {
 public:
  Learner(const config::LoadedConfig& cfg, std::uint32_t agent_id);
  Learner(const Learner&) = delete;
  Learner& operator=(const Learner&) = delete;

  // Starts episode 'episode' (1-based) with its seed: resets per-episode statistics, sets the
  // exploration rate and the exploration stream RandomStream(episode_seed, "explore", id).
  void BeginEpisode(std::uint32_t episode, std::uint64_t episode_seed);
  // Frame k's observation -> the action for frame k (and, for k > 0, the learning update).
  Decision Act(const Observation& obs);
  // The final frame of the episode: scores and learns the last action, takes no new one.
  // 'terminal' (arrival with end_on_arrival) updates without bootstrapping.
  void EndEpisode(const Observation& obs, bool terminal);
  // Before a merge within the episode (sharing.every_iterations with
  // learning.q.replay_before_each_share): replays the episode's transitions so far, as
  // EndEpisode does (the pending action, not yet scored, is not among them). Nothing in
  // evaluation mode or without replay_sweeps.
  void ReplayEpisodeSoFar();
  // An ABORT of the current episode (the distributed agent): the learner back to what
  // BeginEpisode left — its table, and its replay memory without this attempt (even one that
  // already ended), with no replay after the merge due — so BeginEpisode of the rerun starts
  // it exactly as the aborted attempt started.
  void RollBackEpisode();

  // Between episodes (after EndEpisode and any merge, before the next BeginEpisode): the replay
  // state a checkpoint keeps, and putting it back in a learner resumed from that checkpoint.
  [[nodiscard]] ReplayMemory replay_memory() const { return {memory_, replay_after_merge_due_}; }
  void RestoreReplayMemory(ReplayMemory m);

  // What the learner perceives of 'obs' (its own position with the profile's pose error).
  // Draws this frame's pose noise, so call it once per frame; Act and EndEpisode call it.
  Observation Perceive(const Observation& obs);

  // Greedy evaluation (no exploration, no learning), e.g. for a saved table.
  void SetEvaluationMode(bool on) { evaluate_ = on; }

  [[nodiscard]] std::uint32_t id() const { return id_; }
  [[nodiscard]] const EpisodeStats& stats() const { return stats_; }
  [[nodiscard]] const QTable& table() const { return q_; }
  QTable& mutable_table() { return q_; }
  [[nodiscard]] const StateSpace& states() const { return states_; }
  [[nodiscard]] const ActionSet& actions() const { return actions_; }
  [[nodiscard]] double epsilon() const { return epsilon_; }
  [[nodiscard]] double last_reward() const { return last_reward_; }

 private:
  void Learn(const Observation& obs, std::optional<std::uint32_t> next_state);
  // Q(lambda): after choosing 'action' in 'state', decay the traces or cut them.
  void DecayTraces(std::uint32_t state, std::uint32_t action);
  // 'sweeps' times: the remembered episodes (oldest first), then this episode's transitions.
  void Replay(std::uint32_t sweeps);

  config::Config cfg_;
  std::uint32_t id_;
  StateSpace states_;
  ActionSet actions_;
  QTable q_;
  std::unique_ptr<RewardFunction> reward_;
  RandomStream explore_{0, "explore", 0};
  RandomStream pose_rng_{0, "pose", 0};
  Vec2 pose_bias_{0, 0};
  double pose_noise_mm_ = 0.0;
  std::uint32_t fresh_from_episode_ = 0;
  double epsilon_ = 0.0;
  bool evaluate_ = false;
  EpisodeStats stats_;
  double last_reward_ = 0.0;
  // The previous frame, while an action is outstanding.
  struct Pending {
    std::uint32_t state;
    std::uint32_t action;
    Vec2 insect;
    double goal_bearing;  // Bearing(insect, goal), for the reward of this action
  };
  std::optional<Pending> pending_;
  struct Trace {
    std::uint32_t state, action;
    double e;
  };
  std::vector<Trace> traces_;  // Q(lambda): the pairs with a nonzero trace
  std::vector<Transition> episode_;  // replay: this episode's transitions, in order
  // Replay memory: completed episodes' transitions, oldest first (at most m + 1 between an
  // episode's end and the next BeginEpisode, m during an episode).
  std::deque<std::vector<Transition>> memory_;
  QTable start_q_;                   // the table as BeginEpisode left it (RollBackEpisode)
  std::size_t start_memory_ = 0;     // memory_.size() then
  bool replay_after_merge_due_ = false;  // a completed episode not yet replayed after its merge
  // One pass over 'transitions' with eq. 2.1, in replay_order.
  void ReplayOne(const std::vector<Transition>& transitions);
};

}  // namespace brids::agents
