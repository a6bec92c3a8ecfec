#include "idl/dds/sample_checks.hpp"

#include <gtest/gtest.h>

#include <limits>

namespace brids::dds {
namespace {

config::World Arena2200x1800() {
  config::World w;
  w.mutable_arena()->set_width_mm(2200);
  w.mutable_arena()->set_height_mm(1800);
  return w;
}

wire::Pose At(std::int32_t id, double x, double y,
               std::int32_t insect_id = wire::kInsectEntityId) {
  return {.entity_id = id,
          .kind = id == insect_id ? wire::EntityKind::kInsect : wire::EntityKind::kRobot,
          .x_mm = x,
          .y_mm = y,
          .theta_rad = 0.5};
}

TEST(PoseProblem, TakesRobotsAndTheInsectInsideTheArenaAndItsMargin) {
  const auto w = Arena2200x1800();
  EXPECT_EQ(PoseProblem(At(1, 0, 0), w, 3), "");
  EXPECT_EQ(PoseProblem(At(3, 2200, 1800), w, 3), "");
  EXPECT_EQ(PoseProblem(At(wire::kInsectEntityId, 1100, 900), w, 3), "");
  EXPECT_EQ(PoseProblem(At(2, -kPoseOutsideArenaMm, -kPoseOutsideArenaMm), w, 3), "");
  EXPECT_EQ(PoseProblem(At(2, 2200 + kPoseOutsideArenaMm, 1800 + kPoseOutsideArenaMm), w, 3), "");
}

TEST(PoseProblem, NamesWhatIsWrong) {
  const auto w = Arena2200x1800();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(PoseProblem(At(4, 10, 10), w, 3),
            "entity id not in this deployment (robots 1..3, the insect 0)");
  EXPECT_EQ(PoseProblem(At(-1, 10, 10), w, 3),
            "entity id not in this deployment (robots 1..3, the insect 0)");
  EXPECT_EQ(PoseProblem(At(1, nan, 10), w, 3), "non-finite position");
  EXPECT_EQ(PoseProblem(At(1, 10, inf), w, 3), "non-finite position");
  wire::Pose spinning = At(1, 10, 10);
  spinning.theta_rad = nan;
  EXPECT_EQ(PoseProblem(spinning, w, 3), "non-finite heading");
  wire::Pose odd = At(1, 10, 10);
  odd.kind = static_cast<wire::EntityKind>(7);
  EXPECT_EQ(PoseProblem(odd, w, 3), "unknown entity kind 7");
  EXPECT_EQ(PoseProblem(At(100, 10, 10, 50), w, 3, 50),
            "entity id not in this deployment (robots 1..3, the insect 50)");
  EXPECT_EQ(PoseProblem(At(50, 10, 10, 50), w, 3, 50), "");
  EXPECT_EQ(PoseProblem(At(1, -101, 10), w, 3),
            "(-101, 10) mm is outside the 2200 x 1800 mm arena");
  EXPECT_EQ(PoseProblem(At(wire::kInsectEntityId, 1000, 1901), w, 3),
            "(1000, 1901) mm is outside the 2200 x 1800 mm arena");
  EXPECT_EQ(PoseProblem(At(2, 2301, 900), w, 3),
            "(2301, 900) mm is outside the 2200 x 1800 mm arena");
}

// The insect is entity 0 (wire schema 8), outside the robots' 1..N: a deployment of 100 (or
// 1 000) robots has a robot 100 of its own, which was the insect's instance up to schema 7.
TEST(PoseProblem, RobotHundredIsARobotAndTheInsectIsOutsideTheRobotsIds) {
  const auto w = Arena2200x1800();
  EXPECT_EQ(wire::kInsectEntityId, 0);
  EXPECT_EQ(PoseProblem(At(100, 10, 10), w, 100), "");
  EXPECT_EQ(PoseProblem(At(1000, 10, 10), w, 1000), "");
  EXPECT_EQ(PoseProblem(At(wire::kInsectEntityId, 10, 10), w, 1000), "");
  wire::Pose beetle_as_robot_100 = At(100, 10, 10);
  beetle_as_robot_100.kind = wire::EntityKind::kInsect;
  EXPECT_EQ(PoseProblem(beetle_as_robot_100, w, 100),
            "entity 100 is a robot but its kind is INSECT");
}

// Entity 0 being the insect must not make a zero-initialised pose (a writer that forgot the
// id: entity 0, kind ROBOT) the beetle's.
TEST(PoseProblem, AZeroInitialisedPoseIsNotTheInsect) {
  const auto w = Arena2200x1800();
  wire::Pose unset;
  unset.x_mm = 10;
  unset.y_mm = 10;
  EXPECT_EQ(PoseProblem(unset, w, 3), "entity 0 is the insect but its kind is ROBOT");
}

}  // namespace
}  // namespace brids::dds
