// A robot out of view and a silent agent never hang a run (issue 15 item 3), over real agent
// and coordinator processes (brids_launch) in REAL_TIME. The pose source is this test: a
// stand-in participant that follows brids/episode and publishes poses and frames itself (it
// shares no code with the agents or the coordinator), so it can leave a robot out of view for
// exactly the frames it chooses. Domain ids 118..122.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "idl/config/config_loader.hpp"
#include "idl/dds/cyclone_xml.hpp"
#include "idl/dds/frame_poses.hpp"
#include "idl/dds/topics.hpp"
#include "tests/integration/lockstep/lockstep_support.hpp"

namespace brids::lockstep {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

const fs::path kConfig = fs::path(BRIDS_SOURCE_DIR) / "deploy" / "config" / "sim_realtime.pbtxt";
constexpr std::uint32_t kFrames = 30;     // per episode: frames 0..29, then the final frame 30
constexpr auto kFramePeriod = 50ms;       // 20 Hz
constexpr double kCollectTimeoutS = 3.0;  // runtime.collect_timeout_s in these runs

std::vector<std::string> Overrides(int domain, int episodes, const fs::path& out) {
  return StandInRunOverrides(domain, episodes, out,
                             {"runtime.pose_stale_s=0.5",
                              "runtime.collect_timeout_s=" + std::to_string(kCollectTimeoutS)});
}

// The stand-in tracker: on START n it publishes frames 0..kFrames-1 of episode n (each after
// the poses of the robots 'visible(n, frame)' lets through, and of the insect), then the final
// frame (truncated), written again every 0.5 s until the next START or END.
class StandInPoseSource {
 public:
  using Visible = std::function<bool(std::uint32_t episode, std::uint32_t frame, int robot)>;
  StandInPoseSource(const dds::Participant& p, Visible visible)
      : poses_(p, dds::kPoseTopic),
        frames_(p, dds::kFrameTopic),
        sampled_(p, dds::kFrameSampledTopic),
        control_(p, dds::kEpisodeTopic, ObserverQos(16)),
        actions_(p, dds::kActionTopic, ObserverQos(1000)),
        visible_(std::move(visible)),
        thread_([this] { Loop(); }) {}
  ~StandInPoseSource() {
    stop_ = true;
    thread_.join();
  }
  // When the final frame of 'episode' was first written (nullopt: not yet).
  std::optional<dds::Clock::time_point> FinalAt(std::uint32_t episode) {
    std::lock_guard lock(mutex_);
    const auto it = final_at_.find(episode);
    return it == final_at_.end() ? std::nullopt : std::optional(it->second);
  }

 private:
  // Frame 'number' of 'episode' after the poses of the robots 'visible' lets through and of the
  // insect, carrying them (wire schema 9), as a tracker writes it.
  void Frame(std::uint32_t episode, std::uint32_t number, bool final) {
    std::vector<wire::Pose> poses;
    for (int robot = 1; robot <= 3; ++robot) {
      if (visible_(episode, number, robot)) poses.push_back(StandInPose(robot, episode, number));
    }
    poses.push_back(StandInPose(wire::kInsectEntityId, episode, number));
    for (const auto& p : poses) poses_.Write(p);
    wire::Frame f;
    f.episode = episode;
    f.number = number;
    f.stamp_ns = poses.back().stamp_ns;
    dds::CarryPoses(f, poses);
    f.truncated = final;
    f.mean_insect_goal_distance_mm = 900.0;
    frames_.Write(f);
    sampled_.Write(f);  // kFramePeriod apart: each is sampled (idl/dds/frame_writer.hpp)
  }
  // The newest START (its episode) or END (0 for none), taken.
  std::optional<wire::EpisodeControl> Control() {
    std::optional<wire::EpisodeControl> newest;
    for (auto& s : control_.Take()) {
      if (s.info.valid) newest = s.data;
    }
    return newest;
  }
  void Loop() {
    std::uint32_t episode = 0;
    auto final_again = dds::Clock::now();
    while (!stop_) {
      actions_.Take();  // the agents' first action waits for a reader: this is it
      const auto c = Control();
      if (c && c->phase == wire::EpisodePhase::kEnd) return;
      if (!c || c->phase != wire::EpisodePhase::kStart || c->episode <= episode) {
        if (episode > 0 && dds::Clock::now() >= final_again) {
          Frame(episode, kFrames, true);  // the final frame again
          final_again = dds::Clock::now() + 500ms;
        }
        std::this_thread::sleep_for(10ms);
        continue;
      }
      episode = c->episode;
      std::this_thread::sleep_for(50ms);  // the agents take the START
      for (std::uint32_t k = 0; k < kFrames && !stop_; ++k) {
        Frame(episode, k, false);
        std::this_thread::sleep_for(kFramePeriod);
      }
      Frame(episode, kFrames, true);
      final_again = dds::Clock::now() + 500ms;
      std::lock_guard lock(mutex_);
      final_at_[episode] = dds::Clock::now();
    }
  }

