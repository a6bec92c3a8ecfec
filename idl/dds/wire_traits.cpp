#include "idl/dds/wire_traits.hpp"

#include <cstring>

namespace brids::dds {
namespace {

// Borrowing views for dds_write: the C sequence/string points into the C++ value.
template <typename Seq, typename Elem>
void Borrow(const std::vector<Elem>& in, Seq& out) {
  out._maximum = static_cast<uint32_t>(in.size());
  out._length = static_cast<uint32_t>(in.size());
  out._buffer = const_cast<Elem*>(in.data());  // dds_write only reads it
  out._release = false;
}
char* Borrow(const std::string& in) { return const_cast<char*>(in.c_str()); }

template <typename Elem, typename Seq>
std::vector<Elem> Copy(const Seq& in) {
  if (in._buffer == nullptr || in._length == 0) return {};
  return std::vector<Elem>(in._buffer, in._buffer + in._length);
}
std::string Copy(const char* in) { return in == nullptr ? std::string() : std::string(in); }

// A sequence<string> borrows an array of pointers into the strings: it lives in a per-thread
// buffer, valid until the next borrow on the same thread (Writer::Write calls ToC and then
// dds_write at once, so one buffer per thread is enough).
void Borrow(const std::vector<std::string>& in, dds_sequence_string& out) {
  thread_local std::vector<char*> pointers;
  pointers.clear();
  for (const std::string& s : in) pointers.push_back(Borrow(s));
  out._maximum = static_cast<uint32_t>(pointers.size());
  out._length = static_cast<uint32_t>(pointers.size());
  out._buffer = pointers.data();
  out._release = false;
}
std::vector<std::string> Copy(const dds_sequence_string& in) {
  std::vector<std::string> out;
  if (in._buffer == nullptr) return out;
  for (uint32_t i = 0; i < in._length; ++i) out.push_back(Copy(in._buffer[i]));
  return out;
}

template <typename E, typename CEnum>
E Enum(CEnum value) {
  return static_cast<E>(static_cast<std::uint32_t>(value));
}
template <typename CEnum, typename E>
CEnum CEnumOf(E value) {
  return static_cast<CEnum>(static_cast<std::uint32_t>(value));
}

}  // namespace

void WireTraits<wire::Pose>::ToC(const wire::Pose& v, CType& c) {
  c.entity_id = v.entity_id;
  c.kind = CEnumOf<brids_wire_EntityKind>(v.kind);
  c.x_mm = v.x_mm;
  c.y_mm = v.y_mm;
  c.theta_rad = v.theta_rad;
  c.episode = v.episode;
  c.frame = v.frame;
  c.stamp_ns = v.stamp_ns;
  c.source = CEnumOf<brids_wire_PoseSource>(v.source);
  c.quality = v.quality;
}
wire::Pose WireTraits<wire::Pose>::FromC(const CType& c) {
  return {c.entity_id,
          Enum<wire::EntityKind>(c.kind),
          c.x_mm,
          c.y_mm,
          c.theta_rad,
          c.episode,
          c.frame,
          c.stamp_ns,
          Enum<wire::PoseSource>(c.source),
          c.quality};
}

void WireTraits<wire::Frame>::ToC(const wire::Frame& v, CType& c) {
  c.episode = v.episode;
  c.number = v.number;
  c.stamp_ns = v.stamp_ns;
  c.entity_count = v.entity_count;
  c.terminated = v.terminated;
  c.truncated = v.truncated;
  c.arrival_frame = v.arrival_frame;
  c.mean_insect_goal_distance_mm = v.mean_insect_goal_distance_mm;
}
wire::Frame WireTraits<wire::Frame>::FromC(const CType& c) {
  return {c.episode,    c.number,    c.stamp_ns,      c.entity_count,
          c.terminated, c.truncated, c.arrival_frame, c.mean_insect_goal_distance_mm};
}

void WireTraits<wire::Action>::ToC(const wire::Action& v, CType& c) {
  c.agent_id = v.agent_id;
  c.episode = v.episode;
  c.frame = v.frame;
  c.action_index = v.action_index;
  c.target_x_mm = v.target_x_mm;
  c.target_y_mm = v.target_y_mm;
  c.actuators.odor_pump_1 = v.actuators.odor_pump_1;
  c.actuators.odor_pump_2 = v.actuators.odor_pump_2;
  c.actuators.fan_1 = v.actuators.fan_1;
  c.actuators.fan_2 = v.actuators.fan_2;
  c.actuators.vibration = v.actuators.vibration;
  c.stamp_ns = v.stamp_ns;
}
wire::Action WireTraits<wire::Action>::FromC(const CType& c) {
  wire::Action v;
  v.agent_id = c.agent_id;
  v.episode = c.episode;
  v.frame = c.frame;
  v.action_index = c.action_index;
  v.target_x_mm = c.target_x_mm;
  v.target_y_mm = c.target_y_mm;
  v.actuators = {c.actuators.odor_pump_1, c.actuators.odor_pump_2, c.actuators.fan_1,
                 c.actuators.fan_2, c.actuators.vibration};
  v.stamp_ns = c.stamp_ns;
  return v;
}

void WireTraits<wire::EStop>::ToC(const wire::EStop& v, CType& c) {
  c.source_id = v.source_id;
  c.engaged = v.engaged;
  c.reason = Borrow(v.reason);
  c.stamp_ns = v.stamp_ns;
}
wire::EStop WireTraits<wire::EStop>::FromC(const CType& c) {
  return {c.source_id, c.engaged, Copy(c.reason), c.stamp_ns};
}

void WireTraits<wire::EpisodeControl>::ToC(const wire::EpisodeControl& v, CType& c) {
  c.episode = v.episode;
  c.phase = CEnumOf<brids_wire_EpisodePhase>(v.phase);
  c.seed = v.seed;
  c.strategy = Borrow(v.strategy);
  c.stamp_ns = v.stamp_ns;
  Borrow(v.agent_ids, c.agent_ids);
}
wire::EpisodeControl WireTraits<wire::EpisodeControl>::FromC(const CType& c) {
  return {c.episode,  Enum<wire::EpisodePhase>(c.phase), c.seed, Copy(c.strategy),
          c.stamp_ns, Copy<std::int32_t>(c.agent_ids)};
}

void WireTraits<wire::OperatorCommand>::ToC(const wire::OperatorCommand& v, CType& c) {
  c.command = CEnumOf<brids_wire_OperatorCommandKind>(v.command);
  c.source_id = v.source_id;
  c.stamp_ns = v.stamp_ns;
}
wire::OperatorCommand WireTraits<wire::OperatorCommand>::FromC(const CType& c) {
  return {Enum<wire::OperatorCommandKind>(c.command), c.source_id, c.stamp_ns};
}

void WireTraits<wire::EpisodeStats>::ToC(const wire::EpisodeStats& v, CType& c) {
  c.agent_id = v.agent_id;
  c.episode = v.episode;
  c.iterations = v.iterations;
  c.avg_reward = v.avg_reward;
  c.positive_fraction = v.positive_fraction;
  c.abs_avg_reward = v.abs_avg_reward;
  c.reward_sum = v.reward_sum;
  c.abs_reward_sum = v.abs_reward_sum;
  c.positive_reward_sum = v.positive_reward_sum;
  c.negative_reward_sum = v.negative_reward_sum;
  c.unobserved_frames = v.unobserved_frames;
  c.remark = Borrow(v.remark);
}
wire::EpisodeStats WireTraits<wire::EpisodeStats>::FromC(const CType& c) {
  return {c.agent_id,           c.episode,           c.iterations,
          c.avg_reward,         c.positive_fraction, c.abs_avg_reward,
          c.reward_sum,         c.abs_reward_sum,    c.positive_reward_sum,
          c.negative_reward_sum, c.unobserved_frames, Copy(c.remark)};
}

void WireTraits<wire::QTable>::ToC(const wire::QTable& v, CType& c) {
  c.agent_id = v.agent_id;
  c.episode = v.episode;
  c.n_states = v.n_states;
  c.n_actions = v.n_actions;
  Borrow(v.values, c.values);
  Borrow(v.visits, c.visits);
}
wire::QTable WireTraits<wire::QTable>::FromC(const CType& c) {
  return {c.agent_id,
          c.episode,
          c.n_states,
          c.n_actions,
          Copy<double>(c.values),
          Copy<std::uint32_t>(c.visits)};
}

void WireTraits<wire::MergedQTable>::ToC(const wire::MergedQTable& v, CType& c) {
  c.target_agent_id = v.target_agent_id;
  c.episode = v.episode;
  c.strategy = Borrow(v.strategy);
  Borrow(v.source_ids, c.source_ids);
  Borrow(v.weights, c.weights);
  c.n_states = v.n_states;
  c.n_actions = v.n_actions;
  Borrow(v.values, c.values);
}
wire::MergedQTable WireTraits<wire::MergedQTable>::FromC(const CType& c) {
  return {c.target_agent_id,       c.episode,  Copy(c.strategy), Copy<std::int32_t>(c.source_ids),
          Copy<double>(c.weights), c.n_states, c.n_actions,      Copy<double>(c.values)};
}

void WireTraits<wire::EpisodeRecord>::ToC(const wire::EpisodeRecord& v, CType& c) {
  // wire::AgentScore and brids_wire_AgentScore are both {int32, double, double}; the
  // static_asserts make the borrowed reinterpretation safe.
  static_assert(sizeof(wire::AgentScore) == sizeof(brids_wire_AgentScore));
  static_assert(offsetof(wire::AgentScore, score) == offsetof(brids_wire_AgentScore, score));
  static_assert(offsetof(wire::AgentScore, weight) == offsetof(brids_wire_AgentScore, weight));
  c.episode = v.episode;
  c.arrived = v.arrived;
  c.arrival_frame = v.arrival_frame;
  c.iterations = v.iterations;
  c.mean_insect_goal_distance_mm = v.mean_insect_goal_distance_mm;
  Borrow(v.live_agent_ids, c.live_agent_ids);
  c.scores._maximum = static_cast<uint32_t>(v.scores.size());
  c.scores._length = static_cast<uint32_t>(v.scores.size());
  c.scores._buffer =
      reinterpret_cast<brids_wire_AgentScore*>(const_cast<wire::AgentScore*>(v.scores.data()));
  c.scores._release = false;
  c.strategy = Borrow(v.strategy);
  c.seed = v.seed;
  Borrow(v.absent_agent_ids, c.absent_agent_ids);
  c.interrupted_attempts = v.interrupted_attempts;
  Borrow(v.absent_reasons, c.absent_reasons);
}
wire::EpisodeRecord WireTraits<wire::EpisodeRecord>::FromC(const CType& c) {
  wire::EpisodeRecord v;
  v.episode = c.episode;
  v.arrived = c.arrived;
  v.arrival_frame = c.arrival_frame;
  v.iterations = c.iterations;
  v.mean_insect_goal_distance_mm = c.mean_insect_goal_distance_mm;
  v.live_agent_ids = Copy<std::int32_t>(c.live_agent_ids);
  if (c.scores._buffer != nullptr) {
    for (uint32_t i = 0; i < c.scores._length; ++i) {
      const auto& s = c.scores._buffer[i];
      v.scores.push_back({s.agent_id, s.score, s.weight});
    }
  }
  v.strategy = Copy(c.strategy);
  v.seed = c.seed;
  v.absent_agent_ids = Copy<std::int32_t>(c.absent_agent_ids);
  v.interrupted_attempts = c.interrupted_attempts;
  v.absent_reasons = Copy(c.absent_reasons);
  return v;
}

void WireTraits<wire::Telemetry>::ToC(const wire::Telemetry& v, CType& c) {
  static_assert(sizeof(c.proximity) / sizeof(c.proximity[0]) == wire::kProximitySensors);
  c.robot_id = v.robot_id;
  c.link_state = CEnumOf<brids_wire_LinkState>(v.link_state);
  c.reply_latency_ms = v.reply_latency_ms;
  c.battery_v = v.battery_v;
  std::memcpy(c.proximity, v.proximity.data(), sizeof(c.proximity));
  c.left_steps = v.left_steps;
  c.right_steps = v.right_steps;
  c.stamp_ns = v.stamp_ns;
  c.stop_reason = CEnumOf<brids_wire_RobotStopReason>(v.stop_reason);
  c.stop_detail = Borrow(v.stop_detail);
  c.cycles_ok = v.cycles_ok;
  c.reply_timeouts = v.reply_timeouts;
  c.rejected_replies = v.rejected_replies;
  c.reconnects = v.reconnects;
  c.targets_clamped = v.targets_clamped;
  c.tracking_error_mm = v.tracking_error_mm;
}
wire::Telemetry WireTraits<wire::Telemetry>::FromC(const CType& c) {
  wire::Telemetry v;
  v.robot_id = c.robot_id;
  v.link_state = Enum<wire::LinkState>(c.link_state);
  v.reply_latency_ms = c.reply_latency_ms;
  v.battery_v = c.battery_v;
  std::memcpy(v.proximity.data(), c.proximity, sizeof(c.proximity));
  v.left_steps = c.left_steps;
  v.right_steps = c.right_steps;
  v.stamp_ns = c.stamp_ns;
  v.stop_reason = Enum<wire::RobotStopReason>(c.stop_reason);
  v.stop_detail = Copy(c.stop_detail);
  v.cycles_ok = c.cycles_ok;
  v.reply_timeouts = c.reply_timeouts;
  v.rejected_replies = c.rejected_replies;
  v.reconnects = c.reconnects;
  v.targets_clamped = c.targets_clamped;
  v.tracking_error_mm = c.tracking_error_mm;
  return v;
}

}  // namespace brids::dds

namespace brids::wire {
namespace {
std::string SizeMismatch(const char* what, std::size_t got, std::size_t want) {
  return std::string(what) + " has " + std::to_string(got) +
         " elements, n_states*n_actions=" + std::to_string(want);
}
}  // namespace

std::string ShapeError(const QTable& table) {
  const std::size_t want = std::size_t{table.n_states} * table.n_actions;
  if (table.n_states == 0 || table.n_actions == 0) return "n_states and n_actions must be > 0";
  if (table.values.size() != want) return SizeMismatch("values", table.values.size(), want);
  if (!table.visits.empty() && table.visits.size() != want) {
    return SizeMismatch("visits", table.visits.size(), want);
  }
  return "";
}

std::string ShapeError(const MergedQTable& table) {
  const std::size_t want = std::size_t{table.n_states} * table.n_actions;
  if (table.n_states == 0 || table.n_actions == 0) return "n_states and n_actions must be > 0";
  if (table.values.size() != want) return SizeMismatch("values", table.values.size(), want);
  if (table.source_ids.size() != table.weights.size()) {
    return "source_ids has " + std::to_string(table.source_ids.size()) + " elements, weights " +
           std::to_string(table.weights.size());
  }
  return "";
}

}  // namespace brids::wire
