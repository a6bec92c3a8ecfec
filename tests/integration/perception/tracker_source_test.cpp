// The tracker node on recorded footage, as real processes: brids_render writes a clip (an FFV1
// video, or a PNG image sequence) with its ground-truth CSV, brids_calibrate calibrates the
// camera from rendered chessboards and arena markers, brids_tracker reads the recording
// (perception.source VIDEO_FILE / IMAGE_SEQUENCE, --episode N) and publishes brids/pose and
// brids/frame on loopback; this process subscribes as an independent participant
// (runtime.observers = 1, so the tracker waits for it) and checks the poses against the ground
// truth, the frame markers after their poses, and the annotated snapshots. Bad inputs: one
// line naming the problem, exit status 2, no crash. A live-camera episode ends at the real-time
// timeout, also for a tracker that joins the episode after its START. Domain ids 171 (video),
// 173 (bad inputs), 174 (bad frames), 175 (joining an episode), 25 (timeout).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/core/persistence.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <tuple>

#include "idl/config/config_loader.hpp"
#include "idl/dds/cyclone_xml.hpp"
#include "idl/dds/topics.hpp"
#include "perception/camera/camera_model.hpp"
#include "perception/tracker/annotate.hpp"
#include "perception/tracker/pose_score.hpp"
#include "perception/tracker/tracked_pose.hpp"
#include "tests/integration/lockstep/lockstep_support.hpp"

