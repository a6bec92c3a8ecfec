#include "deploy/recorder/log_export.hpp"

#include <google/protobuf/text_format.h>

#include <fstream>
#include <map>
#include <memory>
#include <sstream>

namespace brids::record {
namespace {

// One CSV row: Field(name, value) appends a cell, and the names of the first row become the
// header line.
class Row {
 public:
  template <typename V>
  void Field(std::string_view name, const V& value) {
    if (!names_.empty()) names_ += ',';
    names_ += name;
    if (!cells_.empty()) cells_ += ',';
    std::ostringstream s;
    s.precision(17);
    if constexpr (std::is_enum_v<V>) {
      s << static_cast<std::uint32_t>(value);
    } else if constexpr (std::is_same_v<V, bool>) {
      s << (value ? 1 : 0);
    } else if constexpr (std::is_convertible_v<V, std::string_view>) {
      // Text is quoted when it holds a separator, a quote or a line break (RFC 4180).
      const std::string_view text(value);
      if (text.find_first_of(",\"\r\n") == std::string_view::npos) {
        s << text;
      } else {
        s << '"';
        for (char ch : text) s << (ch == '"' ? "\"\"" : std::string(1, ch));
        s << '"';
      }
    } else {
      s << value;
    }
    cells_ += s.str();
  }
  [[nodiscard]] const std::string& names() const { return names_; }
  [[nodiscard]] const std::string& cells() const { return cells_; }

