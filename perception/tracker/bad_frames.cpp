#include "perception/tracker/bad_frames.hpp"

#include <cstdio>

namespace brids::perception {
namespace {

std::string Counts(const std::map<std::string, std::int64_t>& by_cause) {
  std::string out;
  for (const auto& [cause, n] : by_cause) {
    out += (out.empty() ? "" : ", ") + cause + " " + std::to_string(n);
  }
  return out;
}

std::string Seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", s);
  return buf;
}

}  // namespace

FrameResult TrackRead(Tracker& tracker, ReadStatus status, const cv::Mat& frame,
                      const FrameSource& source, std::int64_t index) {
  if (status != ReadStatus::kCorrupt) return tracker.Track(frame, index);
  FrameResult r = tracker.Track(cv::Mat(), index);  // rejected, counted, bridged
  if (!source.Problem().cause.empty()) {
    r.cause = source.Problem().cause;
    r.rejection = "frame " + std::to_string(index) + ": " + source.Problem().detail;
  }
  return r;
}

BadFrameLog::BadFrameLog(double summary_every_s) : every_s_(summary_every_s) {}

std::string BadFrameLog::Rejected(const FrameResult& result, double now_s) {
  ++total_;
  const bool first = by_cause_[result.cause]++ == 0;
  if (first) {
    last_line_s_ = now_s;
    return result.rejection + ": rejected, no poses published (the first '" + result.cause +
           "' frame; the next are counted and summarised every " + Seconds(every_s_) + " s) [" +
           std::to_string(total_) + " rejected frames]";
  }
  if (pending_.empty()) pending_first_ = result.frame_index;
  pending_last_ = result.frame_index;
  ++pending_[result.cause];
  return "";
}

std::string BadFrameLog::Summary(double now_s) {
  if (pending_.empty() || (last_line_s_ && now_s - *last_line_s_ < every_s_)) return "";
  std::int64_t n = 0;
  for (const auto& [cause, k] : pending_) n += k;
  const std::string frames =
      pending_first_ == pending_last_
          ? "frame " + std::to_string(pending_first_)
          : "frames " + std::to_string(pending_first_) + "-" + std::to_string(pending_last_);
  std::string line = std::to_string(n) + " more rejected frames in the last " +
                     Seconds(now_s - last_line_s_.value_or(now_s)) + " s (" + frames + ": " +
                     Counts(pending_) + "), no poses published from them; " + Totals() +
                     " since the start";
  pending_.clear();
  last_line_s_ = now_s;
  return line;
}

std::string BadFrameLog::Totals() const {
  const std::string n = std::to_string(total_) + " rejected frames";
  return total_ == 0 ? n : n + " (" + Counts(by_cause_) + ")";
}

}  // namespace brids::perception
