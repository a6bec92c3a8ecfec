#include "perception/camera/calibration.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <opencv2/imgproc.hpp>
#include <utility>

#include "perception/testing/default_scene.hpp"

namespace brids::perception {
namespace {

// Seven rendered chessboard views (2x supersampling keeps the full-frame renders cheap) and one
// image of the default arena markers (ids 20..27 on robots at 50 mm), shared by the tests.
class Boards : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    config_ = new config::Config(testing::DefaultConfig({"perception.renderer.supersampling=2"}));
    renderer_ = new Renderer(testing::DefaultRenderer(*config_));
    const auto poses = CalibrationBoardPoses(7, 8 * 60.0, 5 * 60.0, 1500, 11);
    images_ = new std::vector<cv::Mat>;
    names_ = new std::vector<std::string>;
    for (std::size_t i = 0; i < poses.size(); ++i) {
      images_->push_back(
          renderer_->RenderChessboard(9, 6, 60, poses[i].rotation, poses[i].translation, i));
      names_->push_back("board " + std::to_string(i));
    }
    WorldState s;
    for (const auto& m : DefaultArenaMarkers(2200, 1800)) {
      s.robots.push_back({static_cast<std::uint32_t>(m.id), {m.world, 0.3}});
    }
    arena_ = new cv::Mat(renderer_->Render(s, 0));
  }
  static void TearDownTestSuite() {
    delete arena_;
    delete names_;
    delete images_;
    delete renderer_;
    delete config_;
  }

  // Worst and rms error (mm) over the arena of the robots' marker plane of an arena fit made
  // with 'intrinsics', against the renderer's true plane.
  static std::pair<double, double> RobotPlaneError(const Intrinsics& intrinsics) {
    const ArenaGeometry truth = renderer_->TrueGeometry();
    const CameraModel cam(intrinsics);
    const ArenaFit fit = FitArena(*arena_, cam, DefaultArenaMarkers(2200, 1800), 50);
    double worst = 0;
    double sum = 0;
    int n = 0;
    for (double x = 100; x <= 2100; x += 250) {
      for (double y = 100; y <= 1700; y += 200) {
        const cv::Point2d observed = truth.MarkerPlaneToPixel({x, y});
        const double e = (fit.marker_plane.ToWorld(cam.Undistort(observed)) - Vec2(x, y)).norm();
        worst = std::max(worst, e);
        sum += e * e;
        ++n;
      }
    }
    return {worst, std::sqrt(sum / n)};
  }

  static config::Config* config_;
  static Renderer* renderer_;
  static std::vector<cv::Mat>* images_;
  static std::vector<std::string>* names_;
  static cv::Mat* arena_;
};
config::Config* Boards::config_ = nullptr;
Renderer* Boards::renderer_ = nullptr;
std::vector<cv::Mat>* Boards::images_ = nullptr;
std::vector<std::string>* Boards::names_ = nullptr;
cv::Mat* Boards::arena_ = nullptr;

TEST_F(Boards, RecoverTheRendererIntrinsics) {
  std::vector<cv::Mat> images = *images_;
  std::vector<std::string> names = *names_;
  images.emplace_back(768, 1024, CV_8U, cv::Scalar(128));  // no board: skipped, reported
  names.emplace_back("blank");
  const IntrinsicsFit fit = CalibrateIntrinsics(images, names, {9, 6, 60});
  ASSERT_EQ(fit.skipped.size(), 1U);
  EXPECT_NE(fit.skipped[0].find("blank"), std::string::npos);
  EXPECT_LT(fit.rms_px, 0.3);
  ASSERT_EQ(fit.views.size(), 7U);
  for (const auto& v : fit.views) {
    EXPECT_FALSE(v.dropped) << v.name;
    EXPECT_GT(v.rms_px, 0.0) << v.name;
    EXPECT_LT(v.rms_px, 0.3) << v.name;
  }
  const auto& truth = renderer_->camera().intrinsics;
  EXPECT_NEAR(fit.intrinsics.camera_matrix(0, 0), truth.camera_matrix(0, 0),
              0.005 * truth.camera_matrix(0, 0));
  EXPECT_NEAR(fit.intrinsics.camera_matrix(1, 1), truth.camera_matrix(1, 1),
              0.005 * truth.camera_matrix(1, 1));
  EXPECT_NEAR(fit.intrinsics.camera_matrix(0, 2), truth.camera_matrix(0, 2), 3.0);
  EXPECT_NEAR(fit.intrinsics.camera_matrix(1, 2), truth.camera_matrix(1, 2), 3.0);
  EXPECT_NEAR(fit.intrinsics.distortion[0], truth.distortion[0], 0.01);
}

