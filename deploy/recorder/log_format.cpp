#include "deploy/recorder/log_format.hpp"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>

#include <algorithm>
#include <array>
#include <cstring>

#include "deploy/recorder/wire_reflection.hpp"
#include "idl/core/file_bytes.hpp"

namespace brids::record {
namespace {

constexpr std::array<std::string_view, std::variant_size_v<WireValue>> kPayloadNames{
    "pose",          "frame",  "action",        "estop",          "episode",  "operator_command",
    "episode_stats", "qtable", "qtable_merged", "episode_record", "telemetry"};

// The log's messages (idl/record/log.proto) have a field for every IDL member, of the same
// name (log_format_test checks it, and the numbers: member index + 1). Values go through
// protobuf reflection, member by member (wire::ForEachMember), so no type is written out here.
namespace pb = google::protobuf;

template <typename T>
void ToMessage(const T& value, pb::Message& m);
template <typename T>
void FromMessage(const pb::Message& m, T& value);

const pb::FieldDescriptor& FieldOf(const pb::Message& m, std::string_view member) {
  const pb::FieldDescriptor* f = m.GetDescriptor()->FindFieldByName(std::string(member));
  if (f == nullptr) {
    throw LogError("idl/record/log.proto: message " + m.GetDescriptor()->name() +
                   " has no field '" + std::string(member) + "' (the IDL member)");
  }
  return *f;
}

// One scalar (or enum, or text) into field f: element 'index' of a repeated field, or the field.
template <typename S>
void PutScalar(pb::Message& m, const pb::FieldDescriptor& f, const S& x) {
  const pb::Reflection& r = *m.GetReflection();
  const bool rep = f.is_repeated();
  if constexpr (std::is_same_v<S, std::string>) {
    rep ? r.AddString(&m, &f, x) : r.SetString(&m, &f, x);
  } else {
    using N = std::conditional_t<std::is_enum_v<S>, std::uint32_t, S>;
    const N n = static_cast<N>(x);
    switch (f.cpp_type()) {
      case pb::FieldDescriptor::CPPTYPE_BOOL:
        rep ? r.AddBool(&m, &f, n != N{}) : r.SetBool(&m, &f, n != N{});
        break;
      case pb::FieldDescriptor::CPPTYPE_INT32:
        rep ? r.AddInt32(&m, &f, static_cast<std::int32_t>(n))
            : r.SetInt32(&m, &f, static_cast<std::int32_t>(n));
        break;
      case pb::FieldDescriptor::CPPTYPE_UINT32:
        rep ? r.AddUInt32(&m, &f, static_cast<std::uint32_t>(n))
            : r.SetUInt32(&m, &f, static_cast<std::uint32_t>(n));
        break;
      case pb::FieldDescriptor::CPPTYPE_INT64:
        rep ? r.AddInt64(&m, &f, static_cast<std::int64_t>(n))
            : r.SetInt64(&m, &f, static_cast<std::int64_t>(n));
        break;
      case pb::FieldDescriptor::CPPTYPE_UINT64:
        rep ? r.AddUInt64(&m, &f, static_cast<std::uint64_t>(n))
            : r.SetUInt64(&m, &f, static_cast<std::uint64_t>(n));
        break;
      case pb::FieldDescriptor::CPPTYPE_DOUBLE:
        rep ? r.AddDouble(&m, &f, static_cast<double>(n))
            : r.SetDouble(&m, &f, static_cast<double>(n));
        break;
      default:
        throw LogError("idl/record/log.proto: field " + f.full_name() +
                       " has a type the IDL member cannot take");
    }
  }
}

template <typename S>
S GetScalar(const pb::Message& m, const pb::FieldDescriptor& f, int index) {
  const pb::Reflection& r = *m.GetReflection();
  const bool rep = f.is_repeated();
  if constexpr (std::is_same_v<S, std::string>) {
    return rep ? r.GetRepeatedString(m, &f, index) : r.GetString(m, &f);
  } else {
    using N = std::conditional_t<std::is_enum_v<S>, std::uint32_t, S>;
    N n{};
    switch (f.cpp_type()) {
      case pb::FieldDescriptor::CPPTYPE_BOOL:
        n = static_cast<N>(rep ? r.GetRepeatedBool(m, &f, index) : r.GetBool(m, &f));
        break;
      case pb::FieldDescriptor::CPPTYPE_INT32:
        n = static_cast<N>(rep ? r.GetRepeatedInt32(m, &f, index) : r.GetInt32(m, &f));
        break;
      case pb::FieldDescriptor::CPPTYPE_UINT32:
        n = static_cast<N>(rep ? r.GetRepeatedUInt32(m, &f, index) : r.GetUInt32(m, &f));
        break;
      case pb::FieldDescriptor::CPPTYPE_INT64:
        n = static_cast<N>(rep ? r.GetRepeatedInt64(m, &f, index) : r.GetInt64(m, &f));
        break;
      case pb::FieldDescriptor::CPPTYPE_UINT64:
        n = static_cast<N>(rep ? r.GetRepeatedUInt64(m, &f, index) : r.GetUInt64(m, &f));
        break;
      case pb::FieldDescriptor::CPPTYPE_DOUBLE:
        n = static_cast<N>(rep ? r.GetRepeatedDouble(m, &f, index) : r.GetDouble(m, &f));
        break;
      default:
        throw LogError("idl/record/log.proto: field " + f.full_name() +
                       " has a type the IDL member cannot take");
    }
    return static_cast<S>(n);
  }
}

template <typename M>
void PutMember(pb::Message& m, const pb::FieldDescriptor& f, const M& x) {
  const pb::Reflection& r = *m.GetReflection();
  if constexpr (WireStruct<M>) {
    ToMessage(x, *r.MutableMessage(&m, &f));
  } else if constexpr (IsVector<M>::value || IsArray<M>::value) {
    for (const auto& e : x) {
      if constexpr (WireStruct<std::decay_t<decltype(e)>>) {
        ToMessage(e, *r.AddMessage(&m, &f));
      } else {
        PutScalar(m, f, e);
      }
    }
  } else {
    PutScalar(m, f, x);
  }
}

template <typename M>
void GetMember(const pb::Message& m, const pb::FieldDescriptor& f, M& x) {
  const pb::Reflection& r = *m.GetReflection();
  if constexpr (WireStruct<M>) {
    FromMessage(r.GetMessage(m, &f), x);
  } else if constexpr (IsVector<M>::value) {
    using E = typename M::value_type;
    x.clear();
    for (int i = 0; i < r.FieldSize(m, &f); ++i) {
      if constexpr (WireStruct<E>) {
        FromMessage(r.GetRepeatedMessage(m, &f, i), x.emplace_back());
      } else {
        x.push_back(GetScalar<E>(m, f, i));
      }
    }
  } else if constexpr (IsArray<M>::value) {
    const int n = std::min(r.FieldSize(m, &f), static_cast<int>(x.size()));
    for (int i = 0; i < n; ++i) {
      x[static_cast<std::size_t>(i)] = GetScalar<typename M::value_type>(m, f, i);
    }
  } else {
    x = GetScalar<M>(m, f, 0);
  }
}

template <typename T>
void ToMessage(const T& value, pb::Message& m) {
  wire::ForEachMember(
      value, [&](std::string_view name, const auto& x) { PutMember(m, FieldOf(m, name), x); });
}

template <typename T>
void FromMessage(const pb::Message& m, T& value) {
  wire::ForEachMember(value, [&](std::string_view name, auto& x) {
    const pb::FieldDescriptor& f = FieldOf(m, name);
    // A field an older recorder did not write keeps the member's IDL default.
    if (f.is_repeated() || m.GetReflection()->HasField(m, &f)) GetMember(m, f, x);
  });
}

const pb::FieldDescriptor& PayloadField(std::size_t index) {
  const pb::FieldDescriptor* f =
      LogRecord::descriptor()->FindFieldByName(std::string(kPayloadNames[index]));
  if (f == nullptr)
    throw LogError("idl/record/log.proto: LogRecord has no payload field " +
                   std::string(kPayloadNames[index]));
  return *f;
}

// The WireValue alternative 'index' read from 'm'.
template <std::size_t... I>
WireValue FromPayload(std::size_t index, const pb::Message& m, std::index_sequence<I...>) {
  WireValue out;
  ((index == I ? (void)(out =
                            [&] {
                              std::variant_alternative_t<I, WireValue> v;
                              FromMessage(m, v);
                              return WireValue(std::move(v));
                            }())
               : void()),
   ...);
  return out;
}

}  // namespace

std::string_view PayloadName(const WireValue& value) { return kPayloadNames[value.index()]; }

void SetPayload(const WireValue& value, LogRecord& record) {
  const pb::FieldDescriptor& f = PayloadField(value.index());
  std::visit(
      [&](const auto& v) { ToMessage(v, *record.GetReflection()->MutableMessage(&record, &f)); },
      value);
}

std::optional<WireValue> GetPayload(const LogRecord& r) {
  if (r.payload_case() == LogRecord::PAYLOAD_NOT_SET) return std::nullopt;
  for (std::size_t i = 0; i < kPayloadNames.size(); ++i) {
    const pb::FieldDescriptor& f = PayloadField(i);
    if (r.GetReflection()->HasField(r, &f)) {
      return FromPayload(i, r.GetReflection()->GetMessage(r, &f),
                         std::make_index_sequence<std::variant_size_v<WireValue>>{});
    }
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
