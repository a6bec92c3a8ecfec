// The state of a run as brids_web shows it: the dashboard's JSON (GET /api/state) and the
// Foxglove scene (channel "brids/scene", foxglove.SceneUpdate in JSON), built from the wire
// values the node takes off the bus. A plain library: no DDS, no clock, no sockets.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "idl/config/brids_config.pb.h"
#include "idl/dds/messages.hpp"

namespace brids::web {

struct EStopState {
  bool latched = false;  // as the simulator and the bridge latch it (dds::EStopLatch)
  std::string reason;    // the first engaging source's reason while latched
};

class RunView {
 public:
  explicit RunView(const config::Config& config);

  // A pose of a robot (1..N) or of the beetle (kind ENTITY_INSECT); non-finite ones are
  // refused (false).
  bool OnPose(const wire::Pose& pose);
  void OnFrame(const wire::Frame& frame);
  // START of an episode clears the trail.
  void OnEpisode(const wire::EpisodeControl& control);
  void OnStats(const wire::EpisodeStats& stats);
  // Episode records fill the table (one row per episode, the newest record of it wins).
  void OnRecord(const wire::EpisodeRecord& record);
  void SetEStop(EStopState estop) { estop_ = std::move(estop); }

  // The dashboard's JSON. 'extra' fields (control, message, server counters) are merged in.
  [[nodiscard]] std::string StateJson(std::string_view extra_json_object = "{}") const;
  // A foxglove.SceneUpdate (JSON) stamped 'stamp_ns' (ns since the epoch): the arena (walls,
  // floor), the goal and its arrival circle, every robot (body, heading arrow, id label), the
  // beetle (body, heading arrow) and its trail. Millimetres become metres, frame "arena".
  [[nodiscard]] std::string SceneJson(std::int64_t stamp_ns) const;
  // The JSON schema the scene channel advertises.
  static std::string_view SceneSchema();

  [[nodiscard]] std::uint32_t episode() const { return episode_; }
  [[nodiscard]] std::uint32_t frame() const { return frame_; }
  [[nodiscard]] std::size_t episodes_recorded() const { return records_.size(); }

 private:
  struct Body {
    double x = 0, y = 0, theta = 0;
  };
  struct Agent {
    std::optional<double> reward, score, weight;
    std::uint32_t stats_episode = 0;
  };
  config::Config config_;
  std::size_t trail_max_;
  std::map<int, Body> robots_;
  std::optional<Body> beetle_;
  std::deque<std::pair<double, double>> trail_;
  std::map<int, Agent> agents_;
  std::map<std::uint32_t, wire::EpisodeRecord> records_;
  std::uint32_t episode_ = 0;
  std::uint32_t frame_ = 0;
  bool running_ = false;
  std::uint32_t arrival_frame_ = 0;
  double mean_distance_mm_ = 0;
  EStopState estop_;
};

}  // namespace brids::web
