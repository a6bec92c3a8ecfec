// The tracker node: the overhead camera as a DDS participant, a thin adapter over
// perception::Tracker (issue 5 item 7). It publishes every tracked pose of a frame on
// brids/pose (source TRACKER, the tracker's quality, the episode and frame numbers of the frame
// it tracked), then the frame marker on brids/frame with the episode outcome tallied from the
// tracked insect (sim::EpisodeTally: arrival from the configured goal, mean insect-goal
// distance, terminated/truncated) — what the simulator writes when perception is not in the
// loop. In REAL_TIME an episode is also truncated runtime.episode_timeout_s after it began on
// this node's clock (its START on brids/episode, the first truth frame of the episode in the
// loop, the first frame with --episode), by the same EpisodeTally rule the free-running
// simulator applies; a tracker started after the START was stamped (restarted mid-episode)
// counts from the START's stamp instead (sim::EpisodeStartS). A LOST entity is not published as a
// fresh position: its instance is disposed once.
//
// Sources (perception.source.kind):
//   SIMULATED (perception in the loop, perception.in_the_loop): brids/truth from the
//     simulator; once every robot 1..episode.agents and the insect have arrived for frame k,
//     the frame is rendered with the Renderer (the same camera model; geometry from
//     perception.calibration or, without files, the renderer's exact maps), tracked and
//     published. A new episode starts a fresh Tracker. Truth republished for a frame already
//     tracked (the simulator's late-joiner resend) republishes that frame's output.
//   V4L2 / VIDEO_FILE / IMAGE_SEQUENCE (real-time): frames as they come (files paced at
//     source.fps); poses always, frame markers while an episode started on brids/episode runs
//     (frame numbers count from its START) or, with --episode N (files only), for the whole
//     recording as episode N (frame k = the k-th frame of the file, brids/episode ignored: a
//     replay). The first frame waits (up to 10 s) for runtime.observers readers of brids/pose
//     and brids/frame. The run ends with the stream (exit 0).
// Bad truth samples (non-finite, unknown entity) are logged and counted, never rendered. A
// rejected frame (an empty, unreadable, undecodable or truncated image file, a decoder error, a
// frame of the wrong size or type) is counted by cause; the first of each cause is one line
// naming the source, the frame and why, the next ones are summarised at most every
// --rejected-summary-s (10 s), and the stop line gives the totals by cause. Nothing is
// published from a rejected frame: no poses, no frame marker (its frame number is skipped), so
// readers keep the last good frame's poses and see a gap; the tracker's filter bridges it and
// tracks again from the next good frame (an entity unseen for filter.lost_timeout_s that this
// frame does not find is LOST, and disposed). Only a real-time episode's timeout that falls on a
// rejected frame writes that frame's marker, truncated, with no poses, so the episode still ends on
// time. In the loop a rendered frame has the calibration's size (checked at start-up).
//
// Annotated view (issue 5 item 7): --show opens a live window with every frame's detections
// drawn (perception/tracker/annotate.hpp); without a display it says so in one line and runs
// on. --snapshots DIR writes the same view as PNGs (frame_<source index>.png for camera
// sources, e<episode>_f<frame>.png in the loop), every --snapshot-every-th frame.
//
// Exit status: 0 at the end of the stream or on SIGINT/SIGTERM; 2 for a configuration error,
// one line naming it: calibration files missing or of the wrong shape, a source that cannot be
// opened (no such video file or first image, a file that is not a video, a bad image pattern,
// no such V4L2 device /dev/videoN), --episode with a live camera, a snapshot directory that
// cannot be made; 1 for anything unexpected ("fatal: ...").
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "idl/dds/frame_writer.hpp"
#include "idl/dds/node_runtime.hpp"
#include "idl/dds/topics.hpp"
#include "perception/render/renderer.hpp"
#include "perception/tracker/bad_frames.hpp"
#include "perception/tracker/frame_source.hpp"
#include "perception/tracker/tracker.hpp"
#include "simulator/world/episode_tally.hpp"

namespace brids::perception {

class TrackerNode {
 public:
  static constexpr std::string_view kKind = "tracker";
  static constexpr std::string_view kExamples =
      "brids_launch --config deploy/config/sim_tracker.pbtxt   (in the loop)\n"
      "brids_tracker --config deploy/config/sim_local.pbtxt --set "
      "perception.source.kind=VIDEO_FILE --set perception.source.path=clip.mkv --set "
      "perception.calibration.intrinsics_file=i.yaml --set "
      "perception.calibration.homography_file=h.yaml --episode 1 --snapshots shots\n"
      "brids_tracker --config F --set perception.source.kind=V4L2 --show\n";
  struct Flags {
    bool show = false;          // live annotated window (needs a display)
    std::string snapshots;      // annotated PNGs in this directory
    int snapshot_every = 1;     // every n-th frame
    std::uint32_t episode = 0;  // files: the recording is this episode (0: from brids/episode)
    double rejected_summary_s = 10.0;  // rejected frames: one summary line at most this often
  };
  static void AddFlags(CLI::App& app, Flags& flags);
  // Throws config::ConfigError for an unusable configuration (SIMULATED without in_the_loop,
  // calibration files that do not load, a source that cannot be opened, bad flags).
  TrackerNode(dds::NodeContext& ctx, const Flags& flags);
  ~TrackerNode();
  TrackerNode(const TrackerNode&) = delete;
  TrackerNode& operator=(const TrackerNode&) = delete;
  int Run();

