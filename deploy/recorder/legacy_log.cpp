#include "deploy/recorder/legacy_log.hpp"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>

#include <cstring>

#include "deploy/recorder/topic_set.hpp"
#include "idl/core/file_bytes.hpp"
#include "idl/dds/raw_cdr.hpp"
#include "idl/record/durable_file.hpp"
#include "idl/record/log.pb.h"

namespace brids::record {
namespace {

namespace pb = google::protobuf;

constexpr char kFileMagic[8] = {'B', 'R', 'I', 'D', 'S', 'L', 'O', 'G'};
constexpr std::uint32_t kLogFormatVersion = 1;

// log.proto's messages have a field for every IDL member of the recorder's release, of the
// same name; values come out member by member (wire::ForEachMember), a member the old log has
// no field for keeps its IDL default.
template <typename T>
void FromMessage(const pb::Message& m, T& value);

template <typename S>
S GetScalar(const pb::Message& m, const pb::FieldDescriptor& f, int index) {
  const pb::Reflection& r = *m.GetReflection();
  const bool rep = f.is_repeated();
  if constexpr (std::is_same_v<S, std::string>) {
    return rep ? r.GetRepeatedString(m, &f, index) : r.GetString(m, &f);
  } else {
    using N = std::conditional_t<std::is_enum_v<S>, std::uint32_t, S>;
    const auto as = [](auto v) { return static_cast<S>(static_cast<N>(v)); };
    using F = pb::FieldDescriptor;
    // clang-format off
    switch (f.cpp_type()) {
      case F::CPPTYPE_BOOL: return as(rep ? r.GetRepeatedBool(m, &f, index) : r.GetBool(m, &f));
      case F::CPPTYPE_INT32: return as(rep ? r.GetRepeatedInt32(m, &f, index) : r.GetInt32(m, &f));
      case F::CPPTYPE_UINT32: return as(rep ? r.GetRepeatedUInt32(m, &f, index) : r.GetUInt32(m, &f));
      case F::CPPTYPE_INT64: return as(rep ? r.GetRepeatedInt64(m, &f, index) : r.GetInt64(m, &f));
      case F::CPPTYPE_UINT64: return as(rep ? r.GetRepeatedUInt64(m, &f, index) : r.GetUInt64(m, &f));
      case F::CPPTYPE_DOUBLE: return as(rep ? r.GetRepeatedDouble(m, &f, index) : r.GetDouble(m, &f));
      default: break;
    }
    // clang-format on
    throw LegacyLogError("idl/record/log.proto: field " + f.full_name() +
                         " has a type the IDL member cannot take");
  }
}

template <typename M>
void GetMember(const pb::Message& m, const pb::FieldDescriptor& f, M& x) {
  const pb::Reflection& r = *m.GetReflection();
  if constexpr (wire::WireStruct<M>) {
    FromMessage(r.GetMessage(m, &f), x);
  } else if constexpr (wire::IsSequence<M>::value) {
    using E = typename M::value_type;
    x.clear();
    for (int i = 0; i < r.FieldSize(m, &f); ++i) {
      if constexpr (wire::WireStruct<E>) {
        FromMessage(r.GetRepeatedMessage(m, &f, i), x.emplace_back());
      } else {
        x.push_back(GetScalar<E>(m, f, i));
      }
    }
  } else if constexpr (wire::IsArray<M>::value) {
    const int n = std::min(r.FieldSize(m, &f), static_cast<int>(x.size()));
    for (int i = 0; i < n; ++i) {
      x[static_cast<std::size_t>(i)] = GetScalar<typename M::value_type>(m, f, i);
    }
  } else {
    x = GetScalar<M>(m, f, 0);
  }
}

template <typename T>
void FromMessage(const pb::Message& m, T& value) {
  wire::ForEachMember(value, [&](std::string_view name, auto& x) {
    const pb::FieldDescriptor* f = m.GetDescriptor()->FindFieldByName(std::string(name));
    if (f == nullptr) return;  // a member appended after this log was written
    if (f->is_repeated() || m.GetReflection()->HasField(m, f)) GetMember(m, *f, x);
  });
}

// "brids::wire::Pose" -> "Pose": log.proto's message of that type has the IDL struct's name.
std::string_view ShortName(std::string_view qualified) {
  return qualified.substr(qualified.rfind(':') + 1);
}

// The value of the record's payload, whose log.proto message has the IDL type's name.
std::optional<WireValue> Payload(const LogRecord& r, std::string& field) {
  const pb::Reflection& refl = *r.GetReflection();
  const pb::OneofDescriptor* oneof = LogRecord::descriptor()->FindOneofByName("payload");
  const pb::FieldDescriptor* f = refl.GetOneofFieldDescriptor(r, oneof);
  if (f == nullptr) return std::nullopt;
  field = f->name();
  std::optional<WireValue> out;
  const auto try_type = [&](auto tag) {
    using T = decltype(tag);
    if (!out && f->message_type()->name() == ShortName(wire::Describe<T>::kName)) {
      T v;
      FromMessage(refl.GetMessage(r, f), v);
      out = WireValue(std::move(v));
    }
  };
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    (try_type(std::variant_alternative_t<I, WireValue>{}), ...);
  }
  (std::make_index_sequence<std::variant_size_v<WireValue>>{});
  return out;
}

}  // namespace

