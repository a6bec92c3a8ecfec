// The tracker node: the overhead camera as a DDS participant, a thin adapter over
// perception::Tracker (issue 5 item 7). It publishes every tracked pose of a frame on
// brids/pose (source TRACKER, the tracker's quality, the episode and frame numbers of the frame
// it tracked), then the frame marker on brids/frame with the episode outcome tallied from the
// tracked insect (sim::EpisodeTally: arrival from the configured goal, mean insect-goal
// distance, terminated/truncated) — what the simulator writes when perception is not in the
// loop. A LOST entity is not published as a fresh position: its instance is disposed once.
//
// Sources (perception.source.kind):
//   SIMULATED (perception in the loop, perception.in_the_loop): brids/truth from the
//     simulator; once every robot 1..episode.agents and the insect have arrived for frame k,
//     the frame is rendered with the Renderer (the same camera model; geometry from
//     perception.calibration or, without files, the renderer's exact maps), tracked and
//     published. A new episode starts a fresh Tracker. Truth republished for a frame already
//     tracked (the simulator's late-joiner resend) republishes that frame's output.
//   V4L2 / VIDEO_FILE / IMAGE_SEQUENCE (real-time): frames as they come; poses always, frame
//     markers while an episode started on brids/episode runs (frame numbers count from its
//     START); the run ends with the stream.
// Bad truth samples (non-finite, unknown entity) are logged and counted, never rendered.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "idl/dds/node_runtime.hpp"
#include "idl/dds/topics.hpp"
#include "perception/render/renderer.hpp"
#include "perception/tracker/tracker.hpp"
#include "simulator/world/episode_tally.hpp"

namespace brids::perception {

class TrackerNode {
 public:
  static constexpr std::string_view kKind = "tracker";
  // Throws std::invalid_argument for an unusable configuration (SIMULATED without
  // in_the_loop, calibration files that do not load, a source that cannot be opened).
  explicit TrackerNode(dds::NodeContext& ctx);
  int Run();

 private:
  struct Accuracy {  // tracked vs truth over one episode (in the loop only)
    double robot_sq = 0.0, robot_max = 0.0, insect_sq = 0.0, insect_max = 0.0;
    std::int64_t robot_n = 0, insect_n = 0;
  };
  int RunSimulated();
  int RunCamera();
  void TakeTruth(bool& repeat);
  void TrackTruthFrame(std::uint32_t episode, std::uint32_t frame, const WorldState& scene);
  void BeginEpisode(std::uint32_t episode);
  // Publishes 'result' as frame 'frame' of 'episode'; 'with_frame' adds the brids/frame marker.
  void Publish(const FrameResult& result, std::uint32_t episode, std::uint32_t frame,
               bool with_frame);
  void Republish();
  void LogAccuracy() const;

  dds::NodeContext& ctx_;
  config::Perception config_;
  std::uint32_t agents_;
  std::int32_t insect_id_;
  dds::Writer<wire::Pose> poses_;
  dds::Writer<wire::Frame> frames_;
  dds::Reader<wire::EpisodeControl> control_;
  std::optional<dds::Reader<wire::Pose>> truth_;
  dds::WaitSet waitset_;
  std::unique_ptr<Renderer> renderer_;
  std::optional<ArenaGeometry> geometry_;
  std::unique_ptr<Tracker> tracker_;
  sim::EpisodeTally tally_;
  std::map<std::uint32_t, std::uint32_t> markers_;  // robot id -> marker id

  std::map<std::int32_t, wire::Pose> truth_latest_;              // by entity id
  std::optional<std::pair<std::uint32_t, std::uint32_t>> done_;  // last (episode, frame) tracked
  std::uint32_t episode_ = 0;
  bool episode_running_ = false;
  std::vector<wire::Pose> last_poses_;  // the last frame's output, for republishing
  std::optional<wire::Frame> last_frame_;
  std::set<std::int32_t> live_;  // entities with a published, undisposed pose
  std::optional<Vec2> last_insect_;
  Accuracy accuracy_;
  std::uint64_t rejected_truth_ = 0;
  std::uint64_t lost_poses_ = 0;
  std::uint64_t frames_tracked_ = 0;
};

}  // namespace brids::perception