  dds::Writer<wire::Pose> poses_;
  dds::Writer<wire::Frame> frames_;
  dds::Writer<wire::Frame> sampled_;
  dds::Reader<wire::EpisodeControl> control_;
  dds::Reader<wire::Action> actions_;
  Visible visible_;
  std::mutex mutex_;
  std::map<std::uint32_t, dds::Clock::time_point> final_at_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

struct Bus {
  explicit Bus(const std::vector<std::string>& overrides)
      : cfg(config::LoadConfig(kConfig, overrides)),
        domain(cfg.config.runtime().domain_id(), dds::CycloneXml(cfg.config.runtime().network())),
        participant(domain, "lost-robot-test"),
        records(participant, dds::kEpisodeRecordTopic, ObserverQos(64)),
        stats(participant, dds::kEpisodeStatsTopic, ObserverQos(64)) {}
  // Polls records and statistics until 'episodes' records are in; false at 'deadline'.
  bool WaitForRecords(std::size_t episodes, dds::Deadline deadline) {
    return dds::internal::PollUntil(
        [&] {
          for (auto& s : records.Take()) {
            if (s.info.valid && got_record.count(s.data.episode) == 0) {
              got_record[s.data.episode] = s.data;
              record_at[s.data.episode] = dds::Clock::now();
            }
          }
          for (auto& s : stats.Take()) {
            if (s.info.valid && s.data.episode > 0)
              got_stats[{s.data.episode, s.data.agent_id}] = s.data;
          }
          return got_record.size() >= episodes;
        },
        deadline, 5ms);
  }
  config::LoadedConfig cfg;
  dds::Domain domain;
  dds::Participant participant;
  dds::Reader<wire::EpisodeRecord> records;
  dds::Reader<wire::EpisodeStats> stats;
  std::map<std::uint32_t, wire::EpisodeRecord> got_record;
  std::map<std::uint32_t, dds::Clock::time_point> record_at;
  std::map<std::pair<std::uint32_t, std::int32_t>, wire::EpisodeStats> got_stats;
};

double Seconds(dds::Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// The data rows of episodes.csv (no comments, no header).
std::vector<std::string> CsvRows(const fs::path& csv) {
  std::istringstream in(ReadFile(csv));
  std::vector<std::string> rows;
  bool header = true;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    if (!std::exchange(header, false)) rows.push_back(line);
  }
  return rows;
}

// Robot 3 is in view for frames 0..4 of episode 1 and then lost for its rest, never seen in
// episode 2, and in view throughout episode 3. Every episode ends (the final frame comes);
// agent 3 says once per episode that it has no fresh pose of robot 3, publishes episode 1's
// statistics with the unobserved frames and a remark (scored), is recorded absent from
// episode 2 with the reason "no observation" (nothing to score), keeps its own table after
// it, and takes part in episode 3. Each record comes well within the collection deadline of
// its final frame; the coordinator and the launcher exit 0 with episodes.csv complete.
TEST(LostRobot, AnAgentWithoutObservationsStillEndsItsEpisodesAndTheRunGoesOn) {
  const auto dir = TestDir("lost_robot");
  const auto overrides = Overrides(118, 3, dir / "out");
  Bus bus(overrides);
  StandInPoseSource source(bus.participant,
                           [](std::uint32_t episode, std::uint32_t frame, int robot) {
                             return robot != 3 || (episode == 1 && frame < 5) || episode == 3;
                           });
  Process nodes(NodeArgv("brids_launch", kConfig, overrides, {"--only", "agent,coordinator"}),
                dir / "nodes.log", dir);
  ASSERT_TRUE(bus.WaitForRecords(3, dds::In(60s))) << nodes.Log();
  EXPECT_EQ(ExitCode(nodes.Wait(dds::In(20s))), 0) << nodes.Log();
  const std::string log = nodes.Log();

  for (std::uint32_t e = 1; e <= 3; ++e) {
    const auto final_at = source.FinalAt(e);
    ASSERT_TRUE(final_at.has_value()) << e;
    const double s = Seconds(bus.record_at.at(e) - *final_at);
    std::printf("episode %u recorded %.2f s after its final frame\n", e, s);
    EXPECT_LT(s, kCollectTimeoutS) << "episode " << e << " waited for the deadline\n" << log;
  }
  // Episode 1: agent 3 lost from frame 5 (stale after 0.5 s, 10 frames): marked, and scored.
  const wire::EpisodeStats& lost = bus.got_stats.at({1, 3});
  std::printf("episode 1: agent 3 unobserved on %u of %u frames: %s\n", lost.unobserved_frames,
              kFrames, lost.remark.c_str());
  EXPECT_GE(lost.unobserved_frames, 8u);
  EXPECT_LE(lost.unobserved_frames, kFrames - 5);
  EXPECT_NE(lost.remark.find("no fresh pose of robot 3 on"), std::string::npos) << lost.remark;
  EXPECT_EQ(bus.got_record.at(1).live_agent_ids, (std::vector<std::int32_t>{1, 2, 3}));
  EXPECT_TRUE(bus.got_record.at(1).absent_agent_ids.empty());
  // Episode 2: never observed: statistics and table all the same, recorded absent with why.
  const wire::EpisodeStats& never = bus.got_stats.at({2, 3});
  EXPECT_EQ(never.iterations, 0u);
  EXPECT_GE(never.unobserved_frames, kFrames - 1);  // every frame it was in the episode for
  const wire::EpisodeRecord& r2 = bus.got_record.at(2);
  EXPECT_EQ(r2.live_agent_ids, (std::vector<std::int32_t>{1, 2}));
  ASSERT_EQ(r2.absent_agent_ids, std::vector<std::int32_t>{3});
  ASSERT_EQ(r2.absent_reasons.size(), 1u);
  EXPECT_TRUE(r2.absent_reasons[0].starts_with("no observation: no fresh pose of robot 3 on"))
      << r2.absent_reasons[0];
  // Episode 3: back, with every frame observed.
  EXPECT_EQ(bus.got_record.at(3).live_agent_ids, (std::vector<std::int32_t>{1, 2, 3}));
  EXPECT_EQ(bus.got_stats.at({3, 3}).unobserved_frames, 0u);
  for (std::int32_t id : {1, 2}) {
    for (std::uint32_t e = 1; e <= 3; ++e) {
      // (at most frame 0, should it overtake its poses)
      EXPECT_LE(bus.got_stats.at({e, id}).unobserved_frames, 1u) << "agent " << id << " ep " << e;
    }
  }
  // Said once per outage (episodes 1 and 2), by agent 3 only.
  EXPECT_EQ(Count(log, "no new pose of robot 3 for"), 2u) << log;
  EXPECT_EQ(Count(log, "since the episode began"), 1u) << log;
  EXPECT_EQ(Count(log, "Episode 2 was recorded without agent 3"), 1u) << log;
  EXPECT_EQ(Count(log, "Episode 2 is recorded without agent 3: no observation"), 1u) << log;
  // episodes.csv: 8 rows (agent 3 absent from episode 2), episode 2's naming the reason.
  const auto rows = CsvRows(dir / "out" / "episodes.csv");
  ASSERT_EQ(rows.size(), 8u) << ReadFile(dir / "out" / "episodes.csv");
  for (const auto& row : rows) {
    EXPECT_EQ(row.find("\"3 (no observation: ") != std::string::npos, row.starts_with("2,")) << row;
  }
}

// Agent 3 is a stand-in process that announces itself (statistics of episode 0, its writer
// alive all along) and never sends anything more: after each final frame the coordinator waits
// runtime.collect_timeout_s for it, records it absent with the reason, and goes on; the run
// completes and exits 0.
TEST(LostRobot, ASilentAgentIsRecordedAbsentAfterTheCollectionDeadline) {
  const auto dir = TestDir("silent_agent");
  const auto overrides = Overrides(119, 2, dir / "out");
  Bus bus(overrides);
  dds::Participant stand_in(bus.domain, "silent-agent-3");  // its own process, to the bus
  dds::QosOptions agent3;
  agent3.user_data = dds::AgentLabel(3);  // labelled as the agent node labels its writers
  dds::Writer<wire::EpisodeStats> silent(stand_in, dds::kEpisodeStatsTopic, agent3);
  wire::EpisodeStats hello;
  hello.agent_id = 3;
  silent.Write(hello);
  StandInPoseSource source(bus.participant, [](auto, auto, int) { return true; });
  Process nodes(
      NodeArgv("brids_launch", kConfig, overrides, {"--only", "agent:1,agent:2,coordinator"}),
      dir / "nodes.log", dir);
  ASSERT_TRUE(bus.WaitForRecords(2, dds::In(60s))) << nodes.Log();
  EXPECT_EQ(ExitCode(nodes.Wait(dds::In(20s))), 0) << nodes.Log();
  const std::string log = nodes.Log();
  for (std::uint32_t e = 1; e <= 2; ++e) {
    const double s = Seconds(bus.record_at.at(e) - *source.FinalAt(e));
    std::printf("episode %u recorded %.2f s after its final frame\n", e, s);
    EXPECT_GE(s, kCollectTimeoutS - 0.1) << e;  // (the final frame's trip: well under 0.1 s)
    EXPECT_LT(s, kCollectTimeoutS + 1.5) << e;
    const wire::EpisodeRecord& r = bus.got_record.at(e);
    EXPECT_EQ(r.live_agent_ids, (std::vector<std::int32_t>{1, 2})) << e;
    ASSERT_EQ(r.absent_agent_ids, std::vector<std::int32_t>{3}) << e;
    ASSERT_EQ(r.absent_reasons.size(), 1u);
    EXPECT_EQ(r.absent_reasons[0],
              "no statistics and Q-table within 3.0 s of the final frame "
              "(runtime.collect_timeout_s)");
  }
  EXPECT_EQ(Count(log, "waited runtime.collect_timeout_s (3.0 s) after its final frame"), 2u)
      << log;
  EXPECT_EQ(CsvRows(dir / "out" / "episodes.csv").size(), 4u);
}

}  // namespace
}  // namespace brids::lockstep