 private:
  struct Accuracy {  // tracked vs truth over one episode (in the loop only)
    double robot_sq = 0.0, robot_max = 0.0, insect_sq = 0.0, insect_max = 0.0;
    std::int64_t robot_n = 0, insect_n = 0;
  };
  int RunSimulated();
  int RunCamera();
  void TakeTruth(bool& repeat);
  // In the loop: the coordinator's ABORT of the episode being tracked (the simulator was
  // lost, or an operator's abort): forgets its frames, so its run again is tracked from frame
  // 0. (brids/episode keeps one sample: an ABORT replaced by the next START before this node
  // took it is not seen; the coordinator waits for a simulator between the two.)
  void ForgetAborted(const wire::EpisodeControl& abort);
  void TrackTruthFrame(std::uint32_t episode, std::uint32_t frame, const WorldState& scene);
  void BeginEpisode(std::uint32_t episode);
  // When 'episode' began on this node's clock: its START's stamp if this node started after it.
  [[nodiscard]] double EpisodeStart(std::uint32_t episode, std::int64_t start_stamp_ns) const;
  // Counts and (first of its cause) logs the rejected frame 'result' of 'where'; publishes
  // nothing from it but, in a running episode past its real-time timeout, the final marker
  // 'frame' with no poses.
  void Rejected(const FrameResult& result, const std::string& where, bool marker,
                std::uint32_t frame);
  // Publishes 'result' as frame 'frame' of 'episode', stamped 'stamp' (when the image was
  // captured, so a consumer can tell the poses' age); 'with_frame' adds the brids/frame marker.
  void Publish(const FrameResult& result, std::uint32_t episode, std::uint32_t frame,
               bool with_frame, std::int64_t stamp);
  void Republish();
  // One warning per marker id not in the config ('where': the source or episode).
  void LogUnknownMarkers(const FrameResult& result, const std::string& where);
  void LogAccuracy() const;
  // The annotated view of 'image' in the window and/or the snapshot 'name' (.png added).
  void Annotated(const cv::Mat& image, const FrameResult& result, const std::string& name);

  dds::NodeContext& ctx_;
  Flags flags_;
  // world.arena's extent (a beetle outside it is never MEASURED).
  [[nodiscard]] Vec2 ArenaSize() const {
    return {ctx_.config().world().arena().width_mm(), ctx_.config().world().arena().height_mm()};
  }
  config::Perception config_;
  std::uint32_t agents_;
  std::int32_t insect_id_;
  dds::Writer<wire::Pose> poses_;
  dds::FrameWriter frames_;  // brids/frame and brids/frame_sampled
  dds::Reader<wire::EpisodeControl> control_;
  std::optional<dds::Reader<wire::Pose>> truth_;
  dds::WaitSet waitset_;
  std::unique_ptr<Renderer> renderer_;
  std::optional<ArenaGeometry> geometry_;
  std::unique_ptr<Tracker> tracker_;
  std::unique_ptr<FrameSource> source_;  // camera sources, opened by the constructor
  bool window_ = false;
  std::uint64_t annotated_ = 0;
  std::uint64_t snapshots_ = 0;
  sim::EpisodeTally tally_;
  BadFrameLog bad_frames_;
  std::int64_t started_ns_ = dds::StampNowNs();     // this process's start (wall clock)
  std::optional<wire::EpisodeControl> last_start_;  // the newest START taken (in the loop)
  std::map<std::uint32_t, std::uint32_t> markers_;  // robot id -> marker id

  std::map<std::int32_t, wire::Pose> truth_latest_;  // by entity id
  // In the loop: an episode aborted while tracked, until the first truth sample of its run
  // again (frame 0); its other samples are the aborted attempt's.
  std::optional<std::uint32_t> aborted_episode_;
  std::optional<std::pair<std::uint32_t, std::uint32_t>> done_;  // last (episode, frame) tracked
  std::uint32_t episode_ = 0;
  bool episode_running_ = false;
  std::vector<wire::Pose> last_poses_;  // the last frame's output, for republishing
  std::optional<wire::Frame> last_frame_;
  std::set<int> unknown_markers_;  // marker ids not in the config, already logged
  std::set<std::int32_t> live_;    // entities with a published, undisposed pose
  std::optional<Vec2> last_insect_;
  Accuracy accuracy_;
  std::uint64_t rejected_truth_ = 0;
  std::uint64_t lost_poses_ = 0;
  std::uint64_t frames_tracked_ = 0;
};

}  // namespace brids::perception
