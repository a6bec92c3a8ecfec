#include "deploy/recorder/log_format.hpp"

#include <algorithm>
#include <array>
#include <cstring>

#include "idl/core/file_bytes.hpp"

namespace brids::record {
namespace {

constexpr std::array<std::string_view, std::variant_size_v<WireValue>> kPayloadNames{
    "pose",          "frame",  "action",        "estop",          "episode",  "operator_command",
    "episode_stats", "qtable", "qtable_merged", "episode_record", "telemetry"};

template <typename E>
E EnumOf(std::uint32_t v) {
  return static_cast<E>(v);
}
template <typename E>
std::uint32_t ValueOf(E e) {
  return static_cast<std::uint32_t>(e);
}
template <typename Field, typename T>
void Put(const std::vector<T>& in, Field* out) {
  out->Reserve(static_cast<int>(in.size()));
  for (const T& v : in) out->Add(v);
}
template <typename T, typename Field>
std::vector<T> Get(const Field& in) {
  return std::vector<T>(in.begin(), in.end());
}

void ToProto(const wire::Pose& v, Pose& p) {
  p.set_entity_id(v.entity_id);
  p.set_kind(ValueOf(v.kind));
  p.set_x_mm(v.x_mm);
  p.set_y_mm(v.y_mm);
  p.set_theta_rad(v.theta_rad);
  p.set_episode(v.episode);
  p.set_frame(v.frame);
  p.set_stamp_ns(v.stamp_ns);
  p.set_source(ValueOf(v.source));
  p.set_quality(v.quality);
}
wire::Pose FromProto(const Pose& p) {
  return {p.entity_id(),
          EnumOf<wire::EntityKind>(p.kind()),
          p.x_mm(),
          p.y_mm(),
          p.theta_rad(),
          p.episode(),
          p.frame(),
          p.stamp_ns(),
          EnumOf<wire::PoseSource>(p.source()),
          p.quality()};
}

void ToProto(const wire::Frame& v, Frame& p) {
  p.set_episode(v.episode);
  p.set_number(v.number);
  p.set_stamp_ns(v.stamp_ns);
  p.set_entity_count(v.entity_count);
  p.set_terminated(v.terminated);
  p.set_truncated(v.truncated);
  p.set_arrival_frame(v.arrival_frame);
  p.set_mean_insect_goal_distance_mm(v.mean_insect_goal_distance_mm);
}
wire::Frame FromProto(const Frame& p) {
  return {p.episode(),    p.number(),    p.stamp_ns(),      p.entity_count(),
          p.terminated(), p.truncated(), p.arrival_frame(), p.mean_insect_goal_distance_mm()};
}

void ToProto(const wire::Action& v, Action& p) {
  p.set_agent_id(v.agent_id);
  p.set_episode(v.episode);
  p.set_frame(v.frame);
  p.set_action_index(v.action_index);
  p.set_target_x_mm(v.target_x_mm);
  p.set_target_y_mm(v.target_y_mm);
  Actuators& a = *p.mutable_actuators();
  a.set_odor_pump_1(v.actuators.odor_pump_1);
  a.set_odor_pump_2(v.actuators.odor_pump_2);
  a.set_fan_1(v.actuators.fan_1);
  a.set_fan_2(v.actuators.fan_2);
  a.set_vibration(v.actuators.vibration);
  p.set_stamp_ns(v.stamp_ns);
}
wire::Action FromProto(const Action& p) {
  const Actuators& a = p.actuators();
  return {p.agent_id(),
          p.episode(),
          p.frame(),
          p.action_index(),
          p.target_x_mm(),
          p.target_y_mm(),
          {a.odor_pump_1(), a.odor_pump_2(), a.fan_1(), a.fan_2(), a.vibration()},
          p.stamp_ns()};
}

void ToProto(const wire::EStop& v, EStop& p) {
  p.set_source_id(v.source_id);
  p.set_engaged(v.engaged);
  p.set_reason(v.reason);
  p.set_stamp_ns(v.stamp_ns);
}
wire::EStop FromProto(const EStop& p) {
  return {p.source_id(), p.engaged(), p.reason(), p.stamp_ns()};
}

void ToProto(const wire::EpisodeControl& v, EpisodeControl& p) {
  p.set_episode(v.episode);
  p.set_phase(ValueOf(v.phase));
  p.set_seed(v.seed);
  p.set_strategy(v.strategy);
  p.set_stamp_ns(v.stamp_ns);
  Put(v.agent_ids, p.mutable_agent_ids());
}
wire::EpisodeControl FromProto(const EpisodeControl& p) {
  return {p.episode(),  EnumOf<wire::EpisodePhase>(p.phase()), p.seed(), p.strategy(),
          p.stamp_ns(), Get<std::int32_t>(p.agent_ids())};
}

void ToProto(const wire::OperatorCommand& v, OperatorCommand& p) {
  p.set_command(ValueOf(v.command));
  p.set_source_id(v.source_id);
  p.set_stamp_ns(v.stamp_ns);
}
wire::OperatorCommand FromProto(const OperatorCommand& p) {
  return {EnumOf<wire::OperatorCommandKind>(p.command()), p.source_id(), p.stamp_ns()};
}

void ToProto(const wire::EpisodeStats& v, EpisodeStats& p) {
  p.set_agent_id(v.agent_id);
  p.set_episode(v.episode);
  p.set_iterations(v.iterations);
  p.set_avg_reward(v.avg_reward);
  p.set_positive_fraction(v.positive_fraction);
  p.set_abs_avg_reward(v.abs_avg_reward);
  p.set_reward_sum(v.reward_sum);
  p.set_abs_reward_sum(v.abs_reward_sum);
  p.set_positive_reward_sum(v.positive_reward_sum);
  p.set_negative_reward_sum(v.negative_reward_sum);
  p.set_unobserved_frames(v.unobserved_frames);
  p.set_remark(v.remark);
}
wire::EpisodeStats FromProto(const EpisodeStats& p) {
  return {p.agent_id(),           p.episode(),           p.iterations(),
          p.avg_reward(),         p.positive_fraction(), p.abs_avg_reward(),
          p.reward_sum(),         p.abs_reward_sum(),    p.positive_reward_sum(),
          p.negative_reward_sum(), p.unobserved_frames(),  p.remark()};
}

void ToProto(const wire::QTable& v, QTable& p) {
  p.set_agent_id(v.agent_id);
  p.set_episode(v.episode);
  p.set_n_states(v.n_states);
  p.set_n_actions(v.n_actions);
  Put(v.values, p.mutable_values());
  Put(v.visits, p.mutable_visits());
}
wire::QTable FromProto(const QTable& p) {
  return {p.agent_id(),
          p.episode(),
          p.n_states(),
          p.n_actions(),
          Get<double>(p.values()),
          Get<std::uint32_t>(p.visits())};
}

void ToProto(const wire::MergedQTable& v, MergedQTable& p) {
  p.set_target_agent_id(v.target_agent_id);
  p.set_episode(v.episode);
  p.set_strategy(v.strategy);
  Put(v.source_ids, p.mutable_source_ids());
  Put(v.weights, p.mutable_weights());
  p.set_n_states(v.n_states);
  p.set_n_actions(v.n_actions);
  Put(v.values, p.mutable_values());
}
wire::MergedQTable FromProto(const MergedQTable& p) {
  return {p.target_agent_id(),      p.episode(),  p.strategy(),  Get<std::int32_t>(p.source_ids()),
          Get<double>(p.weights()), p.n_states(), p.n_actions(), Get<double>(p.values())};
}

void ToProto(const wire::EpisodeRecord& v, EpisodeRecord& p) {
  p.set_episode(v.episode);
  p.set_arrived(v.arrived);
  p.set_arrival_frame(v.arrival_frame);
  p.set_iterations(v.iterations);
  p.set_mean_insect_goal_distance_mm(v.mean_insect_goal_distance_mm);
  Put(v.live_agent_ids, p.mutable_live_agent_ids());
  for (const wire::AgentScore& s : v.scores) {
    AgentScore& a = *p.add_scores();
    a.set_agent_id(s.agent_id);
    a.set_score(s.score);
    a.set_weight(s.weight);
  }
  p.set_strategy(v.strategy);
  p.set_seed(v.seed);
  Put(v.absent_agent_ids, p.mutable_absent_agent_ids());
  p.set_interrupted_attempts(v.interrupted_attempts);
  for (const std::string& reason : v.absent_reasons) p.add_absent_reasons(reason);
}
wire::EpisodeRecord FromProto(const EpisodeRecord& p) {
  wire::EpisodeRecord r{p.episode(),
                        p.arrived(),
                        p.arrival_frame(),
                        p.iterations(),
                        p.mean_insect_goal_distance_mm(),
                        Get<std::int32_t>(p.live_agent_ids()),
                        {},
                        p.strategy(),
                        p.seed(),
                        Get<std::int32_t>(p.absent_agent_ids()),
                        p.interrupted_attempts(),
                        {p.absent_reasons().begin(), p.absent_reasons().end()}};
  for (const AgentScore& a : p.scores()) r.scores.push_back({a.agent_id(), a.score(), a.weight()});
  return r;
}

void ToProto(const wire::Telemetry& v, Telemetry& p) {
  p.set_robot_id(v.robot_id);
  p.set_link_state(ValueOf(v.link_state));
  p.set_reply_latency_ms(v.reply_latency_ms);
  p.set_battery_v(v.battery_v);
  for (std::uint16_t x : v.proximity) p.add_proximity(x);
  p.set_left_steps(v.left_steps);
  p.set_right_steps(v.right_steps);
  p.set_stamp_ns(v.stamp_ns);
  p.set_stop_reason(ValueOf(v.stop_reason));
  p.set_stop_detail(v.stop_detail);
  p.set_cycles_ok(v.cycles_ok);
  p.set_reply_timeouts(v.reply_timeouts);
  p.set_rejected_replies(v.rejected_replies);
  p.set_reconnects(v.reconnects);
  p.set_targets_clamped(v.targets_clamped);
  p.set_tracking_error_mm(v.tracking_error_mm);
}
wire::Telemetry FromProto(const Telemetry& p) {
  wire::Telemetry t;
  t.robot_id = p.robot_id();
  t.link_state = EnumOf<wire::LinkState>(p.link_state());
  t.reply_latency_ms = p.reply_latency_ms();
  t.battery_v = p.battery_v();
  for (int i = 0; i < p.proximity_size() && i < static_cast<int>(t.proximity.size()); ++i) {
    t.proximity[static_cast<std::size_t>(i)] = static_cast<std::uint16_t>(p.proximity(i));
  }
  t.left_steps = p.left_steps();
  t.right_steps = p.right_steps();
  t.stamp_ns = p.stamp_ns();
  t.stop_reason = EnumOf<wire::RobotStopReason>(p.stop_reason());
  t.stop_detail = p.stop_detail();
  t.cycles_ok = p.cycles_ok();
  t.reply_timeouts = p.reply_timeouts();
  t.rejected_replies = p.rejected_replies();
  t.reconnects = p.reconnects();
  t.targets_clamped = p.targets_clamped();
  t.tracking_error_mm = p.tracking_error_mm();
  return t;
}

}  // namespace

std::string_view PayloadName(const WireValue& value) { return kPayloadNames[value.index()]; }

void SetPayload(const WireValue& value, LogRecord& record) {
  std::visit(
      [&record](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, wire::Pose>) ToProto(v, *record.mutable_pose());
        if constexpr (std::is_same_v<T, wire::Frame>) ToProto(v, *record.mutable_frame());
        if constexpr (std::is_same_v<T, wire::Action>) ToProto(v, *record.mutable_action());
        if constexpr (std::is_same_v<T, wire::EStop>) ToProto(v, *record.mutable_estop());
        if constexpr (std::is_same_v<T, wire::EpisodeControl>)
          ToProto(v, *record.mutable_episode());
        if constexpr (std::is_same_v<T, wire::OperatorCommand>)
          ToProto(v, *record.mutable_operator_command());
        if constexpr (std::is_same_v<T, wire::EpisodeStats>)
          ToProto(v, *record.mutable_episode_stats());
        if constexpr (std::is_same_v<T, wire::QTable>) ToProto(v, *record.mutable_qtable());
        if constexpr (std::is_same_v<T, wire::MergedQTable>)
          ToProto(v, *record.mutable_qtable_merged());
        if constexpr (std::is_same_v<T, wire::EpisodeRecord>)
          ToProto(v, *record.mutable_episode_record());
        if constexpr (std::is_same_v<T, wire::Telemetry>) ToProto(v, *record.mutable_telemetry());
      },
      value);
}