LegacyLog ReadLegacyLog(const std::filesystem::path& file, const WarningSink& warn) {
  const std::string source = file.string();
  const std::optional<std::string> bytes = ReadFileBytes(file);
  if (!bytes) throw LegacyLogError(source + ": cannot open");
  const std::string& data = *bytes;
  if (data.size() < sizeof kFileMagic || std::memcmp(data.data(), kFileMagic, sizeof kFileMagic)) {
    throw LegacyLogError(source + ": offset 0: not a BRIDS log (no BRIDSLOG magic)");
  }
  LegacyLog log;
  std::string payload, why;
  std::uint64_t at = sizeof kFileMagic, next = 0;
  LogHeader header;
  if (CheckFrame(data, at, payload, next, why) != FrameResult::kOk) {
    throw LegacyLogError(source + ": offset 8: unreadable header: " + why);
  }
  if (!header.ParseFromString(payload)) {
    throw LegacyLogError(source + ": offset 8: the header does not decode");
  }
  if (header.format_version() > kLogFormatVersion) {
    throw LegacyLogError(source + ": offset 8: log format " +
                         std::to_string(header.format_version()) + " is newer than this reader's " +
                         std::to_string(kLogFormatVersion));
  }
  log.format_version = header.format_version();
  log.info.wire_schema_version = header.wire_schema_version();
  log.info.config_file = header.config_file();
  log.info.config_text = header.config_text();
  log.info.domain_id = header.domain_id();
  log.info.node_name = header.node_name();
  log.info.start_unix_ns = header.start_unix_ns();
  for (const auto& t : header.topics()) log.topics.push_back({t.name(), t.type()});
  const auto warning = [&](std::uint64_t where, const std::string& what, std::uint64_t skipped) {
    log.warnings.push_back(source + ": offset " + std::to_string(where) + ": " + what +
                           "; skipped " + std::to_string(skipped) + " bytes");
    if (warn) warn(log.warnings.back());
  };
  for (at = next;;) {
    const std::uint64_t frame = at;
    const FrameResult result = CheckFrame(data, frame, payload, next, why);
    if (result == FrameResult::kEnd) break;
    if (result != FrameResult::kOk) {
      next = ResyncFrame(data, frame + 1);
      warning(frame, why, next - frame);
      at = next;
      continue;
    }
    at = next;
    LogRecord r;
    if (!r.ParseFromString(payload)) {
      warning(frame, "the record does not decode", next - frame);
      continue;
    }
    if (r.topic() >= log.topics.size()) {
      warning(frame, "topic index " + std::to_string(r.topic()) + " is not in the header",
              next - frame);
      continue;
    }
    const LegacyTopic& topic = log.topics[r.topic()];
    std::string field;
    std::optional<WireValue> value = Payload(r, field);
    if (!value) {
      warning(frame, "a record of topic " + topic.name + " without a payload", next - frame);
      continue;
    }
    if (field != topic.payload) {
      warning(frame,
              "topic " + topic.name + " carries " + field + ", the header says " + topic.payload,
              next - frame);
      continue;
    }
    log.samples.push_back(
        {r.topic(), r.receive_unix_ns(), r.source_timestamp_ns(), std::move(*value), frame});
  }
  return log;
}

ConvertResult ConvertLegacyLog(const LegacyLog& log, const std::filesystem::path& source,
                               const std::filesystem::path& out, const WarningSink& warn) {
  ConvertResult result{0, log.warnings};
  const auto warning = [&](const std::string& w) {
    result.warnings.push_back(w);
    if (warn) warn(w);
  };
  SessionInfo info = log.info;
  info.wire_schema_version = wire::kWireSchemaVersion;  // the schemas are this build's IDL
  info.wire_schema_fingerprint = std::string(wire::kWireSchemaFingerprint);
  SessionWriter w(out, info);
  w.AddMetadata("brids.converted_from",
                {{"file", source.string()},
                 {"log_format_version", std::to_string(log.format_version)},
                 {"wire_schema_version", std::to_string(log.info.wire_schema_version)}});
  // Old topic index -> (new topic index, an encoder of the value).
  using Encoder = std::function<std::vector<std::uint8_t>(const WireValue&)>;
  std::vector<std::optional<std::pair<std::uint32_t, Encoder>>> map(log.topics.size());
  for (std::size_t i = 0; i < log.topics.size(); ++i) {
    ForEachTopic([&](const auto& topic) {
      using T = typename std::decay_t<decltype(topic)>::Type;
      if (topic.name != log.topics[i].name) return;
      map[i] = std::make_pair(w.AddTopic(topic), Encoder([](const WireValue& v) {
                                return dds::EncodeCdr(std::get<T>(v));
                              }));
    });
    if (!map[i]) {
      warning(source.string() + ": header: topic " + log.topics[i].name +
              " is not a BRIDS topic of this build; its samples are not converted");
    }
  }
  for (const LegacySample& s : log.samples) {
    const auto& m = map[s.topic];
    if (!m) continue;
    std::vector<std::uint8_t> cdr;
    WireValue value = s.value;
    // The beetle was entity 100 before wire schema 8; the recording is of this build's schema.
    if (auto* pose = std::get_if<wire::Pose>(&value);
        pose != nullptr && log.info.wire_schema_version < kInsectMovedInSchema &&
        CarriesInsectPoses(log.topics[s.topic].name) &&
        pose->entity_id == kInsectEntityIdBeforeSchema8) {
      pose->entity_id = wire::kInsectEntityId;
    }
    try {
      cdr = m->second(value);
    } catch (const std::bad_variant_access&) {
      warning(source.string() + ": offset " + std::to_string(s.offset) + ": topic " +
              log.topics[s.topic].name + " carries another type; skipped");
      continue;
    }
    w.Write(m->first, s.receive_unix_ns, s.source_timestamp_ns, cdr);
    ++result.messages;
  }
  w.Close();
  return result;
}

}  // namespace brids::record
