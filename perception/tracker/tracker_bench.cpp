// brids_perception_bench: tracker frames per second on one core at 1024x768 with 10 robots
// and a beetle, against plain full-frame cv::aruco::detectMarkers with OpenCV's default
// parameters on the same frames, at 70 mm (~30 px) and 50 mm (~21 px) markers. Prints a
// table; not a test.
// Then the same tracker on clips with robots in contact against the same clips without.
//   brids_perception_bench [--frames 100] [--seed 1] [--contact-only]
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
  bp::TrackerStats stats;  // the tracker's counters over the whole clip
};

double Seconds(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

brids::config::Config BenchConfig(double marker_mm, double defocus) {
  return brids::config::ParseConfig(
             "", "<bench>",
             {"perception.aruco.marker_size_mm=" + std::to_string(marker_mm),
              "perception.aruco.plate_size_mm=" + std::to_string(marker_mm + 16),
              "perception.renderer.defocus_sigma_px=" + std::to_string(defocus)})
      .config;
}

// The tracker over 'images' (world states 'clip'); time and detection over the frames from
// 'from' on (the earlier ones are tracked too: the tracks start there).
Row TrackClip(const brids::config::Perception& p, const bp::ArenaGeometry& geometry,
              const std::vector<bp::WorldState>& clip, const std::vector<cv::Mat>& images,
              std::size_t from) {
  Row row;
  bp::Tracker tracker(p, geometry);
  int hit = 0;
  int n = 0;
  double se = 0;
  std::chrono::steady_clock::duration spent{};
  for (std::size_t k = 0; k < images.size(); ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = tracker.Track(images[k], static_cast<std::int64_t>(k));
    if (k < from) continue;
    spent += std::chrono::steady_clock::now() - t0;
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
  row.ms = 1e3 * Seconds(spent) / static_cast<double>(images.size() - from);
  row.detected = n > 0 ? static_cast<double>(hit) / n : NAN;
  row.pos_rms = hit > 0 ? std::sqrt(se / hit) : NAN;
  row.stats = tracker.stats();
  return row;
}

std::vector<cv::Mat> RenderClip(const bp::Renderer& renderer,
                                const std::vector<bp::WorldState>& clip) {
  std::vector<cv::Mat> images;
  for (std::size_t k = 0; k < clip.size(); ++k) images.push_back(renderer.Render(clip[k], k));
  return images;
}

void Measure(double marker_mm, double defocus, int frames, std::uint64_t seed) {
  const auto c = BenchConfig(marker_mm, defocus);
  const auto& p = c.perception();
  const bp::Renderer renderer(p.renderer(), p.aruco(), c.world().arena().width_mm(),
                              c.world().arena().height_mm());
  bp::ScriptOptions o;
  o.frames = frames;
  o.seed = seed;
  const auto clip = bp::ScriptedClip(o);
  const std::vector<cv::Mat> images = RenderClip(renderer, clip);
  const Row tracker_row = TrackClip(p, renderer.TrueGeometry(), clip, images, 0);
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

// Robots in contact (issue 16): the last four robots parked two by two, markers touching (the
// detector misses them or merges them: their code is read on the predicted quad), robot 1
// touching the beetle; against the same clip without the parked pairs, in the same run. Both
// timed over the frames after the first second (the pairs close in during it).
void MeasureContact(double marker_mm, int frames, std::uint64_t seed) {
  const auto c = BenchConfig(marker_mm, 0.0);
  const auto& p = c.perception();
  const bp::Renderer renderer(p.renderer(), p.aruco(), c.world().arena().width_mm(),
                              c.world().arena().height_mm());
  const auto from = static_cast<std::size_t>(p.source().fps());
  Row rows[2];
  for (int pairs : {0, 2}) {
    bp::ScriptOptions o;
    o.frames = frames + static_cast<int>(from);
    o.seed = seed;
    o.parked_pairs = pairs;
    o.marker_size_mm = marker_mm;
    o.plate_size_mm = marker_mm + 16;
    o.fps = p.source().fps();
    const auto clip = bp::ScriptedClip(o);
    rows[pairs / 2] = TrackClip(p, renderer.TrueGeometry(), clip, RenderClip(renderer, clip), from);
  }
  std::printf("| %4.0f mm | no contact | %7.2f | %7.2f %% | %5.2f mm |\n", marker_mm, rows[0].ms,
              100 * rows[0].detected, rows[0].pos_rms);
  std::printf("| %4.0f mm | 2 pairs in contact | %7.2f | %7.2f %% | %5.2f mm |\n", marker_mm,
              rows[1].ms, 100 * rows[1].detected, rows[1].pos_rms);
  std::printf("| %4.0f mm | contact / no contact | %6.2fx | | |\n", marker_mm,
              rows[1].ms / rows[0].ms);
  for (const Row& r : rows) {
    std::printf("  (%s: %lld full scans, %lld upsampled hits, %lld read on a quad)\n",
                &r == &rows[0] ? "no contact" : "in contact",
                static_cast<long long>(r.stats.full_scans),
                static_cast<long long>(r.stats.upsampled_hits),
                static_cast<long long>(r.stats.predicted_decodes));
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"BRIDS tracker benchmark (one core, 1024x768, 10 robots + beetle)"};
  int frames = 100;
  std::uint64_t seed = 1;
  app.add_option("--frames", frames)->check(CLI::Range(2, 100000));
  app.add_option("--seed", seed);
  bool contact_only = false;
  app.add_flag("--contact-only", contact_only, "only the contact table (robots in contact)");
  CLI11_PARSE(app, argc, argv);
  cv::setNumThreads(1);
  try {
    if (!contact_only) {
      std::printf(
          "| marker | defocus px | method | ms/frame | fps | robots detected | centre rms |\n"
          "|---|---|---|---|---|---|---|\n");
      Measure(70, 0.0, frames, seed);
      Measure(50, 0.0, frames, seed);
      Measure(50, 1.5, frames, seed);
      std::printf("\n");
    }
    std::printf(
        "| marker | scene (frames after the first second) | tracker ms/frame | robots detected "
        "| centre rms |\n|---|---|---|---|---|\n");
    MeasureContact(70, frames, seed);
    MeasureContact(50, frames, seed);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "brids_perception_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