std::optional<WireValue> GetPayload(const LogRecord& r) {
  switch (r.payload_case()) {
    case LogRecord::kPose:
      return FromProto(r.pose());
    case LogRecord::kFrame:
      return FromProto(r.frame());
    case LogRecord::kAction:
      return FromProto(r.action());
    case LogRecord::kEstop:
      return FromProto(r.estop());
    case LogRecord::kEpisode:
      return FromProto(r.episode());
    case LogRecord::kOperatorCommand:
      return FromProto(r.operator_command());
    case LogRecord::kEpisodeStats:
      return FromProto(r.episode_stats());
    case LogRecord::kQtable:
      return FromProto(r.qtable());
    case LogRecord::kQtableMerged:
      return FromProto(r.qtable_merged());
    case LogRecord::kEpisodeRecord:
      return FromProto(r.episode_record());
    case LogRecord::kTelemetry:
      return FromProto(r.telemetry());
    case LogRecord::PAYLOAD_NOT_SET:
      break;
  }
  return std::nullopt;
}

LogWriter::LogWriter(const std::filesystem::path& file, const LogHeader& header) : file_(file) {
  if (file.has_parent_path()) {
    std::error_code ec;
    std::filesystem::create_directories(file.parent_path(), ec);
  }
  out_.open(file, std::ios::binary | std::ios::trunc);
  if (!out_) throw LogError(file.string() + ": cannot open for writing");
  Put(std::string(kFileMagic, sizeof kFileMagic));
  Put(FrameBytes(header.SerializeAsString()));
  Flush();
}

