#include "perception/render/scripted_motion.hpp"

#include <algorithm>
#include <cmath>

#include "idl/core/random_stream.hpp"

namespace brids::perception {

std::vector<WorldState> ScriptedClip(const ScriptOptions& o) {
  RandomStream rng(o.seed, "scripted_motion");
  const int n = std::max(o.robot_count, 0);
  // Homes on a 5 x 2 grid (more robots: more rows), each robot circling its home.
  struct Loop {
    Vec2 home;
    double radius;
    double phase;
    double direction;
  };
  std::vector<Loop> loops;
  const int cols = 5;
  const int rows = std::max(1, (n + cols - 1) / cols);
  for (int i = 0; i < n; ++i) {
    const int c = i % cols;
    const int r = i / cols;
    const Vec2 home(o.arena_w_mm * (c + 0.5) / cols,
                    o.arena_h_mm * (0.15 + 0.7 * (r + 0.5) / rows) + (r == 0 ? -120.0 : 120.0));
    loops.push_back({home, rng.Uniform(60.0, 110.0), rng.Uniform(0.0, kTwoPi),
                     rng.Uniform() < 0.5 ? -1.0 : 1.0});
  }
  // The beetle walks a gentle S-curve across the arena's middle band (y ~ centre), between
  // the two rows of robot loops.
  const Vec2 start(o.arena_w_mm * 0.25, o.arena_h_mm * 0.5);
  const double wiggle_amp = rng.Uniform(0.15, 0.3);
  const double wiggle_freq = rng.Uniform(0.2, 0.3);

  // Parked pairs: robots (j, j + 1) counted from the end, between their two homes.
  struct Pair {
    int a;
    Vec2 centre;
    double distance;
    double heading;
    double twist;  // heading difference of the two robots
  };
  std::vector<Pair> pairs;
  const double contact_mm = o.plate_size_mm / 2 + o.marker_size_mm / std::sqrt(2.0);
  for (int p = 0; p < std::min(o.parked_pairs, n / 2); ++p) {
    const int a = n - 2 * (p + 1);
    const Vec2 centre = 0.5 * (loops[static_cast<std::size_t>(a)].home +
                               loops[static_cast<std::size_t>(a + 1)].home);
    pairs.push_back({a, centre, contact_mm + rng.Uniform(-11.5, -8.5), rng.Uniform(0.0, kTwoPi),
                     kTwoPi / 8 + rng.Uniform(-0.08, 0.08)});
  }

  std::vector<WorldState> clip;
  clip.reserve(static_cast<std::size_t>(std::max(o.frames, 0)));
  Vec2 beetle = start;
  double beetle_heading = 0.0;
  for (int k = 0; k < o.frames; ++k) {
    const double t = k / o.fps;
    WorldState s;
    for (int i = 0; i < n; ++i) {
      const Loop& l = loops[static_cast<std::size_t>(i)];
      const double w = l.direction * o.robot_speed_mm_s / l.radius;
      const double a = l.phase + w * t;
      RobotState r;
      r.marker_id = static_cast<std::uint32_t>(i + 1);
      r.pose.position = l.home + l.radius * UnitVector(a);
      r.pose.theta = WrapTwoPi(a + (l.direction > 0 ? 1.0 : -1.0) * kTwoPi / 4);
      s.robots.push_back(r);
    }
    for (const Pair& p : pairs) {
      const double closing = std::clamp(t / 1.0, 0.0, 1.0);
      const double gap = 60.0 * (1.0 - closing * closing * (3.0 - 2.0 * closing));
      // The second robot, turned by ~45 degrees, points a marker corner at the first one's
      // front edge (the first one's plate, drawn first, hides the tip of that corner).
      const Vec2 along = UnitVector(p.heading) * (0.5 * (p.distance + gap));
      for (int m = 0; m < 2; ++m) {
        Pose2& pose = s.robots[static_cast<std::size_t>(p.a + m)].pose;
        pose.position = p.centre + (m == 0 ? -1.0 : 1.0) * along;
        pose.theta = WrapTwoPi(p.heading + (m == 0 ? 0.0 : p.twist));
      }
    }
    if (k > 0) {
      beetle_heading = wiggle_amp * std::sin(kTwoPi * wiggle_freq * t);
      beetle += (o.beetle_speed_mm_s / o.fps) * UnitVector(beetle_heading);
    }
    s.beetle = Pose2{beetle, WrapTwoPi(beetle_heading)};
    // Robot 1 herds: it touches the beetle's tail during the middle third of the clip, and
    // stays 30 mm behind it otherwise.
    if (n > 0) {
      // The gap closes and opens smoothly (1 s ramps) around the touching phase.
      const double ramp = 1.0 * o.fps;
      const double from = o.frames / 3.0;
      const double to = 2.0 * o.frames / 3.0;
      const double in = std::clamp((k - (from - ramp)) / ramp, 0.0, 1.0);
      const double out = std::clamp(((to + ramp) - k) / ramp, 0.0, 1.0);
      const double closeness = o.touching ? std::min(in, out) : 0.0;
      const double gap = 30.0 * (1.0 - closeness * closeness * (3.0 - 2.0 * closeness));
      const double behind = o.robot_body_radius_mm + 0.5 * o.beetle_length_mm + gap;
      s.robots[0].pose.position = beetle - behind * UnitVector(beetle_heading);
      s.robots[0].pose.theta = WrapTwoPi(beetle_heading);
    }
    clip.push_back(std::move(s));
  }
  return clip;
}

}  // namespace brids::perception
