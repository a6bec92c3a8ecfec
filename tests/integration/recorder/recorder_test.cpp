// Recording and replay over real processes: a short distributed run (brids_launch --only
// simulator,agent, then --only coordinator once the recorder and this process, an independent
// observer, are matched with every simulator and agent writer; runtime.observers=2 makes the
// nodes wait for both) in domain 80 while brids_recorder records it to MCAP; the official
// reader (@mcap/core, by Node: tests/js/mcap_check.mjs) reads the file and Foxglove's decoder
// decodes every message to what the observer saw; brids_replay then publishes the recording
// into fresh domains (180: a subscriber with deep histories; 181: a headless brids_viewer), and
// brids_export turns it into CSV. Domain 81: the recorder joining late still gets every
// transient-local topic. Domain 163: a recorder killed (SIGKILL) while recording leaves a file
// that opens up to its last whole chunk. Domain 182: the replay with
// --source-time recorded. Domain 189: a schema-7 recording's poses refused by the replay.
// Loopback only; domain ids 80, 81, 163, 180, 181, 182, 189.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>
#include <thread>
#include <tuple>

#include "deploy/recorder/csv_export.hpp"
#include "deploy/recorder/session.hpp"
#include "deploy/recorder/topic_set.hpp"
#include "idl/config/config_loader.hpp"
#include "idl/dds/cyclone_xml.hpp"
#include "idl/dds/raw_cdr.hpp"
#include "perception/node/arena_view.hpp"
#include "tests/integration/lockstep/lockstep_support.hpp"
#include "tests/integration/mcap/wire_json.hpp"

namespace brids::record {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using lockstep::NodeArgv;
using lockstep::Process;
namespace test_json = brids::test_json;

const fs::path kBin = fs::path(BRIDS_BINARY_DIR) / "bin";
const fs::path kConfig = fs::path(BRIDS_SOURCE_DIR) / "deploy" / "config" / "sim_local.pbtxt";
constexpr std::uint32_t kEpisodes = 2;
constexpr std::uint32_t kIterations = 40;
constexpr std::uint32_t kAgents = 3;

using PoseKey = std::tuple<std::int32_t, std::uint32_t, std::uint32_t>;  // entity, episode, frame

dds::QosOptions Deep() {
  dds::QosOptions o;
  o.history_depth = 100000;
  return o;
}

std::vector<std::string> Overrides(int domain, const fs::path& dir) {
  return {"runtime.domain_id=" + std::to_string(domain),
          "episode.episodes=" + std::to_string(kEpisodes),
          "episode.iterations=" + std::to_string(kIterations),
          "run.out_dir=" + (dir / "out").string()};
}

// Reads every BRIDS topic with deep histories and keeps each topic's samples in arrival order.
class Subscriber {
 public:
  explicit Subscriber(const dds::Participant& p) {
    ForEachTopic([&](const auto& topic) {
      using T = typename std::decay_t<decltype(topic)>::Type;
      auto reader = std::make_shared<dds::Reader<T>>(p, topic, Deep());
      const std::string name(topic.name);
      writers_[name] = [reader] { return reader->Matched().current; };
      polls_.push_back([this, reader, name] {
        for (auto& s : reader->Take()) {
          if (s.info.valid) seen_[name].push_back(WireValue(std::move(s.data)));
        }
      });
    });
  }
  void Poll() {
    for (auto& p : polls_) p();
  }
  // Writers matched on 'topic' now.
  [[nodiscard]] std::uint32_t Writers(const std::string& topic) const {
    return writers_.at(topic)();
  }
  [[nodiscard]] const std::map<std::string, std::vector<WireValue>>& seen() const { return seen_; }