namespace brids::perception {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using lockstep::NodeArgv;
using lockstep::Process;

const fs::path kConfig = fs::path(BRIDS_SOURCE_DIR) / "deploy" / "config" / "sim_local.pbtxt";
const fs::path kBin = fs::path(BRIDS_BINARY_DIR) / "bin";
constexpr std::uint32_t kRobots = 10;  // perception.default_robot_count: markers 1..10
constexpr std::uint32_t kUnknownMarker = 11;
constexpr std::int32_t kInsect = wire::kInsectEntityId;

// Runs a tool to completion (a Process with a deadline); the exit code.
int RunTool(const std::string& tool, const std::vector<std::string>& args, const fs::path& dir,
            const std::string& log) {
  std::vector<std::string> argv{(kBin / tool).string()};
  argv.insert(argv.end(), args.begin(), args.end());
  Process p(argv, dir / log, dir);
  return lockstep::ExitCode(p.Wait(dds::In(120s)));
}

// Intrinsics and plane maps from rendered views, as a user would make them.
void Calibrate(const fs::path& dir) {
  ASSERT_EQ(RunTool("brids_render",
                    {"--set", "perception.renderer.supersampling=2", "chessboards", "--count", "7",
                     "--out-dir", (dir / "boards").string()},
                    dir, "boards.log"),
            0)
      << lockstep::ReadFile(dir / "boards.log");
  std::vector<std::string> args{"intrinsics",
                                "--board",
                                "9x6",
                                "--square-mm",
                                "60",
                                "--out",
                                (dir / "intrinsics.yaml").string()};
  for (int i = 0; i < 7; ++i)
    args.push_back((dir / "boards" / ("board_" + std::to_string(i) + ".png")).string());
  ASSERT_EQ(RunTool("brids_calibrate", args, dir, "intrinsics.log"), 0)
      << lockstep::ReadFile(dir / "intrinsics.log");
  ASSERT_EQ(RunTool("brids_render", {"arena-markers", "--out", (dir / "arena.png").string()}, dir,
                    "arena.log"),
            0);
  ASSERT_EQ(RunTool("brids_calibrate",
                    {"homography", "--intrinsics", (dir / "intrinsics.yaml").string(), "--image",
                     (dir / "arena.png").string(), "--out", (dir / "homography.yaml").string()},
                    dir, "homography.log"),
            0)
      << lockstep::ReadFile(dir / "homography.log");
}

std::vector<std::string> Overrides(std::uint32_t domain, const fs::path& dir,
                                   const std::string& kind, const std::string& path) {
  std::vector<std::string> o{
      "runtime.domain_id=" + std::to_string(domain),
      "runtime.observers=1",
      "episode.iterations=100000",
      "perception.source.kind=" + kind,
      "perception.calibration.intrinsics_file=" + (dir / "intrinsics.yaml").string(),
      "perception.calibration.homography_file=" + (dir / "homography.yaml").string()};
  if (!path.empty()) o.push_back("perception.source.path=" + path);
  return o;
}

struct Received {
  std::map<std::pair<std::uint32_t, std::int32_t>, dds::Sample<wire::Pose>> poses;  // frame, id
  std::vector<dds::Sample<wire::Frame>> frames;
  std::vector<std::string> errors;  // ordering and content problems found while receiving
  int exit_code = -1;
  std::string log;
  std::int64_t start_ns = 0;  // when RunTracker's 'start' was written (0: none)
};

// Starts brids_tracker with 'overrides' + 'extra' and takes everything it publishes on
// 'domain' until it exits (deep histories: nothing is replaced before it is taken). 'start',
// if given, is written on brids/episode once the first poses have come (a coordinator starting
// an episode while the camera runs), or with 'start_before_tracker' before the tracker starts
// (an episode already running when it joins); Received::start_ns is when (the wall clock of
// stamp_ns; 'start''s own stamp when written first).
Received RunTracker(std::uint32_t domain, const fs::path& dir,
                    const std::vector<std::string>& overrides,
                    const std::vector<std::string>& extra,
                    const std::optional<wire::EpisodeControl>& start = std::nullopt,
                    bool start_before_tracker = false) {
  Received r;
  const auto cfg = config::LoadConfig(kConfig, overrides);
  dds::Domain dom(domain, dds::CycloneXml(cfg.config.runtime().network()));
  dds::Participant participant(dom, "tracker-source-test");
  dds::QosOptions deep;
  deep.history_depth = 100000;
  dds::Reader<wire::Pose> poses(participant, dds::kPoseTopic, deep);
  dds::Reader<wire::Frame> frames(participant, dds::kFrameTopic, deep);
  dds::Writer<wire::EpisodeControl> control(participant, dds::kEpisodeTopic);
  ::unsetenv("DISPLAY");                // headless, whatever the machine
  if (start && start_before_tracker) {  // latched: the tracker joins an episode under way
    r.start_ns = start->stamp_ns;
    control.Write(*start);
  }
  Process tracker(NodeArgv("brids_tracker", kConfig, overrides, extra), dir / "tracker.log", dir);
  std::optional<int> status;
  auto take = [&] {
    for (auto& f : frames.Take()) {
      if (f.info.valid) r.frames.push_back(f);
    }
    for (auto& p : poses.Take()) {
      if (p.info.valid) r.poses[{p.data.frame, p.data.entity_id}] = p;
    }
    if (start && r.start_ns == 0 && !r.poses.empty()) {
      r.start_ns = dds::StampNowNs();
      control.Write(*start);
    }
  };
  const auto deadline = dds::In(90s);
  while (!status && dds::Clock::now() < deadline) {
    frames.WaitForData(dds::In(50ms));
    take();
    status = tracker.Wait(dds::In(0ms));
  }
  take();
  // Each marker was written after its frame's poses (source timestamps, one writing thread),
  // carries their stamp and counts them.
  for (const auto& f : r.frames) {
    std::uint32_t count = 0;
    for (const auto& [key, p] : r.poses) {
      if (key.first != f.data.number) continue;
      ++count;
      if (p.info.source_timestamp_ns > f.info.source_timestamp_ns ||
          p.data.stamp_ns != f.data.stamp_ns) {
        r.errors.push_back("frame " + std::to_string(f.data.number) + ": pose of entity " +
                           std::to_string(key.second) + " written after its frame marker");
      }
    }
    if (count != f.data.entity_count) {
      r.errors.push_back("frame " + std::to_string(f.data.number) + ": marker counts " +
                         std::to_string(f.data.entity_count) + " poses, " + std::to_string(count) +
                         " published");
    }
  }
  r.exit_code = lockstep::ExitCode(status);
  r.log = tracker.Log();
  return r;
}

// The published poses as pose CSV rows (frame = the published frame number).
std::vector<PoseRow> AsRows(const Received& r) {
  std::vector<PoseRow> rows;
  for (const auto& [key, s] : r.poses) {
    const wire::Pose& p = s.data;
    rows.push_back({p.frame,
                    {static_cast<std::uint32_t>(p.entity_id),
                     p.kind == wire::EntityKind::kInsect ? EntityKind::kInsect : EntityKind::kRobot,
                     Pose2{{p.x_mm, p.y_mm}, p.theta_rad}, p.quality, TrackState::kMeasured}});
  }
  return rows;
}

std::vector<PoseRow> TruthWithout(const fs::path& csv, std::uint32_t id) {
  auto rows = ReadPoseCsv(csv);
  std::erase_if(rows, [&](const PoseRow& r) { return r.pose.entity_id == id; });
  return rows;
}

// The issue's accuracy targets (the offline test's), on what came over DDS.
void ExpectIssueFigures(const std::vector<PoseRow>& truth, const std::vector<PoseRow>& got,
                        double fps) {
  const PoseScore robots = ScorePoses(truth, got, EntityKind::kRobot);
  const PoseScore beetle =
      ScorePoses(truth, got, EntityKind::kInsect, static_cast<std::int64_t>(fps));
  std::printf("over DDS: robots %s\n          beetle %s\n", Describe(robots).c_str(),
              Describe(beetle).c_str());
  EXPECT_EQ(MissedTargets(robots, beetle), "");
}

// Every frame 0..frames-1 has one marker of 'episode', in order, none ending the episode;
// the last one's mean insect-goal distance is the tracked insect's.
void ExpectFrameMarkers(const Received& r, std::uint32_t episode, std::uint32_t frames,
                        const config::Config& cfg) {
  for (const auto& e : r.errors) ADD_FAILURE() << e;
  ASSERT_EQ(r.frames.size(), frames);
  double sum = 0;
  for (std::uint32_t k = 0; k < frames; ++k) {
    const wire::Frame& f = r.frames[k].data;
    EXPECT_EQ(f.episode, episode);
    EXPECT_EQ(f.number, k);
    EXPECT_FALSE(f.terminated || f.truncated) << "frame " << k;
    if (k == 0) continue;
    const auto it = r.poses.find({k, kInsect});
    ASSERT_NE(it, r.poses.end()) << "frame " << k;
    sum += std::hypot(it->second.data.x_mm - cfg.world().goal().x_mm(),
                      it->second.data.y_mm - cfg.world().goal().y_mm());
  }
  EXPECT_NEAR(r.frames.back().data.mean_insect_goal_distance_mm, sum / (frames - 1), 1e-6);
  for (const auto& [key, s] : r.poses) {
    EXPECT_EQ(s.data.source, wire::PoseSource::kTracker);
    EXPECT_EQ(s.data.episode, episode);
  }
}

TEST(TrackerNodeSource, VideoFileGivesPosesMatchingTheGroundTruth) {
  const fs::path dir = lockstep::TestDir("tracker_video");
  Calibrate(dir);
  if (HasFatalFailure()) return;
  // 2 s at 50 fps (2x supersampled, to keep the test short on a loaded machine); an 11th robot
  // carries marker 11, which the config does not know.
  constexpr std::uint32_t kFrames = 100;
  ASSERT_EQ(
      RunTool("brids_render",
              {"--set", "perception.renderer.supersampling=2", "clip", "--frames",
               std::to_string(kFrames), "--seed", "11", "--robots", std::to_string(kUnknownMarker),
               "--out", (dir / "clip.mkv").string(), "--truth", (dir / "truth.csv").string()},
              dir, "clip.log"),
      0)
      << lockstep::ReadFile(dir / "clip.log");
  const auto overrides = Overrides(171, dir, "VIDEO_FILE", (dir / "clip.mkv").string());
  const auto cfg = config::LoadConfig(kConfig, overrides).config;
  const Received r = RunTracker(171, dir, overrides,
                                {"--episode", "3", "--show", "--snapshots",
                                 (dir / "shots").string(), "--snapshot-every", "25"});
  ASSERT_EQ(r.exit_code, 0) << r.log;
  // Headless: one notice, and the tracker ran on.
  EXPECT_EQ(lockstep::Count(r.log, "--show: no display"), 1u) << r.log;
  // The unknown marker: logged once, counted, never published.
  EXPECT_EQ(lockstep::Count(r.log, "marker 11 is not in perception.markers"), 1u) << r.log;
  EXPECT_NE(r.log.find("frames tracked, "), std::string::npos);
  for (const auto& [key, s] : r.poses) {
    ASSERT_TRUE((key.second >= 1 && key.second <= static_cast<std::int32_t>(kRobots)) ||
                key.second == kInsect)
        << "pose for entity " << key.second;
  }
  ExpectFrameMarkers(r, 3, kFrames, cfg);
  ExpectIssueFigures(TruthWithout(dir / "truth.csv", kUnknownMarker), AsRows(r),
                     cfg.perception().source().fps());

  // Annotated snapshots of frames 0, 25, 50, 75: each robot's and the beetle's centre dot sits
  // where the published pose maps into the image, in the annotation colour.
  const ArenaGeometry g = LoadArenaGeometry(dir / "intrinsics.yaml", dir / "homography.yaml");
  int snapshots = 0;
  for (std::uint32_t k = 0; k < kFrames; k += 25) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06u.png", k);
    const cv::Mat img = cv::imread((dir / "shots" / name).string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(img.empty()) << name;
    ASSERT_EQ(img.size(), g.camera.intrinsics().image_size);
    ++snapshots;
    for (std::int32_t id = 1; id <= static_cast<std::int32_t>(kRobots); ++id) {
      const auto it = r.poses.find({k, id});
      ASSERT_NE(it, r.poses.end()) << name << " robot " << id;
      const cv::Point2d px = g.MarkerPlaneToPixel({it->second.data.x_mm, it->second.data.y_mm});
      const cv::Point at(static_cast<int>(std::lround(px.x)), static_cast<int>(std::lround(px.y)));
      EXPECT_EQ(img.at<cv::Vec3b>(at), kMeasuredColour) << name << " robot " << id << " at " << at;
    }
    const auto b = r.poses.find({k, kInsect});
    ASSERT_NE(b, r.poses.end()) << name;
    const cv::Point2d px = g.FloorToPixel({b->second.data.x_mm, b->second.data.y_mm});
    EXPECT_EQ(img.at<cv::Vec3b>(cv::Point(static_cast<int>(std::lround(px.x)),
                                          static_cast<int>(std::lround(px.y)))),
              kBeetleColour)
        << name;
  }
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir / "shots")) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, static_cast<std::size_t>(snapshots));
}