void LogWriter::Put(const std::string& bytes) {
  out_.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out_) throw LogError(file_.string() + ": write failed at offset " + std::to_string(bytes_));
  bytes_ += bytes.size();
}

void LogWriter::Write(const LoggedSample& sample) {
  LogRecord r;
  r.set_topic(sample.topic);
  r.set_receive_unix_ns(sample.receive_unix_ns);
  r.set_elapsed_ns(sample.elapsed_ns);
  r.set_source_timestamp_ns(sample.source_timestamp_ns);
  SetPayload(sample.value, r);
  Put(FrameBytes(r.SerializeAsString()));
  ++records_;
}

void LogWriter::Flush() {
  out_.flush();
  if (!out_) throw LogError(file_.string() + ": flush failed at offset " + std::to_string(bytes_));
}

LogReader::LogReader(const std::filesystem::path& file, WarningSink warn)
    : file_(file), warn_(std::move(warn)) {
  std::optional<std::string> bytes = ReadFileBytes(file);
  if (!bytes) throw LogError(file.string() + ": cannot open");
  data_ = std::move(*bytes);
  if (data_.size() < sizeof kFileMagic ||
      std::memcmp(data_.data(), kFileMagic, sizeof kFileMagic) != 0) {
    throw LogError(file.string() + ": offset 0: not a BRIDS log (no BRIDSLOG magic)");
  }
  std::string payload, why;
  std::uint64_t next = 0;
  if (CheckFrame(data_, sizeof kFileMagic, payload, next, why) != FrameResult::kOk) {
    throw LogError(file.string() + ": offset " + std::to_string(sizeof kFileMagic) +
                   ": unreadable header: " + why);
  }
  if (!header_.ParseFromString(payload)) {
    throw LogError(file.string() + ": offset " + std::to_string(sizeof kFileMagic) +
                   ": the header does not decode");
  }
  if (header_.format_version() > kLogFormatVersion) {
    throw LogError(file.string() + ": offset " + std::to_string(sizeof kFileMagic) +
                   ": log format " + std::to_string(header_.format_version()) +
                   " is newer than this reader's " + std::to_string(kLogFormatVersion));
  }
  at_ = next;
}

