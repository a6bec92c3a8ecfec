#include "perception/tracker/marker_align.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace brids::perception {
namespace {

// Moves of every model corner below this (model pixels): converged.
constexpr double kConvergedPx = 1e-2;

cv::Point2d Apply(const cv::Matx33d& h, const cv::Point2d& p) {
  const double z = h(2, 0) * p.x + h(2, 1) * p.y + h(2, 2);
  return {(h(0, 0) * p.x + h(0, 1) * p.y + h(0, 2)) / z,
          (h(1, 0) * p.x + h(1, 1) * p.y + h(1, 2)) / z};
}

}  // namespace

MarkerModel::MarkerModel(const cv::Mat& cells, int cell_px, int margin_px, Surround surround) {
  const int n = cells.cols * cell_px;
  const int size = n + 2 * margin_px;
  // kUnknown: the strip is dark like the border, so the border stays uniformly dark up to
  // its outer edge after the blur (no gradient there), and is left out of the compared pixels.
  const bool plate = surround == Surround::kLightPlate;
  cv::Mat model(size, size, CV_64F, cv::Scalar(plate ? 1.0 : 0.0));
  for (int r = 0; r < cells.rows; ++r) {
    for (int c = 0; c < cells.cols; ++c) {
      model(cv::Rect(margin_px + c * cell_px, margin_px + r * cell_px, cell_px, cell_px))
          .setTo(cells.at<std::uint8_t>(r, c) != 0 ? 1.0 : 0.0);
    }
  }
  // A little blur: the image of a marker is never sharper than a pixel, and the model's
  // gradients then reach a pixel either side of each edge.
  cv::GaussianBlur(model, model, cv::Size(0, 0), 1.0);
  cv::Mat gx;
  cv::Mat gy;
  cv::Sobel(model, gx, CV_64F, 1, 0, 3, 1.0 / 8);
  cv::Sobel(model, gy, CV_64F, 0, 1, 3, 1.0 / 8);
  // Pixel centres at integer coordinates: the square's edges are half a pixel before its first
  // dark pixel and after its last.
  const auto m = static_cast<float>(margin_px) - 0.5F;
  const auto e = static_cast<float>(margin_px + n) - 0.5F;
  square_ = {{m, m}, {e, m}, {e, e}, {m, e}};
  centre_ = {(size - 1) / 2.0, (size - 1) / 2.0};
  std::vector<double> values;
  // Without the plate, the outermost pixel of the border is left out too: in the image it is
  // blurred with whatever lies outside.
  const int first = plate ? 1 : margin_px + 1;
  const int last = plate ? size - 2 : margin_px + n - 2;
  for (int v = first; v <= last; ++v) {
    for (int u = first; u <= last; ++u) {
      const cv::Point2d x(u - centre_.x, v - centre_.y);
      const double dx = gx.at<double>(v, u);
      const double dy = gy.at<double>(v, u);
      if (plate) {
        // d W(x; p) / dp at p = 0, for H = I + [p0 p1 p2; p3 p4 p5; p6 p7 0].
        sd_.push_back({dx * x.x, dx * x.y, dx, dy * x.x, dy * x.y, dy,
                       -dx * x.x * x.x - dy * x.x * x.y, -dx * x.x * x.y - dy * x.y * x.y});
      } else {
        // A similarity of the model, H = [1+p0 -p1 p2; p1 1+p0 p3; 0 0 1]: the predicted
        // quad's perspective is kept (the inside's edges alone fix it poorly).
        sd_.push_back({dx * x.x + dy * x.y, -dx * x.y + dy * x.x, dx, dy, 0, 0, 0, 0});
      }
      points_.push_back(x);
      values.push_back(model.at<double>(v, u));
    }
  }
  // Zero mean, unit norm (the normalised correlation's model); its steepest-descent images
  // scaled alike and without their mean (a change of brightness is not a motion).
  double mean = 0.0;
  for (double t : values) mean += t / static_cast<double>(values.size());
  double norm = 0.0;
  for (double t : values) norm += (t - mean) * (t - mean);
  norm = std::sqrt(norm);
  for (double t : values) model_.push_back((t - mean) / norm);
  std::array<double, 8> sd_mean{};
  for (const auto& s : sd_) {
    for (std::size_t k = 0; k < 8; ++k) sd_mean[k] += s[k] / static_cast<double>(sd_.size());
  }
  cv::Matx<double, 8, 8> hessian = cv::Matx<double, 8, 8>::zeros();
  for (auto& s : sd_) {
    for (std::size_t k = 0; k < 8; ++k) s[k] = (s[k] - sd_mean[k]) / norm;
    for (int i = 0; i < 8; ++i) {
      for (int j = 0; j < 8; ++j) {
        hessian(i, j) += s[static_cast<std::size_t>(i)] * s[static_cast<std::size_t>(j)];
      }
    }
  }
  similarity_ = !plate;
  if (similarity_) {
    cv::Matx44d h4;
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 4; ++j) h4(i, j) = hessian(i, j);
    }
    const cv::Matx44d inv = h4.inv(cv::DECOMP_CHOLESKY);
    hessian_inverse_ = cv::Matx<double, 8, 8>::zeros();
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 4; ++j) hessian_inverse_(i, j) = inv(i, j);
    }
  } else {
    hessian_inverse_ = hessian.inv(cv::DECOMP_CHOLESKY);
  }
}

