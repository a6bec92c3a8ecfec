// The simulator running free (runtime.mode = REAL_TIME) as its own process, driven from this
// process through the typed DDS layer with no coordinator on the bus: an operator command
// starts an episode, frames advance on the simulator's clock, an explicit-target action
// (action_index -1) drives a robot to its target at the wheel-speed limit, robots without an
// action hold still, an operator abort stops the episode. Domain ids 60..64.
#include <gtest/gtest.h>

#include <chrono>

#include "simulator/kinematics/diff_drive.hpp"
#include "tests/integration/lockstep/mode_test_support.hpp"

namespace brids::lockstep {
namespace {

using namespace std::chrono_literals;

Vec2 At(const wire::Pose& p) { return {p.x_mm, p.y_mm}; }

// A free-running simulator process (sim_realtime.pbtxt, no coordinator) and this process on
// its domain with frame, operator and action endpoints.
struct FreeSim {
  FreeSim(const std::string& name, std::vector<std::string> overrides)
      : dir(TestDir(name)),
        obs(kModeConfigs / "sim_realtime.pbtxt", overrides),
        frames(obs.participant, dds::kFrameTopic),
        op(obs.participant, dds::kOperatorTopic),
        actions(obs.participant, dds::kActionTopic),
        sim(NodeArgv("brids_simulator", kModeConfigs / "sim_realtime.pbtxt", overrides),
            dir / "sim.log", dir) {}
  void Operator(wire::OperatorCommandKind kind) { op.Write({.command = kind, .source_id = 77}); }
  std::filesystem::path dir;
  ModeObserver obs;
  dds::Reader<wire::Frame> frames;
  dds::Writer<wire::OperatorCommand> op;
  dds::Writer<wire::Action> actions;
  Process sim;
};

TEST(FreeRun, ExplicitTargetIsReachedOnTheClockAndIdleRobotsHoldStill) {
  FreeSim run("free_run",
              {"runtime.domain_id=60", "episode.iterations=100000", "runtime.episode_timeout_s=0"});
  auto& [dir, obs, frames, op, actions, sim] = run;
  const double period = obs.cfg.config.runtime().frame_period_s();
  const double limit =
      sim::DiffDriveParams::FromConfig(obs.cfg.config.world().robot()).max_speed_mm_s() * period;
  PoseLog poses(obs.participant);
  ASSERT_TRUE(op.WaitForReaders(1, dds::In(30s))) << sim.Log();
  ASSERT_TRUE(actions.WaitForReaders(1, dds::In(30s))) << sim.Log();
  ASSERT_TRUE(poses.reader.WaitForWriters(1, dds::In(30s))) << sim.Log();

  // No coordinator: the operator's START starts episode 1 in the simulator itself.
  run.Operator(wire::OperatorCommandKind::kStartEpisode);
  std::map<std::int32_t, wire::Pose> start;
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        poses.Poll();
        for (auto& [id, p] : poses.latest) {
          if (p.episode == 1 && p.frame == 0) start[id] = p;
        }
        return start.size() == 4;
      },
      dds::In(20s), 2ms))
      << sim.Log();
  ASSERT_TRUE(sim.WaitForLog("started by the simulator", dds::In(5s))) << sim.Log();

  // Robot 1: 200 mm straight away from the insect (clear of the others with this seed).
  const Vec2 from = At(start.at(1));
  const Vec2 target = from + 200.0 * (from - At(start.at(wire::kInsectEntityId))).normalized();
  actions.Write({.agent_id = 1,
                 .episode = 1,
                 .frame = 0,
                 .action_index = -1,
                 .target_x_mm = target.x(),
                 .target_y_mm = target.y()});
  std::vector<std::pair<std::uint32_t, dds::Deadline>> frame_times;
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        for (auto& f : frames.Take()) {
          if (f.info.valid && f.data.episode == 1) {
            frame_times.emplace_back(f.data.number, dds::Clock::now());
          }
        }
        poses.Poll();
        const wire::Pose& p = poses.latest.at(1);
        return p.episode == 1 && (At(p) - target).norm() < 0.5 && frame_times.size() >= 20;
      },
      dds::In(30s), 2ms))
      << sim.Log();
  // Robot 1 moved at most the wheel-speed limit per frame, and it took as many frames.
  const auto& trail = poses.history.at(1);
  for (std::size_t k = 1; k < trail.size(); ++k) {
    if (trail[k].episode != 1 || trail[k - 1].episode != 1) continue;
    const double frames_between = trail[k].frame - trail[k - 1].frame;
    EXPECT_LE((At(trail[k]) - At(trail[k - 1])).norm(), limit * frames_between + 1e-6)
        << "frame " << trail[k].frame;
  }
  const std::uint32_t arrived_at = poses.latest.at(1).frame;
  EXPECT_GE(arrived_at, static_cast<std::uint32_t>(200.0 / limit));
  // Frames came on the clock: increasing numbers, ~period apart (only the lower bound is
  // strict: a loaded machine may be late, never early).
  for (std::size_t k = 1; k < frame_times.size(); ++k) {
    ASSERT_GT(frame_times[k].first, frame_times[k - 1].first);
  }
  const auto span = frame_times.back().second - frame_times.front().second;
  const double frames_spanned = frame_times.back().first - frame_times.front().first;
  EXPECT_GE(std::chrono::duration<double>(span).count(), (frames_spanned - 2) * period);
  // Robots 2 and 3 got no action: every pose they had equals their start pose.
  for (std::int32_t id : {2, 3}) {
    for (const wire::Pose& p : poses.history.at(id)) {
      if (p.episode != 1) continue;
      EXPECT_EQ(At(p), At(start.at(id))) << "robot " << id << " frame " << p.frame;
      EXPECT_EQ(p.theta_rad, start.at(id).theta_rad) << "robot " << id;
    }
  }

  // The operator aborts: frames of episode 1 stop; START begins episode 2, where robot 1 has
  // no action (episode 1's is stale) and holds still.
  run.Operator(wire::OperatorCommandKind::kAbortEpisode);
  ASSERT_TRUE(sim.WaitForLog("episode 1 aborted", dds::In(20s))) << sim.Log();
  frames.Take();
  run.Operator(wire::OperatorCommandKind::kStartEpisode);
  std::uint32_t late_frames_of_1 = 0;
  std::map<std::int32_t, wire::Pose> start2;
  std::uint32_t frames_of_2 = 0;
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        for (auto& f : frames.Take()) {
          if (!f.info.valid) continue;
          late_frames_of_1 += f.data.episode == 1 ? 1 : 0;
          frames_of_2 += f.data.episode == 2 ? 1 : 0;
        }
        poses.Poll();
        for (auto& [id, p] : poses.latest) {
          if (p.episode == 2 && p.frame == 0) start2[id] = p;
        }
        return frames_of_2 >= 10 && start2.size() == 4;
      },
      dds::In(20s), 2ms))
      << sim.Log();
  EXPECT_EQ(late_frames_of_1, 0u);
  EXPECT_EQ(At(poses.latest.at(1)), At(start2.at(1)));
  EXPECT_GE(poses.latest.at(1).frame, 9u);
  EXPECT_EQ(sim.Stop(dds::In(20s)), 0) << sim.Log();
  EXPECT_EQ(Count(sim.Log(), "rejected"), 0u) << sim.Log();
}