// The bad view: three corners of one view shifted by 12 px (a square at ~12 px per
// square, as OpenCV's corner finder mislabels them). The check finds it by its residual alone.
TEST_F(Boards, AViewWithShiftedCornersIsDroppedAndNamedAndTheFitIsTheCleanOne) {
  const ChessboardSpec spec{9, 6, 60};
  const ChessboardViews clean = FindChessboards(*images_, *names_, spec);
  ASSERT_EQ(clean.views.size(), 7U);
  ChessboardViews bad = clean;
  for (const std::size_t k : {21U, 22U, 23U}) bad.views[4].corners[k].x += 12.0F;
  const IntrinsicsFit reference = CalibrateViews(clean, spec);
  const IntrinsicsFit fit = CalibrateViews(bad, spec);
  // What the old code did: every view used.
  const IntrinsicsFit unchecked = CalibrateViews(bad, spec, {1e9, 1e9, 3});
  ASSERT_EQ(fit.views.size(), 7U);
  for (std::size_t i = 0; i < fit.views.size(); ++i) {
    EXPECT_EQ(fit.views[i].dropped, i == 4) << fit.views[i].name << " " << fit.views[i].rms_px;
  }
  EXPECT_EQ(fit.views[4].name, "board 4");
  EXPECT_GT(fit.views[4].rms_px, fit.views[4].limit_px);
  EXPECT_EQ(fit.views_used, 6);
  EXPECT_EQ(unchecked.views_used, 7);
  const auto [clean_worst, clean_rms] = RobotPlaneError(reference.intrinsics);
  const auto [fit_worst, fit_rms] = RobotPlaneError(fit.intrinsics);
  const auto [bad_worst, bad_rms] = RobotPlaneError(unchecked.intrinsics);
  std::cout << "robot plane error: clean " << clean_rms << " mm rms (max " << clean_worst
            << "), bad view dropped " << fit_rms << " (max " << fit_worst << "), bad view used "
            << bad_rms << " (max " << bad_worst << "); reprojection " << reference.rms_px << " / "
            << fit.rms_px << " / " << unchecked.rms_px << " px\n";
  // Back to the clean figure, which the bad view spoilt.
  EXPECT_LT(fit_rms, clean_rms * 1.1 + 0.02);
  EXPECT_GT(bad_rms, clean_rms * 2.0);
  // Asking for all seven views: refused, the dropped view named, with advice.
  try {
    (void)CalibrateViews(bad, spec, {3.0, 0.5, 7});
    FAIL() << "no error";
  } catch (const CalibrationError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("only 6 usable views, need at least 7"), std::string::npos) << what;
    EXPECT_NE(what.find("dropped as outliers: board 4"), std::string::npos) << what;
    EXPECT_NE(what.find("--outlier-ratio"), std::string::npos) << what;
  }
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

// Worst error (mm) over the arena of 'map' against the true map of the same plane.
double WorstError(const PlaneMap& map, const PlaneMap& truth) {
  double worst = 0;
  for (double x = 100; x <= 2100; x += 250) {
    for (double y = 100; y <= 1700; y += 200) {
      worst = std::max(worst, (map.ToWorld(truth.ToPixel({x, y})) - Vec2(x, y)).norm());
    }
  }
  return worst;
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
  EXPECT_LT(fit.rms_mm, 1.0);
  EXPECT_LT(fit.max_loo_mm, 1.0);
  EXPECT_NEAR(fit.placement.height_mm, 2500, 10);
  EXPECT_LT(WorstError(fit.marker_plane, truth.marker_plane), 1.0);
  EXPECT_LT(WorstError(fit.floor, truth.floor), 1.5);
}

