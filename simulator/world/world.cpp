#include "simulator/world/world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "simulator/world/episode_tally.hpp"

namespace brids::sim {
namespace {

constexpr double kDefaultInsectX = 500.0;
constexpr double kDefaultInsectY = 550.0;
constexpr int kPlacementAttempts = 10000;
// Moves stop this far (mm) short of an exact touch, so rounding never leaves an overlap.
constexpr double kContactSkin = 1e-7;

std::string Num(double v) { return std::to_string(v); }

void RequireFinite(double v, const std::string& field) {
  if (!std::isfinite(v)) throw std::invalid_argument("world." + field + ": not finite");
}

void RequireNonNegative(double v, const std::string& field) {
  RequireFinite(v, field);
  if (v < 0.0) throw std::invalid_argument("world." + field + ": " + Num(v) + " is negative");
}

void RequirePositive(double v, const std::string& field) {
  RequireFinite(v, field);
  if (v <= 0.0) throw std::invalid_argument("world." + field + ": " + Num(v) + " must be > 0");
}

// Fraction t in [0, 1] of the move 'delta' from 'p' at which a disc must stop so as not to
// come closer than 'reach' to 'q'; 2 when the path stays clear. The stop point lies a skin
// outside the blocking distance, so a later slide along the contact starts clearly outside
// it. A disc already inside the blocking distance is stopped (t = 0) only if it approaches.
double CircleHit(const Vec2& p, const Vec2& delta, const Vec2& q, double reach) {
  const Vec2 rel = p - q;
  const double b = rel.dot(delta);
  if (b >= 0.0) return 2.0;  // not approaching
  const double block = reach + kContactSkin;
  const double c = rel.squaredNorm() - block * block;
  if (c <= 0.0) return 0.0;
  const double a = delta.squaredNorm();
  if (b * b - a * c < 0.0) return 2.0;
  const double t_block = (-b - std::sqrt(b * b - a * c)) / a;
  if (t_block > 1.0) return 2.0;
  const double stop = reach + 2.0 * kContactSkin;
  const double c_stop = rel.squaredNorm() - stop * stop;
  const double disc_stop = b * b - a * c_stop;
  if (c_stop <= 0.0 || disc_stop < 0.0) return 0.0;
  return std::clamp((-b - std::sqrt(disc_stop)) / a, 0.0, t_block);
}

// Earliest fraction t at which coordinate 'x' moving by 'dx' leaves [lo, hi].
double WallHit(double x, double dx, double lo, double hi) {
  if (dx > 0.0) {
    if (x >= hi) return 0.0;
    const double t = (hi - x) / dx;
    return t <= 1.0 ? t : 2.0;
  }
  if (dx < 0.0) {
    if (x <= lo) return 0.0;
    const double t = (lo - x) / dx;
    return t <= 1.0 ? t : 2.0;
  }
  return 2.0;
}

}  // namespace

Simulator::Simulator(const config::World& world, std::size_t robot_count)
    : world_(world), robot_count_(robot_count) {
  const DiffDriveParams nominal = DiffDriveParams::FromConfig(world.robot());
  const auto& arena = world_.arena();
  RequirePositive(arena.width_mm(), "arena.width_mm");
  RequirePositive(arena.height_mm(), "arena.height_mm");
  RequireFinite(world_.goal().x_mm(), "goal.x_mm");
  RequireFinite(world_.goal().y_mm(), "goal.y_mm");
  RequirePositive(world_.goal().arrival_radius_mm(), "goal.arrival_radius_mm");
  RequirePositive(world_.iteration_period_s(), "iteration_period_s");
  robot_radius_ = world_.robot().body_radius_mm();
  RequireNonNegative(robot_radius_, "robot.body_radius_mm");
  const auto& ins = world_.insect();
  insect_radius_ = ins.body_radius_mm();
  RequireNonNegative(insect_radius_, "insect.body_radius_mm");
  RequireNonNegative(ins.speed_mm(), "insect.speed_mm");
  RequireNonNegative(ins.reaction_radius_mm(), "insect.reaction_radius_mm");
  RequireNonNegative(ins.noise_near_mm(), "insect.noise_near_mm");
  RequireNonNegative(ins.noise_far_mm(), "insect.noise_far_mm");
  RequireNonNegative(ins.walk_step_mm(), "insect.walk_step_mm");
  RequireNonNegative(ins.walk_turn_rad(), "insect.walk_turn_rad");
  RequireNonNegative(ins.odor_range_mm(), "insect.odor_range_mm");
  RequireNonNegative(ins.odor_follow_gap_mm(), "insect.odor_follow_gap_mm");
  RequireNonNegative(ins.odor_noise_mm(), "insect.odor_noise_mm");
  const auto& start = world_.start();
  RequireNonNegative(start.insect_jitter_mm(), "start.insect_jitter_mm");
  RequireNonNegative(start.robot_ring_min_mm(), "start.robot_ring_min_mm");
  RequireNonNegative(start.robot_ring_max_mm(), "start.robot_ring_max_mm");
  if (start.robot_ring_min_mm() > start.robot_ring_max_mm()) {
    throw std::invalid_argument("world.start.robot_ring_min_mm: " + Num(start.robot_ring_min_mm()) +
                                " exceeds robot_ring_max_mm " + Num(start.robot_ring_max_mm()));
  }
  if (start.has_insect()) {
    RequireFinite(start.insect().x_mm(), "start.insect.x_mm");
    RequireFinite(start.insect().y_mm(), "start.insect.y_mm");
  }
  if (world_.robot_motion() == config::World::DIFF_DRIVE && world_.diff_drive_substeps() == 0) {
    throw std::invalid_argument("world.diff_drive_substeps: must be >= 1");
  }
  if (arena.walls()) {
    const double need = 2.0 * std::max(robot_radius_, insect_radius_);
    if (need >= arena.width_mm() || need >= arena.height_mm()) {
      throw std::invalid_argument("world.arena: " + Num(arena.width_mm()) + " x " +
                                  Num(arena.height_mm()) + " mm is too small for the bodies");
    }
    const double sx = start.has_insect() ? start.insect().x_mm() : kDefaultInsectX;
    const double sy = start.has_insect() ? start.insect().y_mm() : kDefaultInsectY;
    if (sx < insect_radius_ || sx > arena.width_mm() - insect_radius_ || sy < insect_radius_ ||
        sy > arena.height_mm() - insect_radius_) {
      throw std::invalid_argument("world.start.insect: (" + Num(sx) + ", " + Num(sy) +
                                  ") is not inside the arena");
    }
  }
  if (robot_count_ > 10000) {
    throw std::invalid_argument("Simulator: robot_count " + std::to_string(robot_count_) +
                                " exceeds 10000");
  }
  drive_.assign(robot_count_, nominal);
  sprays_.assign(robot_count_, false);
  std::vector<bool> seen(robot_count_, false);
  for (int k = 0; k < world_.agent_size(); ++k) {
    const config::AgentProfile& a = world_.agent(k);
    const std::string field = "world.agent[" + std::to_string(k) + "]";
    if (a.id() < 1 || a.id() > robot_count_ || seen[a.id() - 1]) {
      throw std::invalid_argument(field + ".id: " + std::to_string(a.id()) +
                                  (a.id() >= 1 && a.id() <= robot_count_
                                       ? " is listed twice"
                                       : " is not a robot id 1.." + std::to_string(robot_count_)));
    }
    seen[a.id() - 1] = true;
    if (!(a.speed_factor() > 0.0 && a.speed_factor() <= 1.0)) {
      throw std::invalid_argument(field + ".speed_factor: " + Num(a.speed_factor()) +
                                  " is not in (0, 1]");
    }
    drive_[a.id() - 1].max_steps_per_s *= a.speed_factor();
    sprays_[a.id() - 1] = a.sprays_odor();
  }
  max_move_mm_.resize(robot_count_);
  for (std::size_t i = 0; i < robot_count_; ++i) {
    max_move_mm_[i] = drive_[i].max_speed_mm_s() * world_.iteration_period_s();
  }
  state_.robots.resize(robot_count_);
  Reset(0);
}

void Simulator::Reset(std::uint64_t episode_seed) {
  RandomStream rng(episode_seed, "start", 0);
  insect_rng_ = RandomStream(episode_seed, "insect", 0);
  const auto& start = world_.start();
  const auto& arena = world_.arena();
  const double j = start.insect_jitter_mm();
  Vec2 insect{start.has_insect() ? start.insect().x_mm() : kDefaultInsectX,
              start.has_insect() ? start.insect().y_mm() : kDefaultInsectY};
  insect += Vec2(rng.Uniform(-j, j), rng.Uniform(-j, j));
  if (arena.walls()) {
    insect.x() = std::clamp(insect.x(), insect_radius_, arena.width_mm() - insect_radius_);
    insect.y() = std::clamp(insect.y(), insect_radius_, arena.height_mm() - insect_radius_);
  }
  state_.insect = {insect, rng.Uniform(0.0, kTwoPi)};
  state_.insect_last_step = Vec2::Zero();
  state_.iteration = 0;

  const double r2min = start.robot_ring_min_mm() * start.robot_ring_min_mm();
  const double r2max = start.robot_ring_max_mm() * start.robot_ring_max_mm();
  const double reach_insect = robot_radius_ + insect_radius_;
  const double reach_robot = 2.0 * robot_radius_;
  for (std::size_t i = 0; i < robot_count_; ++i) {
    bool placed = false;
    for (int attempt = 0; attempt < kPlacementAttempts && !placed; ++attempt) {
      const double radius = std::sqrt(rng.Uniform(r2min, r2max));  // uniform by area
      const Vec2 p = insect + radius * UnitVector(rng.Uniform(0.0, kTwoPi));
      if (arena.walls() && (p.x() < robot_radius_ || p.x() > arena.width_mm() - robot_radius_ ||
                            p.y() < robot_radius_ || p.y() > arena.height_mm() - robot_radius_)) {
        continue;
      }
      if ((p - insect).norm() < reach_insect) continue;
      bool clear = true;
      for (std::size_t k = 0; k < i && clear; ++k) {
        clear = (p - state_.robots[k].position).norm() >= reach_robot;
      }
      if (!clear) continue;
      state_.robots[i] = {p, Bearing(p, insect)};
      placed = true;
    }
    if (!placed) {
      throw std::runtime_error("Simulator::Reset: cannot place robot " + std::to_string(i + 1) +
                               " on the start ring [" + Num(start.robot_ring_min_mm()) + ", " +
                               Num(start.robot_ring_max_mm()) + "] mm around the insect");
    }
  }
}

void Simulator::Step(std::span<const RobotCommand> commands) {
  if (commands.size() != robot_count_) {
    throw std::invalid_argument("Simulator::Step: " + std::to_string(commands.size()) +
                                " commands for " + std::to_string(robot_count_) + " robots");
  }
  for (std::size_t i = 0; i < robot_count_; ++i) {
    if (!commands[i].hold && !IsFinite(commands[i].target)) {
      throw std::invalid_argument("Simulator::Step: robot " + std::to_string(i + 1) +
                                  ": target is not finite");
    }
  }
  const bool diff = world_.robot_motion() == config::World::DIFF_DRIVE;
  for (std::size_t i = 0; i < robot_count_; ++i) {
    if (commands[i].hold) continue;
    if (diff) {
      MoveRobotDiffDrive(i, commands[i].target);
    } else {
      MoveRobotStraight(i, commands[i].target);
    }
  }
  MoveInsect(commands);
  ++state_.iteration;
}

void Simulator::MoveRobotStraight(std::size_t i, const Vec2& target) {
  Pose2& pose = state_.robots[i];
  Vec2 delta = target - pose.position;
  const double len = delta.norm();
  if (len == 0.0) return;
  if (len > max_move_mm_[i]) delta *= max_move_mm_[i] / len;
  pose.theta = WrapTwoPi(std::atan2(delta.y(), delta.x()));  // heading = commanded direction
  pose.position = SweepMove(i, pose.position, delta);
}

void Simulator::MoveRobotDiffDrive(std::size_t i, const Vec2& target) {
  Pose2& pose = state_.robots[i];
  const std::uint32_t n = world_.diff_drive_substeps();
  const double dt = world_.iteration_period_s() / n;
  for (std::uint32_t k = 0; k < n; ++k) {
    const WheelSpeeds w = GoToPoint(pose, target, drive_[i]);
    if (w.left_steps_s == 0.0 && w.right_steps_s == 0.0) break;
    const Pose2 next = IntegrateWheels(pose, w, dt, drive_[i]);
    pose.position = SweepMove(i, pose.position, next.position - pose.position);
    pose.theta = next.theta;
  }
}

void Simulator::MoveInsect(std::span<const RobotCommand> commands) {
  const auto& model = world_.insect();
  Pose2& insect = state_.insect;
  Vec2 step = Vec2::Zero();
  bool walk = true;
  if (model.kind() == config::InsectModel::REPEL) {
    // Response point: away from the robots inside the reaction radius, each weighted by
    // closeness (1 - d/R); noise std-dev from noise_near (contact) to noise_far (at R) by
    // the nearest robot's distance.
    const double reaction = model.reaction_radius_mm();
    Vec2 push = Vec2::Zero();
    double nearest = std::numeric_limits<double>::infinity();
    for (const Pose2& r : state_.robots) {
      const Vec2 away = insect.position - r.position;
      const double d = away.norm();
      if (d >= reaction) continue;
      nearest = std::min(nearest, d);
      if (d > 0.0) push += (1.0 - d / reaction) * (away / d);
    }
    if (std::isfinite(nearest)) {
      walk = false;
      const double contact = robot_radius_ + insect_radius_;
      const double span = reaction - contact;
      const double f = span > 0.0 ? std::clamp((nearest - contact) / span, 0.0, 1.0) : 0.0;
      const double sigma =
          model.noise_near_mm() + f * (model.noise_far_mm() - model.noise_near_mm());
      const double push_len = push.norm();
      if (push_len > 0.0) step = (model.speed_mm() / push_len) * push;
      step += Vec2(insect_rng_.Normal(0.0, sigma), insect_rng_.Normal(0.0, sigma));
    }
  } else {
    // Follow the nearest spraying robot within odor range, stopping odor_follow_gap short.
    double nearest = std::numeric_limits<double>::infinity();
    Vec2 toward = Vec2::Zero();
    for (std::size_t i = 0; i < robot_count_; ++i) {
      if (!Sprays(commands, i)) continue;
      const Vec2 rel = state_.robots[i].position - insect.position;
      const double d = rel.norm();
      if (d <= model.odor_range_mm() && d < nearest) {
        nearest = d;
        toward = rel;
      }
    }
    if (std::isfinite(nearest)) {
      // Within the gap the beetle rests at the source (no step, no noise); beyond it, it
      // closes in by at most speed_mm per iteration, noisily.
      walk = false;
      if (nearest > model.odor_follow_gap_mm()) {
        const double advance = std::min(nearest - model.odor_follow_gap_mm(), model.speed_mm());
        step = (advance / nearest) * toward;
        const double sigma = model.odor_noise_mm();
        step += Vec2(insect_rng_.Normal(0.0, sigma), insect_rng_.Normal(0.0, sigma));
      }
    }
  }
  if (walk) {
    insect.theta = WrapTwoPi(insect.theta + insect_rng_.Normal(0.0, model.walk_turn_rad()));
    step = model.walk_step_mm() * UnitVector(insect.theta);
  }
  const Vec2 before = insect.position;
  insect.position = SweepMove(kInsect, before, step);
  state_.insect_last_step = insect.position - before;
  if (!walk && state_.insect_last_step.squaredNorm() > 0.0) {
    insect.theta = Bearing(Vec2::Zero(), state_.insect_last_step);  // heading follows motion
  }
}

Vec2 Simulator::SweepMove(std::size_t self, const Vec2& from, const Vec2& delta) const {
  if (delta.x() == 0.0 && delta.y() == 0.0) return from;
  const bool is_insect = self == kInsect;
  const double radius = is_insect ? insect_radius_ : robot_radius_;
  const double reach_robot = radius + robot_radius_;
  const double reach_insect = robot_radius_ + insect_radius_;
  const auto& arena = world_.arena();
  const double x_lo = radius;
  const double x_hi = arena.width_mm() - radius;
  const double y_lo = radius;
  const double y_hi = arena.height_mm() - radius;
  Vec2 p = from;
  Vec2 d = delta;
  for (int pass = 0; pass < 2; ++pass) {  // the move, then one slide along the first contact
    if (d.x() == 0.0 && d.y() == 0.0) break;
    enum class Contact { kNone, kBody, kWallX, kWallY };
    Contact contact = Contact::kNone;
    double t = 2.0;
    Vec2 centre = Vec2::Zero();
    if (reach_robot > 0.0) {
      for (std::size_t k = 0; k < robot_count_; ++k) {
        if (k == self) continue;
        const double hit = CircleHit(p, d, state_.robots[k].position, reach_robot);
        if (hit < t) {
          t = hit;
          contact = Contact::kBody;
          centre = state_.robots[k].position;
        }
      }
    }
    if (!is_insect && reach_insect > 0.0) {
      const double hit = CircleHit(p, d, state_.insect.position, reach_insect);
      if (hit < t) {
        t = hit;
        contact = Contact::kBody;
        centre = state_.insect.position;
      }
    }
    if (arena.walls()) {
      const double hx = WallHit(p.x(), d.x(), x_lo, x_hi);
      if (hx < t) {
        t = hx;
        contact = Contact::kWallX;
      }
      const double hy = WallHit(p.y(), d.y(), y_lo, y_hi);
      if (hy < t) {
        t = hy;
        contact = Contact::kWallY;
      }
    }
    if (contact == Contact::kNone) {
      p += d;
      break;
    }
    p += t * d;
    // Slide: the rest of the move without its component into the contact.
    Vec2 rest = (1.0 - t) * d;
    if (contact == Contact::kWallX) {
      rest.x() = 0.0;
    } else if (contact == Contact::kWallY) {
      rest.y() = 0.0;
    } else {
      const Vec2 n = p - centre;
      const double nn = n.squaredNorm();
      const double into = rest.dot(n);
      if (nn > 0.0 && into < 0.0) rest -= (into / nn) * n;
    }
    d = rest;
  }
  if (arena.walls()) {  // removes rounding residue of a wall stop
    p.x() = std::clamp(p.x(), x_lo, x_hi);
    p.y() = std::clamp(p.y(), y_lo, y_hi);
  }
  return p;
}

void Simulator::SetRobotPose(std::size_t index, const Pose2& pose) {
  if (index >= robot_count_) {
    throw std::invalid_argument("Simulator::SetRobotPose: robot index " + std::to_string(index) +
                                " out of range (" + std::to_string(robot_count_) + " robots)");
  }
  if (!IsFinite(pose.position) || !std::isfinite(pose.theta)) {
    throw std::invalid_argument("Simulator::SetRobotPose: robot " + std::to_string(index + 1) +
                                ": pose is not finite");
  }
  state_.robots[index] = {pose.position, WrapTwoPi(pose.theta)};
}

double Simulator::InsectGoalDistance() const {
  return GoalDistance(world_, state_.insect.position);
}

bool Simulator::InsectArrived() const { return InGoal(world_, state_.insect.position); }

}  // namespace brids::sim
