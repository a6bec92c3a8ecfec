// End to end through the command-line tools, as a user would run them: render calibration
// views and a clip with the issue's conditions, calibrate, track offline, compare the pose
// CSV with the ground-truth CSV.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "idl/config/perception.pb.h"
#include "idl/core/geometry.hpp"
#include "perception/aruco_compat.hpp"
#include "perception/testing/bad_board.hpp"
#include "perception/testing/tool_run.hpp"
#include "perception/tracker/pose_score.hpp"
#include "perception/tracker/tracked_pose.hpp"

namespace brids::perception {
namespace {

// The beetle's entity id: the tracker's default (clip_render.py's BEETLE_ID).
const std::uint32_t kBeetle = config::BeetleDetector().entity_id();

namespace fs = std::filesystem;

fs::path Dir() { return testing::ScratchDir("perception_offline"); }

// Exit status of 'tool args', output to 'log'.
int RunTool(const std::string& tool, const std::string& args, const fs::path& log) {
  return testing::RunTool(tool, args, log).status;
}

// The offline tracker under test: this build's, or the program BRIDS_TEST_TRACK_OFFLINE names
// (another build's brids_track_offline, e.g. an older commit's, to see what these tests catch).
int Track(const std::string& args, const fs::path& log) {
  const char* other = std::getenv("BRIDS_TEST_TRACK_OFFLINE");
  if (other == nullptr || *other == 0) return RunTool("brids_track_offline", args, log);
  return testing::RunProgram(other, args, log).status;
}

std::string Slurp(const fs::path& f) { return ReadFileBytes(f).value_or(""); }

// brids_render 'settings' clip 'clip_args' --out d/<name>.mkv --truth d/<name>_truth.csv.
void RenderClip(const fs::path& d, const std::string& name, const std::string& clip_args,
                const std::string& settings = "") {
  const fs::path log = d / (name + "_render.log");
  ASSERT_EQ(RunTool("brids_render",
                    settings + " clip " + clip_args + " --out " + (d / (name + ".mkv")).string() +
                        " --truth " + (d / (name + "_truth.csv")).string(),
                    log),
            0)
      << Slurp(log);
}

// The arguments that track d/<name>.mkv into d/<name>.csv with the suite's calibration.
std::string TrackArgs(const fs::path& d, const std::string& name) {
  return " --input " + (d / (name + ".mkv")).string() + " --intrinsics " +
         (d / "intrinsics.yaml").string() + " --homography " + (d / "homography.yaml").string() +
         " --out " + (d / (name + ".csv")).string();
}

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
  ASSERT_NO_FATAL_FAILURE(RenderClip(d, "clip", "--frames 150 --seed 5"));
  ASSERT_EQ(Track(TrackArgs(d, "clip"), d / "track.log"), 0) << Slurp(d / "track.log");
  const auto truth = ReadPoseCsv(d / "clip_truth.csv");
  const auto tracked = ReadPoseCsv(d / "clip.csv");
  const PoseScore robots = ScorePoses(truth, tracked, EntityKind::kRobot, 0);
  const PoseScore beetle = ScorePoses(truth, tracked, EntityKind::kInsect, 50);
  std::cout << "robots: " << Describe(robots)
            << "\nbeetle (heading after 1 s): " << Describe(beetle) << "\n";
  EXPECT_EQ(MissedTargets(robots, beetle), "");
  // Never a pose for an entity that is not in the scene.
  for (const auto& r : tracked) {
    EXPECT_TRUE((r.pose.entity_id >= 1 && r.pose.entity_id <= 10) || r.pose.entity_id == kBeetle);
  }
}

TEST_F(OfflineClip, BadInputsGiveClearErrorsNotCrashes) {
  const fs::path d = Dir();
  const std::string calib = " --intrinsics " + (d / "intrinsics.yaml").string() + " --homography " +
                            (d / "homography.yaml").string();
  EXPECT_EQ(
      Track("--input " + (d / "nope.mkv").string() + calib + " --out " + (d / "x.csv").string(),
            d / "missing.log"),
      1);
  EXPECT_NE(Slurp(d / "missing.log").find("nope.mkv: video file does not exist"), std::string::npos)
      << Slurp(d / "missing.log");
  // A bad config: exit 2 (as every BRIDS tool), naming the field.
  EXPECT_EQ(Track("--set perception.source.fps=-5 --input " + (d / "arena.png").string() + calib +
                      " --out " + (d / "x.csv").string(),
                  d / "config.log"),
            2)
      << Slurp(d / "config.log");
  EXPECT_NE(Slurp(d / "config.log").find("perception.source.fps"), std::string::npos)
      << Slurp(d / "config.log");
  // Calibration files swapped: the homography file has no intrinsics (checked before the
  // input is opened).
  EXPECT_EQ(Track("--input " + (d / "arena.png").string() + " --intrinsics " +
                      (d / "homography.yaml").string() + " --homography " +
                      (d / "homography.yaml").string() + " --out " + (d / "x.csv").string(),
                  d / "swapped.log"),
            1);
  EXPECT_NE(
      Slurp(d / "swapped.log").find("homography.yaml: missing or non-numeric node 'image_width'"),
      std::string::npos)
      << Slurp(d / "swapped.log");
  // Frames of the wrong size: every frame rejected and counted, no poses.
  ASSERT_NO_FATAL_FAILURE(
      RenderClip(d, "small", "--frames 3",
                 "--set perception.renderer.width_px=640 --set perception.renderer.height_px=480"));
  EXPECT_EQ(Track(TrackArgs(d, "small"), d / "small.log"), 0);
  const std::string log = Slurp(d / "small.log");
  EXPECT_NE(log.find("frame is 640x480, calibration expects 1024x768"), std::string::npos) << log;
  EXPECT_NE(log.find("3 rejected"), std::string::npos) << log;
  EXPECT_TRUE(ReadPoseCsv(d / "small.csv").empty());
}

// Issue 16's scenes (perception/scripts/contact_scenes.sh runs the same over 20 s), as a lab
// would run them: 8 chessboard views under the scene's optics, one of them bad (three inner
// corners moved ~12 px by this test, the issue's "shifted by a square" at ~12 px a square);
// four reference markers glued to the floor at the arena's corners (Z = 0) while the robots'
// markers ride at 50 mm; both through brids_calibrate. The clip: robots 7/8 and 9/10 drive
// into contact in the first second and stay parked, a marker's corner under the neighbour's
// plate (the detector alone misses or merges them), robot 1 touches the beetle for the middle
// second. Tracked by brids_track_offline with default settings (but the marker size).
struct Scene {
  const char* name;
  const char* settings;  // renderer overrides: the scene's optics
  int marker_mm;
};

void PrintTo(const Scene& scene, std::ostream* os) { *os << scene.name; }

class ContactScene : public ::testing::TestWithParam<Scene> {};

const std::string kFloorMarkers[] = {"30,100,100", "31,2100,100", "32,2100,1700", "33,100,1700"};
constexpr int kBoards = 8;
constexpr int kBadBoard = 3;
// 2 s (the pairs are parked from 1 s on); BRIDS_TEST_CONTACT_FRAMES sets another length
// (perception/scripts/contact_scenes.sh: 1000, the README's 20 s figures).
constexpr int kParkedFrom = 50;  // 1 s at 50 fps: the pairs close in during the first second
int ClipFrames() {
  const char* n = std::getenv("BRIDS_TEST_CONTACT_FRAMES");
  return n != nullptr && std::atoi(n) >= 100 ? std::atoi(n) : 100;
}

TEST_P(ContactScene, RobotsInContactAndTheBeetleMeetTheTargets) {
  const Scene& scene = GetParam();
  const int frames = ClipFrames();
  const fs::path d = Dir() / scene.name;
  fs::create_directories(d);
  const std::string marker =
      " --set perception.aruco.marker_size_mm=" + std::to_string(scene.marker_mm) +
      " --set perception.aruco.plate_size_mm=" + std::to_string(scene.marker_mm + 16) + " ";
  const std::string optics = scene.settings;
  // 1. Intrinsics from the chessboard views, one of them bad: dropped and named.
  ASSERT_EQ(RunTool("brids_render",
                    optics + "--set perception.renderer.supersampling=2 chessboards --count " +
                        std::to_string(kBoards) + " --out-dir " + (d / "boards").string(),
                    d / "boards.log"),
            0)
      << Slurp(d / "boards.log");
  std::string boards;
  for (int i = 0; i < kBoards; ++i) {
    boards += " " + (d / "boards" / ("board_" + std::to_string(i) + ".png")).string();
  }
  const fs::path bad = d / "boards" / ("board_" + std::to_string(kBadBoard) + ".png");
  ASSERT_EQ(testing::ShiftBoardCorners(bad, 21, 23, 12.0, 0.25), 3);
  const fs::path intr = d / "intrinsics.yaml";
  const fs::path homo = d / "homography.yaml";
  ASSERT_EQ(RunTool("brids_calibrate",
                    "intrinsics --board 9x6 --square-mm 60 --out " + intr.string() + boards,
                    d / "intrinsics.log"),
            0)
      << Slurp(d / "intrinsics.log");
  const std::string intrinsics_log = Slurp(d / "intrinsics.log");
  EXPECT_NE(intrinsics_log.find("dropped " + bad.string() + ": rms "), std::string::npos)
      << intrinsics_log;
  EXPECT_NE(intrinsics_log.find("intrinsics from " + std::to_string(kBoards - 1) + " views"),
            std::string::npos)
      << intrinsics_log;
  // 2. The camera pose from four markers on the floor (70 mm, the lab's own, whatever the
  //    robots carry); the robots' plane at the default 50 mm follows from it.
  std::string render_markers;
  std::string calibrate_markers;
  for (const auto& m : kFloorMarkers) {
    render_markers += " --marker " + m;
    calibrate_markers += " --marker " + m + ",0";
  }
  ASSERT_EQ(RunTool("brids_render",
                    optics + "arena-markers --out " + (d / "floor.png").string() + render_markers,
                    d / "floor.log"),
            0)
      << Slurp(d / "floor.log");
  ASSERT_EQ(RunTool("brids_calibrate",
                    "homography --intrinsics " + intr.string() + " --image " +
                        (d / "floor.png").string() + calibrate_markers + " --out " + homo.string(),
                    d / "homography.log"),
            0)
      << Slurp(d / "homography.log");
  // 3. The clip with the robots' markers, tracked.
  ASSERT_NO_FATAL_FAILURE(
      RenderClip(d, "clip", "--frames " + std::to_string(frames) + " --seed 9 --parked-pairs 2",
                 optics + marker + "--set perception.renderer.supersampling=2"));
  ASSERT_EQ(
      Track(marker + " --input " + (d / "clip.mkv").string() + " --intrinsics " + intr.string() +
                " --homography " + homo.string() + " --out " + (d / "clip.csv").string(),
            d / "track.log"),
      0)
      << Slurp(d / "track.log");
  const auto truth = ReadPoseCsv(d / "clip_truth.csv");
  const auto tracked = ReadPoseCsv(d / "clip.csv");

  // The scene has what it is named for: the parked robots are in contact (their marker's
  // corner under the neighbour's plate) and the detector alone, OpenCV's defaults on the whole
  // frame, misses or mismeasures at least one of them in the middle of the contact.
  std::map<std::pair<std::int64_t, std::uint32_t>, Pose2> at;
  for (const auto& r : truth) at[{r.frame, r.pose.entity_id}] = r.pose.pose;
  const double plate = scene.marker_mm + 16;
  const double contact_mm = plate / 2 + scene.marker_mm / std::sqrt(2.0) - 8.0;
  for (std::int64_t k = kParkedFrom; k < frames; ++k) {
    for (std::uint32_t a : {7U, 9U}) {
      ASSERT_LT((at.at({k, a}).position - at.at({k, a + 1}).position).norm(), contact_mm)
          << "frame " << k << ": robots " << a << " and " << a + 1 << " not in contact";
    }
  }
  // Checked on every 5th of the first 50 frames of contact (image noise decides some frames).
  int frames_missing_one = 0;
  {
    cv::VideoCapture video((d / "clip.mkv").string(), cv::CAP_FFMPEG);
    const aruco::Detector detector(aruco::DetectorTuning{});
    cv::Mat frame;
    for (int k = 0; k < std::min(frames, kParkedFrom + 50); ++k) {
      ASSERT_TRUE(video.read(frame)) << "frame " << k;
      if (k < kParkedFrom || (k - kParkedFrom) % 5 != 0) continue;
      if (frame.channels() == 3) cv::cvtColor(frame, frame, cv::COLOR_BGR2GRAY);
      std::vector<std::vector<cv::Point2f>> corners;
      std::vector<int> ids;
      detector.Detect(frame, corners, ids);
      int parked_found = 0;
      for (int id : ids) parked_found += id >= 7 && id <= 10 ? 1 : 0;
      frames_missing_one += parked_found < 4 ? 1 : 0;
    }
  }
  EXPECT_GT(frames_missing_one, 0) << "the detector alone finds the four parked robots";

  const PoseScore robots = ScorePoses(truth, tracked, EntityKind::kRobot, 0);
  const PoseScore beetle = ScorePoses(truth, tracked, EntityKind::kInsect, 50);
  // The parked robots while in contact, on their own.
  std::int64_t contact_frames = 0;
  std::int64_t contact_measured = 0;
  for (const auto& r : tracked) {
    if (r.frame >= kParkedFrom && r.pose.entity_id >= 7 && r.pose.entity_id <= 10 &&
        r.pose.state == TrackState::kMeasured) {
      ++contact_measured;
    }
  }
  for (const auto& r : truth) {
    if (r.frame >= kParkedFrom && r.pose.entity_id >= 7 && r.pose.entity_id <= 10) {
      ++contact_frames;
    }
  }
  std::cout << scene.name << ": robots: " << Describe(robots)
            << "\nrobot heading rms: " << robots.heading_rms_deg << " deg"
            << "\nparked robots in contact: " << contact_measured << " of " << contact_frames
            << " robot-frames measured (the detector alone misses one in " << frames_missing_one
            << " of 10 frames)"
            << "\nbeetle (heading after 1 s): " << Describe(beetle) << "\n"
            << Slurp(d / "track.log");
  EXPECT_EQ(MissedTargets(robots, beetle), "");
  EXPECT_LE(robots.heading_rms_deg, 1.0);
  EXPECT_GE(static_cast<double>(contact_measured), 0.995 * static_cast<double>(contact_frames));
  // No id given to the wrong robot: every MEASURED robot pose is its own marker's (within
  // 10 mm of that marker's truth, while the parked neighbours are 57-84 mm apart).
  for (const auto& r : tracked) {
    EXPECT_TRUE((r.pose.entity_id >= 1 && r.pose.entity_id <= 10) || r.pose.entity_id == kBeetle);
    if (r.pose.state != TrackState::kMeasured) continue;
    EXPECT_TRUE(IsFinite(r.pose.pose.position))
        << "frame " << r.frame << " id " << r.pose.entity_id;
    const auto it = at.find({r.frame, r.pose.entity_id});
    ASSERT_NE(it, at.end());
    EXPECT_LT((r.pose.pose.position - it->second.position).norm(), 10.0)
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
  ASSERT_NO_FATAL_FAILURE(RenderClip(d, "dmg", "--frames 12"));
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
  EXPECT_EQ(Track(TrackArgs(d, "dmg2"), d / "dmg.log"), 0);
  const std::string log = Slurp(d / "dmg.log");
  EXPECT_EQ(log.find(" @ 0x"), std::string::npos) << log;
  EXPECT_NE(log.find("speed: tracker "), std::string::npos) << log;
  EXPECT_NE(log.find(" ms per frame ("), std::string::npos) << log;
  EXPECT_NE(log.find(" frames/s)"), std::string::npos) << log;
}

// A video cut short (its last third gone, the container's header still announcing 12 frames):
// the frames the decoder never gave are counted in the summary, FFmpeg's own lines not printed.
TEST_F(OfflineClip, ACutVideoCountsTheFramesTheDecoderDidNotGive) {
  const fs::path d = Dir();
  ASSERT_NO_FATAL_FAILURE(RenderClip(d, "cut", "--frames 12"));
  const std::string bytes = Slurp(d / "cut.mkv");
  ASSERT_GT(bytes.size(), 100000U);
  {
    std::ofstream out(d / "cut2.mkv", std::ios::binary);
    out << bytes.substr(0, bytes.size() * 2 / 3);
  }
  EXPECT_EQ(Track(TrackArgs(d, "cut2"), d / "cut.log"), 0);
  const std::string log = Slurp(d / "cut.log");
  EXPECT_EQ(log.find(" @ 0x"), std::string::npos) << log;
  const std::size_t end = log.find(" frames from ");
  ASSERT_NE(end, std::string::npos) << log;
  const std::size_t line = log.rfind('\n', end);  // the summary's line
  const int decoded = std::stoi(log.substr(line == std::string::npos ? 0 : line + 1));
  ASSERT_GT(decoded, 0);
  ASSERT_LT(decoded, 12) << log;
  EXPECT_NE(log.find(std::to_string(12 - decoded) +
                     " frames the container announces could not be decoded"),
            std::string::npos)
      << log;
}

// The markers measure 70 mm in the image while perception.aruco.marker_size_mm says 60: the
// tool warns once with both figures; with the right size it does not.
TEST_F(OfflineClip, AWrongMarkerSizeIsWarnedOnceByTheTool) {
  const fs::path d = Dir();
  ASSERT_NO_FATAL_FAILURE(RenderClip(d, "size", "--frames 12"));
  const std::string calib = TrackArgs(d, "size");
  ASSERT_EQ(Track("--set perception.aruco.marker_size_mm=60" + calib, d / "size_wrong.log"), 0)
      << Slurp(d / "size_wrong.log");
  const std::string log = Slurp(d / "size_wrong.log");
  const std::string warning = "warning: markers measure ";
  const std::size_t at = log.find(warning);
  ASSERT_NE(at, std::string::npos) << log;
  EXPECT_NEAR(std::stoi(log.substr(at + warning.size())), 70, 2) << log;
  EXPECT_EQ(log.find(warning, at + 1), std::string::npos) << log;  // once
  EXPECT_NE(log.find("perception.aruco.marker_size_mm is 60 mm"), std::string::npos) << log;
  ASSERT_EQ(Track(calib, d / "size_right.log"), 0) << Slurp(d / "size_right.log");
  EXPECT_EQ(Slurp(d / "size_right.log").find("warning"), std::string::npos)
      << Slurp(d / "size_right.log");
}

}  // namespace
}  // namespace brids::perception