// Reference markers flat at their own heights: four glued to the floor inside the arena corners
// (ids 30..33) and two on 120 mm posts at the middle of the long sides (34, 35); robots' markers
// ride at 50 mm. Rendered once for the tests below.
class ReferenceMarkers : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    config_ = new config::Config(testing::DefaultConfig());
    renderer_ = new Renderer(testing::DefaultRenderer(*config_));
    WorldState s;
    for (const ArenaMarker& m : All()) {
      ReferenceMarkerState r;
      r.marker_id = static_cast<std::uint32_t>(m.id);
      r.centre = m.world;
      r.height_mm = m.height_mm;
      r.theta = 0.1 * m.id;
      s.reference_markers.push_back(r);
    }
    image_ = new cv::Mat(renderer_->Render(s, 0));
  }
  static void TearDownTestSuite() {
    delete image_;
    delete renderer_;
    delete config_;
  }
  static std::vector<ArenaMarker> Floor() {
    return {{30, {100, 100}, 0}, {31, {2100, 100}, 0}, {32, {2100, 1700}, 0}, {33, {100, 1700}, 0}};
  }
  static std::vector<ArenaMarker> All() {
    auto m = Floor();
    m.push_back({34, {1100, 150}, 120});
    m.push_back({35, {1100, 1650}, 120});
    return m;
  }
  static config::Config* config_;
  static Renderer* renderer_;
  static cv::Mat* image_;
};
config::Config* ReferenceMarkers::config_ = nullptr;
Renderer* ReferenceMarkers::renderer_ = nullptr;
cv::Mat* ReferenceMarkers::image_ = nullptr;

// The lab: 4 markers on the floor, robots' markers at 50 mm. The old single plane put
// the robots 8.8 mm off (rms over a clip); the pose from the floor markers gives the robots'
// plane at 50 mm.
TEST_F(ReferenceMarkers, FloorMarkersGiveTheRobotsPlaneAt50mm) {
  const ArenaGeometry truth = renderer_->TrueGeometry();
  const ArenaFit fit = FitArena(*image_, truth.camera, Floor(), 50);
  std::cout << "floor markers: camera " << fit.placement.height_mm << " mm, robot plane worst "
            << WorstError(fit.marker_plane, truth.marker_plane) << " mm, leave-one-out max "
            << fit.max_loo_mm << " mm\n";
  EXPECT_NEAR(fit.placement.height_mm, 2500, 5);
  EXPECT_NEAR(fit.marker_plane.height_mm(), 50, 1e-12);
  EXPECT_LT(WorstError(fit.marker_plane, truth.marker_plane), 1.0);
  EXPECT_LT(WorstError(fit.floor, truth.floor), 1.0);
  EXPECT_LT(fit.max_loo_mm, 2.0);
  EXPECT_EQ(ArenaFitProblem(fit, Floor(), 3.0), "");
}

TEST_F(ReferenceMarkers, MarkersAtDifferentHeightsGiveOnePose) {
  const ArenaGeometry truth = renderer_->TrueGeometry();
  const ArenaFit fit = FitArena(*image_, truth.camera, All(), 50);
  EXPECT_NEAR(fit.placement.height_mm, 2500, 5);
  EXPECT_LT(WorstError(fit.marker_plane, truth.marker_plane), 1.0);
  EXPECT_LT(fit.max_loo_mm, 2.0);
  // The same markers all taken at one height do not fit.
  auto flat = All();
  for (auto& m : flat) m.height_mm = 0;
  EXPECT_GT(FitArena(*image_, truth.camera, flat, 50).max_loo_mm, 3.0);
}

