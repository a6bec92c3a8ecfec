// brids_render: synthetic camera footage for tests, benchmarks and calibration.
//   brids_render clip --out clip.mkv --truth truth.csv [--frames 150] [--seed 1] [--no-touch]
//   brids_render chessboards --out-dir DIR [--count 12]
//   brids_render arena-markers --out arena.png [--marker ID,X,Y[,Z] ... [--marker-mm 70]]
// Settings come from the perception.renderer / perception.aruco sections of --config
// (defaults without one) and --set overrides ("perception.renderer.noise_sigma=2").
// A clip --out containing '%' (e.g. frames/f_%05d.png) is written as an image sequence,
// otherwise as a lossless FFV1 video.
// g++ 12 reports a false -Wnull-dereference inside CLI11's inlined string splitting.
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "idl/config/command_line.hpp"
#include "idl/config/config_loader.hpp"
#include "perception/camera/calibration.hpp"
#include "perception/render/renderer.hpp"
#include "perception/render/scripted_motion.hpp"
#include "perception/tracker/tracked_pose.hpp"

namespace bp = brids::perception;

namespace {
// 'pattern' with its first %d / %0Nd field replaced by 'index'.
std::string FrameName(const std::string& pattern, int index) {
  const auto pos = pattern.find('%');
  const auto end = pattern.find('d', pos);
  if (end == std::string::npos) throw std::runtime_error(pattern + ": pattern needs a %d field");
  const std::string width = pattern.substr(pos + 1, end - pos - 1);
  std::string digits = std::to_string(index);
  const std::size_t w = width.empty() ? 0 : std::stoul(width);
  if (digits.size() < w) digits.insert(0, w - digits.size(), '0');
  return pattern.substr(0, pos) + digits + pattern.substr(end + 1);
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"BRIDS renderer of synthetic overhead-camera frames"};
  std::string config_file;
  std::vector<std::string> overrides;
  app.add_option("--config", config_file, "deployment config (protobuf text format)");
  app.add_option("--set", overrides, "config override path=value (repeatable)");
  app.require_subcommand(1);
  auto* clip = app.add_subcommand("clip", "scripted clip + ground-truth CSV");
  std::string out;
  std::string truth;
  int frames = 150;
  std::uint64_t seed = 1;
  bool no_touch = false;
  int robots = 10;
  int parked_pairs = 0;
  clip->add_option("--out", out, "video file or image pattern")->required();
  clip->add_option("--truth", truth, "ground-truth CSV")->required();
  clip->add_option("--frames", frames)->check(CLI::Range(1, 1000000));
  clip->add_option("--seed", seed, "motion seed");
  clip->add_option("--robots", robots)->check(CLI::Range(0, 99));
  clip->add_flag("--no-touch", no_touch, "robot 1 never touches the beetle");
  clip->add_option(
          "--parked-pairs", parked_pairs,
          "the last 2N robots park two by two, markers in contact (70 mm markers: 81-84 mm apart)")
      ->check(CLI::Range(0, 49));
  auto* boards = app.add_subcommand("chessboards", "chessboard views for brids_calibrate");
  std::string out_dir;
  int count = 12;
  boards->add_option("--out-dir", out_dir)->required();
  boards->add_option("--count", count)->check(CLI::Range(3, 200));
  auto* arena = app.add_subcommand(
      "arena-markers", "calibration reference markers: the default ones on robots, or --marker");
  std::string arena_out;
  std::vector<std::string> marker_specs;
  double reference_mm = 0;
  arena->add_option("--out", arena_out)->required();
  arena->add_option("--marker", marker_specs,
                    "ID,X_MM,Y_MM[,Z_MM]: a flat reference marker centred there, Z (default 0) "
                    "above the floor (repeatable); without it the default markers (ids 20..27) "
                    "ride on robots at perception.aruco.marker_height_mm");
  arena
      ->add_option("--marker-mm", reference_mm,
                   "black-square side of the --marker markers; 0: perception.aruco.marker_size_mm")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  brids::config::SetHelpFooter(
      app,
      "brids_render clip --out clip.avi --truth truth.csv --frames 150 --seed 1\n"
      "brids_render --config deploy/config/sim_tracker.pbtxt clip --out frames/f%05d.png --truth "
      "truth.csv\n"
      "brids_render chessboards --out-dir boards --count 12\n"
      "brids_render arena-markers --out arena.png\n"
      "brids_render arena-markers --out floor.png --marker 40,0,0 --marker 41,2200,0 --marker "
      "42,2200,1800 --marker 43,0,1800",
      "0 written; 1 a file could not be written or the config is bad; 2 bad command line.");
  if (const auto status = brids::config::ParseCommandLine(app, argc, argv)) return *status;

