// brids_calibrate: produces the tracker's calibration files.
//   brids_calibrate intrinsics --board 9x6 --square-mm 60 --out intrinsics.yaml img1.png ...
//   brids_calibrate [--config F] [--set perception.aruco.marker_height_mm=50] homography
//                   --intrinsics intrinsics.yaml --image arena.png
//                   [--marker ID,X_MM,Y_MM[,Z_MM] ...] [--reference-height-mm 50]
//                   --out homography.yaml
// intrinsics prints every view's reprojection rms and drops outlier views (named) before the
// final fit. homography solves the camera pose from the reference markers (each on its own
// height), checks it by leave-one-out, and writes the robots' marker plane at
// perception.aruco.marker_height_mm and the floor. Without --marker, the default arena markers
// (ids 20..27, see DefaultArenaMarkers) of a --arena-mm WxH arena are expected.
// g++ 12 reports a false -Wnull-dereference inside CLI11's inlined string splitting.
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "idl/config/command_line.hpp"
#include "idl/config/config_loader.hpp"
#include "perception/camera/calibration.hpp"

namespace {

namespace bp = brids::perception;

std::pair<double, double> ParsePair(const std::string& s, char sep, const std::string& what) {
  std::stringstream ss(s);
  double a = 0;
  double b = 0;
  char c = 0;
  if (!(ss >> a >> c >> b) || c != sep || !ss.eof()) {
    throw CLI::ValidationError(what, "expected A" + std::string(1, sep) + "B, got '" + s + "'");
  }
  return {a, b};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"BRIDS camera calibration: chessboard intrinsics and the camera pose in the arena"};
  app.option_defaults()->always_capture_default();
  app.require_subcommand(1);
  std::string config_file;
  std::vector<std::string> overrides;
  app.add_option("--config", config_file,
                 "deployment config (protobuf text format): perception.aruco.dictionary and "
                 "perception.aruco.marker_height_mm (the robots' markers)");
  app.add_option("--set", overrides, "config override path=value (repeatable)");

  auto* intr = app.add_subcommand("intrinsics", "intrinsics from chessboard images");
  std::string board = "9x6";
  double square_mm = 60;
  std::string out;
  std::vector<std::string> images;
  bp::ViewCheck check;
  intr->add_option("--board", board, "inner corners COLSxROWS");
  intr->add_option("--square-mm", square_mm, "square side in mm")->check(CLI::PositiveNumber);
  intr->add_option("--outlier-ratio", check.ratio,
                   "a view is dropped when its reprojection rms exceeds this x the median view rms "
                   "and --outlier-min-px")
      ->check(CLI::Range(1.0, 1000.0));
  intr->add_option("--outlier-min-px", check.min_px,
                   "views at or below this reprojection rms are never dropped")
      ->check(CLI::Range(0.0, 1000.0));
  intr->add_option("--min-views", check.min_views,
                   "fewer usable views (after dropping outliers) is an error")
      ->check(CLI::Range(3, 100000));
  intr->add_option("--out", out, "intrinsics YAML to write")->required();
  intr->add_option("images", images, "chessboard images")->required()->check(CLI::ExistingFile);

  auto* hom = app.add_subcommand(
      "homography", "camera pose from reference markers; robots' marker plane and floor maps");
  std::string intrinsics_file;
  std::string image_file;
  std::vector<std::string> marker_specs;
  std::string arena = "2200x1800";
  double reference_height = 50;
  double max_loo_mm = 3.0;
  double old_height = 0;
  double printed_mm = 0;
  double max_size_pct = 2.5;
  std::string hom_out;
  hom->add_option("--intrinsics", intrinsics_file, "intrinsics YAML")->required();
  hom->add_option("--image", image_file, "image of the reference markers")
      ->required()
      ->check(CLI::ExistingFile);
  hom->add_option("--marker", marker_specs,
                  "ID,X_MM,Y_MM[,Z_MM]: a reference marker's centre and its height above the floor "
                  "(default --reference-height-mm); repeatable, at least 4");
  hom->add_option("--arena-mm", arena, "arena WxH for the default markers (no --marker)");
  hom->add_option("--reference-height-mm", reference_height,
                  "height above the floor of the reference markers given without Z (and of the "
                  "default markers)")
      ->check(CLI::Range(0.0, bp::kMaxMarkerHeightMm));
  hom->add_option("--max-loo-mm", max_loo_mm,
                  "refuse when a marker's position predicted from the other markers is further "
                  "than this from the given one")
      ->check(CLI::Range(0.0, 1e6));
  hom->add_option("--reference-marker-mm", printed_mm,
                  "the reference markers' printed side (black border to black border): refuse "
                  "when the fit measures one further off than --max-size-error-pct (a wrong lens "
                  "model that the leave-one-out check cannot see); 0 = not checked")
      ->check(CLI::Range(0.0, 1e4));
  hom->add_option("--max-size-error-pct", max_size_pct,
                  "with --reference-marker-mm: the largest difference, in %, between a marker's "
                  "measured and printed side")
      ->check(CLI::Range(0.0, 100.0));
  hom->add_option("--marker-height-mm", old_height,
                  "removed: it set one plane for the reference and the robots' markers; use "
                  "--reference-height-mm (or Z in --marker) and perception.aruco.marker_height_mm")
      ->default_str("");
  hom->add_option("--out", hom_out, "homography YAML to write")->required();
  brids::config::SetHelpFooter(
      app,
      "brids_calibrate intrinsics --board 9x6 --square-mm 60 --out intrinsics.yaml boards/*.png\n"
      "brids_calibrate homography --intrinsics intrinsics.yaml --image arena.png --out "
      "homography.yaml\n"
      "brids_calibrate --set perception.aruco.marker_height_mm=50 homography --intrinsics "
      "intrinsics.yaml --image arena.png --marker 40,0,0,0 --marker 41,2200,0,0 --marker "
      "42,2200,1800,0 --marker 43,0,1800,0 --out homography.yaml",
      "0 written; 1 calibration failed (too few views or markers, outlier views, a reference "
      "marker off, unreadable image); 2 bad command line or config.");
  if (const auto status = brids::config::ParseCommandLine(app, argc, argv)) return *status;

