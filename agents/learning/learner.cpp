#include "agents/learning/learner.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "simulator/kinematics/diff_drive.hpp"

namespace brids::agents {

void EpisodeStats::Add(double r) {
  ++iterations;
  sum_reward += r;
  sum_abs_reward += std::abs(r);
  if (r > 0) sum_positive += r;
  if (r < 0) sum_negative -= r;
  if (r >= 0) ++nonnegative;
}

double EpisodeStats::average_reward() const {
  return iterations == 0 ? 0.0 : sum_reward / iterations;
}
double EpisodeStats::positive_fraction() const {
  return iterations == 0 ? 0.0 : static_cast<double>(nonnegative) / iterations;
}
double EpisodeStats::abs_average_reward() const {
  return iterations == 0 ? 0.0 : sum_abs_reward / iterations;
}

void CheckStepReachable(const config::LoadedConfig& cfg) {
  const config::World& w = cfg.config.world();
  const double max_move =
      sim::DiffDriveParams::FromConfig(w.robot()).max_speed_mm_s() * w.iteration_period_s();
  try {
    ActionSet(cfg.config.learning().actions()).CheckReachable(max_move);
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(cfg.file.string() + ": " + e.what());
  }
}

Learner::Learner(const config::LoadedConfig& cfg, std::uint32_t agent_id)
    : cfg_(cfg.config),
      id_(agent_id),
      states_(cfg.config.learning().state(), cfg.config.world().robot().body_radius_mm(),
              cfg.config.world().insect().body_radius_mm()),
      actions_(cfg.config.learning().actions()),
      q_(states_.size(), actions_.size(), cfg.config.learning().q().initial_q()),
      reward_(MakeRewardFunction(cfg)),
      start_q_(q_) {
  if (cfg.config.runtime().mode() == config::Runtime::LOCKSTEP) CheckStepReachable(cfg);
  for (const config::AgentProfile& a : cfg.config.world().agent()) {
    if (a.id() != agent_id) continue;
    pose_bias_ = Vec2(a.pose_bias_x_mm(), a.pose_bias_y_mm());
    pose_noise_mm_ = a.pose_noise_mm();
    fresh_from_episode_ = a.fresh_from_episode();
  }
}

Observation Learner::Perceive(const Observation& obs) {
  Observation seen = obs;
  seen.robot += pose_bias_;
  if (pose_noise_mm_ > 0.0) {
    seen.robot +=
        Vec2(pose_rng_.Normal(0.0, pose_noise_mm_), pose_rng_.Normal(0.0, pose_noise_mm_));
  }
  return seen;
}

void Learner::BeginEpisode(std::uint32_t episode, std::uint64_t episode_seed) {
  const config::QLearning& q = cfg_.learning().q();
  epsilon_ = std::max(q.epsilon_min(),
                      q.epsilon() * std::pow(q.epsilon_decay(), static_cast<double>(episode) - 1));
  explore_ = RandomStream(episode_seed, "explore", id_);
  pose_rng_ = RandomStream(episode_seed, "pose", id_);
  if (episode == fresh_from_episode_) {
    q_ = QTable(states_.size(), actions_.size(), q.initial_q());
    memory_.clear();  // a newcomer remembers nothing either
  }
  if (replay_after_merge_due_ && !evaluate_) {
    // On the table this episode starts with: the merged one, adopted before BeginEpisode.
    for (std::uint32_t sweep = 0; sweep < q.replay_sweeps_after_merge(); ++sweep) {
      for (const auto& past : memory_) ReplayOne(past);
    }
  }
  replay_after_merge_due_ = false;
  while (memory_.size() > q.replay_memory_episodes()) memory_.pop_front();
  stats_ = {};
  pending_.reset();
  traces_.clear();
  episode_.clear();
  last_reward_ = 0.0;
  start_q_ = q_;
  start_memory_ = memory_.size();
}

void Learner::RollBackEpisode() {
  q_ = start_q_;
  while (memory_.size() > start_memory_) memory_.pop_back();
  replay_after_merge_due_ = false;
  stats_ = {};
  pending_.reset();
  traces_.clear();
  episode_.clear();
}

void Learner::RestoreReplayMemory(ReplayMemory m) {
  memory_ = std::move(m.episodes);
  replay_after_merge_due_ = m.replay_after_merge_due;
}

void Learner::Learn(const Observation& obs, std::optional<std::uint32_t> next_state) {
  if (!pending_) return;
  // The reward inputs only for a robot that earns the step's reward (the same value either way).
  const double r = EarnsCredit(cfg_, obs.robot, pending_->insect)
                       ? (*reward_)(ComputeRewardInputs(pending_->insect, pending_->goal_bearing,
                                                        obs.insect, obs.goal))
                       : 0.0;
  last_reward_ = r;
  stats_.Add(r);
  if (!evaluate_) {
    const config::QLearning& q = cfg_.learning().q();
    const std::uint32_t s = pending_->state;
    const std::uint32_t a = pending_->action;
    if (q.trace_lambda() > 0.0) {
      const double target = next_state ? r + q.gamma() * q_.MaxValue(*next_state) : r;
      const double delta = target - q_.at(s, a);
      auto it = std::find_if(traces_.begin(), traces_.end(),
                             [&](const Trace& t) { return t.state == s && t.action == a; });
      if (it == traces_.end()) {
        traces_.push_back({s, a, 1.0});
      } else {
        it->e = 1.0;
      }
      for (const Trace& t : traces_) q_.Add(t.state, t.action, q.alpha() * delta * t.e);
      q_.CountVisit(s, a);
    } else if (next_state) {
      q_.Update(s, a, r, *next_state, q.alpha(), q.gamma());
    } else {
      q_.UpdateTerminal(s, a, r, q.alpha());
    }
    if (q.replay_sweeps() > 0 || q.replay_sweeps_after_merge() > 0) {
      episode_.push_back({s, a, r, next_state});
    }
  }
  pending_.reset();
}

void Learner::DecayTraces(std::uint32_t state, std::uint32_t action) {
  if (traces_.empty()) return;
  if (q_.at(state, action) != q_.MaxValue(state)) {
    traces_.clear();  // Watkins: an exploratory action cuts every trace
    return;
  }
  const config::QLearning& q = cfg_.learning().q();
  const double decay = q.gamma() * q.trace_lambda();
  for (Trace& t : traces_) t.e *= decay;
  std::erase_if(traces_, [](const Trace& t) { return t.e < 1e-6; });
}

void Learner::ReplayOne(const std::vector<Transition>& transitions) {
  const config::QLearning& q = cfg_.learning().q();
  const bool backward = q.replay_order() == config::QLearning::BACKWARD;
  for (std::size_t i = 0; i < transitions.size(); ++i) {
    const Transition& t = transitions[backward ? transitions.size() - 1 - i : i];
    const double target = t.next ? t.reward + q.gamma() * q_.MaxValue(*t.next) : t.reward;
    q_.Add(t.state, t.action, q.alpha() * (target - q_.at(t.state, t.action)));
  }
}

void Learner::Replay(std::uint32_t sweeps) {
  for (std::uint32_t sweep = 0; sweep < sweeps; ++sweep) {
    for (const auto& past : memory_) ReplayOne(past);
    ReplayOne(episode_);
  }
}

Decision Learner::Act(const Observation& obs) {
  const Observation seen = Perceive(obs);
  const StateSpace::Encoded e = states_.EncodeFull(seen);
  Learn(seen, e.state);
  const std::uint32_t a =
      evaluate_ ? q_.Greedy(e.state, explore_) : EpsilonGreedy(q_, e.state, epsilon_, explore_);
  if (!evaluate_) DecayTraces(e.state, a);
  pending_ = Pending{e.state, a, obs.insect, e.goal_bearing};
  return {a, actions_.Target(obs.robot, a, e.reference), actions_.IsStay(a)};
}

void Learner::ReplayEpisodeSoFar() {
  if (!evaluate_) Replay(cfg_.learning().q().replay_sweeps());
}

void Learner::EndEpisode(const Observation& obs, bool terminal) {
  const Observation seen = Perceive(obs);
  if (terminal) {
    Learn(seen, std::nullopt);
  } else {
    Learn(seen, states_.Encode(seen));
  }
  traces_.clear();
  if (evaluate_) return;
  const config::QLearning& q = cfg_.learning().q();
  Replay(q.replay_sweeps());
  if (q.replay_memory_episodes() > 0 || q.replay_sweeps_after_merge() > 0) {
    memory_.push_back(std::move(episode_));
    replay_after_merge_due_ = q.replay_sweeps_after_merge() > 0;
  }
  episode_.clear();
}

}  // namespace brids::agents