// The frame writer truncates an episode after runtime.episode_timeout_s of its clock; the
// next operator START begins the next episode.
TEST(FreeRun, EpisodeTimeoutTruncatesOnTheSimulatorsClock) {
  FreeSim run("free_run_timeout",
              {"runtime.domain_id=61", "episode.iterations=100000", "runtime.episode_timeout_s=1"});
  auto& [dir, obs, frames, op, actions, sim] = run;
  ASSERT_TRUE(op.WaitForReaders(1, dds::In(30s))) << sim.Log();
  ASSERT_TRUE(frames.WaitForWriters(1, dds::In(30s))) << sim.Log();
  run.Operator(wire::OperatorCommandKind::kStartEpisode);
  std::vector<std::pair<wire::Frame, dds::Deadline>> got;
  auto take = [&] {
    for (auto& f : frames.Take()) {
      if (f.info.valid) got.emplace_back(f.data, dds::Clock::now());
    }
  };
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        take();
        return !got.empty() && got.back().first.truncated;
      },
      dds::In(30s), 2ms))
      << sim.Log();
  const wire::Frame& last = got.back().first;
  EXPECT_EQ(last.episode, 1u);
  EXPECT_FALSE(last.terminated);
  EXPECT_LE(last.number, 11u);  // 1 s of 0.1 s frames (fewer if the machine was slow)
  EXPECT_GE(last.number, 2u);
  EXPECT_GE(std::chrono::duration<double>(got.back().second - got.front().second).count(),
            1.0 - 0.1 * (got.front().first.number + 1));
  ASSERT_TRUE(sim.WaitForLog("episode 1 ends at frame", dds::In(5s))) << sim.Log();
  run.Operator(wire::OperatorCommandKind::kStartEpisode);
  const std::size_t before = got.size();
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        take();
        return got.size() > before && got.back().first.episode == 2;
      },
      dds::In(30s), 2ms))
      << sim.Log();
  for (std::size_t k = before; k < got.size(); ++k) {
    EXPECT_EQ(got[k].first.episode, 2u) << "a frame of episode 1 after its final frame";
  }
  EXPECT_EQ(sim.Stop(dds::In(20s)), 0) << sim.Log();
}

}  // namespace
}  // namespace brids::lockstep