// An image sequence that mixes good frames with every kind of bad one, as a camera or a
// recording gone wrong delivers them: frames of the wrong size, an empty file, a file that is
// not an image, a truncated PNG, a 16-bit image, and a stretch of 30 wrong-size frames (0.6 s,
// longer than filter.lost_timeout_s) after which every entity must be found again. Over DDS:
// poses and frame markers for exactly the good frames (a rejected frame publishes nothing, its
// number is a gap), every robot and the beetle in every good frame near the truth, also right
// after the long stretch; the last marker's mean insect-goal distance over the published
// frames. The log: the first frame of each cause one line naming the source, the frame and
// why; no line per frame after it, periodic summaries during the long stretch, the totals by
// cause at the end. Domain 174.
TEST(TrackerNodeSource, ImageSequenceWithBadFramesPublishesExactlyTheGoodOnes) {
  const fs::path dir = lockstep::TestDir("tracker_bad_frames");
  Calibrate(dir);
  if (HasFatalFailure()) return;
  constexpr std::uint32_t kFrames = 100;
  fs::create_directories(dir / "seq");
  const std::string pattern = (dir / "seq" / "f_%05d.png").string();
  ASSERT_EQ(RunTool("brids_render",
                    {"--set", "perception.renderer.supersampling=2", "clip", "--frames",
                     std::to_string(kFrames), "--seed", "12", "--no-touch", "--out", pattern,
                     "--truth", (dir / "truth.csv").string()},
                    dir, "clip.log"),
            0)
      << lockstep::ReadFile(dir / "clip.log");
  const auto file = [&](std::uint32_t k) {
    char name[32];
    std::snprintf(name, sizeof name, "f_%05u.png", k);
    return dir / "seq" / name;
  };
  const auto overwrite = [&](std::uint32_t k, const std::string& bytes) {
    std::ofstream(file(k), std::ios::binary | std::ios::trunc) << bytes;
  };
  const auto shrink = [&](std::uint32_t k) {  // the same picture at 640x480
    cv::Mat small;
    cv::resize(cv::imread(file(k).string(), cv::IMREAD_UNCHANGED), small, cv::Size(640, 480));
    ASSERT_TRUE(cv::imwrite(file(k).string(), small));
  };
  std::set<std::uint32_t> bad;
  for (std::uint32_t k : {20u, 21u, 22u}) shrink(k);
  overwrite(23, "");                                // empty file
  overwrite(24, "these bytes are not an image\n");  // not an image
  {                                                 // a truncated PNG: the first half
    const std::string png = lockstep::ReadFile(file(25));
    ASSERT_GT(png.size(), 1000u);
    overwrite(25, png.substr(0, png.size() / 2));
  }
  {  // 16-bit grey, the right size
    cv::Mat grey, deep;
    cv::cvtColor(cv::imread(file(26).string(), cv::IMREAD_COLOR), grey, cv::COLOR_BGR2GRAY);
    grey.convertTo(deep, CV_16U, 256.0);
    ASSERT_TRUE(cv::imwrite(file(26).string(), deep));
  }
  for (std::uint32_t k = 40; k < 70; ++k) shrink(k);
  if (HasFatalFailure()) return;
  for (std::uint32_t k = 20; k <= 26; ++k) bad.insert(k);
  for (std::uint32_t k = 40; k < 70; ++k) bad.insert(k);
  std::vector<std::uint32_t> good;
  for (std::uint32_t k = 0; k < kFrames; ++k) {
    if (bad.count(k) == 0) good.push_back(k);
  }

  const auto overrides = Overrides(174, dir, "IMAGE_SEQUENCE", pattern);
  const auto cfg = config::LoadConfig(kConfig, overrides).config;
  ASSERT_LT(cfg.perception().filter().lost_timeout_s() * cfg.perception().source().fps(), 30);
  const Received r =
      RunTracker(174, dir, overrides, {"--episode", "2", "--rejected-summary-s", "0.2"});
  ASSERT_EQ(r.exit_code, 0) << r.log;
  for (const auto& e : r.errors) ADD_FAILURE() << e;

  // Frame markers: exactly the good frames, in order, episode 2, none ending it.
  std::vector<std::uint32_t> marked;
  for (const auto& f : r.frames) {
    marked.push_back(f.data.number);
    EXPECT_EQ(f.data.episode, 2u);
    EXPECT_FALSE(f.data.terminated || f.data.truncated) << "frame " << f.data.number;
  }
  EXPECT_EQ(marked, good);
  // Poses: none from a rejected frame; every robot and the beetle in every good frame near the
  // truth, also in frame 70, the first after the stretch that left them all LOST.
  std::set<std::uint32_t> posed;
  for (const auto& [key, s] : r.poses) posed.insert(key.first);
  EXPECT_EQ(std::vector<std::uint32_t>(posed.begin(), posed.end()), good);
  const auto truth = ReadPoseCsv(dir / "truth.csv");
  std::size_t checked = 0;
  for (const auto& t : truth) {
    const auto k = static_cast<std::uint32_t>(t.frame);
    if (bad.count(k) != 0) continue;
    const auto id = static_cast<std::int32_t>(t.pose.entity_id);
    const auto it = r.poses.find({k, id});
    ASSERT_NE(it, r.poses.end()) << "frame " << k << " entity " << id;
    const double e = std::hypot(it->second.data.x_mm - t.pose.pose.position.x(),
                                it->second.data.y_mm - t.pose.pose.position.y());
    EXPECT_LT(e, t.pose.kind == EntityKind::kInsect ? 10.0 : 3.0)
        << "frame " << k << " entity " << id;
    ++checked;
  }
  EXPECT_EQ(checked, good.size() * (kRobots + 1));
  // The episode's mean insect-goal distance: over the published frames 1.. only.
  double sum = 0;
  int n = 0;
  for (const std::uint32_t k : good) {
    if (k == 0) continue;
    const auto& p = r.poses.at({k, kInsect}).data;
    sum += std::hypot(p.x_mm - cfg.world().goal().x_mm(), p.y_mm - cfg.world().goal().y_mm());
    ++n;
  }
  ASSERT_FALSE(r.frames.empty());
  EXPECT_NEAR(r.frames.back().data.mean_insect_goal_distance_mm, sum / n, 1e-6);

  // The log: the first of each cause once, naming the source, the frame and why.
  const std::string src = "image sequence " + pattern + ": ";
  const std::vector<std::string> firsts{
      src + "frame 20: frame is 640x480, calibration expects 1024x768: rejected",
      src + "frame 23: " + file(23).string() + ": empty file (0 bytes): rejected",
      src + "frame 24: " + file(24).string() +
          ": not an image file OpenCV can read (29 bytes): rejected",
      src + "frame 25: " + file(25).string() +
          ": image data cannot be decoded (truncated or corrupt)",
      src + "frame 26: frame must be 8-bit grey or BGR, is 16-bit with 1 channels: rejected"};
  for (const auto& line : firsts)
    EXPECT_EQ(lockstep::Count(r.log, line), 1u) << line << "\n" << r.log;
  EXPECT_EQ(lockstep::Count(r.log, "rejected, no poses published (the first"), firsts.size())
      << r.log;
  for (std::uint32_t k = 41; k < 70; ++k) {  // no line of its own for a later frame of a cause
    EXPECT_EQ(r.log.find("frame " + std::to_string(k) + ": frame is 640x480"), std::string::npos)
        << r.log;
  }
  // The 30-frame stretch (0.6 s, paced at 50 fps) gets summaries, 0.2 s apart at the most.
  const std::size_t summaries = lockstep::Count(r.log, "more rejected frames in the last");
  EXPECT_GE(summaries, 1u) << r.log;
  EXPECT_LE(summaries, 30u) << r.log;
  EXPECT_NE(r.log.find("tracker stops: 100 frames read, 63 frames tracked, "), std::string::npos)
      << r.log;
  EXPECT_NE(r.log.find("37 rejected frames (empty file 1, not an image 1, undecodable image 1, "
                       "wrong size 33, wrong type 1)"),
            std::string::npos)
      << r.log;
  EXPECT_EQ(r.log.find("fatal"), std::string::npos) << r.log;
}