 private:
  std::string names_, cells_;
};

template <typename T>
std::string Joined(const std::vector<T>& v) {
  std::ostringstream s;
  s.precision(17);
  for (std::size_t i = 0; i < v.size(); ++i) s << (i ? ";" : "") << v[i];
  return s.str();
}

void Fields(Row& r, const wire::Pose& p) {
  r.Field("entity_id", p.entity_id);
  r.Field("kind", p.kind);
  r.Field("x_mm", p.x_mm);
  r.Field("y_mm", p.y_mm);
  r.Field("theta_rad", p.theta_rad);
  r.Field("episode", p.episode);
  r.Field("frame", p.frame);
  r.Field("stamp_ns", p.stamp_ns);
  r.Field("source", p.source);
  r.Field("quality", p.quality);
}
void Fields(Row& r, const wire::Frame& f) {
  r.Field("episode", f.episode);
  r.Field("frame", f.number);
  r.Field("stamp_ns", f.stamp_ns);
  r.Field("entity_count", f.entity_count);
  r.Field("terminated", f.terminated);
  r.Field("truncated", f.truncated);
  r.Field("arrival_frame", f.arrival_frame);
  r.Field("mean_insect_goal_distance_mm", f.mean_insect_goal_distance_mm);
}
void Fields(Row& r, const wire::Action& a) {
  r.Field("agent_id", a.agent_id);
  r.Field("episode", a.episode);
  r.Field("frame", a.frame);
  r.Field("action_index", a.action_index);
  r.Field("target_x_mm", a.target_x_mm);
  r.Field("target_y_mm", a.target_y_mm);
  r.Field("odor_pump_1", a.actuators.odor_pump_1);
  r.Field("odor_pump_2", a.actuators.odor_pump_2);
  r.Field("fan_1", a.actuators.fan_1);
  r.Field("fan_2", a.actuators.fan_2);
  r.Field("vibration", a.actuators.vibration);
  r.Field("stamp_ns", a.stamp_ns);
}
void Fields(Row& r, const wire::EStop& e) {
  r.Field("source_id", e.source_id);
  r.Field("engaged", e.engaged);
  r.Field("reason", '"' + e.reason + '"');
  r.Field("stamp_ns", e.stamp_ns);
}
void Fields(Row& r, const wire::EpisodeControl& e) {
  r.Field("episode", e.episode);
  r.Field("phase", e.phase);
  r.Field("seed", e.seed);
  r.Field("strategy", e.strategy);
  r.Field("stamp_ns", e.stamp_ns);
  r.Field("agent_ids", Joined(e.agent_ids));
}
void Fields(Row& r, const wire::OperatorCommand& c) {
  r.Field("command", c.command);
  r.Field("source_id", c.source_id);
  r.Field("stamp_ns", c.stamp_ns);
}
void Fields(Row& r, const wire::EpisodeStats& s) {
  r.Field("agent_id", s.agent_id);
  r.Field("episode", s.episode);
  r.Field("iterations", s.iterations);
  r.Field("avg_reward", s.avg_reward);
  r.Field("positive_fraction", s.positive_fraction);
  r.Field("abs_avg_reward", s.abs_avg_reward);
  r.Field("reward_sum", s.reward_sum);
  r.Field("abs_reward_sum", s.abs_reward_sum);
  r.Field("positive_reward_sum", s.positive_reward_sum);
  r.Field("negative_reward_sum", s.negative_reward_sum);
  r.Field("unobserved_frames", s.unobserved_frames);
  r.Field("remark", s.remark);
}
void Fields(Row& r, const wire::Telemetry& t) {
  r.Field("robot_id", t.robot_id);
  r.Field("link_state", t.link_state);
  r.Field("reply_latency_ms", t.reply_latency_ms);
  r.Field("battery_v", t.battery_v);
  for (std::size_t i = 0; i < t.proximity.size(); ++i) {
    r.Field("proximity_" + std::to_string(i), t.proximity[i]);
  }
  r.Field("left_steps", t.left_steps);
  r.Field("right_steps", t.right_steps);
  r.Field("stamp_ns", t.stamp_ns);
  r.Field("stop_reason", t.stop_reason);
  r.Field("stop_detail", t.stop_detail);
  r.Field("cycles_ok", t.cycles_ok);
  r.Field("reply_timeouts", t.reply_timeouts);
  r.Field("rejected_replies", t.rejected_replies);
  r.Field("reconnects", t.reconnects);
  r.Field("targets_clamped", t.targets_clamped);
  r.Field("tracking_error_mm", t.tracking_error_mm);
}

// A row per state and action of a table; 'visits' may be empty.
template <typename Prefix>
void TableRows(const Prefix& prefix, std::uint32_t n_actions, const std::vector<double>& values,
               const std::vector<std::uint32_t>* visits, std::vector<Row>& rows) {
  for (std::size_t k = 0; k < values.size(); ++k) {
    Row r;
    prefix(r);
    r.Field("state", n_actions == 0 ? 0 : k / n_actions);
    r.Field("action", n_actions == 0 ? 0 : k % n_actions);
    r.Field("value", values[k]);
    if (visits != nullptr) r.Field("visits", k < visits->size() ? (*visits)[k] : 0u);
    rows.push_back(std::move(r));
  }
}

// The rows of one sample (after the receive-time cells 'time' adds).
std::vector<Row> RowsOf(const WireValue& value, const std::function<void(Row&)>& time) {
  std::vector<Row> rows;
  std::visit(
      [&](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, wire::QTable>) {
          TableRows(
              [&](Row& r) {
                time(r);
                r.Field("agent_id", v.agent_id);
                r.Field("episode", v.episode);
              },
              v.n_actions, v.values, &v.visits, rows);
        } else if constexpr (std::is_same_v<T, wire::MergedQTable>) {
          std::string sources;
          for (std::size_t i = 0; i < v.source_ids.size(); ++i) {
            std::ostringstream s;
            s.precision(17);
            s << (i ? ";" : "") << v.source_ids[i] << ':'
              << (i < v.weights.size() ? v.weights[i] : 0.0);
            sources += s.str();
          }
          TableRows(
              [&](Row& r) {
                time(r);
                r.Field("target_agent_id", v.target_agent_id);
                r.Field("episode", v.episode);
                r.Field("strategy", v.strategy);
                r.Field("sources", sources);
              },
              v.n_actions, v.values, nullptr, rows);
        } else if constexpr (std::is_same_v<T, wire::EpisodeRecord>) {
          for (const wire::AgentScore& s : v.scores) {
            Row r;
            time(r);
            r.Field("episode", v.episode);
            r.Field("arrived", v.arrived);
            r.Field("arrival_frame", v.arrival_frame);
            r.Field("iterations", v.iterations);
            r.Field("mean_insect_goal_distance_mm", v.mean_insect_goal_distance_mm);
            r.Field("seed", v.seed);
            r.Field("strategy", v.strategy);
            r.Field("live_agent_ids", Joined(v.live_agent_ids));
            r.Field("absent_agent_ids", Joined(v.absent_agent_ids));
            r.Field("interrupted_attempts", v.interrupted_attempts);
            std::string reasons;
            for (std::size_t i = 0; i < v.absent_reasons.size(); ++i) {
              reasons += (i ? ";" : "") + v.absent_reasons[i];
            }
            r.Field("absent_reasons", reasons);
            r.Field("agent_id", s.agent_id);
            r.Field("score", s.score);
            r.Field("weight", s.weight);
            rows.push_back(std::move(r));
          }
        } else {
          Row r;
          time(r);
          Fields(r, v);
          rows.push_back(std::move(r));
        }
      },
      value);
  return rows;
}

}  // namespace

