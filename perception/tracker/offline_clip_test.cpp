// End to end through the command-line tools, as a user would run them: render calibration
// views and a clip with the issue's conditions, calibrate, track offline, compare the pose
// CSV with the ground-truth CSV.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>

#include "idl/core/file_bytes.hpp"
#include "idl/core/geometry.hpp"
#include "perception/tracker/pose_score.hpp"
#include "perception/tracker/tracked_pose.hpp"

namespace brids::perception {
namespace {

namespace fs = std::filesystem;

const fs::path kBin = fs::path(BRIDS_BINARY_DIR) / "bin";

// One directory per process: CTest runs each case as its own process, possibly in parallel.
fs::path Dir() {
  const auto d = fs::path(BRIDS_BINARY_DIR) / "test_tmp" /
                 ("perception_offline_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

// Runs 'tool args', output to 'log'; returns the exit status.
int RunTool(const std::string& tool, const std::string& args, const fs::path& log) {
  const std::string cmd = (kBin / tool).string() + " " + args + " > " + log.string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::string Slurp(const fs::path& f) { return ReadFileBytes(f).value_or(""); }

class OfflineClip : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const fs::path d = Dir();
    fs::remove_all(d / "boards");
    ASSERT_EQ(RunTool("brids_render",
                      "--set perception.renderer.supersampling=2 chessboards --count 7 --out-dir " +
                          (d / "boards").string(),
                      d / "boards.log"),
              0)
        << Slurp(d / "boards.log");
    std::string boards;
    for (int i = 0; i < 7; ++i)
      boards += " " + (d / "boards" / ("board_" + std::to_string(i) + ".png")).string();
    ASSERT_EQ(RunTool("brids_calibrate",
                      "intrinsics --board 9x6 --square-mm 60 --out " +
                          (d / "intrinsics.yaml").string() + boards,
                      d / "intrinsics.log"),
              0)
        << Slurp(d / "intrinsics.log");
    ASSERT_EQ(RunTool("brids_render", "arena-markers --out " + (d / "arena.png").string(),
                      d / "arena.log"),
              0)
        << Slurp(d / "arena.log");
    ASSERT_EQ(RunTool("brids_calibrate",
                      "homography --intrinsics " + (d / "intrinsics.yaml").string() + " --image " +
                          (d / "arena.png").string() + " --out " + (d / "homography.yaml").string(),
                      d / "homography.log"),
              0)
        << Slurp(d / "homography.log");
  }
};

TEST_F(OfflineClip, IssueConditionsMeetTheAccuracyTargets) {
  const fs::path d = Dir();
  // 3 s at 50 fps, robot 1 touching the beetle for the middle second.
  ASSERT_EQ(RunTool("brids_render",
                    "clip --frames 150 --seed 5 --out " + (d / "clip.mkv").string() + " --truth " +
                        (d / "truth.csv").string(),
                    d / "clip.log"),
            0)
      << Slurp(d / "clip.log");
  ASSERT_EQ(RunTool("brids_track_offline",
                    "--input " + (d / "clip.mkv").string() + " --intrinsics " +
                        (d / "intrinsics.yaml").string() + " --homography " +
                        (d / "homography.yaml").string() + " --out " + (d / "poses.csv").string(),
                    d / "track.log"),
            0)
      << Slurp(d / "track.log");
  const auto truth = ReadPoseCsv(d / "truth.csv");
  const auto tracked = ReadPoseCsv(d / "poses.csv");
  const PoseScore robots = ScorePoses(truth, tracked, EntityKind::kRobot, 0);
  const PoseScore beetle = ScorePoses(truth, tracked, EntityKind::kInsect, 50);
  std::cout << "robots: " << Describe(robots)
            << "\nbeetle (heading after 1 s): " << Describe(beetle) << "\n";
  EXPECT_EQ(MissedTargets(robots, beetle), "");
  // Never a pose for an entity that is not in the scene.
  for (const auto& r : tracked) {
    EXPECT_TRUE((r.pose.entity_id >= 1 && r.pose.entity_id <= 10) || r.pose.entity_id == 100);
  }
}

TEST_F(OfflineClip, BadInputsGiveClearErrorsNotCrashes) {
  const fs::path d = Dir();
  const std::string calib = " --intrinsics " + (d / "intrinsics.yaml").string() + " --homography " +
                            (d / "homography.yaml").string();
  EXPECT_EQ(
      RunTool("brids_track_offline",
              "--input " + (d / "nope.mkv").string() + calib + " --out " + (d / "x.csv").string(),
              d / "missing.log"),
      1);
  EXPECT_NE(Slurp(d / "missing.log").find("nope.mkv: video file does not exist"), std::string::npos)
      << Slurp(d / "missing.log");
  // A bad config: exit 2 (as every BRIDS tool), naming the field.
  EXPECT_EQ(RunTool("brids_track_offline",
                    "--set perception.source.fps=-5 --input " + (d / "arena.png").string() + calib +
                        " --out " + (d / "x.csv").string(),
                    d / "config.log"),
            2)
      << Slurp(d / "config.log");
  EXPECT_NE(Slurp(d / "config.log").find("perception.source.fps"), std::string::npos)
      << Slurp(d / "config.log");
  // Calibration files swapped: the homography file has no intrinsics (checked before the
  // input is opened).
  EXPECT_EQ(RunTool("brids_track_offline",
                    "--input " + (d / "arena.png").string() + " --intrinsics " +
                        (d / "homography.yaml").string() + " --homography " +
                        (d / "homography.yaml").string() + " --out " + (d / "x.csv").string(),
                    d / "swapped.log"),
            1);
  EXPECT_NE(
      Slurp(d / "swapped.log").find("homography.yaml: missing or non-numeric node 'image_width'"),
      std::string::npos)
      << Slurp(d / "swapped.log");
  // Frames of the wrong size: every frame rejected and counted, no poses.
  ASSERT_EQ(RunTool("brids_render",
                    "--set perception.renderer.width_px=640 --set "
                    "perception.renderer.height_px=480 clip --frames 3 --out " +
                        (d / "small.mkv").string() + " --truth " + (d / "small_truth.csv").string(),
                    d / "small_render.log"),
            0)
      << Slurp(d / "small_render.log");
  EXPECT_EQ(RunTool("brids_track_offline",
                    "--input " + (d / "small.mkv").string() + calib + " --out " +
                        (d / "small.csv").string(),
                    d / "small.log"),
            0);
  const std::string log = Slurp(d / "small.log");
  EXPECT_NE(log.find("frame is 640x480, calibration expects 1024x768"), std::string::npos) << log;
  EXPECT_NE(log.find("3 rejected"), std::string::npos) << log;
  EXPECT_TRUE(ReadPoseCsv(d / "small.csv").empty());
}

}  // namespace
}  // namespace brids::perception
