// C++ value types of the wire contract (idl/wire/brids.idl), one per IDL struct.
//
// These own their data (std::string, std::vector), so code above idl/dds never touches the
// generated C structs, their sequence buffers or loans. Members mirror the IDL one to one
// (same names, same order, same units); idl/dds/wire_traits.cpp converts both ways and is
// the only place that must change when a member is appended to the IDL.
//
// Enumerations keep the IDL's numeric values; a value a newer writer added is carried
// through unchanged (check with the Is*Known helpers before switching on it).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace brids::wire {

inline constexpr std::uint32_t kWireSchemaVersion = 6;  // = WIRE_SCHEMA_VERSION in the IDL
inline constexpr std::int32_t kInsectEntityId = 100;    // robots are 1..N
inline constexpr std::size_t kProximitySensors = 8;

enum class EntityKind : std::uint32_t { kRobot = 0, kInsect = 1 };
enum class PoseSource : std::uint32_t { kSim = 0, kTracker = 1 };
enum class EpisodePhase : std::uint32_t { kStart = 0, kEnd = 1, kAbort = 2 };
enum class OperatorCommandKind : std::uint32_t {
  kStartEpisode = 0,
  kAbortEpisode = 1,
  kClearEstop = 2
};
enum class LinkState : std::uint32_t { kDown = 0, kConnecting = 1, kUp = 2, kDegraded = 3 };
enum class RobotStopReason : std::uint32_t {
  kNone = 0,
  kNoCommand = 1,
  kNoPose = 2,
  kEStop = 3,
  kLinkDown = 4,
  kTrackingDisagrees = 5,
  kOutsideFence = 6
};

// brids/pose, brids/truth and brids/robot_truth. Key: entity_id.
struct Pose {
  std::int32_t entity_id = 0;
  EntityKind kind = EntityKind::kRobot;
  double x_mm = 0;
  double y_mm = 0;
  double theta_rad = 0;
  std::uint32_t episode = 0;
  std::uint32_t frame = 0;
  std::int64_t stamp_ns = 0;
  PoseSource source = PoseSource::kSim;  // logs and viewers only, never agent logic
  double quality = 1;
  friend bool operator==(const Pose&, const Pose&) = default;
};

// brids/frame: written after all poses of frame 'number'. No key.
struct Frame {
  std::uint32_t episode = 0;
  std::uint32_t number = 0;
  std::int64_t stamp_ns = 0;
  std::uint32_t entity_count = 0;
  bool terminated = false;                  // arrival
  bool truncated = false;                   // iteration cap or real-time timeout
  std::uint32_t arrival_frame = 0;          // first frame with the insect in the goal; 0 = none
  double mean_insect_goal_distance_mm = 0;  // mean over frames 1..number
  friend bool operator==(const Frame&, const Frame&) = default;
};

struct Actuators {
  bool odor_pump_1 = false;
  bool odor_pump_2 = false;
  bool fan_1 = false;
  bool fan_2 = false;
  bool vibration = false;
  friend bool operator==(const Actuators&, const Actuators&) = default;
};

// brids/action. Key: agent_id. Exclusive ownership: the strongest live writer wins.
struct Action {
  std::int32_t agent_id = 0;
  std::uint32_t episode = 0;
  std::uint32_t frame = 0;
  std::int32_t action_index = 0;  // -1 = explicit target only
  double target_x_mm = 0;
  double target_y_mm = 0;
  Actuators actuators{};
  std::int64_t stamp_ns = 0;
  friend bool operator==(const Action&, const Action&) = default;
};

// brids/estop. Key: source_id.
struct EStop {
  std::int32_t source_id = 0;
  bool engaged = true;
  std::string reason;
  std::int64_t stamp_ns = 0;
  friend bool operator==(const EStop&, const EStop&) = default;
};

// brids/episode. No key.
struct EpisodeControl {
  std::uint32_t episode = 0;
  EpisodePhase phase = EpisodePhase::kStart;
  std::uint64_t seed = 0;
  std::string strategy;
  std::int64_t stamp_ns = 0;
  std::vector<std::int32_t> agent_ids;  // START: the agents taking part; empty = all
  friend bool operator==(const EpisodeControl&, const EpisodeControl&) = default;
};

// brids/operator. No key.
struct OperatorCommand {
  OperatorCommandKind command = OperatorCommandKind::kStartEpisode;
  std::int32_t source_id = 0;
  std::int64_t stamp_ns = 0;
  friend bool operator==(const OperatorCommand&, const OperatorCommand&) = default;
};