  try {
    const auto loaded = config_file.empty()
                            ? brids::config::ParseConfig("", "<defaults>", overrides)
                            : brids::config::LoadConfig(config_file, overrides);
    const auto& p = loaded.config.perception();
    const auto& a = loaded.config.world().arena();
    const bp::Renderer renderer(p.renderer(), p.aruco(), a.width_mm(), a.height_mm());
    if (clip->parsed()) {
      bp::ScriptOptions opt;
      opt.frames = frames;
      opt.seed = seed;
      opt.robot_count = robots;
      opt.touching = !no_touch;
      opt.parked_pairs = parked_pairs;
      opt.marker_size_mm = p.aruco().marker_size_mm();
      opt.plate_size_mm = p.aruco().plate_size_mm();
      opt.fps = p.source().fps();
      opt.arena_w_mm = a.width_mm();
      opt.arena_h_mm = a.height_mm();
      opt.robot_body_radius_mm = p.renderer().body_radius_mm();
      opt.beetle_length_mm = p.renderer().beetle_length_mm();
      const auto states = bp::ScriptedClip(opt);
      std::ofstream csv(truth);
      if (!csv) throw std::runtime_error(truth + ": cannot write");
      bp::WritePoseCsvHeader(csv);
      const bool sequence = out.find('%') != std::string::npos;
      cv::VideoWriter writer;
      const cv::Size size(static_cast<int>(p.renderer().width_px()),
                          static_cast<int>(p.renderer().height_px()));
      if (!sequence &&
          !writer.open(out, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('F', 'F', 'V', '1'),
                       p.source().fps(), size, false)) {
        throw std::runtime_error(out + ": cannot open an FFV1 video for writing");
      }
      for (std::size_t k = 0; k < states.size(); ++k) {
        const cv::Mat img = renderer.Render(states[k], k);
        if (sequence) {
          const std::string name = FrameName(out, static_cast<int>(k));
          if (!cv::imwrite(name, img)) throw std::runtime_error(name + ": cannot write frame");
        } else {
          writer.write(img);
        }
        std::vector<bp::TrackedPose> gt;
        for (const auto& r : states[k].robots) {
          gt.push_back({r.marker_id, bp::EntityKind::kRobot, r.pose, 1.0, bp::TrackState::kTruth});
        }
        if (states[k].beetle) {
          gt.push_back({p.beetle().entity_id(), bp::EntityKind::kInsect, *states[k].beetle, 1.0,
                        bp::TrackState::kTruth});
        }
        bp::WritePoseRows(csv, static_cast<std::int64_t>(k), gt);
      }
      std::cout << states.size() << " frames -> " << out << ", truth -> " << truth << "\n";
    } else if (boards->parsed()) {
      std::filesystem::create_directories(out_dir);
      const int cols = 9;
      const int rows = 6;
      const double sq = 60;
      const auto poses = bp::CalibrationBoardPoses(count, (cols - 1) * sq, (rows - 1) * sq,
                                                   p.renderer().camera_height_mm() * 0.6, 7);
      for (std::size_t i = 0; i < poses.size(); ++i) {
        const auto img =
            renderer.RenderChessboard(cols, rows, sq, poses[i].rotation, poses[i].translation, i);
        const auto name =
            (std::filesystem::path(out_dir) / ("board_" + std::to_string(i) + ".png"));
        if (!cv::imwrite(name.string(), img))
          throw std::runtime_error(name.string() + ": cannot write");
      }
      std::cout << poses.size() << " boards (9x6 inner corners, 60 mm) -> " << out_dir << "\n";
    } else {
      bp::WorldState s;
      for (const auto& spec : marker_specs) {
        bp::ArenaMarker m;
        try {
          m = bp::ParseArenaMarker(spec, 0.0);
        } catch (const std::invalid_argument& e) {
          std::cerr << "brids_render: --marker " << e.what() << "\n";
          return 2;
        }
        bp::ReferenceMarkerState r;
        r.marker_id = static_cast<std::uint32_t>(m.id);
        r.centre = m.world;
        r.height_mm = m.height_mm;
        r.side_mm = reference_mm > 0 ? reference_mm : p.aruco().marker_size_mm();
        s.reference_markers.push_back(r);
      }
      if (marker_specs.empty()) {
        for (const auto& m : bp::DefaultArenaMarkers(a.width_mm(), a.height_mm())) {
          s.robots.push_back({static_cast<std::uint32_t>(m.id), brids::Pose2{m.world, 0.0}});
        }
      }
      if (!cv::imwrite(arena_out, renderer.Render(s, 0))) {
        throw std::runtime_error(arena_out + ": cannot write");
      }
      std::cout << "arena markers -> " << arena_out << "\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "brids_render: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
