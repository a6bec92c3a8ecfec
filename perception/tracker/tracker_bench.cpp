// brids_perception_bench: tracker frames per second on one core at 1024x768 with 10 robots
// and a beetle, against plain full-frame cv::aruco::detectMarkers with OpenCV's default
// parameters on the same frames, at 70 mm (~30 px) and 50 mm (~21 px) markers. Prints a
// table; not a test.
//   brids_perception_bench [--frames 100] [--seed 1]
// g++ 12 reports a false -Wnull-dereference inside CLI11's inlined string splitting.
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <opencv2/core/utility.hpp>

#include "idl/config/config_loader.hpp"
#include "perception/aruco_compat.hpp"
#include "perception/render/renderer.hpp"
#include "perception/render/scripted_motion.hpp"
#include "perception/tracker/tracker.hpp"

namespace bp = brids::perception;

namespace {

struct Row {
  double ms = 0;
  double detected = 0;  // robots measured with the right id, fraction
  double pos_rms = 0;
};

double Seconds(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

void Measure(double marker_mm, double defocus, int frames, std::uint64_t seed) {
  const auto c = brids::config::ParseConfig(
                     "", "<bench>",
                     {"perception.aruco.marker_size_mm=" + std::to_string(marker_mm),
                      "perception.aruco.plate_size_mm=" + std::to_string(marker_mm + 16),
                      "perception.renderer.defocus_sigma_px=" + std::to_string(defocus)})
                     .config;
  const auto& p = c.perception();
  const bp::Renderer renderer(p.renderer(), p.aruco(), c.world().arena().width_mm(),
                              c.world().arena().height_mm());
  bp::ScriptOptions o;
  o.frames = frames;
  o.seed = seed;
  const auto clip = bp::ScriptedClip(o);
  std::vector<cv::Mat> images;
  for (std::size_t k = 0; k < clip.size(); ++k) images.push_back(renderer.Render(clip[k], k));

  Row tracker_row;
  {
    bp::Tracker tracker(p, renderer.TrueGeometry());
    int hit = 0;
    int n = 0;
    double se = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (std::size_t k = 0; k < images.size(); ++k) {
      const auto r = tracker.Track(images[k], static_cast<std::int64_t>(k));
      for (const auto& truth : clip[k].robots) {
        ++n;
        for (const auto& pose : r.poses) {
          if (pose.entity_id == truth.marker_id && pose.state == bp::TrackState::kMeasured) {
            ++hit;
            se += (pose.pose.position - truth.pose.position).squaredNorm();
          }
        }
      }
    }
    tracker_row.ms = 1e3 * Seconds(std::chrono::steady_clock::now() - t0) / images.size();
    tracker_row.detected = static_cast<double>(hit) / n;
    tracker_row.pos_rms = hit > 0 ? std::sqrt(se / hit) : NAN;
  }
  Row plain;
  {
    const bp::aruco::Detector detector(bp::aruco::DetectorTuning{});  // OpenCV defaults
    std::vector<std::vector<cv::Point2f>> corners;
    std::vector<int> ids;
    int hit = 0;
    int n = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (std::size_t k = 0; k < images.size(); ++k) {
      detector.Detect(images[k], corners, ids);
      for (const auto& truth : clip[k].robots) {
        ++n;
        hit += std::count(ids.begin(), ids.end(), static_cast<int>(truth.marker_id)) > 0 ? 1 : 0;
      }
    }
    plain.ms = 1e3 * Seconds(std::chrono::steady_clock::now() - t0) / images.size();
    plain.detected = static_cast<double>(hit) / n;
    plain.pos_rms = NAN;
  }
  std::printf(
      "| %4.0f mm | %4.1f | tracker (robots + beetle)     | %7.2f | %6.1f | %7.2f %% | %5.2f mm "
      "|\n",
      marker_mm, defocus, tracker_row.ms, 1e3 / tracker_row.ms, 100 * tracker_row.detected,
      tracker_row.pos_rms);
  std::printf(
      "| %4.0f mm | %4.1f | detectMarkers, defaults, full | %7.2f | %6.1f | %7.2f %% |    -     "
      "|\n",
      marker_mm, defocus, plain.ms, 1e3 / plain.ms, 100 * plain.detected);
  std::printf(
      "|         |      | speed-up                      | %6.1fx |        |           |          "
      "|\n",
      plain.ms / tracker_row.ms);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"BRIDS tracker benchmark (one core, 1024x768, 10 robots + beetle)"};
  int frames = 100;
  std::uint64_t seed = 1;
  app.add_option("--frames", frames)->check(CLI::Range(2, 100000));
  app.add_option("--seed", seed);
  CLI11_PARSE(app, argc, argv);
  cv::setNumThreads(1);
  std::printf("| marker | defocus px | method | ms/frame | fps | robots detected | centre rms |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  try {
    Measure(70, 0.0, frames, seed);
    Measure(50, 0.0, frames, seed);
    Measure(50, 1.5, frames, seed);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "brids_perception_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
