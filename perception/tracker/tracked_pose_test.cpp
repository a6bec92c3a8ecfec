#include "perception/tracker/tracked_pose.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace brids::perception {
namespace {

TEST(PoseCsv, RoundTripsIncludingLost) {
  const auto file = std::filesystem::path(BRIDS_BINARY_DIR) / "test_tmp" / "perception_poses.csv";
  std::filesystem::create_directories(file.parent_path());
  std::vector<TrackedPose> poses{
      {3, EntityKind::kRobot, {{12.5, -3.25}, 1.5}, 0.9, TrackState::kMeasured},
      {100,
       EntityKind::kInsect,
       {{std::nan(""), std::nan("")}, std::nan("")},
       0.0,
       TrackState::kLost}};
  {
    std::ofstream out(file);
    WritePoseCsvHeader(out);
    WritePoseRows(out, 42, poses);
  }
  const auto rows = ReadPoseCsv(file);
  ASSERT_EQ(rows.size(), 2U);
  EXPECT_EQ(rows[0].frame, 42);
  EXPECT_EQ(rows[0].pose.entity_id, 3U);
  EXPECT_DOUBLE_EQ(rows[0].pose.pose.position.x(), 12.5);
  EXPECT_NEAR(rows[0].pose.pose.theta, 1.5, 1e-6);
  EXPECT_EQ(rows[1].pose.kind, EntityKind::kInsect);
  EXPECT_EQ(rows[1].pose.state, TrackState::kLost);
  EXPECT_TRUE(std::isnan(rows[1].pose.pose.position.x()));
}

TEST(PoseCsv, MalformedRowNamesFileAndLine) {
  const auto file = std::filesystem::path(BRIDS_BINARY_DIR) / "test_tmp" / "perception_bad.csv";
  std::filesystem::create_directories(file.parent_path());
  {
    std::ofstream out(file);
    WritePoseCsvHeader(out);
    out << "1,2,ROBOT,1,2,3,1,MEASURED\n1,2,CAT,1,2,3,1,MEASURED\n";
  }
  try {
    (void)ReadPoseCsv(file);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("perception_bad.csv:3"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace brids::perception