void LogReader::Warn(std::uint64_t at, const std::string& why, std::uint64_t skipped) {
  ++warnings_;
  if (warn_) {
    warn_(file_.string() + ": offset " + std::to_string(at) + ": " + why + "; skipped " +
          std::to_string(skipped) + " bytes");
  }
}

std::optional<LoggedSample> LogReader::Next() {
  while (true) {
    std::string payload, why;
    std::uint64_t next = 0;
    const std::uint64_t at = at_;
    switch (CheckFrame(data_, at, payload, next, why)) {
      case FrameResult::kEnd:
        return std::nullopt;
      case FrameResult::kTorn:
      case FrameResult::kBad: {
        next = ResyncFrame(data_, at + 1);
        Warn(at, why, next - at);
        at_ = next;
        continue;
      }
      case FrameResult::kOk:
        break;
    }
    at_ = next;
    LogRecord r;
    if (!r.ParseFromString(payload)) {
      Warn(at, "the record does not decode", next - at);
      continue;
    }
    if (r.topic() >= static_cast<std::uint32_t>(header_.topics_size())) {
      Warn(at, "topic index " + std::to_string(r.topic()) + " is not in the header", next - at);
      continue;
    }
    const LogTopic& topic = header_.topics(static_cast<int>(r.topic()));
    std::optional<WireValue> value = GetPayload(r);
    if (!value) {
      Warn(at, "a record of topic " + topic.name() + " without a payload", next - at);
      continue;
    }
    if (PayloadName(*value) != topic.type()) {
      Warn(at,
           "topic " + topic.name() + " carries " + std::string(PayloadName(*value)) +
               ", the header says " + topic.type(),
           next - at);
      continue;
    }
    return LoggedSample{r.topic(),         r.receive_unix_ns(),
                        r.elapsed_ns(),    r.source_timestamp_ns(),
                        std::move(*value), at};
  }
}

