#include "perception/node/viewer_node.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <opencv2/highgui.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "idl/dds/sample_checks.hpp"
#include "perception/node/pose_wire.hpp"

namespace brids::perception {

using namespace std::chrono_literals;

namespace {
const char* LinkName(wire::LinkState s) {
  switch (s) {
    case wire::LinkState::kDown:
      return "down";
    case wire::LinkState::kConnecting:
      return "connecting";
    case wire::LinkState::kUp:
      return "up";
    case wire::LinkState::kDegraded:
      return "degraded";
  }
  return "?";
}
// Why the bridge holds the robot (telemetry stop_reason), "" while it drives it.
const char* StopName(wire::RobotStopReason r) {
  switch (r) {
    case wire::RobotStopReason::kNone:
      return "";
    case wire::RobotStopReason::kNoCommand:
      return ", stopped: no command";
    case wire::RobotStopReason::kNoPose:
      return ", stopped: no pose";
    case wire::RobotStopReason::kEStop:
      return ", stopped: E-STOP";
    case wire::RobotStopReason::kLinkDown:
      return ", stopped: link down";
    case wire::RobotStopReason::kTrackingDisagrees:
      return ", STOPPED: pose does not follow odometry";
    case wire::RobotStopReason::kOutsideFence:
      return ", outside the geofence";
  }
  return ", stopped: ?";
}
}  // namespace

void ViewerNode::AddFlags(CLI::App& app, Flags& f) {
  app.add_option("--video", f.video, "write the views to this video file (.avi: MJPG, .mkv: FFV1)");
  app.add_option("--snapshots", f.snapshots,
                 "write PNG snapshots view_e<episode>_f<frame>.png here");
  app.add_option("--snapshot-every", f.snapshot_every, "every n-th drawn view becomes a snapshot")
      ->check(CLI::Range(1, 1000000));
  app.add_option("--max-fps", f.max_fps, "draw at most this many views a second")
      ->check(CLI::Range(0.1, 1000.0));
  app.add_option("--scale", f.scale, "pixels per mm")->check(CLI::Range(0.05, 5.0));
  app.add_option("--trail", f.trail, "insect trail length in frames")->check(CLI::Range(0, 100000));
  app.add_flag("--headless", f.headless, "never open a window (the default without DISPLAY)");
}

ViewerNode::ViewerNode(dds::NodeContext& ctx, const Flags& flags)
    : ctx_(ctx),
      flags_(flags),
      view_(ctx.config().world(), flags.scale),
      poses_(ctx.MakeReader(dds::kPoseTopic)),
      actions_(ctx.MakeReader(dds::kActionTopic)),
      telemetry_(ctx.MakeReader(dds::kTelemetryTopic)),
      stats_(ctx.MakeReader(dds::kEpisodeStatsTopic)),
      records_(ctx.MakeReader(dds::kEpisodeRecordTopic)),
      frames_(ctx.MakeReader(dds::kFrameTopic)),
      waitset_(ctx.MakeWaitSet()) {
  waitset_.AttachData(poses_);
  waitset_.AttachData(frames_);
  const char* display = std::getenv("DISPLAY");
  window_ = !flags_.headless && display != nullptr && *display != '\0';
  if (!flags_.snapshots.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(flags_.snapshots, ec);
    if (ec) {
      throw std::invalid_argument("--snapshots " + flags_.snapshots +
                                  ": cannot create the directory: " + ec.message());
    }
  }
  if (!flags_.video.empty()) {
    const bool mkv = flags_.video.ends_with(".mkv");
    const int fourcc = mkv ? cv::VideoWriter::fourcc('F', 'F', 'V', '1')
                           : cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
    video_ = std::make_unique<cv::VideoWriter>(flags_.video, cv::CAP_FFMPEG, fourcc, flags_.max_fps,
                                               view_.ImageSize());
    if (!video_->isOpened()) {
      throw std::invalid_argument("--video " + flags_.video +
                                  ": cannot open for writing (use .avi or .mkv)");
    }
  }
  if (!window_ && flags_.video.empty() && flags_.snapshots.empty()) {
    ctx_.log().warn("no display and neither --video nor --snapshots: nothing will be shown");
  }
}

ViewerNode::~ViewerNode() {
  if (video_) video_->release();
  if (window_) cv::destroyAllWindows();
}

void ViewerNode::TakeAll() {
  for (auto& s : poses_.Take()) {
    if (!s.info.valid) {
      if (s.info.instance_state != dds::InstanceState::kAlive) {  // lost or writer gone
        latest_.erase(s.data.entity_id);
        state_.robots.erase(s.data.entity_id);
      }
      continue;
    }
    if (const std::string why =
            dds::PoseProblem(s.data, ctx_.config().world(), ctx_.config().episode().agents());
        !why.empty()) {
      ++rejected_;
      frames_seen_.AddRefused(s.data.episode, s.data.frame);
      ctx_.log().warn("rejected pose of entity {}: {} [{} rejected]", s.data.entity_id, why,
                      rejected_);
      continue;
    }
    latest_[s.data.entity_id] = s.data;
    frames_seen_.AddPose(s.data);
  }
  for (auto& s : frames_.Take()) {
    if (s.info.valid) frames_seen_.AddMarker(s.data);
  }
  for (auto& s : actions_.Take()) {
    if (!s.info.valid || !std::isfinite(s.data.target_x_mm) || !std::isfinite(s.data.target_y_mm))
      continue;
    state_.robots[s.data.agent_id].target = Vec2(s.data.target_x_mm, s.data.target_y_mm);
  }
  for (auto& s : telemetry_.Take()) {
    if (!s.info.valid) continue;
    char buf[112];
    std::snprintf(buf, sizeof buf, "link %s, %.2f V%s", LinkName(s.data.link_state),
                  s.data.battery_v, StopName(s.data.stop_reason));
    state_.robots[s.data.robot_id].link = buf;
  }
  for (auto& s : stats_.Take()) {
    if (s.info.valid) state_.agents[s.data.agent_id].avg_reward = s.data.avg_reward;
  }
  for (auto& s : records_.Take()) {
    if (!s.info.valid) continue;
    const wire::EpisodeRecord& r = s.data;
    for (const auto& sc : r.scores) {
      state_.agents[sc.agent_id].score = sc.score;
      state_.agents[sc.agent_id].weight = sc.weight;
    }
    char buf[96];
    if (r.arrived) {
      std::snprintf(buf, sizeof buf, "ep %u: arrival %u, mean %.0f mm", r.episode, r.arrival_frame,
                    r.mean_insect_goal_distance_mm);
    } else {
      std::snprintf(buf, sizeof buf, "ep %u: no arrival, mean %.0f mm", r.episode,
                    r.mean_insect_goal_distance_mm);
    }
    state_.last_record = buf;
  }
}

void ViewerNode::Show(const cv::Mat& view) {
  ++views_;
  if (window_) {
    cv::imshow("BRIDS", view);
    cv::waitKey(1);
  }
  if (video_) video_->write(view);
  if (!flags_.snapshots.empty() &&
      (views_ - 1) % static_cast<std::uint64_t>(flags_.snapshot_every) == 0) {
    char name[64];
    std::snprintf(name, sizeof name, "view_e%03u_f%05u.png", state_.episode, state_.frame);
    const auto file = std::filesystem::path(flags_.snapshots) / name;
    if (cv::imwrite(file.string(), view)) {
      ++snapshots_;
    } else {
      ctx_.log().warn("cannot write snapshot {}", file.string());
    }
  }
}

int ViewerNode::Run() {
  ctx_.log().info("viewer ready ({}{}{})", window_ ? "window" : "headless",
                  flags_.video.empty() ? "" : ", video " + flags_.video,
                  flags_.snapshots.empty() ? "" : ", snapshots in " + flags_.snapshots);
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(1.0 / flags_.max_fps));
  auto next_draw = std::chrono::steady_clock::now();
  while (!ctx_.StopRequested()) {
    waitset_.Wait(dds::In(std::chrono::milliseconds(200)));
    TakeAll();
    if (std::chrono::steady_clock::now() < next_draw) continue;
    const auto frame =
        latest_.empty() ? std::nullopt : frames_seen_.Newest(ctx_.config().episode().agents() + 1);
    if (!frame || (drawn_ && *frame <= *drawn_)) continue;
    // Draw the newest complete frame; the ones in between are dropped.
    state_.episode = frame->first;
    state_.frame = frame->second;
    if (state_.trail.size() > 0 && drawn_ && drawn_->first != frame->first) state_.trail.clear();
    state_.insect.reset();
    for (const auto& [id, p] : frames_seen_.PosesOf(*frame)) {
      if (!latest_.contains(id)) continue;  // gone since
      state_.source = p.source == wire::PoseSource::kTracker ? "TRACKER" : "SIM";
      const Pose2 pose{Vec2(p.x_mm, p.y_mm), p.theta_rad};
      if (p.kind == wire::EntityKind::kInsect) {
        state_.insect = pose;
        state_.trail.push_back(pose.position);
        while (state_.trail.size() > static_cast<std::size_t>(flags_.trail))
          state_.trail.pop_front();
      } else {
        state_.robots[id].pose = pose;
        state_.robots[id].quality = p.quality;
      }
    }
    // Robots known only from actions or telemetry (no pose yet) are not drawn.
    ViewState shown = state_;
    std::erase_if(shown.robots, [&](const auto& kv) { return !latest_.contains(kv.first); });
    Show(view_.Draw(shown));
    drawn_ = frame;
    next_draw = std::chrono::steady_clock::now() + period;
  }
  ctx_.log().info("viewer stops: {} views drawn, {} snapshots, {} rejected poses", views_,
                  snapshots_, rejected_);
  return 0;
}

}  // namespace brids::perception
