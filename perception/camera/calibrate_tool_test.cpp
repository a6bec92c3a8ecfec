// brids_calibrate as a lab uses it, through the command-line tools: chessboard views with one
// bad view among them (its squares warped by this test, outside the renderer), reference
// markers glued to the floor at the arena corners while the robots' markers ride at 50 mm, a
// reference marker given at the wrong place, heights that make no sense, the dictionary.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "idl/config/config_loader.hpp"
#include "perception/camera/camera_model.hpp"
#include "perception/render/renderer.hpp"
#include "perception/testing/bad_board.hpp"
#include "perception/testing/tool_run.hpp"
#include "perception/tracker/pose_score.hpp"
#include "perception/tracker/tracked_pose.hpp"

namespace brids::perception {
namespace {

namespace fs = std::filesystem;

using testing::ToolRun;

fs::path Dir() { return testing::ScratchDir("perception_calibrate"); }

ToolRun Tool(const std::string& tool, const std::string& args, const std::string& log_name) {
  return testing::RunTool(tool, args, Dir() / (log_name + ".log"));
}

std::string P(const fs::path& p) { return p.string(); }

// The four floor markers inside the arena corners: ids 30..33, Z = 0.
const std::string kFloorMarkers =
    " --marker 30,100,100,0 --marker 31,2100,100,0 --marker 32,2100,1700,0 --marker 33,100,1700,0";

constexpr int kBadView = 3;

// Every case: the renderer camera's exact intrinsics (as a perfect chessboard calibration would
// give them) and an image of the four floor markers.
class CalibrateTool : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const fs::path d = Dir();
    const auto c = config::ParseConfig("", "<defaults>").config;
    SaveIntrinsics(d / "intrinsics.yaml",
                   OverheadCamera(c.perception().renderer(), c.world().arena().width_mm(),
                                  c.world().arena().height_mm())
                       .intrinsics,
                   0.0);
    const ToolRun floor =
        Tool("brids_render", "arena-markers --out " + P(d / "floor.png") + kFloorMarkers,
             "floor_render");
    ASSERT_EQ(floor.status, 0) << floor.output;
  }
};

// Seven rendered chessboard views, one warped by this test: that view is dropped and named, the
// others printed with their residuals.
TEST(CalibrateToolBoards, TheWarpedViewIsDroppedAndNamedTheOthersPrinted) {
  const fs::path d = Dir();
  fs::remove_all(d / "boards");
  const ToolRun boards = Tool("brids_render",
                              "--set perception.renderer.supersampling=2 chessboards --count 7 "
                              "--out-dir " +
                                  P(d / "boards"),
                              "boards");
  ASSERT_EQ(boards.status, 0) << boards.output;
  const std::string bad = "board_" + std::to_string(kBadView) + ".png";
  // A smooth bump about 1.5 squares wide around inner corner 22: three or four corners land
  // where no square edge is.
  ASSERT_GE(testing::ShiftBoardCorners(d / "boards" / bad, 22, 22, 12.0, 0.8), 1);
  std::string files;
  for (int i = 0; i < 7; ++i)
    files += " " + P(d / "boards" / ("board_" + std::to_string(i) + ".png"));
  const ToolRun r = Tool(
      "brids_calibrate",
      "intrinsics --board 9x6 --square-mm 60 --out " + P(d / "boards.yaml") + files, "intrinsics");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("dropped " + P(d / "boards" / bad) + ": rms "), std::string::npos)
      << r.output;
  for (int i = 0; i < 7; ++i) {
    if (i == kBadView) continue;
    EXPECT_NE(r.output.find("view " + P(d / "boards" / ("board_" + std::to_string(i) + ".png")) +
                            ": rms "),
              std::string::npos)
        << r.output;
  }
  EXPECT_NE(r.output.find("intrinsics from 6 views"), std::string::npos) << r.output;
  // Asking for all 7: refused, the dropped view named, with advice.
  const ToolRun strict =
      Tool("brids_calibrate", "intrinsics --min-views 7 --out " + P(d / "strict.yaml") + files,
           "strict");
  EXPECT_EQ(strict.status, 1) << strict.output;
  EXPECT_NE(strict.output.find("dropped as outliers: " + P(d / "boards" / bad)), std::string::npos)
      << strict.output;
  EXPECT_FALSE(fs::exists(d / "strict.yaml"));
}

