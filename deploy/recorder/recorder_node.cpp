#include "deploy/recorder/recorder_node.hpp"

#include <google/protobuf/text_format.h>

#include <algorithm>

#include "deploy/recorder/topic_set.hpp"

namespace brids::record {

void RecorderNode::AddFlags(CLI::App& app, Flags& f) {
  app.add_option("-o,--output", f.output, "the log file to write (truncated if it exists)")
      ->required();
  app.add_option("--topics", f.topics, "record only these topics (default: every BRIDS topic)")
      ->delimiter(',');
  app.add_option("--flush-ms", f.flush_ms, "flush the log at least this often")
      ->check(CLI::Range(1, 60000));
  app.add_option("--history", f.history, "keep-last depth of each reader")
      ->check(CLI::Range(1, 1000000));
}

RecorderNode::RecorderNode(dds::NodeContext& ctx, const Flags& flags)
    : ctx_(ctx),
      flags_(flags),
      waitset_(ctx.MakeWaitSet()),
      start_(std::chrono::steady_clock::now()) {
  if (const std::string bad = CheckTopicSelection(flags_.topics, AllTopicNames()); !bad.empty()) {
    throw config::ConfigError("--topics: " + bad);
  }
  LogHeader header;
  header.set_format_version(kLogFormatVersion);
  header.set_wire_schema_version(wire::kWireSchemaVersion);
  header.set_start_unix_ns(dds::StampNowNs());
  header.set_config_file(ctx.loaded_config().file.empty() ? "<defaults>"
                                                          : ctx.loaded_config().file.string());
  std::string text;
  google::protobuf::TextFormat::PrintToString(ctx.config(), &text);
  header.set_config_text(text);
  header.set_domain_id(ctx.domain_id());
  header.set_node_name(ctx.node_name());
  ForEachTopic([&](const auto& topic) {
    if (!Selected(flags_.topics, topic.name)) return;
    *header.add_topics() = Describe(topic);
    Subscribe(topic, static_cast<std::uint32_t>(header.topics_size() - 1));
  });
  log_ = std::make_unique<LogWriter>(flags_.output, header);
}

template <typename T>
void RecorderNode::Subscribe(const dds::TopicDef<T>& topic, std::uint32_t index) {
  dds::QosOptions options = ctx_.qos_options();
  options.history_depth = flags_.history;
  auto reader = std::make_shared<dds::Reader<T>>(ctx_.participant(), topic, options);
  waitset_.AttachData(*reader);
  Channel c;
  c.name = std::string(topic.name);
  c.index = index;
  c.reader = reader;
  c.take = [reader, index, this](std::vector<Pending>& out) {
    std::size_t n = 0;
    const auto elapsed = std::chrono::duration_cast<std::chrono::nanoseconds>(
                             std::chrono::steady_clock::now() - start_)
                             .count();
    const std::int64_t now = dds::StampNowNs();
    for (auto& s : reader->Take()) {
      if (!s.info.valid) continue;  // instance-state changes carry no sample
      out.push_back({s.info.source_timestamp_ns,
                     {index, now, elapsed, s.info.source_timestamp_ns, std::move(s.data), 0}});
      ++n;
    }
    return n;
  };
  c.writers = [reader] { return reader->Matched().current; };
  channels_.push_back(std::move(c));
}

std::size_t RecorderNode::Drain() {
  std::vector<Pending> batch;
  for (Channel& c : channels_) c.count += c.take(batch);
  // Within one batch, the order the writers wrote in (pose before its frame marker).
  std::stable_sort(batch.begin(), batch.end(), [](const Pending& a, const Pending& b) {
    return a.source_timestamp_ns < b.source_timestamp_ns;
  });
  for (const Pending& p : batch) log_->Write(p.sample);
  return batch.size();
}

void RecorderNode::ReportWriters() {
  bool changed = false;
  std::string counts;
  for (Channel& c : channels_) {
    const std::uint32_t n = c.writers();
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
  while (!ctx_.StopRequested()) {
    waitset_.Wait(std::min(next_flush, dds::In(flush_period)));
    Drain();
    ReportWriters();
    if (std::chrono::steady_clock::now() >= next_flush) {
      log_->Flush();
      next_flush = std::chrono::steady_clock::now() + flush_period;
    }
  }
  Drain();
  log_->Flush();
  std::string counts;
  for (const Channel& c : channels_) {
    if (c.count > 0)
      counts += (counts.empty() ? "" : ", ") + c.name + " " + std::to_string(c.count);
  }
  ctx_.log().info("recorded {} samples ({} bytes) to {}: {}", log_->records(), log_->bytes(),
                  flags_.output, counts.empty() ? "nothing" : counts);
  return 0;
}

}  // namespace brids::record
