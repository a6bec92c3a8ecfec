#include "perception/tracker/annotate.hpp"

#include <array>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

namespace brids::perception {
namespace {

cv::Point Px(const cv::Point2d& p) {
  return {static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y))};
}

cv::Scalar Bgr(const cv::Vec3b& c) {
  return {static_cast<double>(c[0]), static_cast<double>(c[1]), static_cast<double>(c[2])};
}

void Label(cv::Mat& img, const std::string& text, cv::Point at, const cv::Vec3b& colour) {
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, 0.45, Bgr(colour), 1, cv::LINE_AA);
}

}  // namespace

cv::Mat Annotate(const cv::Mat& frame, const FrameResult& result, const ArenaGeometry& geometry,
                 double marker_size_mm, double beetle_length_mm) {
  const cv::Size size = geometry.camera.intrinsics().image_size;
  cv::Mat img;
  if (!result.rejected && frame.size() == size && frame.depth() == CV_8U &&
      (frame.channels() == 1 || frame.channels() == 3)) {
    if (frame.channels() == 1) {
      cv::cvtColor(frame, img, cv::COLOR_GRAY2BGR);
    } else {
      img = frame.clone();
    }
  } else {
    img = cv::Mat(size, CV_8UC3, cv::Scalar(0, 0, 0));
  }
  std::vector<std::pair<cv::Point, cv::Vec3b>> dots;
  std::string lost;
  for (const TrackedPose& p : result.poses) {
    if (p.state == TrackState::kLost || !IsFinite(p.pose.position)) {
      lost += (lost.empty() ? "" : " ") + std::to_string(p.entity_id);
      continue;
    }
    const Vec2 c = p.pose.position;
    const Vec2 f = UnitVector(p.pose.theta);
    const Vec2 l = UnitVector(p.pose.theta + kTwoPi / 4);
    if (p.kind == EntityKind::kRobot) {
      const cv::Vec3b colour =
          p.state == TrackState::kMeasured ? kMeasuredColour : kPredictedColour;
      const double h = marker_size_mm / 2.0;
      const std::array<Vec2, 4> corners{c + h * (f + l), c + h * (f - l), c - h * (f + l),
                                        c - h * (f - l)};
      std::vector<cv::Point> poly;
      for (const Vec2& q : corners) poly.push_back(Px(geometry.MarkerPlaneToPixel(q)));
      cv::polylines(img, poly, true, Bgr(colour), 1, cv::LINE_AA);
      const cv::Point centre = Px(geometry.MarkerPlaneToPixel(c));
      cv::arrowedLine(img, centre, Px(geometry.MarkerPlaneToPixel(c + 1.3 * h * f)), Bgr(colour), 1,
                      cv::LINE_AA, 0, 0.3);
      Label(img, std::to_string(p.entity_id),
            Px(geometry.MarkerPlaneToPixel(c + h * (1.4 * l - f))), colour);
      dots.emplace_back(centre, colour);
    } else {
      const double h = beetle_length_mm / 2.0;
      const cv::Point tail = Px(geometry.FloorToPixel(c - h * f));
      const cv::Point head = Px(geometry.FloorToPixel(c + h * f));
      cv::arrowedLine(img, tail, head, Bgr(kBeetleColour), 1, cv::LINE_AA, 0, 0.4);
      const cv::Point centre = Px(geometry.FloorToPixel(c));
      Label(img, p.state == TrackState::kMeasured ? "beetle" : "beetle?",
            Px(geometry.FloorToPixel(c + 1.5 * h * l)), kBeetleColour);
      dots.emplace_back(centre, kBeetleColour);
    }
  }
  std::string status = "frame " + std::to_string(result.frame_index);
  if (result.rejected) status += "  REJECTED: " + result.rejection;
  Label(img, status, {8, 18}, result.rejected ? kLostColour : kMeasuredColour);
  if (!lost.empty()) Label(img, "LOST: " + lost, {8, 38}, kLostColour);
  for (const auto& [at, colour] : dots) {
    cv::circle(img, at, kDotRadiusPx, Bgr(colour), cv::FILLED, cv::LINE_8);
  }
  return img;
}

}  // namespace brids::perception
