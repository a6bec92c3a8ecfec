#include "deploy/recorder/recorder_node.hpp"

#include <google/protobuf/text_format.h>

#include <algorithm>

#include "deploy/recorder/topic_set.hpp"

namespace brids::record {

void RecorderNode::AddFlags(CLI::App& app, Flags& f) {
  app.add_option("-o,--output", f.output, "the MCAP file to write (truncated if it exists)")
      ->required();
  app.add_option("--topics", f.topics, "record only these topics (default: every BRIDS topic)")
      ->delimiter(',');
  app.add_option("--flush-ms", f.flush_ms, "write and flush the open chunk at least this often")
      ->check(CLI::Range(1, 60000));
  app.add_option("--history", f.history, "keep-last depth of each reader")
      ->check(CLI::Range(1, 1000000));
}

RecorderNode::RecorderNode(dds::NodeContext& ctx, const Flags& flags)
    : ctx_(ctx), flags_(flags), waitset_(ctx.MakeWaitSet()) {
  if (const std::string bad = CheckTopicSelection(flags_.topics, AllTopicNames()); !bad.empty()) {
    throw config::ConfigError("--topics: " + bad);
  }
  SessionInfo info;
  info.wire_schema_version = wire::kWireSchemaVersion;
  info.wire_schema_fingerprint = std::string(wire::kWireSchemaFingerprint);
  info.start_unix_ns = dds::StampNowNs();
  info.config_file =
      ctx.loaded_config().file.empty() ? "<defaults>" : ctx.loaded_config().file.string();
  google::protobuf::TextFormat::PrintToString(ctx.config(), &info.config_text);
  info.domain_id = ctx.domain_id();
  info.node_name = ctx.node_name();
  try {
    out_ = std::make_unique<SessionWriter>(flags_.output, info);
    ForEachTopic([&](const auto& topic) {
      if (Selected(flags_.topics, topic.name)) Subscribe(topic, out_->AddTopic(topic));
    });
    out_->Flush();  // header, schemas, channels and metadata are on disk before any sample
  } catch (const SessionError& e) {
    throw config::ConfigError(e.what());
  }
}

template <typename T>
void RecorderNode::Subscribe(const dds::TopicDef<T>& topic, std::uint32_t index) {
  dds::QosOptions options = ctx_.qos_options();
  options.history_depth = flags_.history;
  Channel c;
  c.name = std::string(topic.name);
  c.index = index;
  c.reader = std::make_unique<dds::RawReader>(ctx_.participant(), topic, options);
  waitset_.AttachData(*c.reader);
  channels_.push_back(std::move(c));
}

std::size_t RecorderNode::Drain() {
  std::vector<Pending> batch;
  for (Channel& c : channels_) {
    const std::int64_t now = dds::StampNowNs();
    for (dds::RawSample& s : c.reader->Take()) {
      if (!s.info.valid) continue;  // instance-state changes carry no sample
      batch.push_back({c.index, now, std::move(s)});
      ++c.count;
    }
  }
  // Within one batch, the order the writers wrote in (pose before its frame marker).
  std::stable_sort(batch.begin(), batch.end(), [](const Pending& a, const Pending& b) {
    return a.sample.info.source_timestamp_ns < b.sample.info.source_timestamp_ns;
  });
  for (const Pending& p : batch) {
    out_->Write(p.topic, p.receive_unix_ns, p.sample.info.source_timestamp_ns, p.sample.cdr);
  }
  return batch.size();
}

void RecorderNode::ReportWriters() {
  bool changed = false;
  std::string counts;
  for (Channel& c : channels_) {
    const std::uint32_t n = c.reader->Matched().current;
    changed = changed || n != c.writers_seen;
    c.writers_seen = n;
    if (n > 0) counts += (counts.empty() ? "" : ", ") + c.name + " " + std::to_string(n);
  }
  if (changed) ctx_.log().info("writers: {}", counts.empty() ? "none" : counts);
}

int RecorderNode::Run() {
  ctx_.log().info("recorder ready: {} topics to {}", channels_.size(), flags_.output);
  const auto flush_period = std::chrono::milliseconds(flags_.flush_ms);
  auto next_flush = std::chrono::steady_clock::now() + flush_period;
  try {
    while (!ctx_.StopRequested()) {
      waitset_.Wait(std::min(next_flush, dds::In(flush_period)));
      Drain();
      ReportWriters();
      if (std::chrono::steady_clock::now() >= next_flush) {
        out_->Flush();
        next_flush = std::chrono::steady_clock::now() + flush_period;
      }
    }
    Drain();
    out_->Close();
  } catch (const SessionError& e) {
    ctx_.log().error("{}", e.what());
    return 1;
  }
  std::string counts;
  for (const Channel& c : channels_) {
    if (c.count > 0)
      counts += (counts.empty() ? "" : ", ") + c.name + " " + std::to_string(c.count);
  }
  ctx_.log().info("recorded {} samples ({} bytes) to {}: {}", out_->messages(), out_->bytes(),
                  flags_.output, counts.empty() ? "nothing" : counts);
  return 0;
}

}  // namespace brids::record
