#include "deploy/recorder/replay_node.hpp"

#include "deploy/recorder/topic_set.hpp"

namespace brids::record {

using namespace std::chrono_literals;

void ReplayNode::AddFlags(CLI::App& app, Flags& f) {
  app.add_option("recording", f.log, "the MCAP recording (brids_recorder --output)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--speed", f.speed, "pace relative to the recording (2 = twice as fast)")
      ->check(CLI::Range(0.001, 1e6));
  app.add_flag("--fast", f.fast, "as fast as possible (order kept, no pacing)");
  app.add_option("--topics", f.topics, "replay only these topics (default: all in the log)")
      ->delimiter(',');
  app.add_option("--wait-readers", f.wait_readers,
                 "before the first sample, wait until this many readers match every replayed "
                 "topic (or each of --wait-topics)");
  app.add_option("--wait-topics", f.wait_topics, "the topics --wait-readers waits on")
      ->delimiter(',');
  app.add_option("--wait-timeout", f.wait_timeout_s, "seconds --wait-readers waits at most")
      ->check(CLI::Range(0.0, 3600.0));
  app.add_option("--linger", f.linger_s, "seconds the writers stay up after the last sample")
      ->check(CLI::Range(0.0, 1e6));
  app.add_option_function<std::string>(
         "--source-time",
         [&f](const std::string& v) { f.recorded_source_time = v == "recorded"; },
         "the source timestamp of each replayed sample: now (the replay's time) or recorded "
         "(the one it carried when recorded; a sample recorded without one is stamped now). "
         "Readers that judge staleness by it (the bridge) see a recording's age.")
      ->check(CLI::IsMember({"now", "recorded"}))
      ->default_str("now");
}

ReplayNode::ReplayNode(dds::NodeContext& ctx, const Flags& flags)
    : ctx_(ctx), flags_(flags), waitset_(ctx.MakeWaitSet()) {
  try {
    contents_ = ReadSession(flags_.log, [&](const std::string& w) { ctx_.log().warn("{}", w); });
  } catch (const SessionError& e) {
    throw config::ConfigError(e.what());
  }
  const auto names = TopicNames(contents_);
  if (const std::string bad = CheckTopicSelection(flags_.topics, names); !bad.empty()) {
    throw config::ConfigError("--topics: " + bad + " in " + flags_.log);
  }
  if (const std::string bad = CheckTopicSelection(flags_.wait_topics, names); !bad.empty()) {
    throw config::ConfigError("--wait-topics: " + bad + " in " + flags_.log);
  }
  if (contents_.info.wire_schema_version < kInsectMovedInSchema) {
    for (const SessionTopic& t : contents_.topics) {
      if (!CarriesInsectPoses(t.name) || !Selected(flags_.topics, t.name)) continue;
      throw config::ConfigError(
          flags_.log + ": recorded with wire schema " +
          std::to_string(contents_.info.wire_schema_version) + ", where the beetle is entity " +
          std::to_string(kInsectEntityIdBeforeSchema8) + " on " + t.name + "; this build (schema " +
          std::to_string(wire::kWireSchemaVersion) + ") takes it as entity " +
          std::to_string(wire::kInsectEntityId) +
          " and replays bytes unchanged: leave out brids/pose and brids/truth (--topics), or "
          "read it with brids_export / brids_plot, which tell the beetle by its kind");
    }
  }
  if (contents_.info.wire_schema_version != wire::kWireSchemaVersion) {
    ctx_.log().warn("{}: recorded with wire schema {}, this build speaks {}", flags_.log,
                    contents_.info.wire_schema_version, wire::kWireSchemaVersion);
  }
  // ReadSession kept only the topics of this build whose schema is this build's type.
  by_index_.resize(contents_.topics.size());
  for (std::size_t i = 0; i < contents_.topics.size(); ++i) {
    if (!Selected(flags_.topics, contents_.topics[i].name)) continue;
    ForEachTopic([&](const auto& topic) {
      if (topic.name == contents_.topics[i].name) Publish(topic, static_cast<std::uint32_t>(i));
    });
  }
}

template <typename T>
void ReplayNode::Publish(const dds::TopicDef<T>& topic, std::uint32_t index) {
  auto c = std::make_unique<Channel>();
  c->name = std::string(topic.name);
  dds::QosOptions options = ctx_.qos_options();
  c->writer = std::make_unique<dds::RawWriter>(ctx_.participant(), topic, options);
  by_index_[index] = std::move(c);
}

bool ReplayNode::SleepUntil(dds::Deadline until) {
  while (!ctx_.StopRequested() && dds::Clock::now() < until) waitset_.Wait(until);
  return !ctx_.StopRequested();
}

int ReplayNode::Run() {
  std::size_t total = 0;
  for (const auto& s : contents_.samples) total += by_index_[s.topic] ? 1 : 0;
  ctx_.log().info("replay ready: {} samples of {} ({}){}", total, flags_.log,
                  flags_.fast ? "as fast as possible" : "speed " + std::to_string(flags_.speed),
                  contents_.warnings.empty()
                      ? ""
                      : ", " + std::to_string(contents_.warnings.size()) + " warnings (above)");
  if (flags_.wait_readers > 0) {
    const auto deadline = dds::In(std::chrono::duration_cast<std::chrono::nanoseconds>(
        std::chrono::duration<double>(flags_.wait_timeout_s)));
    for (const auto& c : by_index_) {
      if (!c || !Selected(flags_.wait_topics, c->name)) continue;
      if (!c->writer->WaitForReaders(flags_.wait_readers, deadline)) {
        ctx_.log().error("{}: fewer than {} readers matched within {} s (--wait-readers)", c->name,
                         flags_.wait_readers, flags_.wait_timeout_s);
        return 1;
      }
    }
  }
  const auto start = dds::Clock::now();
  std::optional<std::int64_t> first_ns;
  auto next_progress = start + 5s;
  std::size_t done = 0;
  for (const SessionSample& s : contents_.samples) {
    Channel* c = by_index_[s.topic].get();
    if (c == nullptr) continue;
    if (!first_ns) first_ns = s.receive_unix_ns;
    if (!flags_.fast) {
      // The recorded spacing of the log (receive) times; never backwards.
      const auto offset = std::chrono::nanoseconds(static_cast<std::int64_t>(
          static_cast<double>(std::max<std::int64_t>(0, s.receive_unix_ns - *first_ns)) /
          flags_.speed));
      if (!SleepUntil(start + offset)) break;
    } else if (ctx_.StopRequested()) {
      break;
    }
    try {
      // The recorded bytes, unchanged; stamped now or with their recorded source time.
      c->writer->Write(s.cdr, flags_.recorded_source_time && s.source_timestamp_ns > 0
                                  ? std::optional<std::int64_t>(s.source_timestamp_ns)
                                  : std::nullopt);
    } catch (const dds::DdsError& e) {
      ctx_.log().error("{}: {} message {}: {}", flags_.log, c->name, s.sequence, e.what());
      return 1;
    }
    ++c->count;
    ++done;
    if (dds::Clock::now() >= next_progress) {
      ctx_.log().info("replayed {} of {} samples", done, total);
      next_progress += 5s;
    }
  }
  const double seconds = std::chrono::duration<double>(dds::Clock::now() - start).count();
  ctx_.log().info("replayed {} of {} samples in {:.2f} s", done, total, seconds);
  SleepUntil(dds::In(std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::duration<double>(flags_.linger_s))));
  return done == total || ctx_.StopRequested() ? 0 : 1;
}

}  // namespace brids::record
