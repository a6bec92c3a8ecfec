// The separation rule of the formation controller: robots drive toward their goals but never
// close a gap to another robot below a clearance.
//
// Each robot's step this period starts as the straight move toward its goal, at most
// 'lookahead_mm' long. For every other robot j at distance d (centre to centre) along the unit
// vector n from this robot to j, the step's component toward j may be at most
// (d - clearance - margin) / 2: each of the two robots may use half of the free gap, so even
// if both close in at once the pair stays at least 'clearance' apart. Obstacles (the beetle)
// do not take part, so a robot may use the whole gap to them minus 'obstacle_clearance'.
// Components toward a neighbour are cut (the step slides along it), then the step is scaled
// down until every limit holds (a zero step always does). A robot that is blocked this way
// (its step shorter than a quarter of what it wanted) steps aside to its right of the
// blocking neighbour by 'sidestep_mm': two robots meeting head-on both go right and pass.
// Robots already too close may always move apart. A plain library: no clock, no randomness.
#pragma once

#include <span>
#include <vector>

#include "idl/core/geometry.hpp"

namespace brids::formation {

struct SeparationParams {
  double clearance_mm = 100;          // robot centre to robot centre (bodies are 70 mm)
  double margin_mm = 15;              // kept in reserve for latency and curved paths
  double lookahead_mm = 26;           // longest step commanded at once
  double sidestep_mm = 13;            // sideways step of a blocked robot
  double obstacle_clearance_mm = 80;  // robot centre to obstacle centre
  double arrived_mm = 2;              // closer than this to its goal a robot holds
};

// Throws std::invalid_argument naming the field if a value is not finite or out of range
// (clearance, lookahead > 0; margin, sidestep, obstacle clearance, arrived >= 0).
void CheckSeparationParams(const SeparationParams& p);

// The targets for one period: robots[i] should drive to result[i] (within lookahead of
// robots[i]). goals.size() must equal robots.size() (else std::invalid_argument).
std::vector<Vec2> SeparatedTargets(std::span<const Vec2> robots, std::span<const Vec2> goals,
                                   std::span<const Vec2> obstacles, const SeparationParams& p);

}  // namespace brids::formation