 private:
  std::vector<std::function<void()>> polls_;
  std::map<std::string, std::function<std::uint32_t()>> writers_;
  std::map<std::string, std::vector<WireValue>> seen_;
};

// The writers per topic of the recorder's last "writers: brids/pose 1, ..." line.
std::map<std::string, std::uint32_t> RecorderWriters(const std::string& log) {
  std::map<std::string, std::uint32_t> out;
  const auto at = log.rfind("writers: ");
  if (at == std::string::npos) return out;
  std::stringstream line(log.substr(at + 9, log.find('\n', at) - at - 9));
  for (std::string item; std::getline(line, item, ',');) {
    std::stringstream words(item);
    std::string topic;
    std::uint32_t n = 0;
    if (words >> topic >> n) out[topic] = n;
  }
  return out;
}

// Each topic's samples in the recording, in file order.
std::map<std::string, std::vector<WireValue>> ByTopic(const SessionContents& log) {
  std::map<std::string, std::vector<WireValue>> out;
  for (const auto& s : log.samples) out[log.topics[s.topic].name].push_back(s.value);
  return out;
}

// What a subscriber saw as JSON for tests/js/mcap_check.mjs: {"topics": {"brids/pose":
// [value, ...], ...}} in the decoders' form (tests/integration/mcap/wire_json.hpp).
void WriteManifest(const fs::path& file,
                   const std::map<std::string, std::vector<WireValue>>& seen) {
  std::ofstream out(file);
  out << "{\"topics\":{";
  bool first_topic = true;
  for (const auto& [topic, values] : seen) {
    out << (first_topic ? "\n" : ",\n") << test_json::Quote(topic) << ":[";
    first_topic = false;
    for (std::size_t i = 0; i < values.size(); ++i) {
      out << (i ? ",\n" : "\n")
          << std::visit([](const auto& v) { return test_json::Json(v); }, values[i]);
    }
    out << "]";
  }
  out << "}}\n";
}

std::map<PoseKey, wire::Pose> PosesOf(const std::vector<WireValue>& values) {
  std::map<PoseKey, wire::Pose> out;
  for (const auto& v : values) {
    const auto& p = std::get<wire::Pose>(v);
    out[{p.entity_id, p.episode, p.frame}] = p;
  }
  return out;
}

// The instance key of a sample (0 for unkeyed topics): samples of one instance come from one
// writer in its order, while different writers' samples interleave differently per reader.
std::int64_t KeyOf(const WireValue& v) {
  return std::visit(
      [](const auto& x) -> std::int64_t {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, wire::Pose>) return x.entity_id;
        if constexpr (std::is_same_v<T, wire::Action> || std::is_same_v<T, wire::EpisodeStats> ||
                      std::is_same_v<T, wire::QTable>)
          return x.agent_id;
        if constexpr (std::is_same_v<T, wire::MergedQTable>) return x.target_agent_id;
        if constexpr (std::is_same_v<T, wire::EpisodeRecord>) return x.episode;
        if constexpr (std::is_same_v<T, wire::EStop>) return x.source_id;
        if constexpr (std::is_same_v<T, wire::Telemetry>) return x.robot_id;
        return 0;
      },
      v);
}
std::map<std::int64_t, std::vector<WireValue>> ByKey(const std::vector<WireValue>& values) {
  std::map<std::int64_t, std::vector<WireValue>> out;
  for (const auto& v : values) out[KeyOf(v)].push_back(v);
  return out;
}
// "" when every topic's samples agree instance by instance, in order; else the first
// difference.
std::string Difference(const std::map<std::string, std::vector<WireValue>>& got,
                       const std::map<std::string, std::vector<WireValue>>& want) {
  for (const auto& [topic, values] : want) {
    const auto it = got.find(topic);
    if (it == got.end()) return topic + ": none seen of " + std::to_string(values.size());
    const auto g = ByKey(it->second);
    for (const auto& [key, w] : ByKey(values)) {
      const auto k = g.find(key);
      const std::size_t n = k == g.end() ? 0 : k->second.size();
      if (n != w.size()) {
        // Name the first sample where they part, so a failure says which one was missing.
        std::size_t i = 0;
        while (i < std::min(n, w.size()) && k->second[i] == w[i]) ++i;
        const auto json = [](const std::vector<WireValue>& v, std::size_t at) {
          return at < v.size() ? std::visit([](const auto& x) { return test_json::Json(x); }, v[at])
                               : std::string("(none)");
        };
        return topic + " instance " + std::to_string(key) + ": " + std::to_string(n) +
               " samples, expected " + std::to_string(w.size()) + "; first difference at " +
               std::to_string(i) + ": " +
               json(k == g.end() ? std::vector<WireValue>{} : k->second, i) + " against " +
               json(w, i);
      }
      for (std::size_t i = 0; i < n; ++i) {
        if (!(k->second[i] == w[i])) {
          return topic + " instance " + std::to_string(key) + ": sample " + std::to_string(i) +
                 " differs";
        }
      }
    }
  }
  for (const auto& [topic, values] : got) {
    if (!want.contains(topic)) return topic + ": " + std::to_string(values.size()) + " unexpected";
  }
  return "";
}

// One recorded session shared by the tests of this file.
struct Session {
  fs::path dir;
  fs::path log;
  config::LoadedConfig cfg;
  std::map<std::string, std::vector<WireValue>> live;  // what an independent observer saw
  int launch_exit = -1;                                // the coordinator's launcher
  int nodes_exit = -1;                                 // the simulator's and agents' launcher
  int recorder_exit = -1;
  std::string launch_log, recorder_log;
};
Session* g_session = nullptr;

