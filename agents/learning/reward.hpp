// The learner's reward (thesis sec. 3.4): the fuzzy reward of table 3.1 (deploy/fuzzy/reward.fis)
// or the baseline "normal reward equation" r = clip((D_prev - D_now) / v_max, -1, 1), and the
// credit scheme that decides which robots earn a step's reward.
#pragma once

#include <memory>
#include <span>

#include "agents/fuzzy/fuzzy_system.hpp"
#include "idl/config/brids_config.pb.h"
#include "idl/config/config_loader.hpp"
#include "idl/core/geometry.hpp"

namespace brids::agents {

// The three inputs of the fuzzy reward, from the insect's last move.
struct RewardInputs {
  double delta_distance_mm;  // D_prev - D_now: insect-goal distance decrease (positive is good)
  double angle_deg;          // direction of the insect's move relative to insect->goal, CCW [0,360)
  double distance_mm;        // D_now: insect-goal distance after the move
};

// A move shorter than this has no direction; its angle is taken as 180 deg ("rear": no
// progress is not rewarded as progress).
inline constexpr double kStillMoveMm = 1e-9;

RewardInputs ComputeRewardInputs(const Vec2& insect_before, const Vec2& insect_after,
                                 const Vec2& goal);
// The same with 'goal_bearing_before' == Bearing(insect_before, goal) already computed.
RewardInputs ComputeRewardInputs(const Vec2& insect_before, double goal_bearing_before,
                                 const Vec2& insect_after, const Vec2& goal);

class RewardFunction {
 public:
  virtual ~RewardFunction() = default;
  // A finite reward in [-1, 1].
  virtual double operator()(const RewardInputs& in) const = 0;
  // An independent copy (fuzzylite engines are not re-entrant: one per thread).
  [[nodiscard]] virtual std::unique_ptr<RewardFunction> Clone() const = 0;
};

// Builds the configured reward. Throws fuzzy::FuzzyError / config::ConfigError naming the file.
std::unique_ptr<RewardFunction> MakeRewardFunction(const config::LoadedConfig& cfg);

// Credit: does a robot at 'robot' (after its move) earn the reward of the insect's move from
// 'insect_before'? TEAM: always; PROXIMITY_GATED: within the credit radius (default the insect's
// reaction radius), centre to centre.
bool EarnsCredit(const config::Config& cfg, const Vec2& robot, const Vec2& insect_before);

}  // namespace brids::agents
