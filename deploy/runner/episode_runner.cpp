#include "deploy/runner/episode_runner.hpp"

namespace brids::deploy {

InProcessRun::InProcessRun(const config::LoadedConfig& cfg)
    : cfg_(cfg),
      goal_(cfg_.config.world().goal().x_mm(), cfg_.config.world().goal().y_mm()),
      sim_(cfg_.config.world(), cfg_.config.episode().agents()),
      coordinator_(cfg_),
      commands_(cfg_.config.episode().agents()) {
  for (std::uint32_t id = 1; id <= cfg_.config.episode().agents(); ++id) {
    learners_.push_back(std::make_unique<agents::Learner>(cfg_, id));
  }
}

agents::Observation InProcessRun::ObservationOf(const sim::WorldState& w, std::size_t index,
                                                const Vec2& goal) {
  return {w.robots[index].position, w.insect.position, goal};
}

coordinator::EpisodeRecord InProcessRun::RunEpisode(std::uint32_t episode,
                                                    const FrameObserver& on_frame) {
  const std::uint64_t seed = coordinator_.EpisodeSeed(episode);
  const config::Episode& ep = cfg_.config.episode();
  sim_.Reset(seed);
  for (auto& l : learners_) l->BeginEpisode(episode, seed);

  coordinator::EpisodeRecord rec;
  rec.episode = episode;
  rec.seed = seed;
  rec.strategy = coordinator_.strategy().name();
  double distance_sum = 0.0;
  for (std::uint32_t k = 0; k < ep.iterations(); ++k) {
    for (std::size_t i = 0; i < learners_.size(); ++i) {
      const agents::Decision d = learners_[i]->Act(ObservationOf(sim_.state(), i, goal_));
      commands_[i] = {d.target, d.hold, false};
    }
    sim_.Step(commands_);
    const double distance = sim_.InsectGoalDistance();
    distance_sum += distance;
    rec.iterations = k + 1;
    if (!rec.arrival_iteration && sim_.InsectArrived()) rec.arrival_iteration = k + 1;
    if (on_frame) on_frame({episode, k + 1, sim_.state(), distance});
    if (rec.arrival_iteration && ep.end_on_arrival()) break;
  }
  const bool terminal = rec.arrival_iteration.has_value() && ep.end_on_arrival();
  for (std::size_t i = 0; i < learners_.size(); ++i) {
    learners_[i]->EndEpisode(ObservationOf(sim_.state(), i, goal_), terminal);
  }
  rec.mean_goal_distance_mm = distance_sum / rec.iterations;

  std::vector<coordinator::Contribution> contributions;
  for (const auto& l : learners_) contributions.push_back({l->id(), &l->table(), l->stats(), 0.0});
  coordinator::EpisodeCoordinator::Outcome out =
      coordinator_.FinishEpisode(episode, std::move(contributions));
  rec.agents = std::move(out.agents);
  rec.shared = !out.merged.empty();
  for (std::size_t i = 0; i < out.merged.size(); ++i) {
    learners_[i]->mutable_table().SetValues(out.merged[i].values);
  }
  return rec;
}

RunResult InProcessRun::Run(const FrameObserver& on_frame, const EpisodeObserver& on_episode) {
  RunResult result;
  for (std::uint32_t e = 1; e <= cfg_.config.episode().episodes(); ++e) {
    result.episodes.push_back(RunEpisode(e, on_frame));
    if (on_episode) on_episode(result.episodes.back());
  }
  for (const auto& l : learners_) result.final_tables.push_back(l->table());
  return result;
}

}  // namespace brids::deploy