class Recording : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto* s = new Session;
    g_session = s;
    s->dir = lockstep::TestDir("recorder_session");
    s->log = s->dir / "session.mcap";
    // The recorder and this observer see the run from its first sample (runtime.observers).
    auto overrides = Overrides(80, s->dir);
    overrides.push_back("runtime.observers=2");
    s->cfg = config::LoadConfig(kConfig, overrides);
    dds::Domain domain(80, dds::CycloneXml(s->cfg.config.runtime().network()));
    dds::Participant participant(domain, "recorder-test-observer");
    Subscriber observer(participant);
    Process recorder(NodeArgv("brids_recorder", kConfig, overrides, {"--output", s->log.string()}),
                     s->dir / "recorder.log", s->dir);
    ASSERT_TRUE(recorder.WaitForLog("recorder ready", dds::In(20s))) << recorder.Log();
    // Every writer of the simulator and the agents is matched by both before the coordinator
    // starts the run: a volatile sample reaches only the readers that know its writer.
    Process nodes(NodeArgv("brids_launch", kConfig, overrides, {"--only", "simulator,agent"}),
                  s->dir / "nodes.log", s->dir);
    const std::map<std::string, std::uint32_t> writers = {
        {"brids/pose", 1}, {"brids/frame", 1}, {"brids/action", kAgents}};
    const bool matched = dds::internal::PollUntil(
        [&] {
          const auto recorder_writers = RecorderWriters(recorder.Log());
          for (const auto& [topic, n] : writers) {
            const auto it = recorder_writers.find(topic);
            if (observer.Writers(topic) < n || it == recorder_writers.end() || it->second < n) {
              return false;
            }
          }
          return true;
        },
        dds::In(30s), 10ms);
    ASSERT_TRUE(matched) << recorder.Log() << nodes.Log();
    Process launch(NodeArgv("brids_launch", kConfig, overrides, {"--only", "coordinator"}),
                   s->dir / "launch.log", s->dir);
    const auto deadline = dds::In(150s);
    std::optional<int> status;
    while (!status && dds::Clock::now() < deadline) {
      observer.Poll();
      status = launch.Wait(dds::In(20ms));
    }
    s->launch_exit = lockstep::ExitCode(status);
    // The last merged tables and records are on the bus once the launch ended; give the
    // observer and the recorder until they hold the final episode's record.
    dds::internal::PollUntil(
        [&] {
          observer.Poll();
          const auto it = observer.seen().find("brids/episode_record");
          return it != observer.seen().end() && it->second.size() >= kEpisodes;
        },
        dds::In(10s), 10ms);
    s->nodes_exit = nodes.Stop(dds::In(15s));
    s->recorder_exit = recorder.Stop(dds::In(15s));
    observer.Poll();
    s->live = observer.seen();
    WriteManifest(s->dir / "observer.json", s->live);
    s->launch_log = launch.Log() + nodes.Log();
    s->recorder_log = recorder.Log();
  }
  static void TearDownTestSuite() {
    delete g_session;
    g_session = nullptr;
  }
};

TEST_F(Recording, LogHoldsWhatTheBusCarried) {
  const Session& s = *g_session;
  ASSERT_EQ(s.launch_exit, 0) << s.launch_log;
  ASSERT_EQ(s.nodes_exit, 128 + SIGTERM) << s.launch_log;  // stopped by the test
  for (const std::string node : {"simulator", "agent:1", "agent:2", "agent:3"}) {
    EXPECT_NE(s.launch_log.find(node + ": exited with status 0"), std::string::npos) << node;
  }
  ASSERT_EQ(s.recorder_exit, 0) << s.recorder_log;
  EXPECT_NE(s.recorder_log.find("recorded "), std::string::npos) << s.recorder_log;
  const SessionContents log = ReadSession(s.log);
  EXPECT_TRUE(log.warnings.empty()) << log.warnings.front();
  EXPECT_TRUE(log.complete);
  EXPECT_EQ(log.info.wire_schema_version, wire::kWireSchemaVersion);
  EXPECT_EQ(log.info.wire_schema_fingerprint, wire::kWireSchemaFingerprint);
  EXPECT_EQ(log.topics.size(), dds::kAllTopicNames.size());
  EXPECT_EQ(log.info.domain_id, 80u);
  EXPECT_EQ(RecordedConfig(log.info, s.log).episode().iterations(), kIterations);
  const auto recorded = ByTopic(log);
  // Every frame of every episode, poses and frame markers, as the observer saw them.
  const auto poses = PosesOf(recorded.at("brids/pose"));
  for (std::uint32_t e = 1; e <= kEpisodes; ++e) {
    for (std::uint32_t f = 0; f <= kIterations; ++f) {
      for (std::int32_t id : {1, 2, 3, wire::kInsectEntityId}) {
        ASSERT_TRUE(poses.contains({id, e, f}))
            << "entity " << id << " episode " << e << " frame " << f;
      }
    }
  }
  for (const char* topic :
       {"brids/pose", "brids/frame", "brids/action", "brids/episode", "brids/episode_record",
        "brids/qtable_merged", "brids/episode_stats", "brids/qtable"}) {
    EXPECT_TRUE(recorded.contains(topic)) << topic;
  }
  // The same samples, instance by instance in the same order, as an independent observer.
  EXPECT_EQ(Difference(recorded, s.live), "");
  std::set<std::pair<std::uint32_t, std::uint32_t>> frames;
  for (const auto& v : recorded.at("brids/frame")) {
    frames.insert({std::get<wire::Frame>(v).episode, std::get<wire::Frame>(v).number});
  }
  EXPECT_EQ(frames.size(), kEpisodes * (kIterations + 1));
  EXPECT_EQ(recorded.at("brids/episode_record").size(), kEpisodes);
  // Writer order across topics is kept: in the writers' source-timestamp order the log holds,
  // each frame marker follows its frame's poses. (Arrival order across topics is not the
  // writers' order: DDS orders per writer, and a repaired pose may arrive after its frame.)
  std::vector<SessionSample> by_source = log.samples;
  std::stable_sort(by_source.begin(), by_source.end(), [](const auto& a, const auto& b) {
    return a.source_timestamp_ns < b.source_timestamp_ns;
  });
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::size_t> poses_before;
  for (const auto& smp : by_source) {
    if (const auto* p = std::get_if<wire::Pose>(&smp.value);
        p != nullptr && log.topics[smp.topic].name == "brids/pose") {
      ++poses_before[{p->episode, p->frame}];
    } else if (const auto* f = std::get_if<wire::Frame>(&smp.value)) {
      const std::pair<std::uint32_t, std::uint32_t> key{f->episode, f->number};
      EXPECT_EQ(poses_before[key], kAgents + 1)
          << "frame marker " << f->episode << "/" << f->number << ", message " << smp.sequence;
    }
  }
}

