// The episode outcome that brids/frame carries, from the insect's position at every frame:
// arrival (the first frame with the insect within the goal's arrival radius), the mean
// insect-goal distance over frames 1..k, and whether frame k ends the episode (terminated =
// arrival when episode.end_on_arrival, truncated = the iteration cap). One place for this
// bookkeeping: the simulator node tallies the simulated insect, the tracker node (perception
// in the loop, real camera) the tracked one. A real-time episode (runtime.episode_timeout_s)
// also ends on the frame writer's clock: the tally keeps the episode's start time and
// truncates once a frame is written that long after it, so the simulator and the tracker
// apply one rule. A plain library: no DDS, no clock (times are passed in, seconds of any
// monotonic clock).
#pragma once

#include <cstdint>

#include "idl/config/brids_config.pb.h"
#include "idl/config/world.pb.h"
#include "idl/core/geometry.hpp"

namespace brids::sim {

// Distance from 'point' to world.goal, mm.
double GoalDistance(const config::World& world, const Vec2& point);
// True when GoalDistance(world, point) <= world.goal.arrival_radius_mm.
bool InGoal(const config::World& world, const Vec2& point);

struct FrameOutcome {
  bool terminated = false;
  bool truncated = false;
  std::uint32_t arrival_frame = 0;  // 0 = none yet
  double mean_insect_goal_distance_mm = 0.0;
};

// When an episode began on the frame writer's clock ('now_s', seconds of its monotonic clock),
// for EpisodeTally::Reset, from the wall-clock stamp of the episode's START on brids/episode
// ('start_stamp_ns'; 'now_ns' the wall clock now). A node that joins an episode already running
// — one started after the START was stamped ('node_start_ns' > 'start_stamp_ns': a restarted
// tracker or simulator taking the latched START) — counts runtime.episode_timeout_s from the
// episode's START, not from its own start: now_s less the stamp's age. A node that was running
// when the START was stamped, and a START without a stamp (0), start the episode at now_s (its
// arrival). The age is never negative (a stamp ahead of this host's clock counts as now), and
// across hosts it is as good as their clocks (NTP).
double EpisodeStartS(double now_s, std::int64_t now_ns, std::int64_t start_stamp_ns,
                     std::int64_t node_start_ns);

class EpisodeTally {
 public:
  // 'iterations' is the cap (episode.iterations); 'end_on_arrival' as in episode.end_on_arrival;
  // 'timeout_s' > 0 truncates an episode after that many seconds of the caller's clock.
  EpisodeTally(const config::World& world, std::uint32_t iterations, bool end_on_arrival,
               double timeout_s = 0);
  // The deployment's frame writer's tally: the iteration cap and arrival rule of 'episode',
  // and in REAL_TIME runtime.episode_timeout_s (lockstep episodes have no clock).
  static EpisodeTally FromConfig(const config::Config& c);

  // A new episode starting at 'start_s': frame 0, nothing recorded.
  void Reset(double start_s = 0);
  // The frame writer's clock before it writes a frame: at or past the timeout after the
  // episode's start it truncates the episode (as Truncate()). No timeout: nothing happens.
  void Tick(double now_s);
  // Records frame 'frame' (>= 1: frame 0 is the start layout and not tallied) with the insect
  // at 'insect'. A frame at or before the last recorded one is ignored (republished frames).
  // Frames may be skipped (a tracker publishes nothing from a rejected camera frame): the mean
  // distance is over the frames recorded.
  void Record(std::uint32_t frame, const Vec2& insect);
  // Ends the episode at the last recorded frame (a real-time timeout, decided by the frame
  // writer): from now on Outcome().truncated is true unless the frame is terminated.
  void Truncate() { cut_ = true; }
  // What the brids/frame sample of the last recorded frame (0 before any) carries.
  [[nodiscard]] FrameOutcome Outcome() const;
  [[nodiscard]] std::uint32_t frame() const { return frame_; }

 private:
  config::World world_;
  std::uint32_t iterations_;
  bool end_on_arrival_;
  double timeout_s_;
  double start_s_ = 0;
  std::uint32_t frame_ = 0;
  std::uint32_t recorded_ = 0;  // frames recorded (a tracker skips the ones it rejected)
  double distance_sum_ = 0.0;
  std::uint32_t arrival_ = 0;
  bool cut_ = false;
};

}  // namespace brids::sim
