#include "deploy/recorder/log_export.hpp"

#include <google/protobuf/text_format.h>

#include <fstream>
#include <map>
#include <memory>
#include <sstream>

#include "deploy/recorder/wire_reflection.hpp"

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

// The columns of a sample come from its IDL members (wire::ForEachMember), in IDL order: a
// scalar, enum (its number) or text is one column; a fixed array one column per element
// (name_0 ..); a sequence of scalars or text one column, elements joined by ';'; a nested
// struct its members as name.member. A sequence of structs (EpisodeRecord.scores) is not a
// column: RowsOf gives it one row per element.
template <typename T>
void Fields(Row& r, const T& value, const std::string& prefix = "");

template <typename M>
void Cell(Row& r, const std::string& name, const M& m) {
  if constexpr (WireStruct<M>) {
    Fields(r, m, name + ".");
  } else if constexpr (IsArray<M>::value) {
    for (std::size_t i = 0; i < m.size(); ++i) r.Field(name + "_" + std::to_string(i), m[i]);
  } else if constexpr (IsVector<M>::value) {
    if constexpr (!WireStruct<typename M::value_type>) r.Field(name, Joined(m));
  } else {
    r.Field(name, m);
  }
}

template <typename T>
void Fields(Row& r, const T& value, const std::string& prefix) {
  wire::ForEachMember(
      value, [&](std::string_view name, const auto& m) { Cell(r, prefix + std::string(name), m); });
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
          for (const wire::AgentScore& score : v.scores) {  // one row per agent's score
            Row r;
            time(r);
            Fields(r, v);
            Fields(r, score, "scores.");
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
