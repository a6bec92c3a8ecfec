// The overhead-camera tracker: per frame, robots from their ArUco markers and the beetle as
// a dark blob, in world millimetres. A plain library (no DDS, no clock): the caller hands in
// each frame with its index; time is frame_index / source.fps.
//
// Robots: each tracked marker is predicted by a constant-velocity (alpha-beta) filter and
// searched in a small window first, then in the same window upsampled 2x (small markers,
// ~20 px, are found there when the first pass misses them); the full frame is searched when
// both miss, and every 'full_scan_interval' frames while a configured robot is not tracked.
// Position is the marker centre on the marker plane, heading the direction of the marker's top
// edge. Beetle: pixels darker than 'dark_threshold', with every robot's plate masked out; the
// blob's world moments give centroid and body axis; head/tail follows motion direction and
// heading continuity; when a plate hides part of it, the centre is placed from the visible
// tip and the body extent learnt while it was fully visible.
// An entity unseen for 'lost_timeout_s' is reported LOST (no stale poses); in between, the
// filter's prediction is reported as PREDICTED with decaying quality.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "idl/config/perception.pb.h"
#include "perception/aruco_compat.hpp"
#include "perception/camera/camera_model.hpp"
#include "perception/tracker/marker_align.hpp"
#include "perception/tracker/tracked_pose.hpp"

namespace brids::perception {

struct TrackerStats {
  std::int64_t frames = 0;
  std::int64_t rejected_frames = 0;            // empty, wrong size or wrong type
  std::int64_t unknown_marker_detections = 0;  // (frame, marker id) pairs not in the config
  std::int64_t window_searches = 0;
  std::int64_t window_hits = 0;
  std::int64_t upsampled_hits = 0;  // window misses found again in the 2x upsampled window
  std::int64_t full_scans = 0;
  std::int64_t predicted_decodes = 0;     // markers the detector missed, confirmed by their code
                                          // on the quad predicted from their track
  std::int64_t beetle_misses = 0;         // frames tracked without a beetle measurement
  std::int64_t beetle_outside_arena = 0;  // of them: the blob's pose was outside the arena or
                                          // not finite (never reported MEASURED)
  // What the poses reported say, per entity-frame (rejected frames included).
  std::int64_t robot_measured = 0, robot_predicted = 0, robot_lost = 0;
  std::int64_t beetle_measured = 0, beetle_predicted = 0, beetle_lost = 0;
  // Marker side measured in the image against the one expected from marker_size_mm (median
  // ratio over the first measured markers; 0 until known) and whether a warning is due.
  double marker_size_ratio = 0.0;
};

struct FrameResult {
  std::int64_t frame_index = 0;
  std::vector<TrackedPose> poses;  // robots by id, then the insect
  bool rejected = false;           // the frame was unusable; poses are predictions
  std::string rejection;           // why, naming the frame
  std::string cause;  // a short label grouping rejections ("wrong size", "empty frame", ...)
  std::vector<int> unknown_markers;  // detected marker ids not in the config (counted, ignored)
};

class Tracker {
 public:
  // Throws std::invalid_argument naming the field for an unusable marker map (duplicate
  // marker or robot ids).
  // 'arena_mm' (width, height): a beetle pose outside it (with a margin) is never MEASURED.
  Tracker(const config::Perception& config, ArenaGeometry geometry, Vec2 arena_mm);
  // With the default arena of the world config (2200 x 1800 mm).
  Tracker(const config::Perception& config, ArenaGeometry geometry);

  // Tracks one frame (8-bit grey or BGR, of the configured size). Frame indices must
  // increase. Never throws for bad frame content: the frame is rejected and counted.
  FrameResult Track(const cv::Mat& frame, std::int64_t frame_index);

  [[nodiscard]] const TrackerStats& stats() const { return stats_; }
  [[nodiscard]] const ArenaGeometry& geometry() const { return geometry_; }
  // One line when the marker side seen in the image disagrees with aruco.marker_size_mm by
  // more than 10 % (both figures), once: "" before that is known or when they agree, and
  // after it was returned once.
  std::string TakeMarkerSizeWarning();

