#include "simulator/world/episode_tally.hpp"

namespace brids::sim {

double GoalDistance(const config::World& world, const Vec2& point) {
  return (point - Vec2(world.goal().x_mm(), world.goal().y_mm())).norm();
}

bool InGoal(const config::World& world, const Vec2& point) {
  return GoalDistance(world, point) <= world.goal().arrival_radius_mm();
}

double EpisodeStartS(double now_s, std::int64_t now_ns, std::int64_t start_stamp_ns,
                     std::int64_t node_start_ns) {
  if (start_stamp_ns <= 0 || node_start_ns <= start_stamp_ns || now_ns <= start_stamp_ns) {
    return now_s;
  }
  return now_s - static_cast<double>(now_ns - start_stamp_ns) * 1e-9;
}

EpisodeTally::EpisodeTally(const config::World& world, std::uint32_t iterations,
                           bool end_on_arrival, double timeout_s)
    : world_(world),
      iterations_(iterations),
      end_on_arrival_(end_on_arrival),
      timeout_s_(timeout_s) {}

EpisodeTally EpisodeTally::FromConfig(const config::Config& c) {
  const bool real_time = c.runtime().mode() == config::Runtime::REAL_TIME;
  return {c.world(), c.episode().iterations(), c.episode().end_on_arrival(),
          real_time ? c.runtime().episode_timeout_s() : 0.0};
}

void EpisodeTally::Reset(double start_s) {
  start_s_ = start_s;
  frame_ = 0;
  recorded_ = 0;
  distance_sum_ = 0.0;
  arrival_ = 0;
  cut_ = false;
}

void EpisodeTally::Tick(double now_s) {
  if (timeout_s_ > 0 && now_s - start_s_ >= timeout_s_) cut_ = true;
}

void EpisodeTally::Record(std::uint32_t frame, const Vec2& insect) {
  if (frame <= frame_) return;
  frame_ = frame;
  ++recorded_;
  distance_sum_ += GoalDistance(world_, insect);
  if (arrival_ == 0 && InGoal(world_, insect)) arrival_ = frame;
}

FrameOutcome EpisodeTally::Outcome() const {
  FrameOutcome o;
  o.terminated = end_on_arrival_ && arrival_ != 0;
  o.truncated = !o.terminated && (cut_ || frame_ >= iterations_);
  o.arrival_frame = arrival_;
  o.mean_insect_goal_distance_mm = recorded_ == 0 ? 0.0 : distance_sum_ / recorded_;
  return o;
}

}  // namespace brids::sim
