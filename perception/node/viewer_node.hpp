// The live viewer node (issue 9 item 1): subscribes to brids/pose, brids/action,
// brids/telemetry, brids/episode_stats and brids/episode_record and draws the arena
// (ArenaView) in an OpenCV window, or — with no display (no DISPLAY, or --headless) — writes
// the same view to a video file (--video) and/or PNG snapshots (--snapshots DIR,
// view_e<episode>_f<frame>.png, every --snapshot-every-th drawn view).
//
// It never slows the loop it watches: it only reads (keep-last 1 per instance, nothing it
// does holds a writer back), draws at most --max-fps views a second, and always draws the
// newest complete frame (its brids/frame marker and that many poses of it; without a marker,
// episode.agents robots and the insect, or a newer frame begun), dropping the frames in
// between. A view is labelled with the frame its poses belong to.
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "idl/dds/node_runtime.hpp"
#include "idl/dds/topics.hpp"
#include "perception/node/arena_view.hpp"
#include "perception/node/frame_assembly.hpp"

namespace cv {
class VideoWriter;
}

namespace brids::perception {

class ViewerNode {
 public:
  static constexpr std::string_view kKind = "viewer";
  static constexpr std::string_view kExamples =
      "brids_viewer --config deploy/config/sim_local.pbtxt\n"
      "brids_viewer --config deploy/config/sim_local.pbtxt --headless --video view.avi\n"
      "brids_viewer --headless --snapshots shots --snapshot-every 50\n";
  struct Flags {
    std::string video;       // video file (.avi MJPG, .mkv FFV1)
    std::string snapshots;   // PNG directory
    int snapshot_every = 1;  // every n-th drawn view
    double max_fps = 10.0;   // drawn views per second at most
    double scale = 0.4;      // px per mm
    int trail = 300;         // insect trail length, frames
    bool headless = false;   // never open a window
  };
  static void AddFlags(CLI::App& app, Flags& flags);
  ViewerNode(dds::NodeContext& ctx, const Flags& flags);
  ~ViewerNode();
  ViewerNode(const ViewerNode&) = delete;
  ViewerNode& operator=(const ViewerNode&) = delete;
  int Run();

 private:
  void TakeAll();
  // The newest (episode, frame) with a pose of every live entity.
  void Show(const cv::Mat& view);

  dds::NodeContext& ctx_;
  Flags flags_;
  ArenaView view_;
  dds::Reader<wire::Pose> poses_;
  dds::Reader<wire::Action> actions_;
  dds::Reader<wire::Telemetry> telemetry_;
  dds::Reader<wire::EpisodeStats> stats_;
  dds::Reader<wire::EpisodeRecord> records_;
  dds::Reader<wire::Frame> frames_;
  dds::WaitSet waitset_;
  bool window_ = false;
  std::unique_ptr<cv::VideoWriter> video_;

  ViewState state_;
  std::map<std::int32_t, wire::Pose> latest_;  // by entity id
  FrameAssembly frames_seen_;
  std::optional<FrameAssembly::Key> drawn_;
  std::uint64_t views_ = 0;
  std::uint64_t snapshots_ = 0;
  std::uint64_t rejected_ = 0;
};

}  // namespace brids::perception