TEST_F(Recording, ReplayIntoAFreshDomainDeliversTheSameSamplesInOrder) {
  const Session& s = *g_session;
  const SessionContents log = ReadSession(s.log);
  const auto recorded = ByTopic(log);
  std::size_t total = 0;
  for (const auto& [topic, values] : recorded) total += values.size();
  const auto cfg = config::LoadConfig(kConfig, Overrides(180, s.dir));
  dds::Domain domain(180, dds::CycloneXml(cfg.config.runtime().network()));
  dds::Participant participant(domain, "replay-subscriber");
  Subscriber subscriber(participant);
  dds::RawReader raw_poses(participant, dds::kPoseTopic, Deep());  // the bytes on the bus
  std::vector<std::vector<std::uint8_t>> pose_bytes;
  Process replay({(kBin / "brids_replay").string(), s.log.string(), "--config", kConfig.string(),
                  "--domain", "180", "--wait-readers", "1", "--linger", "60"},
                 s.dir / "replay.log", s.dir);
  std::size_t seen = 0;
  const auto take_bytes = [&] {
    for (auto& r : raw_poses.Take()) {
      if (r.info.valid) pose_bytes.push_back(std::move(r.cdr));
    }
  };
  dds::internal::PollUntil(
      [&] {
        take_bytes();
        subscriber.Poll();
        seen = 0;
        for (const auto& [topic, values] : subscriber.seen()) seen += values.size();
        return seen >= total;
      },
      dds::In(90s), 10ms);
  EXPECT_EQ(seen, total) << replay.Log();
  EXPECT_TRUE(replay.WaitForLog(
      "replayed " + std::to_string(total) + " of " + std::to_string(total) + " samples in",
      dds::In(10s)))
      << replay.Log();
  // Every sample of every topic, instance by instance in log order (DDS orders a reader's
  // samples per instance; a take returns them grouped by instance).
  EXPECT_EQ(Difference(subscriber.seen(), recorded), "");
  // Bit for bit: the bytes replay put on the bus are the recorded bytes.
  take_bytes();
  std::vector<std::vector<std::uint8_t>> recorded_bytes;
  for (const auto& smp : log.samples) {
    if (log.topics[smp.topic].name == "brids/pose") recorded_bytes.push_back(smp.cdr);
  }
  std::sort(pose_bytes.begin(), pose_bytes.end());
  std::sort(recorded_bytes.begin(), recorded_bytes.end());
  EXPECT_EQ(pose_bytes.size(), recorded_bytes.size());
  EXPECT_TRUE(pose_bytes == recorded_bytes);
  EXPECT_EQ(replay.Stop(dds::In(15s)), 0) << replay.Log();
}

// --source-time recorded: each replayed pose carries the source timestamp it was recorded
// with (the default stamps it with the replay's time, which the test above leaves unchecked).
TEST_F(Recording, ReplayWithRecordedSourceTimeStampsEachSampleAsRecorded) {
  const Session& s = *g_session;
  const SessionContents log = ReadSession(s.log);
  std::multiset<std::pair<std::vector<std::uint8_t>, std::int64_t>> recorded;
  for (const auto& smp : log.samples) {
    if (log.topics[smp.topic].name == "brids/pose") {
      recorded.emplace(smp.cdr, smp.source_timestamp_ns);
    }
  }
  ASSERT_FALSE(recorded.empty());
  const auto cfg = config::LoadConfig(kConfig, Overrides(182, s.dir));
  dds::Domain domain(182, dds::CycloneXml(cfg.config.runtime().network()));
  dds::Participant participant(domain, "replay-stamps");
  dds::RawReader raw_poses(participant, dds::kPoseTopic, Deep());
  const auto started_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                              std::chrono::system_clock::now().time_since_epoch())
                              .count();
  Process replay({(kBin / "brids_replay").string(), s.log.string(), "--config", kConfig.string(),
                  "--domain", "182", "--topics", "brids/pose", "--fast", "--source-time",
                  "recorded", "--wait-readers", "1", "--linger", "60"},
                 s.dir / "replay_stamps.log", s.dir);
  std::multiset<std::pair<std::vector<std::uint8_t>, std::int64_t>> seen;
  dds::internal::PollUntil(
      [&] {
        for (auto& r : raw_poses.Take()) {
          if (r.info.valid) seen.emplace(std::move(r.cdr), r.info.source_timestamp_ns);
        }
        return seen.size() >= recorded.size();
      },
      dds::In(60s), 10ms);
  ASSERT_EQ(seen.size(), recorded.size()) << replay.Log();
  // Recorded before this test began, so a replay stamping 'now' cannot pass.
  std::int64_t newest = 0;
  for (const auto& [bytes, stamp] : seen) newest = std::max(newest, stamp);
  EXPECT_LT(newest, started_ns);
  EXPECT_TRUE(seen == recorded) << "the replayed poses' (bytes, source timestamp) differ from the "
                                   "recording's";
  EXPECT_EQ(replay.Stop(dds::In(15s)), 0) << replay.Log();
}

