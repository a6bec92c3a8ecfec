// Aligning a marker's known appearance with an image around a predicted quad (issue 16: a robot
// whose marker touches a neighbour's is read where its track predicts it). The same criterion
// as OpenCV's ECC (the zero-mean normalised correlation of the marker's model with the image,
// a homography from model to image), solved inverse-compositionally: the model's gradients
// and Gauss-Newton matrix are computed once per marker, so one alignment costs a few bilinear
// samplings of the model's pixels (cv::findTransformECC spends ~1 ms a call in allocations
// and per-iteration set-up on these 42x42 models).
#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

namespace brids::perception {

class MarkerModel {
 public:
  // What the model says about the image around the marker's black square.
  enum class Surround {
    kLightPlate,  // a light strip of 'margin_px' (the plate): the square's outer edges align
    kUnknown,     // nothing: only the square's inside is compared, so a neighbour's black
                  // border touching this one (no white between) cannot pull an outer edge
                  // outwards; the inner edges (border to light code cells) align it, by a
                  // similarity of the start quad (its perspective kept)
  };
  // 'cells': the marker's cells, black border included (0 dark, non-zero light), drawn at
  // 'cell_px' pixels a cell with a strip of 'margin_px' around it.
  MarkerModel(const cv::Mat& cells, int cell_px, int margin_px,
              Surround surround = Surround::kLightPlate);

  // The four corners of the marker (its black square) in model pixels: top-left, top-right,
  // bottom-right, bottom-left.
  [[nodiscard]] const std::vector<cv::Point2f>& Square() const { return square_; }

  struct Alignment {
    std::vector<cv::Point2f> corners;  // the marker's corners in the image
    double correlation = 0.0;          // zero-mean normalised correlation, -1..1
  };
  // Starts from the homography that maps Square() onto 'corners' (image pixels of 'gray',
  // 8-bit) and refines it for at most 'max_iterations'. nullopt when the model leaves the
  // image or the system is degenerate.
  [[nodiscard]] std::optional<Alignment> Align(const cv::Mat& gray,
                                               const std::vector<cv::Point2f>& corners,
                                               int max_iterations) const;

 private:
  std::vector<cv::Point2f> square_;
  std::vector<cv::Point2d> points_;         // model pixels, centred on the model's middle
  std::vector<double> model_;               // zero-mean, unit-norm model values at points_
  std::vector<std::array<double, 8>> sd_;   // steepest-descent images (zero-mean) at points_
  cv::Matx<double, 8, 8> hessian_inverse_;  // of the steepest-descent images
  cv::Point2d centre_;                      // model pixel of the centred origin
  bool similarity_ = false;                 // 4 parameters (kUnknown) instead of 8
};

}  // namespace brids::perception
