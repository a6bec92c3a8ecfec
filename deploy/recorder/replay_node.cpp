#include "deploy/recorder/replay_node.hpp"

#include "deploy/recorder/topic_set.hpp"

namespace brids::record {

using namespace std::chrono_literals;

void ReplayNode::AddFlags(CLI::App& app, Flags& f) {
  app.add_option("log", f.log, "the session log (brids_recorder --output)")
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
}

ReplayNode::ReplayNode(dds::NodeContext& ctx, const Flags& flags)
    : ctx_(ctx), flags_(flags), waitset_(ctx.MakeWaitSet()) {
  try {
    contents_ = ReadLog(flags_.log, [&](const std::string& w) { ctx_.log().warn("{}", w); });
  } catch (const LogError& e) {
    throw config::ConfigError(e.what());
  }
  const LogHeader& h = contents_.header;
  if (const std::string bad = CheckTopicSelection(flags_.topics, TopicNames(h)); !bad.empty()) {
    throw config::ConfigError("--topics: " + bad + " in " + flags_.log);
  }
  if (const std::string bad = CheckTopicSelection(flags_.wait_topics, TopicNames(h));
      !bad.empty()) {
    throw config::ConfigError("--wait-topics: " + bad + " in " + flags_.log);
  }
  if (h.wire_schema_version() != wire::kWireSchemaVersion) {
    ctx_.log().warn("{}: recorded with wire schema {}, this build speaks {}", flags_.log,
                    h.wire_schema_version(), wire::kWireSchemaVersion);
  }
  by_index_.resize(static_cast<std::size_t>(h.topics_size()));
  for (int i = 0; i < h.topics_size(); ++i) {
    const LogTopic& t = h.topics(i);
    if (!Selected(flags_.topics, t.name())) continue;
    bool known = false;
    ForEachTopic([&](const auto& topic) {
      if (topic.name != t.name()) return;
      known = true;
      using T = typename std::decay_t<decltype(topic)>::Type;
      if (PayloadNameOf<T>() != t.type()) {
        throw config::ConfigError(flags_.log + ": header: topic " + t.name() + " carries " +
                                  t.type() + ", this build's " + std::string(PayloadNameOf<T>()));
      }
      Publish(topic, static_cast<std::uint32_t>(i));
    });
    if (!known) {
      ctx_.log().warn(
          "{}: header: topic {} is not a BRIDS topic of this build; its samples are "
          "not replayed",
          flags_.log, t.name());
    }
  }
}

template <typename T>
void ReplayNode::Publish(const dds::TopicDef<T>& topic, std::uint32_t index) {
  auto writer = std::make_shared<dds::Writer<T>>(ctx_.MakeWriter(topic));
  auto c = std::make_unique<Channel>();
  c->name = std::string(topic.name);
  c->writer = writer;
  c->write = [writer](const WireValue& v) { writer->Write(std::get<T>(v)); };
  c->wait_readers = [writer](unsigned n, dds::Deadline d) { return writer->WaitForReaders(n, d); };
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
                  contents_.warnings.empty() ? ""
                                             : ", " + std::to_string(contents_.warnings.size()) +
                                                   " damaged frames skipped");
  if (flags_.wait_readers > 0) {
    const auto deadline = dds::In(std::chrono::duration_cast<std::chrono::nanoseconds>(
        std::chrono::duration<double>(flags_.wait_timeout_s)));
    for (const auto& c : by_index_) {
      if (!c || !Selected(flags_.wait_topics, c->name)) continue;
      if (!c->wait_readers(flags_.wait_readers, deadline)) {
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
  for (const LoggedSample& s : contents_.samples) {
    Channel* c = by_index_[s.topic].get();
    if (c == nullptr) continue;
    if (!first_ns) first_ns = s.elapsed_ns;
    if (!flags_.fast) {
      const auto offset = std::chrono::nanoseconds(
          static_cast<std::int64_t>(static_cast<double>(s.elapsed_ns - *first_ns) / flags_.speed));
      if (!SleepUntil(start + offset)) break;
    } else if (ctx_.StopRequested()) {
      break;
    }
    c->write(s.value);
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
