// brids_track_offline: tracks a video (or image sequence) without DDS and writes every
// frame's poses to CSV (frame,entity_id,kind,x_mm,y_mm,theta_rad,quality,state).
//   brids_track_offline --config cfg.pbtxt --intrinsics i.yaml --homography h.yaml
//                       --input clip.mkv --out poses.csv [--truth truth.csv]
// --truth (a brids_render ground-truth CSV) also prints the robot and beetle figures of issue 5
// (detection, centre and heading rms; beetle heading from --heading-after-s on).
// --input / --intrinsics / --homography override perception.source.path and
// perception.calibration.*; a path with '%' is read as an image sequence.
// g++ 12 reports a false -Wnull-dereference inside CLI11's inlined string splitting.
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>

#include "idl/config/command_line.hpp"
#include "idl/config/config_loader.hpp"
#include "perception/tracker/bad_frames.hpp"
#include "perception/tracker/frame_source.hpp"
#include "perception/tracker/pose_score.hpp"
#include "perception/tracker/tracker.hpp"

namespace bp = brids::perception;

int main(int argc, char** argv) {
  CLI::App app{"BRIDS offline tracker: video -> pose CSV"};
  std::string config_file;
  std::vector<std::string> overrides;
  std::string input;
  std::string intrinsics;
  std::string homography;
  std::string out;
  std::string truth;
  double heading_after_s = 1.0;
  app.add_option("--config", config_file, "deployment config (protobuf text format)");
  app.add_option("--set", overrides, "config override path=value (repeatable)");
  app.add_option("--input", input, "video file or image pattern");
  app.add_option("--intrinsics", intrinsics, "intrinsics YAML");
  app.add_option("--homography", homography, "homography YAML");
  app.add_option("--out", out, "pose CSV to write")->required();
  app.add_option("--truth", truth, "ground-truth CSV to score the poses against");
  app.add_option("--heading-after-s", heading_after_s, "beetle heading scored from this time on")
      ->check(CLI::Range(0.0, 1e6));
  brids::config::SetHelpFooter(app,
                               "brids_track_offline --input clip.avi --intrinsics intrinsics.yaml "
                               "--homography homography.yaml --out poses.csv\n"
                               "brids_track_offline --config deploy/config/sim_tracker.pbtxt "
                               "--input frames/f%05d.png --out poses.csv",
                               "0 tracked at least one frame; 1 no frame tracked, or an unreadable "
                               "input or calibration; 2 bad command line or config.");
  if (const auto status = brids::config::ParseCommandLine(app, argc, argv)) return *status;
  try {
    const auto loaded = config_file.empty()
                            ? brids::config::ParseConfig("", "<defaults>", overrides)
                            : brids::config::LoadConfig(config_file, overrides);
    auto perception = loaded.config.perception();
    auto pick = [&](const std::string& flag, const std::string& configured) {
      return !flag.empty() ? flag : configured.empty() ? "" : loaded.Resolve(configured).string();
    };
    const std::string in_path = pick(input, perception.source().path());
    if (in_path.find('%') != std::string::npos) {
      perception.mutable_source()->set_kind(brids::config::CameraSource::IMAGE_SEQUENCE);
    }
    const std::string ipath = pick(intrinsics, perception.calibration().intrinsics_file());
    const std::string hpath = pick(homography, perception.calibration().homography_file());
    if (ipath.empty() || hpath.empty()) {
      throw std::runtime_error("need --intrinsics and --homography (or perception.calibration)");
    }
    const auto& arena = loaded.config.world().arena();
    bp::Tracker tracker(perception,
                        bp::LoadArenaGeometry(ipath, hpath, perception.aruco().marker_height_mm()),
                        brids::Vec2(arena.width_mm(), arena.height_mm()));
    auto source = bp::OpenFrameSource(perception.source(), in_path);
    std::ofstream csv(out);
    if (!csv) throw std::runtime_error(out + ": cannot write");
    bp::WritePoseCsvHeader(csv);
    cv::Mat frame;
    std::int64_t index = 0;
    using Clock = std::chrono::steady_clock;
    Clock::duration tracking{};
    const auto started = Clock::now();
    for (;; ++index) {
      const bp::ReadStatus st = source->Read(frame);
      if (st == bp::ReadStatus::kEnd) break;
      if (st == bp::ReadStatus::kFailed) throw std::runtime_error(source->Problem().detail);
      const auto before = Clock::now();
      const bp::FrameResult r = bp::TrackRead(tracker, st, frame, *source, index);
      tracking += Clock::now() - before;
      if (r.rejected) std::cerr << source->Describe() << ": " << r.rejection << "\n";
      if (const std::string w = tracker.TakeMarkerSizeWarning(); !w.empty()) {
        std::cerr << "brids_track_offline: warning: " << w << "\n";
      }
      bp::WritePoseRows(csv, index, r.poses);
    }
    const double wall = std::chrono::duration<double>(Clock::now() - started).count();
    const auto& s = tracker.stats();
    std::cout << index << " frames from " << source->Describe() << ": " << s.rejected_frames
              << " rejected, " << s.unknown_marker_detections << " unknown-marker detections, "
              << s.full_scans << " full scans, " << s.window_hits << "/" << s.window_searches
              << " window hits (" << s.upsampled_hits << " upsampled, " << s.predicted_decodes
              << " confirmed on the predicted quad) -> " << out << "\n";
    std::cout << "robot-frames: " << s.robot_measured << " measured, " << s.robot_predicted
              << " predicted, " << s.robot_lost << " lost; beetle frames: " << s.beetle_measured
              << " measured, " << s.beetle_predicted << " predicted, " << s.beetle_lost << " lost, "
              << s.beetle_misses << " without a beetle measurement (of them "
              << s.beetle_outside_arena << " a blob outside the arena)\n";
    if (const std::int64_t announced = source->AnnouncedFrames();
        announced > index && s.frames == index) {
      std::cout << source->Describe() << ": " << announced - index
                << " frames the container announces could not be decoded (decoder problems)\n";
    }
    if (index > 0) {
      const double ms =
          1e3 * std::chrono::duration<double>(tracking).count() / static_cast<double>(index);
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "speed: tracker %.2f ms per frame (%.0f frames/s); with decoding and "
                    "writing %.2f ms per frame (%.0f frames/s)",
                    ms, ms > 0 ? 1e3 / ms : 0.0, 1e3 * wall / static_cast<double>(index),
                    wall > 0 ? static_cast<double>(index) / wall : 0.0);
      std::cout << buf << "\n";
    }
    if (!truth.empty()) {
      csv.close();
      const auto t = bp::ReadPoseCsv(truth);
      const auto got = bp::ReadPoseCsv(out);
      const auto from =
          static_cast<std::int64_t>(std::lround(heading_after_s * perception.source().fps()));
      const auto robots = bp::ScorePoses(t, got, bp::EntityKind::kRobot);
      const auto beetle = bp::ScorePoses(t, got, bp::EntityKind::kInsect, from);
      const std::string missed = bp::MissedTargets(robots, beetle);
      std::cout << "robots: " << bp::Describe(robots) << "\nbeetle: " << bp::Describe(beetle)
                << " (heading from frame " << from
                << ")\nissue 5 targets: " << (missed.empty() ? "met" : "missed: " + missed) << "\n";
    }
    return s.frames > 0 ? 0 : 1;
  } catch (const brids::config::ConfigError& e) {
    // A bad config or option: exit 2, as every BRIDS tool does for bad input it was given.
    std::cerr << "brids_track_offline: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "brids_track_offline: " << e.what() << "\n";
    return 1;
  }
}
