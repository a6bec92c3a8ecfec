// Test helper: a bad chessboard view made from a rendered one outside the renderer (issue 16:
// a view whose corners OpenCV's finder places wrong, accepted silently by the old calibration).
#pragma once

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

namespace brids::perception::testing {

// Moves the image content around the inner corners 'first'..'last' (one row of a 9x6 board, in
// the corner finder's order) by up to 'shift_px' along x: a smooth bump whose height falls off
// with the distance to the segment through those corners ('sigma_squares' board squares wide),
// so those corners land where no square edge is and the others stay. Rewrites 'file'. Returns how
// many of the corner finder's corners (cv::findChessboardCorners + cv::cornerSubPix, 5 px
// window) moved by more than shift_px / 2; throws when the board is not found before or after.
inline int ShiftBoardCorners(const std::filesystem::path& file, int first, int last,
                             double shift_px, double sigma_squares) {
  const cv::Size board(9, 6);
  auto corners_of = [&](const cv::Mat& img) {
    std::vector<cv::Point2f> c;
    if (!cv::findChessboardCorners(img, board, c)) {
      throw std::runtime_error(file.string() + ": no 9x6 chessboard found");
    }
    cv::cornerSubPix(img, c, {5, 5}, {-1, -1},
                     {cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01});
    return c;
  };
  const cv::Mat img = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
  if (img.empty()) throw std::runtime_error(file.string() + ": cannot read");
  const std::vector<cv::Point2f> before = corners_of(img);
  const cv::Point2f a = before.at(static_cast<std::size_t>(first));
  const cv::Point2f ab = before.at(static_cast<std::size_t>(last)) - a;
  const double sigma = sigma_squares * cv::norm(before[1] - before[0]);
  cv::Mat map_x(img.size(), CV_32F);
  cv::Mat map_y(img.size(), CV_32F);
  for (int v = 0; v < img.rows; ++v) {
    for (int u = 0; u < img.cols; ++u) {
      const cv::Point2f p(static_cast<float>(u), static_cast<float>(v));
      const double len2 = ab.dot(ab);
      const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
      const cv::Point2f q = a + ab * static_cast<float>(t);
      const double d2 = (p - q).dot(p - q);
      const double bump = shift_px * std::exp(-d2 / (2 * sigma * sigma));
      map_x.at<float>(v, u) = static_cast<float>(u - bump);
      map_y.at<float>(v, u) = static_cast<float>(v);
    }
  }
  cv::Mat out;
  cv::remap(img, out, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  if (!cv::imwrite(file.string(), out)) throw std::runtime_error(file.string() + ": cannot write");
  const std::vector<cv::Point2f> after = corners_of(out);
  int moved = 0;
  for (std::size_t i = 0; i < after.size(); ++i) {
    if (cv::norm(after[i] - before[i]) > shift_px / 2) ++moved;
  }
  return moved;
}

}  // namespace brids::perception::testing
