#include "perception/node/tracker_node.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <opencv2/highgui.hpp>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <thread>

#include "idl/dds/frame_poses.hpp"
#include "idl/dds/sample_checks.hpp"
#include "perception/node/pose_wire.hpp"
#include "perception/tracker/annotate.hpp"

namespace brids::perception {

using namespace std::chrono_literals;

namespace {

bool Simulated(const config::Perception& p) {
  return p.source().kind() == config::CameraSource::SIMULATED;
}

constexpr const char* kWindow = "brids_tracker";

}  // namespace

void TrackerNode::AddFlags(CLI::App& app, Flags& f) {
  app.add_flag("--show", f.show,
               "live window with the detections drawn (needs a display; without one, a one-line "
               "notice and the tracker runs on)");
  app.add_option("--snapshots", f.snapshots,
                 "write the annotated frames as PNGs here (frame_<index>.png; in the loop "
                 "e<episode>_f<frame>.png)");
  app.add_option("--snapshot-every", f.snapshot_every, "every n-th frame becomes a snapshot")
      ->check(CLI::Range(1, 1000000));
  app.add_option("--episode", f.episode,
                 "video file / image sequence: publish the recording as this episode (frame k = "
                 "the file's k-th frame, frame markers from the first frame; brids/episode is "
                 "ignored)")
      ->check(CLI::Range(1, 1000000000));
  app.add_option("--rejected-summary-s", f.rejected_summary_s,
                 "rejected frames: the first of each cause is logged, the next ones in one "
                 "summary line at most this often")
      ->check(CLI::Range(0.01, 86400.0));
  app.footer(
      "Status 0 also at the end of a file; 1 when a live camera is gone (no frame in " +
      std::to_string(kLiveReadFailures) +
      " reads in a row: unplugged, driver error; a launcher restart policy reopens it); 2 also for "
      "a source that cannot be opened (no such "
      "video file or first image, not a video, no such /dev/videoN) and for calibration files "
      "that are missing or of the wrong shape.");
}

TrackerNode::TrackerNode(dds::NodeContext& ctx, const Flags& flags)
    : ctx_(ctx),
      flags_(flags),
      config_(ctx.config().perception()),
      agents_(ctx.config().episode().agents()),
      insect_id_(static_cast<std::int32_t>(config_.beetle().entity_id())),
      poses_(ctx.MakeWriter(dds::kPoseTopic)),
      frames_(ctx),
      control_(ctx.MakeReader(dds::kEpisodeTopic)),
      waitset_(ctx.MakeWaitSet()),
      tally_(sim::EpisodeTally::FromConfig(ctx.config())),
      bad_frames_(flags.rejected_summary_s),
      markers_(RobotMarkers(config_)) {
  waitset_.AttachData(control_);
  const auto& cal = config_.calibration();
  const bool files = !cal.intrinsics_file().empty() || !cal.homography_file().empty();
  if (files) {
    if (cal.intrinsics_file().empty() || cal.homography_file().empty()) {
      throw config::ConfigError(
          "perception.calibration: set both intrinsics_file and homography_file (or neither "
          "for a simulated source)");
    }
    try {
      geometry_ = LoadArenaGeometry(ctx.loaded_config().Resolve(cal.intrinsics_file()),
                                    ctx.loaded_config().Resolve(cal.homography_file()),
                                    config_.aruco().marker_height_mm());
    } catch (const CalibrationError& e) {
      throw config::ConfigError(std::string("perception.calibration: ") + e.what());
    }
  }
  if (Simulated(config_)) {
    if (!config_.in_the_loop()) {
      throw config::ConfigError(
          "perception.source.kind SIMULATED needs perception.in_the_loop: true (else nothing "
          "publishes brids/truth)");
    }
    const auto& arena = ctx.config().world().arena();
    renderer_ = std::make_unique<Renderer>(config_.renderer(), config_.aruco(), arena.width_mm(),
                                           arena.height_mm());
    if (!geometry_) geometry_ = renderer_->TrueGeometry();
    const cv::Size calibrated = geometry_->camera.intrinsics().image_size;
    const cv::Size rendered(static_cast<int>(config_.renderer().width_px()),
                            static_cast<int>(config_.renderer().height_px()));
    if (calibrated != rendered) {
      // Every rendered frame would be rejected: nothing would ever be tracked.
      throw config::ConfigError(
          "perception.renderer: renders " + std::to_string(rendered.width) + "x" +
          std::to_string(rendered.height) + " frames but perception.calibration." +
          "intrinsics_file " + cal.intrinsics_file() + " is for " +
          std::to_string(calibrated.width) + "x" + std::to_string(calibrated.height));
    }
    truth_.emplace(ctx.MakeReader(dds::kTruthTopic));
    waitset_.AttachData(*truth_);
  } else if (!geometry_) {
    throw config::ConfigError(
        "perception.calibration: a camera source needs intrinsics_file and homography_file "
        "(brids_calibrate)");
  } else {
    const auto& src = config_.source();
    if (flags_.episode > 0 && src.kind() == config::CameraSource::V4L2) {
      throw config::ConfigError("--episode replays a recording: not with a live V4L2 camera");
    }
    const std::string path =
        src.path().empty() ? "" : ctx_.loaded_config().Resolve(src.path()).string();
    try {
      source_ = OpenFrameSource(src, path);
    } catch (const SourceError& e) {
      throw config::ConfigError(std::string("perception.source: ") + e.what());
    }
  }
  if (flags_.episode > 0 && Simulated(config_)) {
    throw config::ConfigError("--episode replays a recording: not with a SIMULATED source");
  }
  try {
    tracker_ =
        std::make_unique<Tracker>(config_, *geometry_, ArenaSize());  // checks the marker map now
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(e.what());
  }
  if (!flags_.snapshots.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(flags_.snapshots, ec);
    if (ec) {
      throw config::ConfigError("--snapshots " + flags_.snapshots +
                                ": cannot create the directory: " + ec.message());
    }
  }
  if (flags_.show) {
    const char* display = std::getenv("DISPLAY");
    if (display == nullptr || *display == '\0') {
      ctx_.log().warn(
          "--show: no display (DISPLAY is not set): no live window; the tracker runs on{}",
          flags_.snapshots.empty() ? " (--snapshots DIR writes the annotated frames)"
                                   : ", annotated frames go to " + flags_.snapshots);
    } else {
      try {
        cv::namedWindow(kWindow, cv::WINDOW_AUTOSIZE);
        window_ = true;
      } catch (const cv::Exception& e) {
        ctx_.log().warn("--show: cannot open a window on display {} ({}); the tracker runs on",
                        display, e.err);
      }
    }
  }
}

TrackerNode::~TrackerNode() {
  if (window_) cv::destroyWindow(kWindow);
}

void TrackerNode::Annotated(const cv::Mat& image, const FrameResult& result,
                            const std::string& name) {
  const bool snapshot = !flags_.snapshots.empty() &&
                        annotated_ % static_cast<std::uint64_t>(flags_.snapshot_every) == 0;
  ++annotated_;
  if (!window_ && !snapshot) return;
  const cv::Mat view = Annotate(image, result, *geometry_, config_.aruco().marker_size_mm(),
                                config_.renderer().beetle_length_mm());
  if (snapshot) {
    const auto file = std::filesystem::path(flags_.snapshots) / (name + ".png");
    if (cv::imwrite(file.string(), view)) {
      ++snapshots_;
    } else {
      ctx_.log().warn("{}: cannot write the snapshot", file.string());
    }
  }
  if (window_) {
    cv::imshow(kWindow, view);
    cv::waitKey(1);
  }
}

void TrackerNode::BeginEpisode(std::uint32_t episode) {
  episode_ = episode;
  episode_running_ = true;
  tracker_ = std::make_unique<Tracker>(config_, *geometry_, ArenaSize());
  // The simulator's START of this episode, if taken (none when it runs episodes of its own).
  tally_.Reset(EpisodeStart(
      episode, last_start_ && last_start_->episode == episode ? last_start_->stamp_ns : 0));
  last_insect_.reset();
  accuracy_ = {};
}

double TrackerNode::EpisodeStart(std::uint32_t episode, std::int64_t start_stamp_ns) const {
  const double now = dds::ClockSeconds();
  const double start = sim::EpisodeStartS(now, dds::StampNowNs(), start_stamp_ns, started_ns_);
  const auto& runtime = ctx_.config().runtime();
  if (start < now && runtime.mode() == config::Runtime::REAL_TIME &&
      runtime.episode_timeout_s() > 0) {
    ctx_.log().info(
        "episode {} began {:.1f} s before this tracker joined it: runtime.episode_timeout_s "
        "counts from its START",
        episode, now - start);
  }
  return start;
}

void TrackerNode::Rejected(const FrameResult& result, const std::string& where, bool marker,
                           std::uint32_t frame) {
  const std::string line = bad_frames_.Rejected(result, dds::ClockSeconds());
  if (!line.empty()) ctx_.log().warn("{}: {}", where, line);
  if (!marker) return;
  tally_.Tick(dds::ClockSeconds());
  if (tally_.Outcome().truncated) {
    ctx_.log().warn(
        "{}: frame {}: the episode's real-time timeout falls on a rejected frame: "
        "its final frame marker goes out with no poses",
        where, result.frame_index);
    Publish(FrameResult{}, episode_, frame, /*with_frame=*/true, dds::StampNowNs());
  }
}

void TrackerNode::Publish(const FrameResult& result, std::uint32_t episode, std::uint32_t frame,
                          bool with_frame, std::int64_t stamp) {
  last_poses_.clear();
  for (const TrackedPose& tp : result.poses) {
    const auto id = static_cast<std::int32_t>(tp.entity_id);
    const auto pose = ToWirePose(tp, episode, frame, stamp);
    if (!pose) {
      ++lost_poses_;
      if (live_.erase(id) > 0) {
        wire::Pose key;
        key.entity_id = id;
        poses_.Dispose(key);
        ctx_.log().warn("episode {} frame {}: entity {} LOST (no pose published) [{} lost poses]",
                        episode, frame, id, lost_poses_);
      }
      continue;
    }
    if (tp.kind == EntityKind::kInsect) last_insect_ = tp.pose.position;
    poses_.Write(*pose);
    live_.insert(id);
    last_poses_.push_back(*pose);
  }
  last_frame_.reset();
  if (!with_frame) return;
  // A lost insect keeps its last known position in the tally (counted above). In REAL_TIME
  // the episode also ends runtime.episode_timeout_s after it began, as the simulator's does.
  tally_.Tick(dds::ClockSeconds());
  if (frame > 0 && last_insect_) tally_.Record(frame, *last_insect_);
  const sim::FrameOutcome outcome = tally_.Outcome();
  wire::Frame f;
  f.episode = episode;
  f.number = frame;
  f.stamp_ns = stamp;
  dds::CarryPoses(f, last_poses_);  // the frame carries them (wire schema 9)
  f.terminated = outcome.terminated;
  f.truncated = outcome.truncated;
  f.arrival_frame = outcome.arrival_frame;
  f.mean_insect_goal_distance_mm = outcome.mean_insect_goal_distance_mm;
  frames_.Write(f);
  last_frame_ = f;
  if (f.terminated || f.truncated) {
    episode_running_ = false;
    ctx_.log().info("episode {} ends at tracked frame {} (arrival {}, mean distance {:.1f} mm)",
                    episode, frame, f.arrival_frame, f.mean_insect_goal_distance_mm);
    LogAccuracy();
  }
}

void TrackerNode::LogUnknownMarkers(const FrameResult& result, const std::string& where) {
  for (const int id : result.unknown_markers) {
    if (!unknown_markers_.insert(id).second) continue;  // logged once per id, always counted
    ctx_.log().warn(
        "{}: frame {}: marker {} is not in perception.markers: ignored, never published [{} "
        "unknown-marker detections]",
        where, result.frame_index, id, tracker_->stats().unknown_marker_detections);
  }
  // And, once, markers that measure other than perception.aruco.marker_size_mm.
  if (const std::string w = tracker_->TakeMarkerSizeWarning(); !w.empty()) {
    ctx_.log().warn("{}: {}", where, w);
  }
}

void TrackerNode::Republish() {
  for (const auto& p : last_poses_) poses_.Write(p);
  if (last_frame_) frames_.Write(*last_frame_);
}

void TrackerNode::LogAccuracy() const {
  const auto& a = accuracy_;
  if (a.robot_n == 0) return;
  ctx_.log().info(
      "episode {} tracked vs truth: robots {:.2f} mm rms (max {:.2f}, {} poses), insect {:.2f} "
      "mm rms (max {:.2f}, {} poses); {} lost poses, {} so far",
      episode_, std::sqrt(a.robot_sq / static_cast<double>(a.robot_n)), a.robot_max, a.robot_n,
      a.insect_n == 0 ? 0.0 : std::sqrt(a.insect_sq / static_cast<double>(a.insect_n)),
      a.insect_max, a.insect_n, lost_poses_, bad_frames_.Totals());
}

void TrackerNode::ForgetAborted(const wire::EpisodeControl& abort) {
  // The attempt is discarded (the simulator was lost, or an operator's ABORT in real time):
  // its run again starts from frame 0.
  ctx_.log().info("episode {} aborted after frame {}: tracking it again from its start",
                  abort.episode, done_->second);
  done_.reset();
  tracker_.reset();  // a new tracker and tally for the run again (BeginEpisode)
  std::erase_if(truth_latest_, [&](const auto& e) { return e.second.episode == abort.episode; });
  aborted_episode_ = abort.episode;  // until its run again starts (frame 0)
}

void TrackerNode::TakeTruth(bool& repeat) {
  for (auto& s : truth_->Take()) {
    if (!s.info.valid) continue;
    const wire::Pose& p = s.data;
    // Late samples of an aborted attempt are not its run again, which starts at frame 0: the
    // same simulator's arrive in order before it, a dead one's were written a liveliness lease
    // before the ABORT (none is still in flight).
    if (aborted_episode_ && p.episode == *aborted_episode_) {
      if (p.frame != 0) continue;
      aborted_episode_.reset();
    }
    const std::string why = dds::PoseProblem(p, ctx_.config().world(), agents_, insect_id_);
    if (!why.empty()) {
      ++rejected_truth_;
      ctx_.log().warn("rejected truth pose of entity {} (episode {}, frame {}): {} [{} rejected]",
                      p.entity_id, p.episode, p.frame, why, rejected_truth_);
      continue;
    }
    if (done_ && std::pair(p.episode, p.frame) == *done_) repeat = true;
    truth_latest_[p.entity_id] = p;
  }
}

void TrackerNode::TrackTruthFrame(std::uint32_t episode, std::uint32_t frame,
                                  const WorldState& scene) {
  if (!tracker_ || episode != episode_) BeginEpisode(episode);
  const cv::Mat image = renderer_->Render(scene, frame);
  const FrameResult result = tracker_->Track(image, frame);
  const std::string where = "episode " + std::to_string(episode);
  if (result.rejected) {  // not after the start-up size check; never published
    Rejected(result, where, /*marker=*/false, frame);
    done_ = std::pair(episode, frame);
    return;
  }
  LogUnknownMarkers(result, where);
  ++frames_tracked_;
  // Tracked vs truth (logged per episode; the tracker never sees the truth).
  for (const TrackedPose& tp : result.poses) {
    if (tp.state == TrackState::kLost) continue;
    const auto it = truth_latest_.find(static_cast<std::int32_t>(tp.entity_id));
    if (it == truth_latest_.end()) continue;
    const double e = (tp.pose.position - Vec2(it->second.x_mm, it->second.y_mm)).norm();
    if (tp.kind == EntityKind::kInsect) {
      accuracy_.insect_sq += e * e;
      accuracy_.insect_max = std::max(accuracy_.insect_max, e);
      ++accuracy_.insect_n;
    } else {
      accuracy_.robot_sq += e * e;
      accuracy_.robot_max = std::max(accuracy_.robot_max, e);
      ++accuracy_.robot_n;
    }
  }
  // The simulated camera captured the world the truth describes, when the simulator wrote it.
  const auto truth = truth_latest_.find(1);
  Publish(result, episode, frame, /*with_frame=*/true,
          truth != truth_latest_.end() ? truth->second.stamp_ns : dds::StampNowNs());
  done_ = std::pair(episode, frame);
  if (window_ || !flags_.snapshots.empty()) {
    Annotated(image, result, "e" + std::to_string(episode) + "_f" + std::to_string(frame));
  }
}

int TrackerNode::RunSimulated() {
  ctx_.log().info("tracker ready (simulated camera {}x{}, in the loop): {} robots + insect {}",
                  config_.renderer().width_px(), config_.renderer().height_px(), agents_,
                  insect_id_);
  while (!ctx_.StopRequested()) {
    waitset_.Wait(dds::In(1s));
    // Episodes are known from the truth samples' numbers; a START only gives the stamp.
    for (auto& s : control_.Take()) {
      if (!s.info.valid) continue;
      if (s.data.phase == wire::EpisodePhase::kStart &&
          (!last_start_ || s.data.episode >= last_start_->episode)) {
        last_start_ = s.data;
      } else if (s.data.phase == wire::EpisodePhase::kAbort && done_ &&
                 done_->first == s.data.episode) {
        ForgetAborted(s.data);
      }
    }
    bool repeat = false;
    TakeTruth(repeat);
    if (truth_latest_.empty()) continue;
    // The newest frame any truth sample announces; track it once all its poses are in.
    std::pair<std::uint32_t, std::uint32_t> newest{0, 0};
    for (const auto& [id, p] : truth_latest_)
      newest = std::max(newest, std::pair(p.episode, p.frame));
    const bool fresh = !done_ || newest > *done_;
    if (fresh) {
      try {
        const auto scene = SceneFromTruth(truth_latest_, newest.first, newest.second, agents_,
                                          insect_id_, markers_);
        if (scene) {
          TrackTruthFrame(newest.first, newest.second, *scene);
          continue;
        }
      } catch (const std::invalid_argument& e) {
        ctx_.log().error("{}", e.what());
        return 2;
      }
    }
    if (repeat) Republish();
  }
  ctx_.log().info("tracker stops: {} frames tracked, {} lost poses, {} rejected truth samples, {}",
                  frames_tracked_, lost_poses_, rejected_truth_, bad_frames_.Totals());
  return 0;
}

int TrackerNode::RunCamera() {
  const auto& src = config_.source();
  ctx_.log().info("tracker ready: {}{}", source_->Describe(),
                  flags_.episode > 0 ? " as episode " + std::to_string(flags_.episode) : "");
  // Observers (recorders, viewers, tests) see the stream from its first frame.
  ctx_.AwaitReaders(poses_, 0);
  frames_.AwaitReaders(0, 0);
  if (flags_.episode > 0) {
    episode_ = flags_.episode;
    episode_running_ = true;
    tally_.Reset(dds::ClockSeconds());
  }
  const bool paced = src.kind() != config::CameraSource::V4L2;  // files play at source.fps
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(1.0 / src.fps()));
  auto next = std::chrono::steady_clock::now();
  std::int64_t index = 0;
  bool failed = false;  // the live camera is gone
  std::uint32_t frame_in_episode = 0;
  cv::Mat image;
  while (!ctx_.StopRequested()) {
    for (auto& s : control_.Take()) {
      if (!s.info.valid || flags_.episode > 0) continue;
      if (s.data.phase == wire::EpisodePhase::kStart && s.data.episode > episode_) {
        episode_ = s.data.episode;
        episode_running_ = true;
        frame_in_episode = 0;
        ctx_.log().info("episode {} starts", episode_);
        tally_.Reset(EpisodeStart(episode_, s.data.stamp_ns));
      } else if (s.data.phase != wire::EpisodePhase::kStart && s.data.episode == episode_) {
        episode_running_ = false;
      }
    }
    const ReadStatus status = source_->Read(image);
    const std::int64_t captured = dds::StampNowNs();  // the poses' stamp: when the frame came
    if (status == ReadStatus::kEnd) break;
    if (status == ReadStatus::kFailed) {
      ctx_.log().error("{} after {} frames read: stopping (status 1)", source_->Problem().detail,
                       index);
      failed = true;
      break;
    }
    const std::int64_t this_index = index++;
    const FrameResult result = TrackRead(*tracker_, status, image, *source_, this_index);
    // A rejected frame keeps its number (a gap in the stream), as it does with --episode.
    const bool marker = episode_running_;
    const std::uint32_t number = marker ? frame_in_episode++ : 0;
    if (result.rejected) {
      Rejected(result, source_->Describe(), marker, number);
    } else {
      LogUnknownMarkers(result, source_->Describe());
      ++frames_tracked_;
      Publish(result, episode_, number, marker, captured);
    }
    const std::string summary = bad_frames_.Summary(dds::ClockSeconds());
    if (!summary.empty()) ctx_.log().warn("{}: {}", source_->Describe(), summary);
    if (window_ || !flags_.snapshots.empty()) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%06lld", static_cast<long long>(this_index));
      Annotated(image, result, name);
    }
    if (paced) {
      next += period;
      std::this_thread::sleep_until(next);
    }
  }
  const auto& st = tracker_->stats();
  ctx_.log().info(
      "tracker stops: {} frames read, {} frames tracked, {} lost poses, {}, {} unknown-marker "
      "detections, {} snapshots",
      index, frames_tracked_, lost_poses_, bad_frames_.Totals(), st.unknown_marker_detections,
      snapshots_);
  return failed ? 1 : 0;
}

int TrackerNode::Run() { return Simulated(config_) ? RunSimulated() : RunCamera(); }

}  // namespace brids::perception
