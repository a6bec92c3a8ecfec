#include "agents/learning/learner.hpp"

#include <algorithm>
#include <cmath>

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

Learner::Learner(const config::LoadedConfig& cfg, std::uint32_t agent_id)
    : cfg_(cfg.config),
      id_(agent_id),
      states_(cfg.config.learning().state(), cfg.config.world().robot().body_radius_mm(),
              cfg.config.world().insect().body_radius_mm()),
      actions_(cfg.config.learning().actions()),
      q_(states_.size(), actions_.size(), cfg.config.learning().q().initial_q()),
      reward_(MakeRewardFunction(cfg)) {}

void Learner::BeginEpisode(std::uint32_t episode, std::uint64_t episode_seed) {
  const config::QLearning& q = cfg_.learning().q();
  epsilon_ = std::max(q.epsilon_min(),
                      q.epsilon() * std::pow(q.epsilon_decay(), static_cast<double>(episode) - 1));
  explore_ = RandomStream(episode_seed, "explore", id_);
  stats_ = {};
  pending_.reset();
  last_reward_ = 0.0;
}

void Learner::Learn(const Observation& obs, std::optional<std::uint32_t> next_state) {
  if (!pending_) return;
  const RewardInputs in = ComputeRewardInputs(pending_->insect, obs.insect, obs.goal);
  const double r = EarnsCredit(cfg_, obs.robot, pending_->insect) ? (*reward_)(in) : 0.0;
  last_reward_ = r;
  stats_.Add(r);
  if (!evaluate_) {
    const config::QLearning& q = cfg_.learning().q();
    if (next_state) {
      q_.Update(pending_->state, pending_->action, r, *next_state, q.alpha(), q.gamma());
    } else {
      q_.UpdateTerminal(pending_->state, pending_->action, r, q.alpha());
    }
  }
  pending_.reset();
}

Decision Learner::Act(const Observation& obs) {
  const std::uint32_t s = states_.Encode(obs);
  Learn(obs, s);
  const std::uint32_t a =
      evaluate_ ? q_.Greedy(s, explore_) : EpsilonGreedy(q_, s, epsilon_, explore_);
  pending_ = Pending{s, a, obs.insect};
  return {a, actions_.Target(obs.robot, a, states_.ReferenceAngle(obs)), actions_.IsStay(a)};
}

void Learner::EndEpisode(const Observation& obs, bool terminal) {
  if (terminal) {
    Learn(obs, std::nullopt);
  } else {
    Learn(obs, states_.Encode(obs));
  }
}

}  // namespace brids::agents
