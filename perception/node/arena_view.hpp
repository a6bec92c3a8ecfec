// The live viewer's picture of the arena (issue 9 item 1), drawn to scale with OpenCV: walls,
// goal and arrival circle, robots (disc of the body radius in the robot's colour, heading
// line, id beside it, action target), the beetle with its trail, and a side panel with the
// episode, frame, pose source and per-agent reward / expertise score / weight. A plain library
// (no DDS, no clock): the viewer node fills a ViewState from the bus.
//
// Pixel contract (what the viewer test checks): the world point (x, y) mm is drawn at
// ToPixel(x, y) (y up in the world, down in the image); a robot's centre pixel is exactly
// RobotColour(id) (the heading line starts outside the inner half of the disc, the id label
// sits outside the disc).
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "idl/config/world.pb.h"
#include "idl/core/geometry.hpp"

namespace brids::perception {

struct ViewRobot {
  Pose2 pose;
  double quality = 1.0;
  std::optional<Vec2> target;       // the last action's target
  std::optional<std::string> link;  // telemetry link state, battery
};

struct ViewAgent {
  std::optional<double> avg_reward;  // last episode's average reward (eq. 3.1)
  std::optional<double> score;       // last episode record's expertise score
  std::optional<double> weight;      // and sharing weight
};

struct ViewState {
  std::uint32_t episode = 0;
  std::uint32_t frame = 0;
  std::string source;  // "SIM" / "TRACKER"
  std::map<std::int32_t, ViewRobot> robots;
  std::optional<Pose2> insect;
  std::deque<Vec2> trail;  // the insect's past positions, oldest first
  std::map<std::int32_t, ViewAgent> agents;
  std::string last_record;  // e.g. "episode 3: arrival 214, mean 402.1 mm"
};

class ArenaView {
 public:
  // 'px_per_mm' scales the arena; 'panel_px' is the width of the text panel on the right.
  // Throws std::invalid_argument for a non-positive scale.
  ArenaView(const config::World& world, double px_per_mm, int panel_px = 240);

  [[nodiscard]] cv::Point ToPixel(const Vec2& world) const;
  [[nodiscard]] cv::Size ImageSize() const { return size_; }
  // The 8-bit BGR view of 'state'.
  [[nodiscard]] cv::Mat Draw(const ViewState& state) const;

  // The fill colour of robot 'id' (distinct for ids 1..12, BGR).
  static cv::Vec3b RobotColour(std::int32_t id);

 private:
  config::World world_;
  double scale_;
  int margin_ = 16;
  int panel_;
  cv::Size size_;
};

}  // namespace brids::perception
