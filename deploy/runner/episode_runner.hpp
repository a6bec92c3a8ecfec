// The in-process episode runner: the thesis protocol (table 3.3) for one seed in one process —
// N learners, the simulator and the coordinator's scoring and merging, all through the same
// library calls the distributed nodes make, in the same order.
#pragma once

#include <functional>
#include <vector>

#include "agents/learning/learner.hpp"
#include "coordinator/coordinator.hpp"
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
};

class InProcessRun {
 public:
  // Builds learners, simulator and coordinator from (a copy of) 'cfg'; throws config::ConfigError or
  // fuzzy::FuzzyError for unusable configurations.
  explicit InProcessRun(const config::LoadedConfig& cfg);

  // Runs every episode of the configuration.
  RunResult Run(const FrameObserver& on_frame = {}, const EpisodeObserver& on_episode = {});

  // The observation of agent 'index' (0-based) in a world state.
  static agents::Observation ObservationOf(const sim::WorldState& w, std::size_t index,
                                           const Vec2& goal);

 private:
  coordinator::EpisodeRecord RunEpisode(std::uint32_t episode, const FrameObserver& on_frame);

  config::LoadedConfig cfg_;  // owned: learners and coordinator are built from it
  Vec2 goal_;
  sim::Simulator sim_;
  coordinator::EpisodeCoordinator coordinator_;
  std::vector<std::unique_ptr<agents::Learner>> learners_;
  std::vector<sim::RobotCommand> commands_;
};

}  // namespace brids::deploy