constexpr std::uint32_t kTimeoutClipFrames = 150;

// A 150-frame video clip (seed 'seed') in 'dir' and the overrides that play it as a camera in
// REAL_TIME with runtime.episode_timeout_s 'timeout_s' on 'domain' (no end on arrival).
std::vector<std::string> TimeoutClip(std::uint32_t domain, const fs::path& dir, int seed,
                                     double timeout_s) {
  EXPECT_EQ(RunTool("brids_render",
                    {"--set", "perception.renderer.supersampling=2", "clip", "--frames",
                     std::to_string(kTimeoutClipFrames), "--seed", std::to_string(seed), "--out",
                     (dir / "clip.mkv").string(), "--truth", (dir / "truth.csv").string()},
                    dir, "clip.log"),
            0)
      << lockstep::ReadFile(dir / "clip.log");
  auto overrides = Overrides(domain, dir, "VIDEO_FILE", (dir / "clip.mkv").string());
  overrides.insert(overrides.end(), {"runtime.mode=REAL_TIME",
                                     "runtime.episode_timeout_s=" + std::to_string(timeout_s),
                                     "episode.end_on_arrival=false"});
  return overrides;
}

// A live camera's episode in REAL_TIME (episode started on brids/episode, as the coordinator
// starts it) ends runtime.episode_timeout_s after its START on the tracker's clock, as the
// free-running simulator's does: one final frame, marked truncated, the first written at or
// past the timeout; no frame marker after it, while the poses go on. Played from a video file
// paced at 50 fps (3 s); the START comes while it plays; the timeout is 1 s. Domain 25.
TEST(TrackerNodeSource, CameraEpisodeIsTruncatedAfterTheRealTimeTimeout) {
  const fs::path dir = lockstep::TestDir("tracker_timeout");
  Calibrate(dir);
  if (HasFatalFailure()) return;
  constexpr std::uint32_t kFrames = kTimeoutClipFrames;
  constexpr double kTimeout = 1.0;
  const auto overrides = TimeoutClip(25, dir, 13, kTimeout);
  if (HasFailure()) return;
  const double fps = config::LoadConfig(kConfig, overrides).config.perception().source().fps();
  ASSERT_EQ(fps, 50);
  wire::EpisodeControl start;  // episode 1 START, as the coordinator writes it
  start.episode = 1;
  start.phase = wire::EpisodePhase::kStart;
  const Received r = RunTracker(25, dir, overrides, {}, start);
  ASSERT_EQ(r.exit_code, 0) << r.log;
  // (r.errors is not for this run: the poses outside the episode carry frame number 0 too.)
  std::vector<wire::Frame> markers;
  for (const auto& f : r.frames) {
    if (f.data.episode == 1) markers.push_back(f.data);
  }
  ASSERT_GE(markers.size(), 2u) << r.log;
  ASSERT_GT(r.start_ns, 0);
  const auto seconds = [&](const wire::Frame& f) {  // since the START was written
    return static_cast<double>(f.stamp_ns - r.start_ns) * 1e-9;
  };
  // The last marker, and only it, ends the episode, truncated (not by the iteration cap).
  const wire::Frame& last = markers.back();
  EXPECT_TRUE(last.truncated) << "frame " << last.number << " at " << seconds(last) << " s";
  EXPECT_FALSE(last.terminated);
  for (std::size_t k = 0; k + 1 < markers.size(); ++k) {
    EXPECT_FALSE(markers[k].truncated || markers[k].terminated) << "frame " << markers[k].number;
    EXPECT_EQ(markers[k].number, k);
  }
  // At the timeout: the frame before it was written earlier, the final one at or after it (the
  // tracker took the START after it was written, within a frame or two), not much later.
  EXPECT_LT(seconds(markers[markers.size() - 2]), kTimeout + 3.0 / fps);
  EXPECT_GE(seconds(last), kTimeout);
  EXPECT_LE(seconds(last), kTimeout + 0.3);
  EXPECT_LT(last.number, kFrames - 1) << "the episode lasted as long as the file";
  // The camera runs on: poses after the episode's end (frame number 0, no marker).
  const std::size_t after = std::count_if(r.poses.begin(), r.poses.end(), [&](const auto& kv) {
    return kv.second.data.stamp_ns > last.stamp_ns;
  });
  EXPECT_GT(after, 0u);
  EXPECT_NE(r.log.find("episode 1 ends at tracked frame " + std::to_string(last.number)),
            std::string::npos)
      << r.log;
  std::printf("camera episode truncated at frame %u, %.3f s after its START (timeout %.1f s)\n",
              last.number, seconds(last), kTimeout);
}