// The official MCAP reader (@mcap/core) and Foxglove's OMG IDL decoder, run by Node, read the
// recording: every record valid, every channel with its omgidl schema, per topic as many
// messages as the independent observer received and each decoding to the observer's values.
TEST_F(Recording, OfficialReaderAndDecoderSeeWhatTheObserverSaw) {
  const Session& s = *g_session;
  ASSERT_EQ(s.recorder_exit, 0) << s.recorder_log;
  ASSERT_FALSE(std::string(BRIDS_NODE).empty()) << "node is needed (./brids deps installs it)";
  Process check({BRIDS_NODE, (fs::path(BRIDS_JS_DIR) / "mcap_check.mjs").string(), "recording",
                 s.log.string(), (s.dir / "observer.json").string()},
                s.dir / "mcap_check.log", BRIDS_JS_DIR);
  EXPECT_EQ(lockstep::ExitCode(check.Wait(dds::In(120s))), 0) << check.Log();
  EXPECT_NE(check.Log().find("recording: "), std::string::npos) << check.Log();
}

// Splits a CSV data line.
std::vector<std::string> Cells(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream in(line);
  for (std::string c; std::getline(in, c, ',');) cells.push_back(c);
  return cells;
}

TEST_F(Recording, ExportedPoseCsvHoldsTheRecordedPoses) {
  const Session& s = *g_session;
  const auto out = s.dir / "csv";
  Process exporter({(kBin / "brids_export").string(), s.log.string(), out.string()},
                   s.dir / "export.log", s.dir);
  ASSERT_EQ(lockstep::ExitCode(exporter.Wait(dds::In(60s))), 0) << exporter.Log();
  const auto poses = ByTopic(ReadSession(s.log)).at("brids/pose");
  std::ifstream in(out / "pose.csv");
  ASSERT_TRUE(in) << exporter.Log();
  std::string line;
  std::vector<std::string> header;
  std::size_t row = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header.empty()) {
      header = Cells(line);
      continue;
    }
    const auto c = Cells(line);
    ASSERT_EQ(c.size(), header.size()) << line;
    ASSERT_LT(row, poses.size());
    std::map<std::string, std::string> cell;
    for (std::size_t i = 0; i < c.size(); ++i) cell[header[i]] = c[i];
    const auto& p = std::get<wire::Pose>(poses[row++]);
    EXPECT_EQ(std::stoi(cell["entity_id"]), p.entity_id) << line;
    EXPECT_EQ(std::stoul(cell["episode"]), p.episode) << line;
    EXPECT_EQ(std::stoul(cell["frame"]), p.frame) << line;
    EXPECT_EQ(std::stod(cell["x_mm"]), p.x_mm) << line;
    EXPECT_EQ(std::stod(cell["y_mm"]), p.y_mm) << line;
    EXPECT_EQ(std::stod(cell["theta_rad"]), p.theta_rad) << line;
  }
  EXPECT_EQ(row, poses.size());
  EXPECT_GE(row, kEpisodes * (kIterations + 1) * (kAgents + 1));

  // The figures from the log: trajectory.csv (the study's columns) holds the recorded
  // positions, and the three PNGs are drawn.
  const auto figures = s.dir / "figures";
  Process plot({(kBin / "brids_plot").string(), "log", s.log.string(), figures.string()},
               s.dir / "plot.log", s.dir);
  ASSERT_EQ(lockstep::ExitCode(plot.Wait(dds::In(120s))), 0) << plot.Log();
  const auto by_key = PosesOf(poses);
  std::ifstream traj(figures / "trajectory.csv");
  std::size_t frames = 0;
  header.clear();
  while (std::getline(traj, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header.empty()) {
      header = Cells(line);
      ASSERT_EQ(header.size(), 7 + 2 * kAgents) << line;
      continue;
    }
    const auto c = Cells(line);
    const auto e = static_cast<std::uint32_t>(std::stoul(c[2]));
    const auto f = static_cast<std::uint32_t>(std::stoul(c[3]));
    const auto& insect = by_key.at({wire::kInsectEntityId, e, f});
    EXPECT_NEAR(std::stod(c[4]), insect.x_mm, 1e-3) << line;
    EXPECT_NEAR(std::stod(c[5]), insect.y_mm, 1e-3) << line;
    const auto& robot2 = by_key.at({2, e, f});
    EXPECT_NEAR(std::stod(c[8]), robot2.x_mm, 1e-3) << line;
    EXPECT_NEAR(std::stod(c[9]), robot2.y_mm, 1e-3) << line;
    ++frames;
  }
  EXPECT_EQ(frames, kEpisodes * (kIterations + 1));
  for (const char* png : {"trajectory.png", "distance_trace.png", "policy.png"}) {
    std::ifstream file(figures / png, std::ios::binary);
    char magic[8] = {};
    file.read(magic, 8);
    EXPECT_EQ(std::string(magic + 1, 3), "PNG") << png << "\n" << plot.Log();
  }
}

