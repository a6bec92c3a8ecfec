// The in-process episode runner: the thesis protocol (table 3.3) for one seed in one process —
// N learners, the simulator and the coordinator's scoring and merging, all through the same
// library calls the distributed nodes make, in the same order.
#pragma once

#include <functional>
#include <memory>
#include <vector>

#include "agents/learning/learner.hpp"
#include "coordinator/coordinator.hpp"
#include "coordinator/sharing_window.hpp"
#include "idl/config/config_loader.hpp"
#include "simulator/world/world.hpp"

namespace brids::deploy {

// Called after every iteration (for trajectories and figures); 'world' is after the step.
struct FrameSample {
  std::uint32_t episode;
  std::uint32_t iteration;  // 1-based: the number of steps taken in this episode
  const sim::WorldState& world;
  double goal_distance_mm;
};
using FrameObserver = std::function<void(const FrameSample&)>;
using EpisodeObserver = std::function<void(const coordinator::EpisodeRecord&)>;

struct RunResult {
  std::vector<coordinator::EpisodeRecord> episodes;
  std::vector<agents::QTable> final_tables;  // agent id i+1 at index i
  // learning.evaluation.greedy_after_episode: evaluations[i] is the greedy evaluation episode
  // after training episode i + 1 (and its merge), on that episode's seed; agents and scores
  // empty, strategy "greedy". Empty without the option.
  std::vector<coordinator::EpisodeRecord> evaluations;
};

// Greedy evaluation: one episode of the world of 'cfg' reset with 'seed', every learner acting
// greedily on its table in 'tables' (agent id i+1 at index i): no exploration, no learning.
// Ties are broken with the learner's exploration stream of (seed, agent id), as the agent node's
// evaluation mode does. Learners and simulator are built once and reused.
class GreedyEvaluator {
 public:
  explicit GreedyEvaluator(const config::LoadedConfig& cfg);
  coordinator::EpisodeRecord Evaluate(const std::vector<const agents::QTable*>& tables,
                                      std::uint32_t episode, std::uint64_t seed,
                                      const FrameObserver& on_frame = {});

 private:
  config::LoadedConfig cfg_;
  Vec2 goal_;
  sim::Simulator sim_;
  std::vector<std::unique_ptr<agents::Learner>> learners_;
  std::vector<sim::RobotCommand> commands_;
};

class InProcessRun {
 public:
  // Builds learners, simulator and coordinator from (a copy of) 'cfg'; throws config::ConfigError
  // or fuzzy::FuzzyError for unusable configurations.
  //
  // sharing.every_iterations = K > 0 (in-process runner and study only so far): in an episode
  // that shares, the learners' tables are also scored and merged after every K-th iteration
  // (not the last), before the next frame is acted on, each learner's expertise on the rewards
  // scored since the last merge (a step's reward is scored when the next frame is acted on, so
  // the merge after step K has seen K - 1 of them); the merge after the episode scores the last
  // window. Traces and the episode's replay buffer carry on across a merge; with
  // learning.q.replay_before_each_share every learner replays the episode so far before it.
  explicit InProcessRun(const config::LoadedConfig& cfg);

  // Runs every episode of the configuration; 'on_evaluation_frame' sees the greedy evaluation
  // episodes' frames (learning.evaluation.greedy_after_episode).
  RunResult Run(const FrameObserver& on_frame = {}, const EpisodeObserver& on_episode = {},
                const FrameObserver& on_evaluation_frame = {});

  // The observation of agent 'index' (0-based) in a world state; with 'teammates' it carries
  // the other robots' positions (the state's teammate dimension reads them).
  static agents::Observation ObservationOf(const sim::WorldState& w, std::size_t index,
                                           const Vec2& goal, bool teammates = false);

 private:
  coordinator::EpisodeRecord RunEpisode(std::uint32_t episode, const FrameObserver& on_frame);

  // Scores the window since the last merge of every learner and merges ('out' of the
  // coordinator adopted by the learners); returns the coordinator's outcome.
  coordinator::EpisodeCoordinator::Outcome Share(std::uint32_t episode);

  config::LoadedConfig cfg_;  // owned: learners and coordinator are built from it
  std::unique_ptr<GreedyEvaluator> evaluator_;  // learning.evaluation.greedy_after_episode
  Vec2 goal_;
  sim::Simulator sim_;
  coordinator::EpisodeCoordinator coordinator_;
  std::vector<std::unique_ptr<agents::Learner>> learners_;
  coordinator::SharingWindow window_;  // sharing.every_iterations
  std::vector<sim::RobotCommand> commands_;
};

}  // namespace brids::deploy