// The lens model with its first radial coefficient's sign flipped: the pose from the four floor
// markers' centres absorbs it (the camera moves up; the leave-one-out check still agrees), but
// every marker then measures smaller than printed (70 mm, the renderer's default side).
TEST_F(ReferenceMarkers, AFlippedLensShowsInTheMarkersSizeNotInTheLeaveOneOut) {
  const ArenaGeometry truth = renderer_->TrueGeometry();
  const ArenaFit good = FitArena(*image_, truth.camera, Floor(), 50);
  Intrinsics flipped_k1 = truth.camera.intrinsics();
  flipped_k1.distortion[0] = -flipped_k1.distortion[0];
  ASSERT_NE(flipped_k1.distortion[0], 0.0);
  const ArenaFit bad = FitArena(*image_, CameraModel(flipped_k1), Floor(), 50);
  for (std::size_t i = 0; i < good.markers.size(); ++i) {
    std::cout << "marker " << good.markers[i].id << ": side " << good.markers[i].side_mm
              << " mm, with k1 flipped " << bad.markers[i].side_mm << " mm\n";
    // Within 2 %: the detector's corners sit ~0.25 px inside the blurred black square (measured
    // -1.3 to -1.7 % here, -0.6 to -1.5 % on tests/equipment's independent clips).
    EXPECT_NEAR(good.markers[i].side_mm, 70.0, 1.4);
    EXPECT_LT(bad.markers[i].side_mm, 70.0 * (1 - 0.03));
  }
  std::cout << "k1 flipped: camera " << bad.placement.height_mm << " mm, leave-one-out max "
            << bad.max_loo_mm << " mm\n";
  EXPECT_EQ(ArenaFitProblem(bad, Floor(), 3.0), "");  // what the old check saw: nothing
  EXPECT_EQ(MarkerSizeProblem(good, 70.0, 0.025), "");
  const std::string problem = MarkerSizeProblem(bad, 70.0, 0.025);
  EXPECT_NE(problem.find("per side through this fit, printed 70.0 mm"), std::string::npos)
      << problem;
  EXPECT_NE(problem.find("distortion coefficients"), std::string::npos) << problem;
  // A printed side given wrong is refused the same way, naming the flag.
  EXPECT_NE(MarkerSizeProblem(good, 80.0, 0.025).find("--reference-marker-mm"),
            std::string::npos);
}

// One reference marker given 30 mm off: each leave-one-out prediction sees it.
TEST_F(ReferenceMarkers, LeaveOneOutRefusesAMarkerGivenAtTheWrongPlace) {
  const ArenaGeometry truth = renderer_->TrueGeometry();
  for (const auto& [markers, wrong] : {std::pair{Floor(), 2U}, std::pair{All(), 1U}}) {
    auto given = markers;
    given[wrong].world += Vec2(30, 0);
    const ArenaFit fit = FitArena(*image_, truth.camera, given, 50);
    // Four markers: the fit itself is exact (the printed rms of the old code checked nothing).
    std::cout << given.size() << " markers, one 30 mm off: fit rms " << fit.rms_mm
              << " mm, leave-one-out max " << fit.max_loo_mm << " mm\n";
    EXPECT_GT(fit.max_loo_mm, 10.0);
    const std::string problem = ArenaFitProblem(fit, given, 3.0);
    EXPECT_NE(problem.find("mm off (limit --max-loo-mm 3.0)"), std::string::npos) << problem;
    if (given.size() > 4) {
      EXPECT_NE(problem.find("reference marker " + std::to_string(given[wrong].id) + " "),
                std::string::npos)
          << problem;
    }
  }
}

TEST(ParseArenaMarker, TakesAnOptionalHeightAndRefusesNegativeOrAbsurdOnes) {
  const ArenaMarker a = ParseArenaMarker("40,100.5,-20", 50);
  EXPECT_EQ(a.id, 40);
  EXPECT_DOUBLE_EQ(a.world.x(), 100.5);
  EXPECT_DOUBLE_EQ(a.world.y(), -20);
  EXPECT_DOUBLE_EQ(a.height_mm, 50);
  EXPECT_DOUBLE_EQ(ParseArenaMarker("40,1,2,0", 50).height_mm, 0);
  for (const char* bad : {"40,1,2,-5", "40,1,2,5000", "40,1", "40,1,2,", "40;1;2", "40,1,2,3,4"}) {
    try {
      (void)ParseArenaMarker(bad, 50);
      ADD_FAILURE() << bad << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  }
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