std::optional<MarkerModel::Alignment> MarkerModel::Align(const cv::Mat& gray,
                                                         const std::vector<cv::Point2f>& corners,
                                                         int max_iterations) const {
  std::vector<cv::Point2f> centred;
  for (const auto& c : square_) {
    centred.emplace_back(static_cast<float>(c.x - centre_.x), static_cast<float>(c.y - centre_.y));
  }
  cv::Matx33d h = cv::Matx33d(cv::getPerspectiveTransform(centred, corners));
  std::vector<double> image(points_.size());
  // The image at the model's points through h, zero mean and unit norm; false when a point
  // leaves the image.
  auto sample = [&]() {
    double mean = 0.0;
    for (std::size_t i = 0; i < points_.size(); ++i) {
      const cv::Point2d y = Apply(h, points_[i]);
      if (!(y.x >= 0 && y.y >= 0 && y.x < gray.cols - 1 && y.y < gray.rows - 1)) return false;
      const int u = static_cast<int>(y.x);
      const int v = static_cast<int>(y.y);
      const double a = y.x - u;
      const double b = y.y - v;
      const std::uint8_t* row0 = gray.ptr<std::uint8_t>(v) + u;
      const std::uint8_t* row1 = gray.ptr<std::uint8_t>(v + 1) + u;
      image[i] =
          (1 - b) * ((1 - a) * row0[0] + a * row0[1]) + b * ((1 - a) * row1[0] + a * row1[1]);
      mean += image[i];
    }
    mean /= static_cast<double>(image.size());
    double norm = 0.0;
    for (double& x : image) {
      x -= mean;
      norm += x * x;
    }
    if (!(norm > 1e-9)) return false;
    norm = std::sqrt(norm);
    for (double& x : image) x /= norm;
    return true;
  };
  for (int it = 0; it < max_iterations; ++it) {
    if (!sample()) return std::nullopt;
    cv::Vec<double, 8> b = cv::Vec<double, 8>::zeros();
    for (std::size_t i = 0; i < points_.size(); ++i) {
      const double err = image[i] - model_[i];
      for (std::size_t k = 0; k < 8; ++k) b[static_cast<int>(k)] += sd_[i][k] * err;
    }
    const cv::Vec<double, 8> dp = hessian_inverse_ * b;
    const cv::Matx33d step =
        similarity_ ? cv::Matx33d(1 + dp[0], -dp[1], dp[2], dp[1], 1 + dp[0], dp[3], 0, 0, 1)
                    : cv::Matx33d(1 + dp[0], dp[1], dp[2], dp[3], 1 + dp[4], dp[5], dp[6], dp[7], 1);
    double moved = 0.0;
    for (const auto& c : centred) {
      const cv::Point2d p(c.x, c.y);
      moved = std::max(moved, cv::norm(Apply(step, p) - p));
    }
    h = h * step.inv();
    if (!(moved < 1e3)) return std::nullopt;  // degenerate
    if (moved < kConvergedPx) break;
  }
  if (!sample()) return std::nullopt;
  Alignment a;
  for (std::size_t i = 0; i < points_.size(); ++i) a.correlation += image[i] * model_[i];
  for (const auto& c : centred) {
    const cv::Point2d y = Apply(h, cv::Point2d(c.x, c.y));
    a.corners.emplace_back(static_cast<float>(y.x), static_cast<float>(y.y));
  }
  return a;
}

}  // namespace brids::perception
