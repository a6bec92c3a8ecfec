// FrameAssembly: which frame a viewer may draw when poses and markers arrive out of order.
#include "perception/node/frame_assembly.hpp"

#include <gtest/gtest.h>

namespace brids::perception {
namespace {

wire::Pose PoseOf(std::int32_t id, std::uint32_t frame, double x = 0) {
  wire::Pose p;
  p.entity_id = id;
  p.episode = 1;
  p.frame = frame;
  p.x_mm = x;
  return p;
}
wire::Frame MarkerOf(std::uint32_t frame, std::uint32_t entities) {
  wire::Frame f;
  f.episode = 1;
  f.number = frame;
  f.entity_count = entities;
  return f;
}
using Key = FrameAssembly::Key;

TEST(FrameAssembly, AMarkedFrameIsWholeOnceEveryPoseItCountsArrived) {
  FrameAssembly a;
  a.AddMarker(MarkerOf(5, 3));
  a.AddPose(PoseOf(1, 5));
  a.AddPose(PoseOf(2, 5));
  EXPECT_EQ(a.Newest(3), std::nullopt);
  a.AddPose(PoseOf(3, 5, 42));
  EXPECT_EQ(a.Newest(3), Key(1, 5));
  EXPECT_EQ(a.PosesOf({1, 5}).at(3).x_mm, 42);
}

// The failure seen under load: robot 2's pose of frame 6 (and frame 6's marker) repaired after
// frame 7's first pose arrived. Frame 6 must not be drawn without it.
TEST(FrameAssembly, ALatePoseOfAMarkedSourceHoldsItsFrameBackEvenWhenNewerPosesArrive) {
  FrameAssembly a;
  for (std::int32_t id : {1, 2, 3}) a.AddPose(PoseOf(id, 5));
  a.AddMarker(MarkerOf(5, 3));
  a.AddPose(PoseOf(1, 6));
  a.AddPose(PoseOf(3, 6));
  a.AddPose(PoseOf(1, 7));
  EXPECT_EQ(a.Newest(3), Key(1, 5));
  a.AddMarker(MarkerOf(6, 3));
  EXPECT_EQ(a.Newest(3), Key(1, 5));
  a.AddPose(PoseOf(2, 6, 7));
  EXPECT_EQ(a.Newest(3), Key(1, 6));
  EXPECT_EQ(a.PosesOf({1, 6}).at(2).x_mm, 7);
}

TEST(FrameAssembly, ARefusedPoseCountsTowardsItsFramesMarker) {
  FrameAssembly a;
  a.AddPose(PoseOf(1, 5));
  a.AddRefused(1, 5);
  a.AddMarker(MarkerOf(5, 2));
  EXPECT_EQ(a.Newest(2), Key(1, 5));
}

TEST(FrameAssembly, WithoutMarkersAFrameIsWholeWithEveryEntityOrOnceANewerFrameArrives) {
  FrameAssembly a;
  a.AddPose(PoseOf(1, 5));
  EXPECT_EQ(a.Newest(2), std::nullopt);
  a.AddPose(PoseOf(1, 6));  // entity 2 is lost: the source moved on
  EXPECT_EQ(a.Newest(2), Key(1, 5));
  a.AddPose(PoseOf(2, 6));
  EXPECT_EQ(a.Newest(2), Key(1, 6));
}

TEST(FrameAssembly, OnlyTheLastFramesAreKept) {
  FrameAssembly a(2);
  for (std::uint32_t f = 1; f <= 3; ++f) a.AddPose(PoseOf(1, f));
  EXPECT_TRUE(a.PosesOf({1, 1}).empty());
  EXPECT_FALSE(a.PosesOf({1, 2}).empty());
  EXPECT_FALSE(a.PosesOf({1, 3}).empty());
}

}  // namespace
}  // namespace brids::perception
