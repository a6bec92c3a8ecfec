// The coordinator never waits without a deadline for an episode's final frame (issue 15): a
// frame writer that stays alive (its liveliness fine) but publishes nothing more ends the
// episode after runtime.frame_stall_timeout_s, while an engaged e-stop, however long, does not.
// The agents and the coordinator are real processes in REAL_TIME; the frame writer is this
// test (a participant that follows brids/episode and writes poses and frames by a script), so
// it can fall silent at exactly the frame it chooses while staying on the bus. Domain ids
// 186..188 (unused elsewhere; 233..239 are past runtime.domain_id's maximum 232), loopback only.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <set>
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
constexpr std::uint32_t kFrames = 30;  // a whole episode: frames 0..29, then the final frame 30
constexpr double kStallS = 2.0;        // runtime.frame_stall_timeout_s in these runs
constexpr auto kStall = 2s;

std::vector<std::string> Overrides(int domain, int episodes, const fs::path& out) {
  return StandInRunOverrides(
      domain, episodes, out,
      {"runtime.collect_timeout_s=3", "runtime.frame_stall_timeout_s=" + std::to_string(kStallS)});
}

double Seconds(dds::Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// The stand-in frame writer and the test's eyes on the bus: it publishes the poses of robots
// 1..3 and the insect and a frame when told to (Frames), and records every control sample and
// episode record with when it came.
class Bus {
 public:
  explicit Bus(const std::vector<std::string>& overrides)
      : cfg_(config::LoadConfig(kConfig, overrides)),
        domain_(cfg_.config.runtime().domain_id(),
                dds::CycloneXml(cfg_.config.runtime().network())),
        participant_(domain_, "stand-in-frame-writer"),
        poses_(participant_, dds::kPoseTopic),
        frames_(participant_, dds::kFrameTopic),
        sampled_(participant_, dds::kFrameSampledTopic),
        estops_(participant_, dds::kEStopTopic),
        operator_(participant_, dds::kOperatorTopic),
        control_(participant_, dds::kEpisodeTopic, ObserverQos(16)),
        actions_(participant_, dds::kActionTopic, ObserverQos(1000)),
        records_(participant_, dds::kEpisodeRecordTopic, ObserverQos(64)) {}

  // Frames first..last of 'episode' 50 ms apart, each after its poses (the last one final if
  // 'final'); returns when the last was written.
  dds::Clock::time_point Frames(std::uint32_t episode, std::uint32_t first, std::uint32_t last,
                                bool final) {
    for (std::uint32_t k = first; k <= last; ++k) {
      std::vector<wire::Pose> poses;
      for (int entity : {1, 2, 3, wire::kInsectEntityId}) {
        poses.push_back(StandInPose(entity, episode, k));
        poses_.Write(poses.back());
      }
      wire::Frame f;
      f.episode = episode;
      f.number = k;
      f.stamp_ns = dds::StampNowNs();
      dds::CarryPoses(f, poses);  // a frame carries its poses (wire schema 9)
      f.truncated = final && k == last;
      f.mean_insect_goal_distance_mm = 900.0;
      frames_.Write(f);
      sampled_.Write(f);  // 50 ms apart: each is sampled (idl/dds/frame_writer.hpp)
      if (k < last) std::this_thread::sleep_for(50ms);
      Poll();
    }
    return dds::Clock::now();
  }
  // Polls until 'done' holds; false at 'deadline'.
  template <typename F>
  bool Until(F done, dds::Deadline deadline) {
    return dds::internal::PollUntil(
        [&] {
          Poll();
          return done();
        },
        deadline, 5ms);
  }
  bool Started(std::uint32_t episode) const { return started_.count(episode) != 0; }
  bool Aborted(std::uint32_t episode) const { return aborted_.count(episode) != 0; }
  bool Recorded(std::uint32_t episode) const { return records.count(episode) != 0; }
  void EngageEStop() {
    wire::EStop e;
    e.source_id = 77;
    e.engaged = true;
    e.reason = "stall test";
    e.stamp_ns = dds::StampNowNs();
    estops_.Write(e);
  }
  void ClearEStop() {
    wire::OperatorCommand c;
    c.command = wire::OperatorCommandKind::kClearEstop;
    c.source_id = 77;
    c.stamp_ns = dds::StampNowNs();
    operator_.Write(c);
  }

  std::map<std::uint32_t, wire::EpisodeRecord> records;
  std::map<std::uint32_t, dds::Clock::time_point> record_at;

 private:
  void Poll() {
    actions_.Take();  // the agents' first action waits for a reader: this is it
    for (auto& s : control_.Take()) {
      if (!s.info.valid) continue;
      if (s.data.phase == wire::EpisodePhase::kStart) started_.insert(s.data.episode);
      if (s.data.phase == wire::EpisodePhase::kAbort) aborted_.insert(s.data.episode);
    }
    for (auto& s : records_.Take()) {
      if (s.info.valid && records.count(s.data.episode) == 0) {
        records[s.data.episode] = s.data;
        record_at[s.data.episode] = dds::Clock::now();
      }
    }
  }

  config::LoadedConfig cfg_;
  dds::Domain domain_;
  dds::Participant participant_;
  dds::Writer<wire::Pose> poses_;
  dds::Writer<wire::Frame> frames_;
  dds::Writer<wire::Frame> sampled_;
  dds::Writer<wire::EStop> estops_;
  dds::Writer<wire::OperatorCommand> operator_;
  dds::Reader<wire::EpisodeControl> control_;
  dds::Reader<wire::Action> actions_;
  dds::Reader<wire::EpisodeRecord> records_;
  std::set<std::uint32_t> started_;
  std::set<std::uint32_t> aborted_;
};

// One scenario: the bus (the stand-in), the agents (brids_launch --only agent) and the
// coordinator, each a process, in a fresh directory.
struct Scenario {
  Scenario(const std::string& name, int domain, int episodes)
      : dir(TestDir(name)),
        overrides(Overrides(domain, episodes, dir / "out")),
        bus(overrides),
        agents(NodeArgv("brids_launch", kConfig, overrides, {"--only", "agent"}),
               dir / "agents.log", dir),
        coordinator(NodeArgv("brids_coordinator", kConfig, overrides), dir / "coordinator.log",
                    dir) {}
  // Waits for START 'episode' and gives the agents a moment to take it.
  [[nodiscard]] bool Started(std::uint32_t episode) {
    if (!bus.Until([&] { return bus.Started(episode); }, dds::In(60s))) return false;
    std::this_thread::sleep_for(50ms);
    return true;
  }
  // Waits for the record of 'episode'.
  [[nodiscard]] bool Recorded(std::uint32_t episode, dds::Deadline deadline = dds::In(20s)) {
    return bus.Until([&] { return bus.Recorded(episode); }, deadline);
  }
  [[nodiscard]] std::string Logs() const { return coordinator.Log() + agents.Log(); }
  fs::path dir;
  std::vector<std::string> overrides;
  Bus bus;
  Process agents;
  Process coordinator;
};

const std::string kStalledReason =
    "the episode stalled before its final frame (no new frame for 2.0 s, "
    "runtime.frame_stall_timeout_s), so no one is scored";

// Episode 1: frames 0..9, then the writer falls silent and stays on the bus. The coordinator
// ends the episode 2 s (+ at most 1.5 s) after frame 9 with one line naming the topic it reads
// (brids/frame_sampled) and the writer, writes ABORT 1, records it with agents 1..3 absent for the stall, and starts episode
// 2, which runs to its final frame with every agent scored (the agents moved on after the
// ABORT); the run completes and the coordinator exits 0. Before the stall deadline existed it
// waited for episode 1's final frame for ever (this test's deadline failed).
TEST(Stall, AStalledFrameWriterEndsTheEpisodeAtTheDeadlineAndTheRunGoesOn) {
  Scenario run("stall_writer", 186, 2);
  ASSERT_TRUE(run.Started(1)) << run.Logs();
  const auto silent_from = run.bus.Frames(1, 0, 9, false);
  ASSERT_TRUE(run.Recorded(1, silent_from + kStall + 10s))
      << "episode 1 was not ended " << kStallS << " s after its writer fell silent\n"
      << run.Logs();
  const double after = Seconds(run.bus.record_at.at(1) - silent_from);
  std::printf("episode 1 recorded %.2f s after its frame writer fell silent (deadline %.1f s)\n",
              after, kStallS);
  EXPECT_GE(after, kStallS - 0.05);
  EXPECT_LT(after, kStallS + 1.5);
  EXPECT_TRUE(run.bus.Aborted(1));
  const wire::EpisodeRecord& r1 = run.bus.records.at(1);
  EXPECT_TRUE(r1.live_agent_ids.empty());
  EXPECT_EQ(r1.absent_agent_ids, (std::vector<std::int32_t>{1, 2, 3}));
  EXPECT_EQ(r1.absent_reasons, std::vector<std::string>(3, kStalledReason));
  EXPECT_FALSE(r1.arrived);
  EXPECT_EQ(r1.iterations, 9u);

  ASSERT_TRUE(run.Started(2)) << run.Logs();
  run.bus.Frames(2, 0, kFrames, true);
  ASSERT_TRUE(run.Recorded(2)) << run.Logs();
  EXPECT_EQ(run.bus.records.at(2).live_agent_ids, (std::vector<std::int32_t>{1, 2, 3}));
  EXPECT_TRUE(run.bus.records.at(2).absent_agent_ids.empty());
  EXPECT_EQ(ExitCode(run.coordinator.Wait(dds::In(20s))), 0) << run.Logs();
  const std::string log = run.coordinator.Log();
  // One line on the stall (the per-agent "recorded without" lines would only repeat it).
  EXPECT_EQ(Count(log, "stalled: no new frame"), 1u) << log;
  EXPECT_EQ(Count(log, "is recorded without agent"), 0u) << log;
  EXPECT_EQ(Count(log,
                  "Episode 1 stalled: no new frame on brids/frame_sampled for 2.0 s "
                  "(runtime.frame_stall_timeout_s) after frame 9 while its writer (the simulator "
                  "or tracker, publication 0x"),
            1u)
      << log;
}

// The writer falls silent at frame 4 of episode 1 and never writes again: episode 1 is recorded
// stalled, and episode 2, which then gets no frame at all within the deadline, ends the run:
// the coordinator exits 1 with one error line saying the frame source is gone for good.
TEST(Stall, AFrameWriterSilentForGoodEndsTheRunWithExit1) {
  Scenario run("stall_gone", 187, 3);
  ASSERT_TRUE(run.Started(1)) << run.Logs();
  run.bus.Frames(1, 0, 4, false);
  ASSERT_TRUE(run.bus.Until([&] { return run.bus.Started(2); }, dds::In(kStall + 10s)))
      << run.Logs();
  const auto started2 = dds::Clock::now();
  EXPECT_EQ(run.bus.records.at(1).absent_reasons, std::vector<std::string>(3, kStalledReason));
  EXPECT_EQ(ExitCode(run.coordinator.Wait(started2 + kStall + 10s)), 1) << run.Logs();
  const double after = Seconds(dds::Clock::now() - started2);
  std::printf("the coordinator exited %.2f s after episode 2's START\n", after);
  EXPECT_LT(after, kStallS + 1.5);
  EXPECT_FALSE(run.bus.Recorded(2));
  const std::string log = run.coordinator.Log();
  EXPECT_EQ(Count(log,
                  "Episode 2 stalled before its first frame, right after episode 1 stalled: "
                  "brids/frame_sampled's writer (the simulator or tracker, publication 0x"),
            1u)
      << log;
  EXPECT_EQ(Count(log, "so the frame source is gone for good and the coordinator exits."), 1u)
      << log;
}

// Frames 0..9, then an e-stop engaged (brids/estop) and the writer silent for three times the
// stall deadline, as a lockstep simulator holds its frame while the e-stop is latched: the
// episode is not ended. After the operator's CLEAR_ESTOP the writer goes on to the final frame
// and the episode is recorded as usual, every agent scored.
TEST(Stall, AnEStopLongerThanTheDeadlineDoesNotEndTheEpisode) {
  Scenario run("stall_estop", 188, 1);
  ASSERT_TRUE(run.Started(1)) << run.Logs();
  run.bus.Frames(1, 0, 9, false);
  run.bus.EngageEStop();
  ASSERT_TRUE(run.coordinator.WaitForLog("E-STOP from source 77", dds::In(5s))) << run.Logs();
  run.bus.Until([] { return false; }, dds::In(3 * kStall));  // silent and e-stopped for 6 s
  EXPECT_FALSE(run.bus.Recorded(1)) << run.Logs();
  EXPECT_FALSE(run.bus.Aborted(1));
  EXPECT_FALSE(run.coordinator.Wait(dds::In(0s)).has_value()) << run.Logs();
  run.bus.ClearEStop();
  ASSERT_TRUE(run.coordinator.WaitForLog("e-stop cleared by operator", dds::In(5s))) << run.Logs();
  run.bus.Frames(1, 10, kFrames, true);
  ASSERT_TRUE(run.Recorded(1)) << run.Logs();
  const wire::EpisodeRecord& r = run.bus.records.at(1);
  EXPECT_EQ(r.live_agent_ids, (std::vector<std::int32_t>{1, 2, 3}));
  EXPECT_TRUE(r.absent_agent_ids.empty());
  EXPECT_EQ(r.iterations, kFrames);
  EXPECT_EQ(ExitCode(run.coordinator.Wait(dds::In(20s))), 0) << run.Logs();
  EXPECT_EQ(Count(run.coordinator.Log(), "stalled"), 0u) << run.Logs();
}

}  // namespace
}  // namespace brids::lockstep