// A tracker that joins an episode already under way (its START latched on brids/episode,
// stamped 1 s before the tracker was started, as a tracker restarted mid-episode finds it)
// ends the episode runtime.episode_timeout_s (6 s) after that START, not after its own start:
// the final marker, truncated, is written at the timeout after the START's stamp, so the
// episode lasts less than the timeout on this tracker. Domain 175.
TEST(TrackerNodeSource, ATrackerJoiningAnEpisodeTimesItFromItsStart) {
  const fs::path dir = lockstep::TestDir("tracker_join");
  Calibrate(dir);
  if (HasFatalFailure()) return;
  constexpr double kTimeout = 6.0;  // leaves the tracker 5 s to start up on a loaded machine
  constexpr double kAge = 1.0;      // the START's age when the tracker starts
  auto overrides = TimeoutClip(175, dir, 15, kTimeout);
  if (HasFailure()) return;
  overrides.push_back("perception.source.fps=20");  // the 150 frames last 7.5 s: past the timeout
  wire::EpisodeControl start;
  start.episode = 4;
  start.phase = wire::EpisodePhase::kStart;
  start.stamp_ns = dds::StampNowNs() - static_cast<std::int64_t>(kAge * 1e9);
  const Received r = RunTracker(175, dir, overrides, {}, start, /*start_before_tracker=*/true);
  ASSERT_EQ(r.exit_code, 0) << r.log;
  std::vector<wire::Frame> markers;
  for (const auto& f : r.frames) {
    if (f.data.episode == 4) markers.push_back(f.data);
  }
  ASSERT_GE(markers.size(), 2u) << r.log;
  const auto since_start = [&](const wire::Frame& f) {
    return static_cast<double>(f.stamp_ns - start.stamp_ns) * 1e-9;
  };
  const wire::Frame& last = markers.back();
  EXPECT_TRUE(last.truncated) << r.log;
  for (std::size_t k = 0; k + 1 < markers.size(); ++k) EXPECT_FALSE(markers[k].truncated);
  EXPECT_GE(since_start(markers.front()), kAge);  // it joined late
  EXPECT_GE(since_start(last), kTimeout);
  EXPECT_LE(since_start(last), kTimeout + 0.3) << "timed from the tracker's own start?";
  EXPECT_LT(since_start(last) - since_start(markers.front()), kTimeout - kAge + 0.3);
  EXPECT_EQ(lockstep::Count(r.log,
                            "before this tracker joined it: runtime.episode_timeout_s "
                            "counts from its START"),
            1u)
      << r.log;
  std::printf("joined %.2f s after the START; truncated at frame %u, %.3f s after it\n",
              since_start(markers.front()), last.number, since_start(last));
}

