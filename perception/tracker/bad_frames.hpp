// Frames a camera source could not give or the tracker could not use, for the node and the
// tools that read a source: TrackRead tracks what a FrameSource read (a frame the source could
// not decode becomes a rejected frame with the source's reason, so the tracker counts it and
// bridges the gap as for any other bad frame), and BadFrameLog decides what of the rejections
// to log, so that a camera gone bad at 50 fps is counted frame by frame but logged once per
// cause and then in a summary every few seconds. A plain library (times are passed in).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include "perception/tracker/frame_source.hpp"
#include "perception/tracker/tracker.hpp"

namespace brids::perception {

// Tracks frame 'index' as 'source' read it ('status' from its Read: kFrame or kCorrupt).
FrameResult TrackRead(Tracker& tracker, ReadStatus status, const cv::Mat& frame,
                      const FrameSource& source, std::int64_t index);

class BadFrameLog {
 public:
  // 'summary_every_s' > 0: at most one summary line that often.
  explicit BadFrameLog(double summary_every_s);
  // Counts the rejected frame 'result' (by its cause) at 'now_s'. Returns the line to log now
  // for the first frame of each cause (naming the frame and why), else "" (counted for the
  // next summary).
  std::string Rejected(const FrameResult& result, double now_s);
  // Called for every frame, good or bad: the summary of the rejections not logged yet, once
  // 'summary_every_s' has passed since the last line; else "".
  std::string Summary(double now_s);
  // "38 rejected frames (empty file 1, wrong size 37)", causes in name order; "0 rejected
  // frames" when none.
  [[nodiscard]] std::string Totals() const;
  [[nodiscard]] std::int64_t total() const { return total_; }
  [[nodiscard]] const std::map<std::string, std::int64_t>& by_cause() const { return by_cause_; }

 private:
  double every_s_;
  std::map<std::string, std::int64_t> by_cause_;  // every rejected frame
  std::map<std::string, std::int64_t> pending_;   // counted, not logged yet
  std::int64_t total_ = 0;
  std::int64_t pending_first_ = 0, pending_last_ = 0;  // frame indices of the pending ones
  std::optional<double> last_line_s_;
};

}  // namespace brids::perception