TEST_F(Recording, HeadlessViewerOnTheReplayDrawsRobotsAtTheirRecordedPositions) {
  const Session& s = *g_session;
  const auto shots = s.dir / "replay_shots";
  fs::remove_all(shots);
  const auto overrides = Overrides(181, s.dir);
  Process viewer(
      NodeArgv("brids_viewer", kConfig, overrides,
               {"--headless", "--snapshots", shots.string(), "--max-fps", "30", "--scale", "0.4"}),
      s.dir / "replay_viewer.log", s.dir);
  ASSERT_TRUE(viewer.WaitForLog("viewer ready", dds::In(20s))) << viewer.Log();
  // The poses and frames, paced to last about 8 s whatever the live run took.
  const SessionContents log = ReadSession(s.log);
  std::int64_t first_ns = -1, last_ns = 0;
  for (const auto& smp : log.samples) {
    if (!std::holds_alternative<wire::Pose>(smp.value)) continue;
    if (first_ns < 0) first_ns = smp.receive_unix_ns;
    last_ns = smp.receive_unix_ns;
  }
  ASSERT_GE(first_ns, 0);
  const double speed = std::max(1e-3, static_cast<double>(last_ns - first_ns) / 1e9 / 8.0);
  Process replay({(kBin / "brids_replay").string(), s.log.string(), "--config", kConfig.string(),
                  "--domain", "181", "--speed", std::to_string(speed), "--topics",
                  "brids/pose,brids/frame", "--wait-readers", "1", "--linger", "1"},
                 s.dir / "replay_view.log", s.dir);
  ASSERT_EQ(lockstep::ExitCode(replay.Wait(dds::In(90s))), 0) << replay.Log();
  EXPECT_EQ(viewer.Stop(dds::In(15s)), 0) << viewer.Log();

  const auto poses = PosesOf(ByTopic(log).at("brids/pose"));
  const perception::ArenaView view(s.cfg.config.world(), 0.4);
  std::size_t checked = 0, robots_checked = 0;
  for (const auto& e : fs::directory_iterator(shots)) {
    unsigned episode = 0, frame = 0;
    ASSERT_EQ(std::sscanf(e.path().filename().c_str(), "view_e%u_f%u.png", &episode, &frame), 2);
    const cv::Mat img = cv::imread(e.path().string(), cv::IMREAD_COLOR);
    ASSERT_EQ(img.size(), view.ImageSize()) << e.path();
    for (std::int32_t id = 1; id <= static_cast<std::int32_t>(kAgents); ++id) {
      const auto it = poses.find({id, episode, frame});
      ASSERT_NE(it, poses.end()) << e.path() << ": no recorded pose of robot " << id;
      // A robot closer than a body and a label to another entity may be drawn over: skip it.
      bool crowded = false;
      for (std::int32_t other : {1, 2, 3, wire::kInsectEntityId}) {
        const auto o = poses.find({other, episode, frame});
        crowded = crowded || (other != id && o != poses.end() &&
                              std::hypot(o->second.x_mm - it->second.x_mm,
                                         o->second.y_mm - it->second.y_mm) < 120);
      }
      if (crowded) continue;
      const cv::Point px = view.ToPixel(Vec2(it->second.x_mm, it->second.y_mm));
      EXPECT_EQ(img.at<cv::Vec3b>(px), perception::ArenaView::RobotColour(id))
          << e.path().filename() << ": robot " << id << " recorded at (" << it->second.x_mm << ", "
          << it->second.y_mm << ") -> " << px;
      ++robots_checked;
    }
    ++checked;
  }
  // About 8 s of frames at 30 views/s at most.
  EXPECT_GE(checked, 5u) << viewer.Log();
  EXPECT_GE(robots_checked, 10u) << viewer.Log();
}