// A bad input: exit status 2 and the one line 'message' (exactly once), no crash.
void ExpectRefused(const fs::path& dir, const std::string& name,
                   const std::vector<std::string>& overrides, const std::string& message) {
  Process tracker(NodeArgv("brids_tracker", kConfig, overrides), dir / (name + ".log"), dir);
  const int code = lockstep::ExitCode(tracker.Wait(dds::In(30s)));
  const std::string log = tracker.Log();
  EXPECT_EQ(code, 2) << name << ":\n" << log;
  EXPECT_EQ(lockstep::Count(log, message), 1u) << name << ":\n" << log;
  EXPECT_EQ(log.find("fatal"), std::string::npos) << log;
}

TEST(TrackerNodeSource, BadInputsAreOneLineErrorsWithExitStatus2) {
  const fs::path dir = lockstep::TestDir("tracker_bad_input");
  // Calibration files of the right shape are needed for the source errors: write them from the
  // renderer's model without the chessboard pipeline.
  {
    cv::FileStorage fs_i((dir / "intrinsics.yaml").string(), cv::FileStorage::WRITE);
    fs_i << "image_width" << 1024 << "image_height" << 768;
    fs_i << "camera_matrix" << cv::Mat(cv::Matx33d(1068, 0, 511.5, 0, 1068, 383.5, 0, 0, 1));
    fs_i << "distortion_coefficients" << cv::Mat(cv::Matx<double, 1, 5>(-0.05, 0, 0, 0, 0));
    fs_i << "rms_reprojection_px" << 0.1;
    cv::FileStorage fs_h((dir / "homography.yaml").string(), cv::FileStorage::WRITE);
    fs_h << "marker_height_mm" << 50.0 << "floor_height_mm" << 0.0 << "fit_rms_mm" << 0.1;
    fs_h << "marker_plane_homography" << cv::Mat(cv::Matx33d(2, 0, 1100, 0, -2, 900, 0, 0, 1));
    fs_h << "floor_homography" << cv::Mat(cv::Matx33d(2.1, 0, 1100, 0, -2.1, 900, 0, 0, 1));
  }
  const std::string video = (dir / "nope.mkv").string();
  ExpectRefused(dir, "missing", Overrides(173, dir, "VIDEO_FILE", video),
                "perception.source: " + video + ": video file does not exist");
  { std::ofstream(dir / "garbage.mkv") << "this is not a video at all"; }
  const std::string garbage = (dir / "garbage.mkv").string();
  ExpectRefused(dir, "corrupt", Overrides(173, dir, "VIDEO_FILE", garbage),
                "perception.source: " + garbage + ": cannot open as a video");
  const std::string none = (dir / "none_%04d.png").string();
  ExpectRefused(dir, "no_images", Overrides(173, dir, "IMAGE_SEQUENCE", none),
                "first image " + (dir / "none_0000.png").string() + " does not exist");
  auto v4l2 = Overrides(173, dir, "V4L2", "");
  v4l2.push_back("perception.source.device_index=63");
  ASSERT_FALSE(fs::exists("/dev/video63"));
  ExpectRefused(dir, "v4l2", v4l2,
                "perception.source: /dev/video63: no such V4L2 device "
                "(perception.source.device_index 63)");
  // A calibration file of the wrong shape: the camera matrix is 2x3.
  {
    cv::FileStorage bad((dir / "bad_intrinsics.yaml").string(), cv::FileStorage::WRITE);
    bad << "image_width" << 1024 << "image_height" << 768;
    bad << "camera_matrix" << cv::Mat(cv::Matx23d(1068, 0, 511.5, 0, 1068, 383.5));
    bad << "distortion_coefficients" << cv::Mat(cv::Matx<double, 1, 5>(-0.05, 0, 0, 0, 0));
  }
  auto shape = Overrides(173, dir, "VIDEO_FILE", garbage);
  shape.push_back("perception.calibration.intrinsics_file=" +
                  (dir / "bad_intrinsics.yaml").string());
  ExpectRefused(dir, "shape", shape, "node 'camera_matrix' must be 3x3, got 2x3");
}

}  // namespace
}  // namespace brids::perception