std::string CsvName(std::string_view topic) {
  const auto slash = topic.rfind('/');
  return std::string(slash == std::string_view::npos ? topic : topic.substr(slash + 1)) + ".csv";
}

config::Config RecordedConfig(const LogHeader& header, const std::filesystem::path& source) {
  config::Config c;
  if (!google::protobuf::TextFormat::ParseFromString(header.config_text(), &c)) {
    throw LogError(source.string() + ": header: the recorded config does not parse");
  }
  return c;
}

std::vector<std::filesystem::path> ExportCsv(const LogContents& log,
                                             const std::filesystem::path& source,
                                             const std::filesystem::path& dir,
                                             const std::vector<std::string>& topics) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw LogError(dir.string() + ": cannot create the directory: " + ec.message());
  std::vector<std::filesystem::path> written;
  const std::string provenance = "# log=" + source.string() + "\n# wire_schema=" +
                                 std::to_string(log.header.wire_schema_version()) +
                                 "\n# config=" + log.header.config_file() + "\n";
  std::map<std::uint32_t, std::unique_ptr<std::ofstream>> files;
  std::map<std::uint32_t, bool> headed;
  for (const LoggedSample& s : log.samples) {
    const LogTopic& topic = log.header.topics(static_cast<int>(s.topic));
    if (!Selected(topics, topic.name())) continue;
    const auto rows = RowsOf(s.value, [&](Row& r) {
      r.Field("receive_unix_ns", s.receive_unix_ns);
      r.Field("elapsed_ns", s.elapsed_ns);
    });
    auto& out = files[s.topic];
    if (!out) {
      written.push_back(dir / CsvName(topic.name()));
      out = std::make_unique<std::ofstream>(written.back());
      if (!*out) throw LogError(written.back().string() + ": cannot write");
      *out << "# topic=" << topic.name() << "\n" << provenance;
    }
    if (!rows.empty() && !headed[s.topic]) {
      *out << rows.front().names() << "\n";
      headed[s.topic] = true;
    }
    for (const Row& r : rows) *out << r.cells() << "\n";
  }
  for (auto& [index, out] : files) {
    out->close();
    if (!*out)
      throw LogError(dir.string() + ": writing " +
                     log.header.topics(static_cast<int>(index)).name() + " failed");
  }
  const auto config = dir / "config.pbtxt";
  std::ofstream c(config);
  c << "# the config recorded in " << source.string() << " (" << log.header.config_file() << ")\n"
    << log.header.config_text();
  if (!c) throw LogError(config.string() + ": cannot write");
  written.push_back(config);
  return written;
}

}  // namespace brids::record
