#include "agents/learning/reward.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <type_traits>

#include "agents/fuzzy/fis_cache.hpp"

namespace brids::agents {
namespace {

class NormalReward final : public RewardFunction {
 public:
  explicit NormalReward(double vmax) : vmax_(vmax) {}
  double operator()(const RewardInputs& in) const override {
    return std::clamp(in.delta_distance_mm / vmax_, -1.0, 1.0);
  }
  std::unique_ptr<RewardFunction> Clone() const override {
    return std::make_unique<NormalReward>(*this);
  }

 private:
  double vmax_;
};

// Either engine behind one interface: fuzzylite itself (an own copy: fuzzylite engines are
// not re-entrant) or the compiled evaluator of the same loaded file (const and thread-safe,
// so every learner shares one).
template <typename Engine>
class FuzzyReward final : public RewardFunction {
 public:
  explicit FuzzyReward(std::shared_ptr<const Engine> engine) : engine_(std::move(engine)) {}
  double operator()(const RewardInputs& in) const override {
    const std::array<double, 3> x{in.delta_distance_mm, in.angle_deg, in.distance_mm};
    return engine_->Evaluate(x);
  }
  std::unique_ptr<RewardFunction> Clone() const override {
    if constexpr (std::is_same_v<Engine, fuzzy::FuzzySystem>) {
      return std::make_unique<FuzzyReward>(std::make_shared<const Engine>(*engine_));
    } else {
      return std::make_unique<FuzzyReward>(engine_);
    }
  }

 private:
  std::shared_ptr<const Engine> engine_;
};

// The reward system of one file, loaded once per process (fis_cache.hpp), with its check.
fuzzy::SharedFis LoadReward(const std::filesystem::path& file, bool compiled) {
  fuzzy::SharedFis fis = fuzzy::LoadShared(file, compiled);
  if (fis.system->input_count() != 3) {
    throw fuzzy::FuzzyError(fis.system->file().string() +
                            ": the reward system needs 3 inputs "
                            "(delta_distance, angle, distance), found " +
                            std::to_string(fis.system->input_count()));
  }
  return fis;
}

}  // namespace

RewardInputs ComputeRewardInputs(const Vec2& insect_before, double goal_bearing_before,
                                 const Vec2& insect_after, const Vec2& goal) {
  const double d_prev = (goal - insect_before).norm();
  const double d_now = (goal - insect_after).norm();
  const Vec2 move = insect_after - insect_before;
  double angle = std::numbers::pi;
  if (move.norm() > kStillMoveMm) {
    angle = WrapTwoPi(std::atan2(move.y(), move.x()) - goal_bearing_before);
  }
  return {d_prev - d_now, angle * 180.0 / std::numbers::pi, d_now};
}

RewardInputs ComputeRewardInputs(const Vec2& insect_before, const Vec2& insect_after,
                                 const Vec2& goal) {
  return ComputeRewardInputs(insect_before, Bearing(insect_before, goal), insect_after, goal);
}

std::unique_ptr<RewardFunction> MakeRewardFunction(const config::LoadedConfig& cfg) {
  const config::Reward& r = cfg.config.learning().reward();
  if (r.kind() == config::Reward::NORMAL) return std::make_unique<NormalReward>(r.normal_vmax_mm());
  const bool compiled = r.engine() == config::Reward::COMPILED;
  const fuzzy::SharedFis loaded = LoadReward(cfg.Resolve(r.fis_file()), compiled);
  if (compiled) return std::make_unique<FuzzyReward<fuzzy::CompiledFis>>(loaded.compiled);
  return std::make_unique<FuzzyReward<fuzzy::FuzzySystem>>(
      std::make_shared<const fuzzy::FuzzySystem>(*loaded.system));
}

bool EarnsCredit(const config::Config& cfg, const Vec2& robot, const Vec2& insect_before) {
  const config::Reward& r = cfg.learning().reward();
  if (r.credit() == config::Reward::TEAM) return true;
  const double radius =
      r.credit_radius_mm() > 0 ? r.credit_radius_mm() : cfg.world().insect().reaction_radius_mm();
  return (robot - insect_before).norm() <= radius;
}

}  // namespace brids::agents