// The lab's setup: four markers glued to the floor, robots' markers at 50 mm (the default). The
// robots come out within 1 mm (the old single plane: 8.8 mm rms with the markers on the floor).
TEST_F(CalibrateTool, FloorMarkersAndRobotsAt50mmTrackWithinAMillimetre) {
  const fs::path d = Dir();
  const ToolRun h = Tool("brids_calibrate",
                         "homography --intrinsics " + P(d / "intrinsics.yaml") + " --image " +
                             P(d / "floor.png") + kFloorMarkers + " --out " + P(d / "floor.yaml"),
                         "floor_calibrate");
  ASSERT_EQ(h.status, 0) << h.output;
  EXPECT_NE(h.output.find("marker 33 at (100.00, 1700.00, 0.00) mm"), std::string::npos)
      << h.output;
  EXPECT_NE(h.output.find("leave-one-out max"), std::string::npos) << h.output;
  EXPECT_NE(h.output.find("robots' marker plane at 50"), std::string::npos) << h.output;
  const ToolRun clip = Tool(
      "brids_render",
      "clip --frames 25 --seed 5 --out " + P(d / "clip.mkv") + " --truth " + P(d / "truth.csv"),
      "clip");
  ASSERT_EQ(clip.status, 0) << clip.output;
  const std::string track_args = "--input " + P(d / "clip.mkv") + " --intrinsics " +
                                 P(d / "intrinsics.yaml") + " --homography " + P(d / "floor.yaml");
  const ToolRun t =
      Tool("brids_track_offline", track_args + " --out " + P(d / "poses.csv"), "track");
  ASSERT_EQ(t.status, 0) << t.output;
  const PoseScore robots =
      ScorePoses(ReadPoseCsv(d / "truth.csv"), ReadPoseCsv(d / "poses.csv"), EntityKind::kRobot);
  std::cout << "floor reference markers, robots at 50 mm: " << Describe(robots) << "\n";
  EXPECT_EQ(robots.detected, robots.truth_rows);
  EXPECT_LT(robots.centre_rms_mm, 1.0);
  EXPECT_EQ(robots.wrong_id, 0);
  // The config's robots' height disagreeing with the file's: refused, both named.
  const ToolRun other = Tool(
      "brids_track_offline",
      "--set perception.aruco.marker_height_mm=30 " + track_args + " --out " + P(d / "other.csv"),
      "other_height");
  EXPECT_EQ(other.status, 1) << other.output;
  EXPECT_NE(other.output.find("robot-marker plane is at 50 mm"), std::string::npos) << other.output;
  EXPECT_NE(other.output.find("perception.aruco.marker_height_mm is 30 mm"), std::string::npos)
      << other.output;
}

