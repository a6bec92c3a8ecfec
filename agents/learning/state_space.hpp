// The learner's view of the world (thesis sec. 3.3, fig. 3.2): 5 robot-insect distance bins
// x 16 bins of the goal's bearing from the insect (theta) x 8 bins of the robot's bearing from
// the insect (phi) = 640 states, and the 8 compass moves (optionally a 9th "stay").
//
// Bearing frame (config, R): WORLD bins world-frame bearings; GOAL_RELATIVE rotates
// everything by theta, so the goal direction is always theta-bin 0, phi is measured from the
// goal direction and action k moves the robot in direction theta + k * 45 deg.
// Angle bins are centred: bin 0 of n covers [-pi/n, pi/n).
//
// INSECT_GOAL (R, beyond the thesis): the robot's position relative to the insect in the
// insect->goal frame, the frame a herder works in (it stands behind the insect on the goal
// line). The state is distance bin x angle bin, where the angle is the robot's bearing from the
// insect measured from "behind" (the goal->insect direction), positive counter-clockwise; its
// bins are mirrored left/right at behind_edges_deg (2n + 1 bins for n edges: bin n is centred
// behind the insect, bins n + k / n - k lie k edges to its left / right, so a position and its
// mirror image across the goal line map to phi and phi_bins - 1 - phi). There is no goal-bearing
// dimension (theta_bins() == 1); actions are rotated as in GOAL_RELATIVE.
#pragma once

#include <cstdint>
#include <vector>

#include "idl/config/learning.pb.h"
#include "idl/core/geometry.hpp"

namespace brids::agents {

// What one learner observes at a frame.
struct Observation {
  Vec2 robot;   // this robot's position, mm
  Vec2 insect;  // insect position, mm
  Vec2 goal;    // goal position, mm
  // The other robots' positions, mm; only the teammate dimension (teammate_bearings > 0) reads
  // them. The in-process runner and the agent node (the other robots' poses of its frame) fill
  // them; an observation without them sees "no teammate".
  std::vector<Vec2> teammates{};
};

// Index of the centred angle bin of 'angle' among 'bins' equal sectors.
std::uint32_t AngleBin(double angle, std::uint32_t bins);

class StateSpace {
 public:
  // 'robot_radius_mm' and 'insect_radius_mm' are used when distances are measured between
  // body surfaces (config distance_to_surface).
  explicit StateSpace(const config::StateSpace& cfg, double robot_radius_mm = 0.0,
                      double insect_radius_mm = 0.0);

  [[nodiscard]] std::uint32_t size() const {
    return distance_bins() * theta_bins_ * phi_bins_ * teammate_bins();
  }
  [[nodiscard]] std::uint32_t distance_bins() const {
    return static_cast<std::uint32_t>(edges_.size()) + 1;
  }
  [[nodiscard]] std::uint32_t theta_bins() const { return theta_bins_; }
  [[nodiscard]] std::uint32_t phi_bins() const { return phi_bins_; }
  // 1 without the teammate dimension, else teammate_bearings + 1 ("none within the radius").
  [[nodiscard]] std::uint32_t teammate_bins() const { return teammate_bearings_ + 1; }
  // The teammate bin of 'o' (0 without the dimension or without a teammate within the radius).
  [[nodiscard]] std::uint32_t TeammateBin(const Observation& o, double reference) const;

  // The angle everything is rotated by: theta in GOAL_RELATIVE, 0 in WORLD.
  [[nodiscard]] double ReferenceAngle(const Observation& o) const;
  [[nodiscard]] std::uint32_t DistanceBin(double distance_mm) const;
  // State index in [0, size()): ((distance_bin * theta_bins + theta_bin) * phi_bins + phi_bin)
  // * teammate_bins + teammate_bin (without the teammate dimension: the thesis's index).
  [[nodiscard]] std::uint32_t Encode(const Observation& o) const { return EncodeFull(o).state; }
  // Encode with the angles it computed on the way, so the learner's hot path does not compute
  // them again: reference == ReferenceAngle(o), goal_bearing == Bearing(o.insect, o.goal).
  struct Encoded {
    std::uint32_t state;
    double reference;
    double goal_bearing;
  };
  [[nodiscard]] Encoded EncodeFull(const Observation& o) const;

  struct Parts {
    std::uint32_t distance, theta, phi;
    std::uint32_t teammate = 0;
  };
  [[nodiscard]] Parts Decode(std::uint32_t state) const;

  // The centre of robot-bearing bin 'phi' as an angle from the reference direction (radians;
  // GOAL_RELATIVE and INSECT_GOAL: from the insect's direction to the goal), for drawing a
  // policy. Throws std::out_of_range for phi >= phi_bins().
  [[nodiscard]] double PhiCentre(std::uint32_t phi) const;

 private:
  [[nodiscard]] std::uint32_t BehindBin(double angle_from_behind) const;

  std::vector<double> edges_;
  std::vector<double> behind_edges_;  // INSECT_GOAL: radians, ascending, in (0, pi)
  std::uint32_t theta_bins_;
  std::uint32_t phi_bins_;
  config::StateSpace::BearingFrame frame_;
  double surface_offset_mm_;
  std::uint32_t teammate_bearings_;
  double teammate_radius_mm_;
};

// The compass moves of fixed length; action k points at reference + k * 2*pi/8.
class ActionSet {
 public:
  explicit ActionSet(const config::ActionSet& cfg);

  [[nodiscard]] std::uint32_t size() const { return include_stay_ ? 9u : 8u; }
  [[nodiscard]] bool IsStay(std::uint32_t action) const { return include_stay_ && action == 8; }
  // Where 'action' sends a robot at 'robot', with the frame's 'reference' angle.
  // Throws std::out_of_range for an action index >= size().
  [[nodiscard]] Vec2 Target(const Vec2& robot, std::uint32_t action, double reference) const;
  [[nodiscard]] double step_mm() const { return step_mm_; }

  // A compass step longer than the longest move a robot can make in one iteration
  // ('max_move_mm' = max wheel speed x iteration period) would be clipped to that move by the
  // simulator (and by a real robot's wheel limit), so the configured step would not be the step
  // taken. Throws std::invalid_argument naming learning.actions.step_mm, the step and the limit.
  void CheckReachable(double max_move_mm) const;

 private:
  double step_mm_;
  bool include_stay_;
};

}  // namespace brids::agents
