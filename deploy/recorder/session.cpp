#include "deploy/recorder/session.hpp"

#include <algorithm>
#include <charconv>
#include <cstring>

#include "deploy/recorder/topic_set.hpp"
#include "idl/core/file_bytes.hpp"
#include "idl/dds/raw_cdr.hpp"

namespace brids::record {
namespace {

constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

template <typename I>
I ParseInt(const mcap::KeyValues& values, const std::string& key, std::string_view source) {
  const auto it = values.find(key);
  I out{};
  if (it == values.end()) {
    throw SessionError(std::string(source) + ": metadata '" + std::string(kSessionMetadata) +
                       "' has no '" + key + "'");
  }
  const auto* end = it->second.data() + it->second.size();
  const auto [ptr, ec] = std::from_chars(it->second.data(), end, out);
  if (ec != std::errc() || ptr != end) {
    throw SessionError(std::string(source) + ": metadata '" + std::string(kSessionMetadata) +
                       "': " + key + " '" + it->second + "' is not a number");
  }
  return out;
}

std::string Text(const mcap::KeyValues& values, const std::string& key) {
  const auto it = values.find(key);
  return it == values.end() ? "" : it->second;
}

// Decoders by schema name: the value of a message of that type, or nullopt and why not.
using Decoder =
    std::function<std::optional<WireValue>(std::span<const std::uint8_t>, std::string&)>;
const std::map<std::string, Decoder, std::less<>>& Decoders() {
  static const auto* decoders = [] {
    auto* d = new std::map<std::string, Decoder, std::less<>>;
    ForEachTopic([&](const auto& topic) {
      using T = typename std::decay_t<decltype(topic)>::Type;
      (*d)[std::string(wire::Describe<T>::kName)] = [](std::span<const std::uint8_t> cdr,
                                                       std::string& why) {
        std::optional<T> v = dds::DecodeCdr<T>(cdr, why);
        return v ? std::optional<WireValue>(std::move(*v)) : std::nullopt;
      };
    });
    return d;
  }();
  return *decoders;
}

// The BRIDS type of topic 'name' in this build ("" if it is not a BRIDS topic).
std::string_view BuildType(std::string_view name) {
  std::string_view type;
  ForEachTopic([&](const auto& topic) {
    using T = typename std::decay_t<decltype(topic)>::Type;
    if (topic.name == name) type = wire::Describe<T>::kName;
  });
  return type;
}

}  // namespace

mcap::KeyValues InfoMetadata(const SessionInfo& info) {
  return {{"wire_schema_version", std::to_string(info.wire_schema_version)},
          {"wire_schema_fingerprint", info.wire_schema_fingerprint},
          {"config_file", info.config_file},
          {"config_text", info.config_text},
          {"domain_id", std::to_string(info.domain_id)},
          {"node_name", info.node_name},
          {"start_unix_ns", std::to_string(info.start_unix_ns)}};
}

SessionInfo InfoFromMetadata(const mcap::KeyValues& values, std::string_view source) {
  SessionInfo info;
  info.wire_schema_version = ParseInt<std::uint32_t>(values, "wire_schema_version", source);
  info.wire_schema_fingerprint = Text(values, "wire_schema_fingerprint");
  info.config_file = Text(values, "config_file");
  info.config_text = Text(values, "config_text");
  info.domain_id = ParseInt<std::uint32_t>(values, "domain_id", source);
  info.node_name = Text(values, "node_name");
  info.start_unix_ns = ParseInt<std::int64_t>(values, "start_unix_ns", source);
  return info;
}

template <typename F>
auto SessionWriter::Guard(F&& f) {
  try {
    return f();
  } catch (const mcap::Error& e) {
    throw SessionError(e.what());
  }
}

SessionWriter::SessionWriter(const std::filesystem::path& file, const SessionInfo& info)
    : file_(file) {
  if (file.has_parent_path()) {
    std::error_code ec;
    std::filesystem::create_directories(file.parent_path(), ec);
  }
  mcap::WriterOptions options;
  options.profile = std::string(kSessionProfile);
  options.library = "brids_recorder";
  options.zstd = true;
  Guard([&] {
    mcap_ = std::make_unique<mcap::Writer>(file, options);
    mcap_->AddMetadata(kSessionMetadata, InfoMetadata(info));
  });
}

std::uint32_t SessionWriter::AddTopic(std::string_view name, std::string_view type,
                                      std::string_view profile) {
  return Guard([&] {
    auto it = schemas_.find(type);
    if (it == schemas_.end()) {
      it = schemas_.emplace(std::string(type), mcap_->AddSchema(type, "omgidl", dds::WireIdlText()))
               .first;
    }
    channels_.push_back(
        mcap_->AddChannel(it->second, name, "cdr", {{"qos_profile", std::string(profile)}}));
    sequence_.push_back(0);
    return static_cast<std::uint32_t>(channels_.size() - 1);
  });
}

void SessionWriter::Write(std::uint32_t topic, std::int64_t receive_unix_ns,
                          std::int64_t source_timestamp_ns, std::span<const std::uint8_t> cdr) {
  if (topic >= channels_.size()) {
    throw SessionError(file_.string() + ": topic index " + std::to_string(topic) +
                       " was never added");
  }
  Guard([&] {
    mcap_->Write(channels_[topic], sequence_[topic]++,
                 static_cast<std::uint64_t>(std::max<std::int64_t>(0, receive_unix_ns)),
                 static_cast<std::uint64_t>(std::max<std::int64_t>(0, source_timestamp_ns)), cdr);
  });
  ++messages_;
}

void SessionWriter::AddMetadata(std::string_view name, const mcap::KeyValues& values) {
  Guard([&] { mcap_->AddMetadata(name, values); });
}

void SessionWriter::Flush() {
  Guard([&] { mcap_->FlushChunk(); });
}

void SessionWriter::Close() {
  Guard([&] { mcap_->Close(); });
}

SessionContents ReadSession(const std::filesystem::path& file, const WarningSink& warn) {
  const std::optional<std::string> bytes = ReadFileBytes(file);
  if (!bytes) throw SessionError(file.string() + ": cannot open");
  return ReadSession(std::span<const std::uint8_t>(
                         reinterpret_cast<const std::uint8_t*>(bytes->data()), bytes->size()),
                     file.string(), warn);
}

SessionContents ReadSession(std::span<const std::uint8_t> data, std::string_view name,
                            const WarningSink& warn) {
  const std::string source(name);
  if (data.size() < sizeof kMagic || std::memcmp(data.data(), kMagic, sizeof kMagic) != 0) {
    throw SessionError(source + ": offset 0: not an MCAP recording (no MCAP magic)");
  }
  SessionContents out;
  const auto warning = [&](const std::string& w) {
    out.warnings.push_back(w);
    if (warn) warn(w);
  };
  mcap::Contents c;
  try {
    c = mcap::ReadIndexed(data, source);
    out.complete = true;
  } catch (const mcap::Error& indexed) {
    mcap::Recovered r;
    try {
      r = mcap::Recover(data, source);
    } catch (const mcap::Error& e) {
      throw SessionError(e.what());
    }
    c = std::move(r.contents);
    warning(std::string(indexed.what()) +
            "; read without the summary: " + std::to_string(c.messages.size()) + " messages in " +
            std::to_string(c.chunk_count) + " whole chunks, " + std::to_string(r.dropped_bytes) +
            " bytes from offset " + std::to_string(r.valid_bytes) + " dropped" +
            (r.problem.empty() ? "" : " (" + r.problem + ")"));
  }
  const auto meta = std::find_if(c.metadata.begin(), c.metadata.end(), [](const mcap::Metadata& m) {
    return m.name == kSessionMetadata;
  });
  if (meta == c.metadata.end()) {
    throw SessionError(source + ": no '" + std::string(kSessionMetadata) +
                       "' metadata: not a BRIDS recording");
  }
  out.info = InfoFromMetadata(meta->values, source);

  // Channels in id order; a channel this build cannot decode is named once and skipped.
  std::map<std::uint16_t, std::uint32_t> topic_of;
  std::map<std::uint16_t, const Decoder*> decoder_of;
  for (const auto& [id, ch] : c.channels) {
    const auto schema = c.schemas.find(ch.schema_id);
    SessionTopic t{ch.topic, schema == c.schemas.end() ? "" : schema->second.name, ""};
    if (const auto p = ch.metadata.find("qos_profile"); p != ch.metadata.end())
      t.profile = p->second;
    const std::string_view build = BuildType(ch.topic);
    const auto d = Decoders().find(t.type);
    if (build.empty() || ch.message_encoding != "cdr" || d == Decoders().end() || build != t.type) {
      warning(source + ": channel " + std::to_string(id) + " (" + ch.topic + ", " +
              ch.message_encoding + ", schema '" + t.type + "') is not a BRIDS topic of this " +
              "build" + (build.empty() ? "" : " (it carries " + std::string(build) + ")") +
              "; its messages are skipped");
      continue;
    }
    topic_of[id] = static_cast<std::uint32_t>(out.topics.size());
    decoder_of[id] = &d->second;
    out.topics.push_back(std::move(t));
  }
  std::size_t skipped = 0;
  for (mcap::Message& m : c.messages) {
    const auto t = topic_of.find(m.channel_id);
    if (t == topic_of.end()) {
      ++skipped;
      continue;
    }
    std::string why;
    std::optional<WireValue> v = (*decoder_of[m.channel_id])(m.data, why);
    if (!v) {
      warning(source + ": " + out.topics[t->second].name + " message " +
              std::to_string(m.sequence) + ": " + why + "; skipped");
      ++skipped;
      continue;
    }
    out.samples.push_back({t->second, static_cast<std::int64_t>(m.log_time_ns),
                           static_cast<std::int64_t>(m.publish_time_ns), m.sequence,
                           std::move(m.data), std::move(*v)});
  }
  out.complete = out.complete && skipped == 0 && out.warnings.empty();
  return out;
}

std::optional<std::uint32_t> TopicIndex(const SessionContents& session, std::string_view name) {
  for (std::size_t i = 0; i < session.topics.size(); ++i) {
    if (session.topics[i].name == name) return static_cast<std::uint32_t>(i);
  }
  return std::nullopt;
}

std::vector<std::string> TopicNames(const SessionContents& session) {
  std::vector<std::string> names;
  for (const auto& t : session.topics) names.push_back(t.name);
  return names;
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

bool CarriesInsectPoses(std::string_view topic) {
  return topic == dds::kPoseTopic.name || topic == dds::kTruthTopic.name;
}

}  // namespace brids::record
