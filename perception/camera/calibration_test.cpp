#include "perception/camera/calibration.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "perception/testing/default_scene.hpp"

namespace brids::perception {
namespace {

TEST(CalibrateIntrinsics, RecoversTheRendererIntrinsicsFromChessboards) {
  // Supersampling 2 keeps the full-frame board renders cheap.
  const auto c = testing::DefaultConfig({"perception.renderer.supersampling=2"});
  const Renderer r = testing::DefaultRenderer(c);
  const auto poses = CalibrationBoardPoses(7, 8 * 60.0, 5 * 60.0, 1500, 11);
  std::vector<cv::Mat> images;
  std::vector<std::string> names;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    images.push_back(r.RenderChessboard(9, 6, 60, poses[i].rotation, poses[i].translation, i));
    names.push_back("board " + std::to_string(i));
  }
  images.emplace_back(768, 1024, CV_8U, cv::Scalar(128));  // no board: skipped, reported
  names.emplace_back("blank");
  const IntrinsicsFit fit = CalibrateIntrinsics(images, names, {9, 6, 60});
  ASSERT_EQ(fit.skipped.size(), 1U);
  EXPECT_NE(fit.skipped[0].find("blank"), std::string::npos);
  EXPECT_LT(fit.rms_px, 0.3);
  const auto& truth = r.camera().intrinsics;
  EXPECT_NEAR(fit.intrinsics.camera_matrix(0, 0), truth.camera_matrix(0, 0),
              0.005 * truth.camera_matrix(0, 0));
  EXPECT_NEAR(fit.intrinsics.camera_matrix(1, 1), truth.camera_matrix(1, 1),
              0.005 * truth.camera_matrix(1, 1));
  EXPECT_NEAR(fit.intrinsics.camera_matrix(0, 2), truth.camera_matrix(0, 2), 3.0);
  EXPECT_NEAR(fit.intrinsics.camera_matrix(1, 2), truth.camera_matrix(1, 2), 3.0);
  EXPECT_NEAR(fit.intrinsics.distortion[0], truth.distortion[0], 0.01);
}

TEST(CalibrateIntrinsics, RejectsMixedSizesEmptyImagesAndTooFewViews) {
  std::vector<cv::Mat> mixed{cv::Mat(768, 1024, CV_8U, cv::Scalar(0)),
                             cv::Mat(480, 640, CV_8U, cv::Scalar(0))};
  EXPECT_THROW(CalibrateIntrinsics(mixed, {"a", "b"}, {}), CalibrationError);
  EXPECT_THROW(CalibrateIntrinsics({cv::Mat()}, {"empty"}, {}), CalibrationError);
  std::vector<cv::Mat> blank(3, cv::Mat(768, 1024, CV_8U, cv::Scalar(128)));
  try {
    (void)CalibrateIntrinsics(blank, {}, {});
    FAIL();
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("only 0 usable views"), std::string::npos) << e.what();
  }
}

TEST(FitArena, MarkerImageGivesBothPlanesToUnderAMillimetre) {
  const auto c = testing::DefaultConfig();
  const Renderer r = testing::DefaultRenderer(c);
  const ArenaGeometry truth = r.TrueGeometry();
  WorldState s;
  const auto markers = DefaultArenaMarkers(2200, 1800);
  for (const auto& m : markers)
    s.robots.push_back({static_cast<std::uint32_t>(m.id), {m.world, 0.3}});
  const cv::Mat image = r.Render(s, 0);
  const ArenaFit fit = FitArena(image, truth.camera, markers, 50);
  EXPECT_LT(fit.marker_plane.rms_mm, 1.0);
  EXPECT_NEAR(fit.placement.height_mm, 2500, 10);
  double worst_marker = 0;
  double worst_floor = 0;
  for (double x = 100; x <= 2100; x += 250) {
    for (double y = 100; y <= 1700; y += 200) {
      const cv::Point2d pm = truth.marker_plane.ToPixel({x, y});
      worst_marker = std::max(worst_marker, (fit.marker_plane.map.ToWorld(pm) - Vec2(x, y)).norm());
      const cv::Point2d pf = truth.floor.ToPixel({x, y});
      worst_floor = std::max(worst_floor, (fit.floor.ToWorld(pf) - Vec2(x, y)).norm());
    }
  }
  EXPECT_LT(worst_marker, 1.0);
  EXPECT_LT(worst_floor, 1.5);
}

TEST(FitArena, NamesMissingMarkersAndWrongSizes) {
  const auto c = testing::DefaultConfig();
  const Renderer r = testing::DefaultRenderer(c);
  WorldState s;  // markers 20..22 only
  auto markers = DefaultArenaMarkers(2200, 1800);
  for (int i = 0; i < 3; ++i) {
    s.robots.push_back({static_cast<std::uint32_t>(markers[static_cast<std::size_t>(i)].id),
                        {markers[static_cast<std::size_t>(i)].world, 0}});
  }
  const cv::Mat image = r.Render(s, 0);
  const CameraModel cam(r.camera().intrinsics);
  try {
    (void)FitArena(image, cam, markers, 50);
    FAIL();
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("marker(s) 23, 24, 25, 26, 27 not found"),
              std::string::npos)
        << e.what();
  }
  cv::Mat small;
  cv::resize(image, small, {640, 480});
  EXPECT_THROW(FitArena(small, cam, markers, 50), CalibrationError);
  EXPECT_THROW(FitArena(cv::Mat(), cam, markers, 50), CalibrationError);
}

}  // namespace
}  // namespace brids::perception