// The recorder joining after everything was published still gets every transient-local topic
// (and none of the volatile ones, which were gone before it came).
TEST(RecorderLateJoin, GetsEveryTransientLocalTopic) {
  const auto dir = lockstep::TestDir("recorder_late_join");
  const std::vector<std::string> overrides{"runtime.domain_id=81"};
  Process probe(
      NodeArgv("brids_dds_probe", kConfig, overrides, {"--publish-all", "3", "--linger", "120"}),
      dir / "probe.log", dir);
  ASSERT_TRUE(probe.WaitForLog("published every topic with pattern 3", dds::In(20s)))
      << probe.Log();
  const auto log = dir / "late.mcap";
  Process recorder(NodeArgv("brids_recorder", kConfig, overrides,
                            {"--output", log.string(), "--flush-ms", "20"}),
                   dir / "recorder.log", dir);
  const std::vector<std::string> latched{"brids/estop",         "brids/episode",
                                         "brids/episode_stats", "brids/qtable",
                                         "brids/qtable_merged", "brids/episode_record"};
  std::map<std::string, std::vector<WireValue>> got;
  dds::internal::PollUntil(
      [&] {
        try {
          got = ByTopic(ReadSession(log));  // the file being written: no summary yet
        } catch (const SessionError&) {
          return false;  // not created yet
        }
        for (const auto& t : latched) {
          if (!got.contains(t)) return false;
        }
        return true;
      },
      dds::In(30s), 20ms);
  EXPECT_EQ(recorder.Stop(dds::In(15s)), 0) << recorder.Log();
  got = ByTopic(ReadSession(log));
  for (const auto& t : latched) ASSERT_EQ(got[t].size(), 1u) << t << "\n" << recorder.Log();
  EXPECT_EQ(std::get<wire::EStop>(got["brids/estop"][0]), (wire::EStop{3, true, "brids-3", 3}));
  EXPECT_EQ(std::get<wire::EpisodeControl>(got["brids/episode"][0]),
            (wire::EpisodeControl{3, wire::EpisodePhase::kEnd, 1003, "brids-3", 3, {}}));
  EXPECT_EQ(std::get<wire::EpisodeStats>(got["brids/episode_stats"][0]).avg_reward, 3.5);
  EXPECT_EQ(std::get<wire::EpisodeRecord>(got["brids/episode_record"][0]).arrival_frame, 30u);
  EXPECT_EQ(std::get<wire::MergedQTable>(got["brids/qtable_merged"][0]).values.front(), -3000.0);
  for (const char* t : {"brids/pose", "brids/frame", "brids/action", "brids/telemetry"}) {
    EXPECT_FALSE(got.contains(t)) << t;
  }
}

// A recorder killed (SIGKILL) while it records leaves a file that opens up to its last whole
// chunk: the summary is missing, every message before the kill's chunk is there, in order.
// Checked with this library and with the official reader (mcap_check.mjs recording --torn).
TEST(RecorderKilled, FileOpensUpToItsLastWholeChunk) {
  const auto dir = lockstep::TestDir("recorder_killed");
  const std::vector<std::string> overrides{"runtime.domain_id=163"};
  const auto cfg = config::LoadConfig(kConfig, overrides);
  dds::Domain domain(163, dds::CycloneXml(cfg.config.runtime().network()));
  dds::Participant participant(domain, "recorder-killed-publisher");
  dds::Writer<wire::Pose> writer(participant, dds::kPoseTopic);
  const auto file = dir / "killed.mcap";
  Process recorder(
      NodeArgv("brids_recorder", kConfig, overrides,
               {"--output", file.string(), "--topics", "brids/pose", "--flush-ms", "20"}),
      dir / "recorder.log", dir);
  ASSERT_TRUE(writer.WaitForReaders(1, dds::In(20s))) << recorder.Log();
  // Rounds of 20 poses of one instance (frame k = the k-th published): each round is in the
  // file within --flush-ms (the wait allows 5 s), although the 1 MiB chunk is far from full;
  // then 20 more, and SIGKILL while they are in the open chunk.
  std::vector<wire::Pose> published;
  const auto publish = [&] {
    for (int i = 0; i < 20; ++i) {
      const auto k = static_cast<double>(published.size());
      wire::Pose p{2,
                   wire::EntityKind::kRobot,
                   10.0 + k,
                   -0.5 * k,
                   0.25,
                   1,
                   static_cast<std::uint32_t>(published.size())};
      writer.Write(p);
      published.push_back(p);
    }
  };
  const auto in_file = [&] {
    try {
      return ReadSession(file).samples.size();  // the file being written: no summary yet
    } catch (const SessionError&) {
      return std::size_t{0};  // not created yet
    }
  };
  for (int round = 0; round < 10; ++round) {
    publish();
    ASSERT_TRUE(
        dds::internal::PollUntil([&] { return in_file() == published.size(); }, dds::In(5s), 5ms))
        << "round " << round << ": " << in_file() << " of " << published.size()
        << " poses in the file\n"
        << recorder.Log();
  }
  const std::size_t flushed = published.size();
  publish();
  ASSERT_EQ(::kill(recorder.pid(), SIGKILL), 0);
  EXPECT_EQ(lockstep::ExitCode(recorder.Wait(dds::In(10s))), 128 + SIGKILL);

  const SessionContents c = ReadSession(file);
  EXPECT_FALSE(c.complete);
  ASSERT_FALSE(c.warnings.empty());
  EXPECT_NE(c.warnings[0].find(file.string() + ": offset "), std::string::npos) << c.warnings[0];
  EXPECT_NE(c.warnings[0].find("read without the summary"), std::string::npos) << c.warnings[0];
  // Every flushed pose, maybe some of the last round (a chunk flushed before the kill), in
  // publication order, each as published.
  ASSERT_GE(c.samples.size(), flushed);
  ASSERT_LE(c.samples.size(), published.size());
  for (std::size_t i = 0; i < c.samples.size(); ++i) {
    ASSERT_EQ(std::get<wire::Pose>(c.samples[i].value), published[i]) << i;
  }
  // The official stream reader agrees (every whole chunk, CRCs valid; a prefix of the poses).
  std::map<std::string, std::vector<WireValue>> published_by_topic;
  for (const auto& p : published) published_by_topic["brids/pose"].push_back(p);
  WriteManifest(dir / "published.json", published_by_topic);
  ASSERT_FALSE(std::string(BRIDS_NODE).empty()) << "node is needed (./brids deps installs it)";
  Process check(
      {BRIDS_NODE, (fs::path(BRIDS_JS_DIR) / "mcap_check.mjs").string(), "recording", file.string(),
       (dir / "published.json").string(), "--torn", std::to_string(c.samples.size())},
      dir / "mcap_check.log", BRIDS_JS_DIR);
  EXPECT_EQ(lockstep::ExitCode(check.Wait(dds::In(120s))), 0) << check.Log();
}

