#include "perception/camera/camera_model.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <utility>

#include "idl/core/random_stream.hpp"
#include "perception/testing/default_scene.hpp"

namespace brids::perception {
namespace {

std::filesystem::path TempDir(const std::string& name) {
  const auto dir = std::filesystem::path(BRIDS_BINARY_DIR) / "test_tmp" / "perception" / name;
  std::filesystem::create_directories(dir);
  return dir;
}

Intrinsics Distorted() {
  Intrinsics in;
  in.image_size = {1024, 768};
  in.camera_matrix = cv::Matx33d(1068, 0, 511.5, 0, 1070, 383.5, 0, 0, 1);
  in.distortion = {-0.05, 0.01, 0.001, -0.0005, 0.0};
  return in;
}

TEST(CameraModel, UndistortInvertsDistortAcrossTheImage) {
  const CameraModel cam(Distorted());
  for (int v = 0; v <= 768; v += 64) {
    for (int u = 0; u <= 1024; u += 64) {
      const cv::Point2d ideal(u, v);
      const cv::Point2d back = cam.Undistort(cam.Distort(ideal));
      EXPECT_NEAR(back.x, ideal.x, 1e-6);
      EXPECT_NEAR(back.y, ideal.y, 1e-6);
    }
  }
  // Distortion really moves the corners (barrel: towards the centre).
  const cv::Point2d corner = cam.Distort({0, 0});
  EXPECT_GT(corner.x, 1.0);
  EXPECT_GT(corner.y, 1.0);
}

TEST(CameraModel, RejectsUnusableIntrinsics) {
  Intrinsics in = Distorted();
  in.camera_matrix(0, 0) = -1;
  EXPECT_THROW(CameraModel{in}, CalibrationError);
  in = Distorted();
  in.image_size = {0, 768};
  EXPECT_THROW(CameraModel{in}, CalibrationError);
  in = Distorted();
  in.distortion[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(CameraModel{in}, CalibrationError);
}

TEST(PlaneMap, RoundTripsAndRejectsSingular) {
  const PlaneMap map(cv::Matx33d(2.1, 0.01, -1000, 0.02, -2.2, 900, 1e-6, 2e-6, 1), 50);
  const Vec2 w = map.ToWorld({300.5, 200.25});
  const cv::Point2d p = map.ToPixel(w);
  EXPECT_NEAR(p.x, 300.5, 1e-9);
  EXPECT_NEAR(p.y, 200.25, 1e-9);
  EXPECT_THROW(PlaneMap(cv::Matx33d::zeros(), 0), CalibrationError);
}

TEST(FitPlaneMap, RecoversTheTrueMapFromNoisyPoints) {
  const auto c = testing::DefaultConfig();
  const ArenaGeometry truth = testing::DefaultGeometry(c);
  RandomStream rng(3, "fit_plane_test");
  std::vector<cv::Point2d> ideal;
  std::vector<Vec2> world;
  for (int i = 0; i < 12; ++i) {
    const Vec2 w(rng.Uniform(0, 2200), rng.Uniform(0, 1800));
    const cv::Point2d p = truth.marker_plane.ToPixel(w);
    ideal.emplace_back(p.x + rng.Normal(0, 0.05), p.y + rng.Normal(0, 0.05));
    world.push_back(w);
  }
  const PlaneFit fit = FitPlaneMap(ideal, world, 50);
  EXPECT_LT(fit.rms_mm, 0.5);
  for (double x = 0; x <= 2200; x += 550) {
    for (double y = 0; y <= 1800; y += 450) {
      const cv::Point2d p = truth.marker_plane.ToPixel({x, y});
      EXPECT_LT((fit.map.ToWorld(p) - Vec2(x, y)).norm(), 0.5) << x << "," << y;
    }
  }
}

TEST(FitPlaneMap, RejectsTooFewMismatchedOrCollinearPoints) {
  const std::vector<cv::Point2d> three{{0, 0}, {1, 0}, {0, 1}};
  const std::vector<Vec2> wthree{{0, 0}, {1, 0}, {0, 1}};
  EXPECT_THROW(FitPlaneMap(three, wthree, 0), CalibrationError);
  EXPECT_THROW(FitPlaneMap(three, {{0, 0}}, 0), CalibrationError);
  const std::vector<cv::Point2d> line{{0, 0}, {1, 1}, {2, 2}, {3, 3}};
  const std::vector<Vec2> wline{{0, 0}, {1, 1}, {2, 2}, {3, 3}};
  EXPECT_THROW(FitPlaneMap(line, wline, 0), CalibrationError);
}

TEST(DerivePlaneMap, FloorFromMarkerPlaneMatchesTheTrueFloor) {
  const auto c = testing::DefaultConfig();
  const ArenaGeometry truth = testing::DefaultGeometry(c);
  const PlaneMap floor = DerivePlaneMap(truth.camera, truth.marker_plane, 0.0);
  for (int v = 0; v < 768; v += 96) {
    for (int u = 0; u < 1024; u += 128) {
      EXPECT_LT(
          (floor.ToWorld({u * 1.0, v * 1.0}) - truth.floor.ToWorld({u * 1.0, v * 1.0})).norm(),
          1e-6);
    }
  }
  const CameraPlacement above = PlacementAbove(truth.camera, floor);
  EXPECT_NEAR(above.height_mm, c.perception().renderer().camera_height_mm(), 1e-6);
  EXPECT_NEAR(above.nadir.x(), 1100, 1e-6);
  EXPECT_NEAR(above.nadir.y(), 900, 1e-6);
  // The height model matters: at the arena edge the two planes differ by centimetres.
  const cv::Point2d edge = truth.marker_plane.ToPixel({100, 100});
  EXPECT_GT((truth.floor.ToWorld(edge) - Vec2(100, 100)).norm(), 20.0);
}

TEST(CalibrationFiles, RoundTrip) {
  const auto dir = TempDir("files");
  const Intrinsics in = Distorted();
  SaveIntrinsics(dir / "i.yaml", in, 0.1);
  const Intrinsics back = LoadIntrinsics(dir / "i.yaml");
  EXPECT_EQ(back.image_size, in.image_size);
  for (int i = 0; i < 9; ++i) EXPECT_DOUBLE_EQ(back.camera_matrix.val[i], in.camera_matrix.val[i]);
  for (int i = 0; i < 5; ++i) EXPECT_DOUBLE_EQ(back.distortion[i], in.distortion[i]);
  const auto c = testing::DefaultConfig();
  const ArenaGeometry truth = testing::DefaultGeometry(c);
  SavePlaneMaps(dir / "h.yaml", truth.marker_plane, truth.floor, 0.2);
  const PlaneMaps maps = LoadPlaneMaps(dir / "h.yaml");
  EXPECT_DOUBLE_EQ(maps.marker_plane.height_mm(), 50);
  EXPECT_LT((maps.floor.ToWorld({10, 20}) - truth.floor.ToWorld({10, 20})).norm(), 1e-9);
}

// The tracker's geometry follows the file's camera pose at the configured robots' height; a
// file made for robots at another height (e.g. the old single plane with floor markers,
// marker_height_mm 0) is refused naming both heights.
TEST(CalibrationFiles, TrackerGeometryFollowsThePoseAndRefusesAnotherRobotHeight) {
  const auto dir = TempDir("robot_height");
  const auto c = testing::DefaultConfig();
  const ArenaGeometry truth = testing::DefaultGeometry(c);
  SaveIntrinsics(dir / "i.yaml", truth.camera.intrinsics(), 0.1);
  const PlacedCamera placed = OverheadCamera(c.perception().renderer(), 2200, 1800);
  const CameraPose pose{placed.rotation, placed.translation};
  SavePlaneMaps(dir / "with_pose.yaml", truth.marker_plane, truth.floor, 0.1, pose);
  const PlaneMaps maps = LoadPlaneMaps(dir / "with_pose.yaml");
  ASSERT_TRUE(maps.pose.has_value());
  EXPECT_LT(cv::norm(maps.pose->translation - pose.translation), 1e-9);
  const ArenaGeometry g = LoadArenaGeometry(dir / "i.yaml", dir / "with_pose.yaml", 50.0);
  // An old file (no pose), planes at the floor only: robots at 50 mm are refused.
  SavePlaneMaps(dir / "floor_only.yaml", truth.floor, truth.floor, 0.1);
  for (const auto& [file, mm] :
       {std::pair{dir / "with_pose.yaml", 30.0}, std::pair{dir / "floor_only.yaml", 50.0}}) {
    try {
      (void)LoadArenaGeometry(dir / "i.yaml", file, mm);
      ADD_FAILURE() << file << " accepted for " << mm << " mm";
    } catch (const CalibrationError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(file.filename().string()), std::string::npos) << what;
      EXPECT_NE(
          what.find("perception.aruco.marker_height_mm is " + std::to_string(static_cast<int>(mm))),
          std::string::npos)
          << what;
      EXPECT_NE(what.find(mm == 30.0 ? "at 50 mm" : "at 0 mm"), std::string::npos) << what;
    }
  }
  // A file without the pose (written before it was stored) still works: pose from the plane.
  SavePlaneMaps(dir / "no_pose.yaml", truth.marker_plane, truth.floor, 0.1);
  const ArenaGeometry old = LoadArenaGeometry(dir / "i.yaml", dir / "no_pose.yaml", 50.0);
  for (double x = 100; x <= 2100; x += 500) {
    for (double y = 100; y <= 1700; y += 400) {
      const cv::Point2d px = truth.marker_plane.ToPixel({x, y});
      EXPECT_LT((g.marker_plane.ToWorld(px) - Vec2(x, y)).norm(), 1e-6);
      EXPECT_LT((old.marker_plane.ToWorld(px) - Vec2(x, y)).norm(), 1e-6);
      const cv::Point2d pf = truth.floor.ToPixel({x, y});
      EXPECT_LT((g.floor.ToWorld(pf) - Vec2(x, y)).norm(), 1e-6);
      EXPECT_LT((old.floor.ToWorld(pf) - Vec2(x, y)).norm(), 1e-6);
    }
  }
}

void ExpectLoadError(const std::filesystem::path& file, const std::string& needle) {
  try {
    (void)LoadIntrinsics(file);
    FAIL() << "no error for " << file;
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(file.filename().string()), std::string::npos) << e.what();
  }
}

TEST(CalibrationFiles, WrongShapesAndBadFilesAreNamed) {
  const auto dir = TempDir("bad_files");
  ExpectLoadError(dir / "missing.yaml", "does not exist");
  { std::ofstream(dir / "garbage.yaml") << "\x01\x02 not yaml {{{"; }
  ExpectLoadError(dir / "garbage.yaml", "garbage.yaml");
  {
    cv::FileStorage fs((dir / "shape.yaml").string(), cv::FileStorage::WRITE);
    fs << "image_width" << 1024 << "image_height" << 768;
    fs << "camera_matrix" << cv::Mat(cv::Matx23d(1, 0, 0, 0, 1, 0));
    fs << "distortion_coefficients" << cv::Mat(cv::Vec<double, 5>());
  }
  ExpectLoadError(dir / "shape.yaml", "'camera_matrix' must be 3x3, got 2x3");
  {
    cv::FileStorage fs((dir / "nodist.yaml").string(), cv::FileStorage::WRITE);
    fs << "image_width" << 1024 << "image_height" << 768;
    fs << "camera_matrix" << cv::Mat(cv::Matx33d::eye());
  }
  ExpectLoadError(dir / "nodist.yaml", "missing node 'distortion_coefficients'");
  // A homography file given as intrinsics and vice versa.
  const auto c = testing::DefaultConfig();
  const ArenaGeometry truth = testing::DefaultGeometry(c);
  SavePlaneMaps(dir / "h.yaml", truth.marker_plane, truth.floor, 0.2);
  ExpectLoadError(dir / "h.yaml", "image_width");
  SaveIntrinsics(dir / "i.yaml", Distorted(), 0.1);
  EXPECT_THROW((void)LoadPlaneMaps(dir / "i.yaml"), CalibrationError);
}

}  // namespace
}  // namespace brids::perception
