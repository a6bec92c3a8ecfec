#include "deploy/recorder/csv_export.hpp"

#include <google/protobuf/text_format.h>

#include <fstream>
#include <map>
#include <memory>
#include <sstream>

namespace brids::record {
namespace {

// One CSV row: Field(name, value) appends a cell (an empty one while blank), and the names of
// the first row become the header line.
class Row {
 public:
  template <typename V>
  void Field(std::string_view name, const V& value) {
    if (!names_.empty()) names_ += ',';
    names_ += name;
    if (!first_) cells_ += ',';
    first_ = false;
    if (blank_) return;
    std::ostringstream s;
    s.precision(17);
    if constexpr (std::is_enum_v<V>) {
      s << static_cast<std::int64_t>(value);
    } else if constexpr (std::is_same_v<V, bool>) {
      s << (value ? 1 : 0);
    } else if constexpr (std::is_same_v<V, std::uint8_t> || std::is_same_v<V, std::int8_t>) {
      s << static_cast<int>(value);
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
  // While set, Field writes names and empty cells (a sequence element this row does not have).
  bool blank_ = false;
  [[nodiscard]] const std::string& names() const { return names_; }
  [[nodiscard]] const std::string& cells() const { return cells_; }

 private:
  std::string names_, cells_;
  bool first_ = true;
};

template <typename E>
std::string Joined(const std::vector<E>& v) {
  std::ostringstream s;
  s.precision(17);
  for (std::size_t i = 0; i < v.size(); ++i) {
    s << (i ? ";" : "");
    if constexpr (std::is_enum_v<E>) {
      s << static_cast<std::int64_t>(v[i]);
    } else if constexpr (std::is_same_v<E, std::uint8_t> || std::is_same_v<E, std::int8_t>) {
      s << static_cast<int>(v[i]);
    } else {
      s << v[i];
    }
  }
  return s.str();
}

// The cells of 'value' for row 'row' (the element of each sequence of structs it shows).
template <typename T>
void Fields(Row& r, const T& value, const std::string& prefix, std::size_t row);

template <typename M>
void Cell(Row& r, const std::string& name, const M& m, std::size_t row) {
  if constexpr (wire::WireStruct<M>) {
    Fields(r, m, name + ".", row);
  } else if constexpr (wire::IsArray<M>::value) {
    for (std::size_t i = 0; i < m.size(); ++i) r.Field(name + "_" + std::to_string(i), m[i]);
  } else if constexpr (wire::IsSequence<M>::value) {
    using E = typename M::value_type;
    if constexpr (wire::WireStruct<E>) {
      const bool blank = r.blank_;
      r.blank_ = blank || row >= m.size();
      Fields(r, row < m.size() ? m[row] : E{}, name + ".", 0);
      r.blank_ = blank;
    } else {
      r.Field(name, Joined(m));
    }
  } else {
    r.Field(name, m);
  }
}

template <typename T>
void Fields(Row& r, const T& value, const std::string& prefix, std::size_t row) {
  wire::ForEachMember(value, [&](std::string_view name, const auto& m) {
    Cell(r, prefix + std::string(name), m, row);
  });
}

// The number of rows of a sample: the longest of its sequences of structs (at least 1).
template <typename T>
std::size_t RowCount(const T& value) {
  std::size_t n = 1;
  wire::ForEachMember(value, [&](std::string_view, const auto& m) {
    using M = std::decay_t<decltype(m)>;
    if constexpr (wire::IsSequence<M>::value) {
      if constexpr (wire::WireStruct<typename M::value_type>) n = std::max(n, m.size());
    }
  });
  return n;
}

std::vector<Row> RowsOf(const SessionSample& s) {
  std::vector<Row> rows;
  std::visit(
      [&](const auto& v) {
        for (std::size_t i = 0, n = RowCount(v); i < n; ++i) {
          Row r;
          r.Field("receive_unix_ns", s.receive_unix_ns);
          r.Field("source_timestamp_ns", s.source_timestamp_ns);
          Fields(r, v, "", i);
          rows.push_back(std::move(r));
        }
      },
      s.value);
  return rows;
}

}  // namespace

std::string CsvName(std::string_view topic) {
  const auto slash = topic.rfind('/');
  return std::string(slash == std::string_view::npos ? topic : topic.substr(slash + 1)) + ".csv";
}

config::Config RecordedConfig(const SessionInfo& info, const std::filesystem::path& source) {
  config::Config c;
  if (!google::protobuf::TextFormat::ParseFromString(info.config_text, &c)) {
    throw SessionError(source.string() + ": metadata 'brids': the recorded config does not parse");
  }
  return c;
}

std::vector<std::filesystem::path> ExportCsv(const SessionContents& session,
                                             const std::filesystem::path& source,
                                             const std::filesystem::path& dir,
                                             const std::vector<std::string>& topics) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw SessionError(dir.string() + ": cannot create the directory: " + ec.message());
  std::vector<std::filesystem::path> written;
  const std::string provenance = "# recording=" + source.string() + "\n# wire_schema=" +
                                 std::to_string(session.info.wire_schema_version) +
                                 "\n# config=" + session.info.config_file + "\n";
  std::map<std::uint32_t, std::unique_ptr<std::ofstream>> files;
  std::map<std::uint32_t, bool> headed;
  for (const SessionSample& s : session.samples) {
    const SessionTopic& topic = session.topics[s.topic];
    if (!Selected(topics, topic.name)) continue;
    const auto rows = RowsOf(s);
    auto& out = files[s.topic];
    if (!out) {
      written.push_back(dir / CsvName(topic.name));
      out = std::make_unique<std::ofstream>(written.back());
      if (!*out) throw SessionError(written.back().string() + ": cannot write");
      *out << "# topic=" << topic.name << "\n# type=" << topic.type << "\n" << provenance;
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
      throw SessionError(dir.string() + ": writing " + session.topics[index].name + " failed");
  }
  const auto config = dir / "config.pbtxt";
  std::ofstream c(config);
  c << "# the config recorded in " << source.string() << " (" << session.info.config_file << ")\n"
    << session.info.config_text;
  if (!c) throw SessionError(config.string() + ": cannot write");
  written.push_back(config);
  return written;
}

}  // namespace brids::record
