// brids_calibrate: produces the tracker's calibration files.
//   brids_calibrate intrinsics --board 9x6 --square-mm 60 --out intrinsics.yaml img1.png ...
//   brids_calibrate homography --intrinsics intrinsics.yaml --image arena.png
//                   [--marker ID,X_MM,Y_MM ...] [--marker-height-mm 50] --out homography.yaml
// Without --marker, the default arena markers (ids 20..27, see DefaultArenaMarkers) of a
// --arena-mm WxH arena are expected.
// g++ 12 reports a false -Wnull-dereference inside CLI11's inlined string splitting.
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "idl/config/command_line.hpp"
#include "perception/camera/calibration.hpp"

namespace {

using brids::perception::ArenaMarker;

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
  CLI::App app{"BRIDS camera calibration: chessboard intrinsics and arena homographies"};
  app.require_subcommand(1);
  auto* intr = app.add_subcommand("intrinsics", "intrinsics from chessboard images");
  std::string board = "9x6";
  double square_mm = 60;
  std::string out;
  std::vector<std::string> images;
  intr->add_option("--board", board, "inner corners COLSxROWS");
  intr->add_option("--square-mm", square_mm, "square side in mm")->check(CLI::PositiveNumber);
  intr->add_option("--out", out, "intrinsics YAML to write")->required();
  intr->add_option("images", images, "chessboard images")->required()->check(CLI::ExistingFile);

  auto* hom = app.add_subcommand("homography", "marker-plane and floor maps from arena markers");
  std::string intrinsics_file;
  std::string image_file;
  std::vector<std::string> marker_specs;
  std::string arena = "2200x1800";
  double marker_height = 50;
  std::string hom_out;
  hom->add_option("--intrinsics", intrinsics_file, "intrinsics YAML")->required();
  hom->add_option("--image", image_file, "image of the arena markers")
      ->required()
      ->check(CLI::ExistingFile);
  hom->add_option("--marker", marker_specs, "ID,X_MM,Y_MM of a marker centre (repeatable)");
  hom->add_option("--arena-mm", arena, "arena WxH for the default markers");
  hom->add_option("--marker-height-mm", marker_height, "marker plane above the floor");
  hom->add_option("--out", hom_out, "homography YAML to write")->required();
  brids::config::SetHelpFooter(
      app,
      "brids_calibrate intrinsics --board 9x6 --square-mm 60 --out intrinsics.yaml boards/*.png\n"
      "brids_calibrate homography --intrinsics intrinsics.yaml --image arena.png --out "
      "homography.yaml\n"
      "brids_calibrate homography --intrinsics intrinsics.yaml --image arena.png --marker "
      "40,100,100 --marker 41,2100,100 --marker 42,2100,1700 --marker 43,100,1700 --out "
      "homography.yaml",
      "0 written; 1 calibration failed (too few views or markers, unreadable image); 2 bad command "
      "line.");
  if (const auto status = brids::config::ParseCommandLine(app, argc, argv)) return *status;

  try {
    if (intr->parsed()) {
      const auto [c, r] = ParsePair(board, 'x', "--board");
      std::vector<cv::Mat> mats;
      for (const auto& f : images) mats.push_back(cv::imread(f, cv::IMREAD_GRAYSCALE));
      const auto fit = brids::perception::CalibrateIntrinsics(
          mats, images, {static_cast<int>(c), static_cast<int>(r), square_mm});
      for (const auto& s : fit.skipped) std::cerr << "skipped " << s << "\n";
      brids::perception::SaveIntrinsics(out, fit.intrinsics, fit.rms_px);
      std::cout << "intrinsics from " << fit.views_used << " views, rms " << fit.rms_px << " px -> "
                << out << "\n";
    } else {
      const brids::perception::CameraModel camera(
          brids::perception::LoadIntrinsics(intrinsics_file));
      std::vector<ArenaMarker> markers;
      for (const auto& spec : marker_specs) {
        std::stringstream ss(spec);
        ArenaMarker m;
        char c1 = 0;
        char c2 = 0;
        double x = 0;
        double y = 0;
        if (!(ss >> m.id >> c1 >> x >> c2 >> y) || c1 != ',' || c2 != ',') {
          std::cerr << "--marker '" << spec << "': expected ID,X_MM,Y_MM\n";
          return 2;
        }
        m.world = {x, y};
        markers.push_back(m);
      }
      if (markers.empty()) {
        const auto [w, h] = ParsePair(arena, 'x', "--arena-mm");
        markers = brids::perception::DefaultArenaMarkers(w, h);
      }
      const auto fit = brids::perception::FitArena(cv::imread(image_file, cv::IMREAD_GRAYSCALE),
                                                   camera, markers, marker_height);
      brids::perception::SavePlaneMaps(hom_out, fit.marker_plane.map, fit.floor,
                                       fit.marker_plane.rms_mm);
      std::cout << "marker plane fit rms " << fit.marker_plane.rms_mm << " mm (max "
                << fit.marker_plane.max_mm << "), camera " << fit.placement.height_mm
                << " mm above the floor -> " << hom_out << "\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "brids_calibrate: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