TEST_F(CalibrateTool, AReferenceMarkerGivenAtTheWrongPlaceIsRefused) {
  const fs::path d = Dir();
  std::string wrong = kFloorMarkers;
  wrong.replace(wrong.find("31,2100,100,0"), 13, "31,2130,100,0");  // 30 mm off in x
  const ToolRun r = Tool("brids_calibrate",
                         "homography --intrinsics " + P(d / "intrinsics.yaml") + " --image " +
                             P(d / "floor.png") + wrong + " --out " + P(d / "wrong.yaml"),
                         "wrong_marker");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("mm off (limit --max-loo-mm 3.0)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("nothing written"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "wrong.yaml"));
}

TEST_F(CalibrateTool, NegativeOrAbsurdHeightsAndTheOldFlagAreRefusedNamingTheFlag) {
  const fs::path d = Dir();
  const std::string base = "homography --intrinsics " + P(d / "intrinsics.yaml") + " --image " +
                           P(d / "floor.png") + " --out " + P(d / "never.yaml");
  struct Case {
    std::string args;
    std::string needle;
  };
  for (const Case& c : std::vector<Case>{
           {base + " --reference-height-mm -5", "--reference-height-mm"},
           {base + " --reference-height-mm 5000", "--reference-height-mm"},
           {base + kFloorMarkers + " --marker 34,1100,150,-5",
            "--marker '34,1100,150,-5': height -5"},
           {base + " --marker-height-mm 0", "--marker-height-mm is removed"},
       }) {
    const ToolRun r = Tool("brids_calibrate", c.args, "bad_height");
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.needle), std::string::npos) << r.output;
  }
  const ToolRun cfg = Tool("brids_calibrate", "--set perception.aruco.marker_height_mm=-5 " + base,
                           "bad_robot_height");
  EXPECT_EQ(cfg.status, 2) << cfg.output;
  EXPECT_NE(cfg.output.find("perception.aruco.marker_height_mm"), std::string::npos) << cfg.output;
  EXPECT_FALSE(fs::exists(d / "never.yaml"));
}

TEST_F(CalibrateTool, HelpShowsTheDefaultOfEveryFlag) {
  const ToolRun i = Tool("brids_calibrate", "intrinsics --help", "help_intrinsics");
  ASSERT_EQ(i.status, 0) << i.output;
  for (const char* flag :
       {"--board", "--square-mm", "--outlier-ratio", "--outlier-min-px", "--min-views"}) {
    const auto at = i.output.find("\n  " + std::string(flag) + " ");
    ASSERT_NE(at, std::string::npos) << flag << "\n" << i.output;
    const std::string line = i.output.substr(at + 1, i.output.find('\n', at + 1) - at - 1);
    EXPECT_NE(line.find('='), std::string::npos) << "no default shown: " << line;
  }
  const ToolRun h = Tool("brids_calibrate", "homography --help", "help_homography");
  ASSERT_EQ(h.status, 0) << h.output;
  for (const char* flag : {"--arena-mm", "--reference-height-mm", "--max-loo-mm"}) {
    const auto at = h.output.find("\n  " + std::string(flag) + " ");
    ASSERT_NE(at, std::string::npos) << flag << "\n" << h.output;
    const std::string line = h.output.substr(at + 1, h.output.find('\n', at + 1) - at - 1);
    EXPECT_NE(line.find('='), std::string::npos) << "no default shown: " << line;
  }
}

// AprilTag 36h11 reference markers: found with the configured dictionary, named as missing with
// the default one.
TEST_F(CalibrateTool, TheDictionaryReachesRenderAndCalibrate) {
  const fs::path d = Dir();
  const std::string april = "--set perception.aruco.dictionary=DICT_APRILTAG_36h11 ";
  const ToolRun img =
      Tool("brids_render", april + "arena-markers --out " + P(d / "april.png") + kFloorMarkers,
           "april_render");
  ASSERT_EQ(img.status, 0) << img.output;
  const std::string args = "homography --intrinsics " + P(d / "intrinsics.yaml") + " --image " +
                           P(d / "april.png") + kFloorMarkers + " --out " + P(d / "april.yaml");
  const ToolRun ok = Tool("brids_calibrate", april + args, "april_calibrate");
  EXPECT_EQ(ok.status, 0) << ok.output;
  const ToolRun wrong = Tool("brids_calibrate", args, "april_as_4x4");
  EXPECT_EQ(wrong.status, 1) << wrong.output;
  EXPECT_NE(wrong.output.find("marker(s) 30, 31, 32, 33 not found"), std::string::npos)
      << wrong.output;
  EXPECT_NE(wrong.output.find("dictionary DICT_4X4_1000"), std::string::npos) << wrong.output;
}

}  // namespace
}  // namespace brids::perception
