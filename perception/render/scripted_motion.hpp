// A small scripted motion generator for test clips: robots circling smoothly around home
// points on a grid, a beetle walking a smooth curve through the middle of the arena, and one
// robot that, for part of the clip, follows the beetle so closely that its body touches the
// beetle's tail; optionally pairs of robots that drive together and stay parked side by side
// with their plates in contact (issue 16). Deterministic for a given seed (RandomStream), no
// physics.
#pragma once

#include <cstdint>
#include <vector>

#include "perception/render/world_state.hpp"

namespace brids::perception {

struct ScriptOptions {
  int robot_count = 10;  // marker ids 1..robot_count
  int frames = 150;
  double fps = 50.0;
  double arena_w_mm = 2200.0;
  double arena_h_mm = 1800.0;
  double robot_speed_mm_s = 80.0;
  double beetle_speed_mm_s = 40.0;
  double robot_body_radius_mm = 35.0;
  double beetle_length_mm = 45.0;
  bool touching = true;  // robot 1 follows and touches the beetle for the middle of the clip
  // The last 2 * parked_pairs robots, two by two, close in on each other during the first
  // second and then stay parked nose to nose, the second turned by ~45 degrees so that a
  // corner of its marker reaches 8.5-11.5 mm (drawn per pair) under the first one's plate:
  // centre to centre plate/2 + marker/sqrt(2) - that, 81-84 mm for 70 mm markers on 86 mm
  // plates, 57-60 mm for 50 mm markers on 66 mm plates (there the plates overlap: no e-puck
  // can do that, but so the small markers touch too). The visible part of that marker then
  // meets the first plate's edge, (plate - marker) / 2 = 8 mm from the first one's marker.
  int parked_pairs = 0;
  double marker_size_mm = 70.0;  // the robots' markers and plates (perception.aruco)
  double plate_size_mm = 86.0;
  std::uint64_t seed = 1;
};

// One world state per frame.
std::vector<WorldState> ScriptedClip(const ScriptOptions& options);

}  // namespace brids::perception