  try {
    if (intr->parsed()) {
      const auto [c, r] = ParsePair(board, 'x', "--board");
      std::vector<cv::Mat> mats;
      for (const auto& f : images) mats.push_back(cv::imread(f, cv::IMREAD_GRAYSCALE));
      const bp::ChessboardSpec spec{static_cast<int>(c), static_cast<int>(r), square_mm};
      const bp::ChessboardViews views = bp::FindChessboards(mats, images, spec);
      for (const auto& s : views.skipped) std::cerr << "skipped " << s << "\n";
      const auto fit = bp::CalibrateViews(views, spec, check);
      std::cout << std::setprecision(3);
      for (const auto& v : fit.views) {
        std::cout << (v.dropped ? "dropped " : "view ") << v.name << ": rms " << v.rms_px << " px";
        if (v.dropped) std::cout << " > limit " << v.limit_px << " px (outlier, not used)";
        std::cout << "\n";
      }
      bp::SaveIntrinsics(out, fit.intrinsics, fit.rms_px);
      std::cout << "intrinsics from " << fit.views_used << " views, rms " << fit.rms_px << " px -> "
                << out << "\n";
      return 0;
    }
    if (hom->count("--marker-height-mm") > 0) {
      std::cerr << "brids_calibrate: --marker-height-mm is removed: give the reference markers' "
                   "height with --reference-height-mm (or Z in --marker ID,X,Y,Z) and the robots' "
                   "with perception.aruco.marker_height_mm (--set)\n";
      return 2;
    }
    const auto loaded = config_file.empty()
                            ? brids::config::ParseConfig("", "<defaults>", overrides)
                            : brids::config::LoadConfig(config_file, overrides);
    const auto& aruco = loaded.config.perception().aruco();
    std::vector<bp::ArenaMarker> markers;
    try {
      for (const auto& spec : marker_specs) {
        markers.push_back(bp::ParseArenaMarker(spec, reference_height));
      }
    } catch (const std::invalid_argument& e) {
      std::cerr << "brids_calibrate: --marker " << e.what() << "\n";
      return 2;
    }
    if (markers.empty()) {
      const auto [w, h] = ParsePair(arena, 'x', "--arena-mm");
      markers = bp::DefaultArenaMarkers(w, h, reference_height);
    }
    const bp::CameraModel camera(bp::LoadIntrinsics(intrinsics_file));
    const auto fit = bp::FitArena(
        cv::imread(image_file, cv::IMREAD_GRAYSCALE), camera, markers, aruco.marker_height_mm(),
        brids::config::ArucoDetector::Dictionary_Name(aruco.dictionary()));
    std::cout << std::fixed << std::setprecision(2);
    for (std::size_t i = 0; i < markers.size(); ++i) {
      const auto& m = markers[i];
      const auto& r = fit.markers[i];
      std::cout << "marker " << m.id << " at (" << m.world.x() << ", " << m.world.y() << ", "
                << m.height_mm << ") mm: reprojection " << r.reprojection_px << " px, fit "
                << r.fit_mm << " mm, predicted by the others at (" << r.predicted.x() << ", "
                << r.predicted.y() << "): " << r.loo_mm << " mm off; side " << r.side_mm
                << " mm\n";
    }
    std::cout << "camera " << fit.placement.height_mm << " mm above the floor over ("
              << fit.placement.nadir.x() << ", " << fit.placement.nadir.y() << "); reference fit "
              << fit.rms_px << " px rms, " << fit.rms_mm << " mm rms; leave-one-out max "
              << fit.max_loo_mm << " mm (limit " << max_loo_mm << ")\n";
    std::string problem = bp::ArenaFitProblem(fit, markers, max_loo_mm);
    if (problem.empty() && printed_mm > 0) {
      problem = bp::MarkerSizeProblem(fit, printed_mm, max_size_pct / 100.0);
    } else if (printed_mm <= 0) {
      std::cout << "reference markers' sides not checked: give their printed side with "
                   "--reference-marker-mm to check the lens model against them\n";
    }
    if (!problem.empty()) throw bp::CalibrationError(problem + "; nothing written");
    bp::SavePlaneMaps(hom_out, fit.marker_plane, fit.floor, fit.rms_mm, fit.pose);
    std::cout << "robots' marker plane at " << fit.marker_plane.height_mm()
              << " mm (perception.aruco.marker_height_mm) and floor -> " << hom_out << "\n";
  } catch (const brids::config::ConfigError& e) {
    std::cerr << "brids_calibrate: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "brids_calibrate: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