// brids/episode_stats. Key: agent_id.
struct EpisodeStats {
  std::int32_t agent_id = 0;
  std::uint32_t episode = 0;
  std::uint32_t iterations = 0;
  double avg_reward = 0;         // eq. 3.1
  double positive_fraction = 0;  // eq. 3.2 (r >= 0 counts as positive)
  double abs_avg_reward = 0;     // eq. 3.3
  double reward_sum = 0;
  double abs_reward_sum = 0;
  double positive_reward_sum = 0;
  double negative_reward_sum = 0;
  std::uint32_t unobserved_frames = 0;  // frames without a fresh observation (not acted on)
  std::string remark;                   // why the statistics are incomplete; "" = they are not
  friend bool operator==(const EpisodeStats&, const EpisodeStats&) = default;
};

// brids/qtable. Key: agent_id. values/visits are row-major [state * n_actions + action].
struct QTable {
  std::int32_t agent_id = 0;
  std::uint32_t episode = 0;
  std::uint32_t n_states = 0;
  std::uint32_t n_actions = 0;
  std::vector<double> values;
  std::vector<std::uint32_t> visits;
  friend bool operator==(const QTable&, const QTable&) = default;
};

// brids/qtable_merged. Key: target_agent_id.
struct MergedQTable {
  std::int32_t target_agent_id = 0;
  std::uint32_t episode = 0;
  std::string strategy;
  std::vector<std::int32_t> source_ids;
  std::vector<double> weights;  // weights[i] belongs to source_ids[i]
  std::uint32_t n_states = 0;
  std::uint32_t n_actions = 0;
  std::vector<double> values;
  friend bool operator==(const MergedQTable&, const MergedQTable&) = default;
};

// MergedQTable::target_agent_id of a table shared by every learner in its source_ids (the
// strategies that give every learner the same merge: one sample instead of one per learner).
inline constexpr std::int32_t kSharedMergeTarget = 0;
// True if 'table' is the merged table of learner 'agent_id': its own (target 'agent_id') or
// the shared one (target kSharedMergeTarget) of an episode it contributed to.
inline bool IsMergedTableOf(const MergedQTable& table, std::int32_t agent_id) {
  return table.target_agent_id == agent_id ||
         (table.target_agent_id == kSharedMergeTarget &&
          std::find(table.source_ids.begin(), table.source_ids.end(), agent_id) !=
              table.source_ids.end());
}

struct AgentScore {
  std::int32_t agent_id = 0;
  double score = 0;
  double weight = 0;
  friend bool operator==(const AgentScore&, const AgentScore&) = default;
};

// brids/episode_record. Key: episode.
struct EpisodeRecord {
  std::uint32_t episode = 0;
  bool arrived = false;
  std::uint32_t arrival_frame = 0;  // meaningful only when 'arrived'
  std::uint32_t iterations = 0;
  double mean_insect_goal_distance_mm = 0;
  std::vector<std::int32_t> live_agent_ids;
  std::vector<AgentScore> scores;
  std::string strategy;
  std::uint64_t seed = 0;
  std::vector<std::int32_t> absent_agent_ids;  // did not complete the episode
  std::uint32_t interrupted_attempts = 0;      // cut off by a lost simulator, run again
  std::vector<std::string> absent_reasons;     // absent_reasons[i]: why absent_agent_ids[i]
  friend bool operator==(const EpisodeRecord&, const EpisodeRecord&) = default;
};

// brids/telemetry. Key: robot_id.
struct Telemetry {
  std::int32_t robot_id = 0;
  LinkState link_state = LinkState::kDown;
  double reply_latency_ms = 0;
  double battery_v = 0;
  std::array<std::uint16_t, kProximitySensors> proximity{};
  std::int32_t left_steps = 0;
  std::int32_t right_steps = 0;
  std::int64_t stamp_ns = 0;
  RobotStopReason stop_reason = RobotStopReason::kNone;
  std::string stop_detail;  // one sentence; "" when driven
  std::uint64_t cycles_ok = 0;
  std::uint64_t reply_timeouts = 0;
  std::uint64_t rejected_replies = 0;
  std::uint64_t reconnects = 0;
  std::uint64_t targets_clamped = 0;
  double tracking_error_mm = 0;  // tracked pose vs odometry
  friend bool operator==(const Telemetry&, const Telemetry&) = default;
};

// Shape checks for messages whose sizes travel separately from their data. Each returns ""
// when consistent, else a one-line reason ("values has 10 elements, n_states*n_actions=12").
std::string ShapeError(const QTable& table);
std::string ShapeError(const MergedQTable& table);

}  // namespace brids::wire