LogContents ReadLog(const std::filesystem::path& file, const WarningSink& warn) {
  LogContents c;
  LogReader reader(file, [&](const std::string& w) {
    c.warnings.push_back(w);
    if (warn) warn(w);
  });
  c.header = reader.header();
  while (auto s = reader.Next()) c.samples.push_back(std::move(*s));
  return c;
}

std::string CheckTopicSelection(const std::vector<std::string>& selected,
                                const std::vector<std::string>& known) {
  for (const auto& name : selected) {
    if (std::find(known.begin(), known.end(), name) != known.end()) continue;
    std::string list;
    for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
    return "unknown topic '" + name + "' (known: " + list + ")";
  }
  return "";
}

bool Selected(const std::vector<std::string>& selected, std::string_view name) {
  return selected.empty() || std::find(selected.begin(), selected.end(), name) != selected.end();
}

std::vector<std::string> TopicNames(const LogHeader& header) {
  std::vector<std::string> names;
  for (const auto& t : header.topics()) names.push_back(t.name());
  return names;
}

std::optional<std::uint32_t> TopicIndex(const LogHeader& header, std::string_view name) {
  for (int i = 0; i < header.topics_size(); ++i) {
    if (header.topics(i).name() == name) return static_cast<std::uint32_t>(i);
  }
  return std::nullopt;
}

}  // namespace brids::record