 private:
  struct Filter {
    bool initialised = false;
    Vec2 position{0, 0};
    Vec2 velocity{0, 0};
    double theta = 0.0;
    double last_time = 0.0;  // time of the filter state
    double last_seen = -1e300;
    double quality = 0.0;
    [[nodiscard]] Vec2 PredictAt(double t) const { return position + velocity * (t - last_time); }
  };
  struct RobotTrack {
    std::uint32_t robot_id = 0;
    Filter filter;
    double marker_px = 0.0;            // observed marker side, pixels
    std::vector<cv::Point2f> corners;  // last corners (this frame if measured)
    bool measured_now = false;
    // Frames in a row this robot was measured by its code read on a quad (in contact), not by
    // the detector: while 1..kCodeFirstFrames - 1 the code is read on the prediction first.
    int code_read_frames = 0;
  };
  struct BeetleTrack {
    Filter filter;
    bool heading_known = false;
    int backward_frames = 0;
    std::deque<std::pair<double, Vec2>> history;  // (time, centroid) for the motion direction
    double extent_front = 0.0;  // centroid -> head tip along the heading, mm (learnt)
    double extent_back = 0.0;
    int extent_samples = 0;
  };
  struct MarkerObservation {
    int marker_id;
    std::vector<cv::Point2f> corners;
    bool code_read = false;  // by its code read on a quad (DecodeOnQuad), not the detector
  };

  void DetectRobots(const cv::Mat& gray, double t, std::int64_t frame_index);
  void AddObservations(const std::vector<std::vector<cv::Point2f>>& corners,
                       const std::vector<int>& ids, const cv::Point2f& offset,
                       std::map<int, MarkerObservation>& found);
  void UpdateRobot(RobotTrack& track, const MarkerObservation& obs, double t);
  // The marker of 'track' looked for on the quad predicted from its track (the detector
  // missed it, e.g. its border touches another marker): corners refined locally, the code
  // read and compared with every configured marker's; the observation only when it is this
  // marker's code in this orientation.
  // The marker's code read on the quad 'corners' after aligning it with the marker's
  // appearance; nullopt unless confirmed (DecodeAtPrediction starts from the prediction).
  [[nodiscard]] std::optional<MarkerObservation> DecodeOnQuad(
      const cv::Mat& gray, int marker, std::vector<cv::Point2f> corners) const;
  [[nodiscard]] std::optional<MarkerObservation> DecodeAtPrediction(const cv::Mat& gray,
                                                                    const RobotTrack& track,
                                                                    int marker, double t) const;
  // 1 for a square of marker_size_mm on the marker plane, down to 0 at a 10 % rms side error;
  // the world corners in 'world' when given.
  [[nodiscard]] double Squareness(const std::vector<cv::Point2f>& corners,
                                  std::array<Vec2, 4>* world) const;
  // Sides and diagonals on the marker plane equal within 'tolerance' of their mean.
  [[nodiscard]] bool LooksSquare(const std::vector<cv::Point2f>& corners, double tolerance) const;
  [[nodiscard]] std::vector<cv::Point2f> PredictedCorners(const RobotTrack& track, double t) const;
  void DetectBeetle(const cv::Mat& gray, double t);
  [[nodiscard]] cv::Mat RobotMask(const cv::Rect& roi, double t) const;
  void Update(Filter& f, const Vec2& z, double theta, double quality, double t) const;
  [[nodiscard]] TrackedPose Report(const Filter& f, std::uint32_t id, EntityKind kind,
                                   double t) const;

  config::Perception config_;
  ArenaGeometry geometry_;
  Vec2 arena_mm_;
  std::map<int, std::uint32_t> marker_to_robot_;
  int code_bits_ = 4;                  // code bits per side of the configured dictionary
  std::map<int, cv::Mat> codes_;       // configured marker -> its inner code bits (0/1)
  // A configured marker's appearance, for alignment: with its light plate around it, and its
  // inside only (for a marker whose black border touches a neighbour's: no white between).
  struct MarkerModels {
    MarkerModel plate;
    MarkerModel inside;
  };
  std::map<int, MarkerModels> models_;  // configured marker -> its models
  std::vector<double> marker_size_samples_;
  bool marker_size_warned_ = false;
  std::map<int, RobotTrack> robots_;  // by marker id, once seen
  BeetleTrack beetle_;
  std::unique_ptr<aruco::Detector> full_detector_;
  std::unique_ptr<aruco::Detector> window_detector_;
  std::unique_ptr<aruco::Detector> upsampled_detector_;  // second pass on a missed window
  double expected_marker_px_ = 0.0;
  double floor_mm_per_px_ = 0.0;
  int closing_px_ = 0;  // width of the closing that gives the local floor brightness
  std::int64_t last_full_scan_ = -1000000;
  std::optional<std::int64_t> last_frame_;
  std::vector<int> unknown_now_;  // this frame's unknown marker ids
  TrackerStats stats_;
};

}  // namespace brids::perception
