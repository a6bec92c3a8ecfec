#include "deploy/runner/episode_runner.hpp"

namespace brids::deploy {
namespace {

bool WantsTeammates(const config::LoadedConfig& cfg) {
  return cfg.config.learning().state().teammate_bearings() > 0;
}

// One episode's frames: every learner acts on frame k (agent-id order), the simulator steps;
// the learners' EndEpisode on the final frame. Fills arrival, iterations and mean distance.
void PlayEpisode(const config::LoadedConfig& cfg, const Vec2& goal, sim::Simulator& sim,
                 std::vector<std::unique_ptr<agents::Learner>>& learners,
                 std::vector<sim::RobotCommand>& commands, coordinator::EpisodeRecord& rec,
                 const FrameObserver& on_frame,
                 const std::function<void(std::uint32_t)>& after_step = {}) {
  const config::Episode& ep = cfg.config.episode();
  const bool teammates = WantsTeammates(cfg);
  double distance_sum = 0.0;
  for (std::uint32_t k = 0; k < ep.iterations(); ++k) {
    for (std::size_t i = 0; i < learners.size(); ++i) {
      const agents::Decision d =
          learners[i]->Act(InProcessRun::ObservationOf(sim.state(), i, goal, teammates));
      commands[i] = {d.target, d.hold, false};
    }
    sim.Step(commands);
    const double distance = sim.InsectGoalDistance();
    distance_sum += distance;
    rec.iterations = k + 1;
    if (!rec.arrival_iteration && sim.InsectArrived()) rec.arrival_iteration = k + 1;
    if (on_frame) on_frame({rec.episode, k + 1, sim.state(), distance});
    if (rec.arrival_iteration && ep.end_on_arrival()) break;
    if (after_step && k + 1 < ep.iterations()) after_step(k + 1);
  }
  const bool terminal = rec.arrival_iteration.has_value() && ep.end_on_arrival();
  for (std::size_t i = 0; i < learners.size(); ++i) {
    learners[i]->EndEpisode(InProcessRun::ObservationOf(sim.state(), i, goal, teammates), terminal);
  }
  rec.mean_goal_distance_mm = distance_sum / rec.iterations;
}

}  // namespace

GreedyEvaluator::GreedyEvaluator(const config::LoadedConfig& cfg)
    : cfg_(cfg),
      goal_(cfg_.config.world().goal().x_mm(), cfg_.config.world().goal().y_mm()),
      sim_(cfg_.config.world(), cfg_.config.episode().agents()),
      commands_(cfg_.config.episode().agents()) {
  for (std::uint32_t id = 1; id <= cfg_.config.episode().agents(); ++id) {
    learners_.push_back(std::make_unique<agents::Learner>(cfg_, id));
    learners_.back()->SetEvaluationMode(true);
  }
}

coordinator::EpisodeRecord GreedyEvaluator::Evaluate(
    const std::vector<const agents::QTable*>& tables, std::uint32_t episode, std::uint64_t seed,
    const FrameObserver& on_frame) {
  if (tables.size() != learners_.size()) {
    throw std::invalid_argument("greedy evaluation: " + std::to_string(tables.size()) +
                                " tables for " + std::to_string(learners_.size()) + " agents");
  }
  sim_.Reset(seed);
  for (std::size_t i = 0; i < learners_.size(); ++i) {
    learners_[i]->BeginEpisode(episode, seed);  // before the table: a newcomer's reset
    learners_[i]->mutable_table().SetValues(tables[i]->values());
  }
  coordinator::EpisodeRecord rec;
  rec.episode = episode;
  rec.seed = seed;
  rec.strategy = "greedy";
  PlayEpisode(cfg_, goal_, sim_, learners_, commands_, rec, on_frame);
  return rec;
}

InProcessRun::InProcessRun(const config::LoadedConfig& cfg)
    : cfg_(cfg),
      goal_(cfg_.config.world().goal().x_mm(), cfg_.config.world().goal().y_mm()),
      sim_(cfg_.config.world(), cfg_.config.episode().agents()),
      coordinator_(cfg_),
      window_(cfg_.config.episode().agents()),
      commands_(cfg_.config.episode().agents()) {
  for (std::uint32_t id = 1; id <= cfg_.config.episode().agents(); ++id) {
    learners_.push_back(std::make_unique<agents::Learner>(cfg_, id));
  }
  if (cfg_.config.learning().evaluation().greedy_after_episode()) {
    evaluator_ = std::make_unique<GreedyEvaluator>(cfg_);
  }
}

agents::Observation InProcessRun::ObservationOf(const sim::WorldState& w, std::size_t index,
                                                const Vec2& goal, bool teammates) {
  agents::Observation o{w.robots[index].position, w.insect.position, goal};
  if (teammates) {
    for (std::size_t j = 0; j < w.robots.size(); ++j) {
      if (j != index) o.teammates.push_back(w.robots[j].position);
    }
  }
  return o;
}

coordinator::EpisodeCoordinator::Outcome InProcessRun::Share(std::uint32_t episode) {
  std::vector<coordinator::Contribution> so_far;
  for (const auto& l : learners_) so_far.push_back({l->id(), &l->table(), l->stats(), 0.0});
  // Without sharing within the episode the window is the whole episode: the thesis's scores.
  coordinator::EpisodeCoordinator::Outcome out =
      coordinator_.FinishEpisode(episode, window_.Close(std::move(so_far)));
  for (std::size_t i = 0; i < out.merged.size(); ++i) {
    learners_[i]->mutable_table().SetValues(out.merged[i].values);
  }
  return out;
}

coordinator::EpisodeRecord InProcessRun::RunEpisode(std::uint32_t episode,
                                                    const FrameObserver& on_frame) {
  const std::uint64_t seed = coordinator_.EpisodeSeed(episode);
  sim_.Reset(seed);
  for (auto& l : learners_) l->BeginEpisode(episode, seed);
  window_.Restart();

  coordinator::EpisodeRecord rec;
  rec.episode = episode;
  rec.seed = seed;
  rec.strategy = coordinator_.strategy().name();
  const std::uint32_t iterations = cfg_.config.episode().iterations();
  std::function<void(std::uint32_t)> within;
  if (coordinator_.share_every() > 0) {
    const bool replay = cfg_.config.learning().q().replay_before_each_share();
    within = [&, replay](std::uint32_t k) {
      if (!coordinator_.SharesWithin(episode, k, iterations)) return;
      if (replay) {
        for (auto& l : learners_) l->ReplayEpisodeSoFar();
      }
      (void)Share(episode);
    };
  }
  PlayEpisode(cfg_, goal_, sim_, learners_, commands_, rec, on_frame, within);

  coordinator::EpisodeCoordinator::Outcome out = Share(episode);
  rec.agents = std::move(out.agents);
  rec.shared = !out.merged.empty();
  return rec;
}

RunResult InProcessRun::Run(const FrameObserver& on_frame, const EpisodeObserver& on_episode,
                            const FrameObserver& on_evaluation_frame) {
  RunResult result;
  for (std::uint32_t e = 1; e <= cfg_.config.episode().episodes(); ++e) {
    result.episodes.push_back(RunEpisode(e, on_frame));
    if (evaluator_) {
      std::vector<const agents::QTable*> tables;
      for (const auto& l : learners_) tables.push_back(&l->table());
      result.evaluations.push_back(
          evaluator_->Evaluate(tables, e, result.episodes.back().seed, on_evaluation_frame));
    }
    if (on_episode) on_episode(result.episodes.back());
  }
  for (const auto& l : learners_) result.final_tables.push_back(l->table());
  return result;
}

}  // namespace brids::deploy