// Bad input: one-line errors naming the place, usage errors exit 2.
TEST(RecorderBadInput, UnknownTopicAndBadLogAreOneLineErrors) {
  const auto dir = lockstep::TestDir("recorder_bad_input");
  {
    Process p(
        NodeArgv("brids_recorder", kConfig, {"runtime.domain_id=81"},
                 {"--output", (dir / "x.mcap").string(), "--topics", "brids/pose,brids/posse"}),
        dir / "topics.log", dir);
    EXPECT_EQ(lockstep::ExitCode(p.Wait(dds::In(20s))), 2);
    EXPECT_NE(p.Log().find("--topics: unknown topic 'brids/posse' (known: brids/pose,"),
              std::string::npos)
        << p.Log();
  }
  std::ofstream(dir / "notalog.log") << "episode,arrival\n";
  for (const std::string program : {"brids_replay", "brids_export"}) {
    std::vector<std::string> argv{(kBin / program).string(), (dir / "notalog.log").string()};
    if (program == "brids_export") argv.push_back((dir / "csv").string());
    Process p(argv, dir / (program + ".log"), dir);
    EXPECT_EQ(lockstep::ExitCode(p.Wait(dds::In(20s))), 2) << program;
    EXPECT_NE(p.Log().find((dir / "notalog.log").string() +
                           ": offset 0: not an MCAP recording (no MCAP magic)"),
              std::string::npos)
        << p.Log();
  }
  // The converter reads only old logs: an MCAP recording (or any other file) is refused.
  Process convert({(kBin / "brids_log_convert").string(), (dir / "notalog.log").string(),
                   (dir / "x.mcap").string()},
                  dir / "convert.log", dir);
  EXPECT_EQ(lockstep::ExitCode(convert.Wait(dds::In(20s))), 2);
  EXPECT_NE(convert.Log().find((dir / "notalog.log").string() +
                               ": offset 0: not a BRIDS log (no BRIDSLOG magic)"),
            std::string::npos)
      << convert.Log();
  EXPECT_FALSE(fs::exists(dir / "x.mcap"));
}

// A recording of wire schema 7 carries the beetle as entity 100; this build takes it as
// entity 0 and replays bytes unchanged, so replaying its poses is refused with the schema named
// (exit 2), and the rest of it still replays. Domain 189.
TEST(ReplayOldSchema, PosesOfSchema7AreRefusedNamingTheSchemaAndTheRestReplays) {
  const auto dir = lockstep::TestDir("replay_old_schema");
  const fs::path file = dir / "schema7.mcap";
  {
    SessionInfo info;
    info.wire_schema_version = 7;
    info.wire_schema_fingerprint = "d1d79ad85810fc36";  // schema_versions.txt's line for 7
    info.config_file = kConfig.string();
    info.node_name = "recorder";
    SessionWriter w(file, info);
    const std::uint32_t pose = w.AddTopic(dds::kPoseTopic);
    const std::uint32_t frame = w.AddTopic(dds::kFrameTopic);
    w.Write(pose, 1000, 1000,
            dds::EncodeCdr(wire::Pose{.entity_id = 100, .kind = wire::EntityKind::kInsect,
                                      .x_mm = 700, .y_mm = 600, .episode = 1, .frame = 1}));
    w.Write(frame, 1001, 1001, dds::EncodeCdr(wire::Frame{.episode = 1, .number = 1}));
    w.Close();
  }
  const auto replay = [&](const std::vector<std::string>& extra, const std::string& log) {
    std::vector<std::string> argv{(kBin / "brids_replay").string(), file.string(), "--config",
                                  kConfig.string(), "--domain", "189", "--fast", "--linger",
                                  "0"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    auto p = std::make_unique<Process>(argv, dir / log, dir);
    const int code = lockstep::ExitCode(p->Wait(dds::In(30s)));
    return std::make_pair(code, p->Log());
  };
  const auto [refused, why] = replay({}, "all.log");
  EXPECT_EQ(refused, 2) << why;
  EXPECT_NE(why.find(file.string() + ": recorded with wire schema 7, where the beetle is entity "
                                     "100 on brids/pose; this build (schema " +
                     std::to_string(wire::kWireSchemaVersion) + ") takes it as entity 0"),
            std::string::npos)
      << why;
  const auto [ok, log] = replay({"--topics", "brids/frame"}, "frames.log");
  EXPECT_EQ(ok, 0) << log;
  EXPECT_NE(log.find("replayed 1 of 1 samples"), std::string::npos) << log;
}

}  // namespace
}  // namespace brids::record
