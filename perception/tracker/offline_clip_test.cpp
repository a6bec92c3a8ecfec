// End to end through the command-line tools, as a user would run them: render calibration
// views and a clip with the issue's conditions, calibrate, track offline, compare the pose
// CSV with the ground-truth CSV.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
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

// Issue 16's scenes (perception/scripts/contact_scenes.sh runs the same over 20 s): robots
// 7/8 and 9/10 driving into contact in the first second and parked there, marker corners
// touching the neighbour's border, robot 1 touching the beetle for the middle second; each
// calibrated under its own optics and tracked with default settings (but the marker size).
struct Scene {
  const char* name;
  const char* settings;  // renderer and marker overrides
  int marker_mm;
};

void PrintTo(const Scene& scene, std::ostream* os) { *os << scene.name; }

class ContactScene : public ::testing::TestWithParam<Scene> {};

TEST_P(ContactScene, RobotsInContactAndTheBeetleMeetTheTargets) {
  const Scene& scene = GetParam();
  const fs::path d = Dir() / scene.name;
  fs::create_directories(d);
  const std::string marker =
      " --set perception.aruco.marker_size_mm=" + std::to_string(scene.marker_mm) +
      " --set perception.aruco.plate_size_mm=" + std::to_string(scene.marker_mm + 16) + " ";
  // The calibration views under the scene's optics (the arena's reference markers are the
  // lab's own, 70 mm, whatever the robots carry); the clip with the robots' markers.
  const std::string optics = scene.settings;
  const std::string scene_set = optics + marker + "--set perception.renderer.supersampling=2 ";
  ASSERT_EQ(RunTool("brids_render",
                    optics +
                        "--set perception.renderer.supersampling=2 chessboards --count 7 "
                        "--out-dir " +
                        (d / "boards").string(),
                    d / "boards.log"),
            0)
      << Slurp(d / "boards.log");
  std::string boards;
  for (int i = 0; i < 7; ++i) {
    boards += " " + (d / "boards" / ("board_" + std::to_string(i) + ".png")).string();
  }
  const fs::path intr = d / "intrinsics.yaml";
  const fs::path homo = d / "homography.yaml";
  ASSERT_EQ(RunTool("brids_calibrate",
                    "intrinsics --board 9x6 --square-mm 60 --out " + intr.string() + boards,
                    d / "intrinsics.log"),
            0)
      << Slurp(d / "intrinsics.log");
  ASSERT_EQ(RunTool("brids_render", optics + "arena-markers --out " + (d / "arena.png").string(),
                    d / "arena.log"),
            0)
      << Slurp(d / "arena.log");
  ASSERT_EQ(RunTool("brids_calibrate",
                    "homography --intrinsics " + intr.string() + " --image " +
                        (d / "arena.png").string() + " --out " + homo.string(),
                    d / "homography.log"),
            0)
      << Slurp(d / "homography.log");
  // 2 s: contact from 1 s on (half of the parked robots' frames); robot 1 touches the beetle
  // from 0.67 s to 1.33 s.
  ASSERT_EQ(RunTool("brids_render",
                    scene_set + "clip --frames 100 --seed 9 --parked-pairs 2 --out " +
                        (d / "clip.mkv").string() + " --truth " + (d / "truth.csv").string(),
                    d / "clip.log"),
            0)
      << Slurp(d / "clip.log");
  ASSERT_EQ(
      RunTool("brids_track_offline",
              marker + "--input " + (d / "clip.mkv").string() + " --intrinsics " + intr.string() +
                  " --homography " + homo.string() + " --out " + (d / "poses.csv").string(),
              d / "track.log"),
      0)
      << Slurp(d / "track.log");
  const auto truth = ReadPoseCsv(d / "truth.csv");
  const auto tracked = ReadPoseCsv(d / "poses.csv");
  const PoseScore robots = ScorePoses(truth, tracked, EntityKind::kRobot, 0);
  const PoseScore beetle = ScorePoses(truth, tracked, EntityKind::kInsect, 50);
  std::cout << scene.name << ": robots: " << Describe(robots)
            << "\nbeetle (heading after 1 s): " << Describe(beetle) << "\n"
            << Slurp(d / "track.log");
  EXPECT_EQ(MissedTargets(robots, beetle), "");
  // No id given to the wrong robot: every MEASURED robot pose is its own marker's (within
  // 10 mm of that marker's truth, while the parked neighbours are 81-84 mm apart).
  std::map<std::pair<std::int64_t, std::uint32_t>, Vec2> at;
  for (const auto& r : truth) at[{r.frame, r.pose.entity_id}] = r.pose.pose.position;
  for (const auto& r : tracked) {
    EXPECT_TRUE((r.pose.entity_id >= 1 && r.pose.entity_id <= 10) || r.pose.entity_id == 100);
    if (r.pose.state != TrackState::kMeasured) continue;
    EXPECT_TRUE(IsFinite(r.pose.pose.position))
        << "frame " << r.frame << " id " << r.pose.entity_id;
    const auto it = at.find({r.frame, r.pose.entity_id});
    ASSERT_NE(it, at.end());
    EXPECT_LT((r.pose.pose.position - it->second).norm(), 10.0)
        << "frame " << r.frame << " id " << r.pose.entity_id;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Issue16, ContactScene,
    ::testing::Values(
        Scene{"a_70mm_k005_vignetting30", "", 70},
        Scene{"b_50mm_motion_blur_noise6",
              "--set perception.renderer.motion_blur_px=3 --set perception.renderer.noise_sigma=6 ",
              50},
        Scene{"c_70mm_k015_vignetting45",
              "--set perception.renderer.k1=-0.15 --set perception.renderer.vignetting=0.45 ", 70}),
    [](const ::testing::TestParamInfo<Scene>& p) { return std::string(p.param.name); });

// A damaged video: FFmpeg's own complaint ("[ffv1 @ 0x...] slice CRC mismatch") is not
// printed raw; the tool tracks what the decoder gives and exits 0.
TEST_F(OfflineClip, DamagedVideoDoesNotPrintTheDecodersLines) {
  const fs::path d = Dir();
  ASSERT_EQ(RunTool("brids_render",
                    "clip --frames 12 --out " + (d / "dmg.mkv").string() + " --truth " +
                        (d / "dmg_truth.csv").string(),
                    d / "dmg_render.log"),
            0)
      << Slurp(d / "dmg_render.log");
  // Bytes in the middle of the file scrambled (frame data, not the container's header).
  std::string bytes = Slurp(d / "dmg.mkv");
  ASSERT_GT(bytes.size(), 100000U);
  for (std::size_t i = bytes.size() / 2; i < bytes.size() / 2 + 4000; ++i) {
    bytes[i] = static_cast<char>(static_cast<unsigned char>(bytes[i]) * 7 + 13);
  }
  {
    std::ofstream out(d / "dmg2.mkv", std::ios::binary);
    out << bytes;
  }
  EXPECT_EQ(RunTool("brids_track_offline",
                    "--input " + (d / "dmg2.mkv").string() + " --intrinsics " +
                        (d / "intrinsics.yaml").string() + " --homography " +
                        (d / "homography.yaml").string() + " --out " + (d / "dmg.csv").string(),
                    d / "dmg.log"),
            0);
  const std::string log = Slurp(d / "dmg.log");
  EXPECT_EQ(log.find(" @ 0x"), std::string::npos) << log;
  EXPECT_NE(log.find("speed: tracker "), std::string::npos) << log;
  EXPECT_NE(log.find(" ms per frame ("), std::string::npos) << log;
}

}  // namespace
}  // namespace brids::perception
