// The simulated world of BRIDS (thesis ch. 3 and 4): arena with walls, goal, e-puck robots
// as bodies that carry out an action as a bounded move, and the insect (REPEL or ODOR model).
//
// One step function: the in-process runner and the distributed simulator node both call
// Simulator::Step, so a run with episode seed S gives the same numbers in either. A plain
// library: no DDS, no wall clock, no global RNG; every random number comes from
// RandomStream(episode_seed, "start", 0) (start layout) and RandomStream(episode_seed,
// "insect", 0) (the insect's motion). Same seed + same commands => bit-identical states.
//
// Bodies are discs (config: robot.body_radius_mm, insect.body_radius_mm; 0 = point).
// Contacts: a moving body stops where it first touches another body or a wall and slides
// along that contact with the rest of its move (one slide); bodies never pass through each
// other. See simulator/README.md for the model choices.
//
// Per-robot differences (world.agent, config::AgentProfile): a robot with speed_factor f moves
// at most f * max wheel speed * iteration_period_s per iteration (DIFF_DRIVE: its wheel limit
// is scaled by f); a robot with sprays_odor sprays every frame, whatever its command says.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "idl/config/world.pb.h"
#include "idl/core/geometry.hpp"
#include "idl/core/random_stream.hpp"
#include "simulator/kinematics/diff_drive.hpp"

namespace brids::sim {

struct WorldState {
  std::vector<Pose2> robots;    // index i is robot/agent id i+1
  Pose2 insect;                 // theta = the insect's body heading
  Vec2 insect_last_step{0, 0};  // displacement of the insect's last move (mm)
  std::uint32_t iteration = 0;  // iterations stepped since Reset
};

struct RobotCommand {  // one robot's action for one frame
  Vec2 target{0, 0};   // where the robot should go (world mm)
  bool hold = false;   // stay where it is (target ignored)
  bool odor = false;   // spraying habitat odor this frame (odor model)
};

class Simulator {
 public:
  // Checks 'world' (finite values, radii and ring consistent, the insect start and the
  // robots fitting in the arena, agent profile ids in [1, robot_count] and unique) and
  // throws std::invalid_argument naming the field.
  // The state is that of Reset(0) until Reset is called.
  Simulator(const config::World& world, std::size_t robot_count);

  // Starts an episode: insect at world.start.insect (default (500,550)) plus uniform jitter
  // in [-insect_jitter_mm, insect_jitter_mm] per axis, heading uniform; robots at uniformly
  // distributed points (by area) of the start ring around the insect, non-overlapping and
  // inside the arena, each heading toward the insect. Throws std::runtime_error (naming the
  // robot id) if a robot cannot be placed after many attempts (ring too crowded).
  void Reset(std::uint64_t episode_seed);

  // One iteration: ALL robots' commands apply together (robots move first, each a bounded
  // move toward its target of at most max wheel speed * iteration_period_s, contacts
  // resolved in robot index order: robots cannot pass through each other, the insect or the
  // walls); then the insect moves according to its model given the new robot positions;
  // walls and contacts again. commands.size() must equal robot_count and every non-hold
  // target must be finite, else std::invalid_argument (naming the robot id) and the state is
  // unchanged. Does not allocate.
  void Step(std::span<const RobotCommand> commands);

  [[nodiscard]] const WorldState& state() const { return state_; }

  // Replaces a robot's pose (world-only mode fed by emulators/tracker). The pose is taken as
  // given (no contact resolution). Throws std::invalid_argument for a bad index or a
  // non-finite pose.
  void SetRobotPose(std::size_t index, const Pose2& pose);

  // Distance from the insect's centre to the goal, mm.
  [[nodiscard]] double InsectGoalDistance() const;
  // True when InsectGoalDistance() <= goal.arrival_radius_mm.
  [[nodiscard]] bool InsectArrived() const;

  [[nodiscard]] const config::World& world() const { return world_; }
  // Robot i carries the odor sprayer (its world.agent profile's sprays_odor).
  [[nodiscard]] bool CarriesSprayer(std::size_t i) const { return sprays_[i]; }

 private:
  void MoveRobotStraight(std::size_t i, const Vec2& target);
  void MoveRobotDiffDrive(std::size_t i, const Vec2& target);
  [[nodiscard]] bool Sprays(std::span<const RobotCommand> commands, std::size_t i) const {
    return commands[i].odor || sprays_[i];
  }
  void MoveInsect(std::span<const RobotCommand> commands);
  // Moves body 'self' (robot index, or kInsect) from 'from' by 'delta', stopping at the
  // first contact and sliding once; returns the reached position.
  Vec2 SweepMove(std::size_t self, const Vec2& from, const Vec2& delta) const;

  static constexpr std::size_t kInsect = static_cast<std::size_t>(-1);

  config::World world_;
  std::size_t robot_count_;
  std::vector<DiffDriveParams> drive_;  // per robot (speed factor applied)
  std::vector<double> max_move_mm_;     // per robot, per iteration
  std::vector<bool> sprays_;            // per robot: carries the odor sprayer
  double robot_radius_;
  double insect_radius_;
  WorldState state_;
  RandomStream insect_rng_{0, "insect", 0};
};

}  // namespace brids::sim
