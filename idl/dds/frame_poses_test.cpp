// Frame.pose_* (wire schema 9): what a frame's writer packs is what a learner unpacks, and a
// frame whose arrays do not add up is named, never unpacked.
#include "idl/dds/frame_poses.hpp"

#include <gtest/gtest.h>

namespace brids::dds {
namespace {

wire::Frame FrameOf(const std::vector<wire::Pose>& poses) {
  wire::Frame f{.episode = 4, .number = 17, .stamp_ns = 123456789};
  CarryPoses(f, poses);
  return f;
}

TEST(FramePoses, WhatTheWriterCarriesIsWhatTheLearnerUnpacks) {
  const std::vector<wire::Pose> poses{
      {.entity_id = 1, .x_mm = 10.5, .y_mm = -3, .theta_rad = 0.25, .episode = 4, .frame = 17,
       .stamp_ns = 123456789, .source = wire::PoseSource::kTracker, .quality = 0.75},
      {.entity_id = 2, .x_mm = 200, .y_mm = 300, .theta_rad = -1, .episode = 4, .frame = 17,
       .stamp_ns = 123456789, .source = wire::PoseSource::kTracker, .quality = 0.5},
      {.entity_id = wire::kInsectEntityId, .kind = wire::EntityKind::kInsect, .x_mm = 900,
       .y_mm = 800, .theta_rad = 3, .episode = 4, .frame = 17, .stamp_ns = 123456789,
       .source = wire::PoseSource::kTracker, .quality = 1}};
  const wire::Frame f = FrameOf(poses);
  EXPECT_EQ(f.entity_count, 3u);
  ASSERT_EQ(FramePosesProblem(f), "");
  EXPECT_EQ(CarriedPoses(f), poses);
}

TEST(FramePoses, ATrackerFrameWithEveryEntityLostIsAFrame) {
  const wire::Frame f = FrameOf({});
  EXPECT_EQ(FramePosesProblem(f), "");
  EXPECT_TRUE(CarriedPoses(f).empty());
}

TEST(FramePoses, ArraysThatDoNotAddUpAreNamed) {
  wire::Frame old{.episode = 1, .number = 2, .entity_count = 4};  // schema <= 8: none carried
  EXPECT_EQ(FramePosesProblem(old),
            "it carries no poses but says entity_count 4: a writer of wire schema <= 8?");
  wire::Frame f = FrameOf({{.entity_id = 1}, {.entity_id = 2}});
  f.entity_count = 3;
  EXPECT_EQ(FramePosesProblem(f), "it carries 2 poses but says entity_count 3");
  f = FrameOf({{.entity_id = 1}, {.entity_id = 2}});
  f.pose_y_mm.pop_back();
  EXPECT_EQ(FramePosesProblem(f), "its pose arrays differ in length (2 ids, 1 values)");
  f = FrameOf({{.entity_id = 2}, {.entity_id = 2}});
  EXPECT_EQ(FramePosesProblem(f), "it carries entity 2 twice");
}

}  // namespace
}  // namespace brids::dds
