// The formation demo and teleop on the free-running simulator (runtime.mode REAL_TIME), as
// real processes on loopback, observed from this process as a DDS participant. Domain ids
// 20..24.
//
//  - Formation: brids_simulator + brids_formation (10 robots, deploy/config/formation_sim.pbtxt,
//    one cycle). From brids/pose alone, this test checks that every letter G, I, S, T is formed
//    in turn (each point of the letter has its own robot within the tolerance at some frame)
//    and that no two robots are ever closer than the clearance in any observed frame.
//  - Formation through the bridge (deploy/config/formation_emulated.pbtxt): 10 emulated
//    e-pucks driven by brids_bridge over real ptys form every letter, with the clearance
//    kept in every frame and between frames (the emulators' true poses).
//  - Teleop: brids_teleop on a real pseudo-terminal (openpty; this test types the keys into
//    the master side) with the simulator and three learners running. Robot 2, selected, moves
//    the way the arrow says while its learner keeps publishing (ownership: the learner's
//    samples stop reaching readers), the odor pump flag appears on brids/action, the e-stop on
//    brids/estop, bad keys and an unknown robot are named on the screen, and after q (and
//    after SIGTERM) the terminal's settings are back as they were.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <utmp.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <regex>
#include <thread>

#include "agents/formation/letters.hpp"
#include "agents/teleop/terminal.hpp"
#include "idl/core/random_stream.hpp"
#include "tests/integration/lockstep/mode_test_support.hpp"

namespace brids::lockstep {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

Vec2 At(const wire::Pose& p) { return {p.x_mm, p.y_mm}; }

dds::QosOptions Deep() {
  dds::QosOptions o;
  o.history_depth = 5000;
  return o;
}

// ------------------------------------------------------------------ formation

// True when every point has a robot of its own within 'tolerance'.
bool Formed(const std::vector<Vec2>& robots, const std::vector<Vec2>& points, double tolerance) {
  std::vector<bool> used(robots.size(), false);
  for (const Vec2& p : points) {
    bool found = false;
    for (std::size_t i = 0; i < robots.size() && !found; ++i) {
      if (!used[i] && (robots[i] - p).norm() <= tolerance) used[i] = found = true;
    }
    if (!found) return false;
  }
  return true;
}

constexpr double kTolerance = 10;   // brids_formation's default --tolerance-mm
constexpr double kClearance = 100;  // its default --clearance-mm

// What the formation tests see on brids/pose: every frame with all robots' poses (in the order
// frames complete), the letters formed in turn (each point of the next letter has its own
// robot within the tolerance), the closest two robots over all frames.
struct FormationWatch {
  FormationWatch(const ModeObserver& obs, std::vector<formation::Letter> order)
      : poses(obs.participant, dds::kPoseTopic, Deep()),
        n(obs.cfg.config.episode().agents()),
        letters(std::move(order)) {
    const config::World& world = obs.cfg.config.world();
    box = formation::BoxInArena(world.arena().width_mm(), world.arena().height_mm(), 2.0 / 3.0,
                                2 * world.robot().body_radius_mm());
  }
  void Poll() {
    for (auto& s : poses.Take()) {
      if (!s.info.valid || s.data.kind != wire::EntityKind::kRobot) continue;
      auto& f = open[{s.data.episode, s.data.frame}];
      f[s.data.entity_id] = At(s.data);
      if (f.size() < n) continue;
      std::vector<Vec2> robots;
      for (auto& [id, p] : f) robots.push_back(p);
      const double gap = formation::MinPairwiseDistance(robots);
      if (!start_gap) start_gap = gap;
      if (gap < min_distance) {
        min_distance = gap;
        min_frame = s.data.frame;
      }
      ++frames;
      if (next_letter < letters.size() &&
          Formed(robots, formation::LetterPoints(letters[next_letter], n, box), kTolerance)) {
        formed_at.push_back(s.data.frame);
        ++next_letter;
      }
      open.erase({s.data.episode, s.data.frame});
    }
  }
  // Polls until 'process' exits or 'deadline'; its wait status (none at the deadline).
  std::optional<int> UntilExit(Process& process, dds::Deadline deadline) {
    std::optional<int> status;
    while (!status && dds::Clock::now() < deadline) {
      poses.WaitForData(dds::In(100ms));
      Poll();
      status = process.Wait(dds::In(0s));
    }
    Poll();
    return status;
  }
  void Print(const char* what) const {
    std::printf("%s: %zu frames observed, letters formed at frames", what, frames);
    for (auto f : formed_at) std::printf(" %u", f);
    std::printf(", closest two robots %.1f mm (clearance %.0f)\n", min_distance, kClearance);
  }

  dds::Reader<wire::Pose> poses;
  std::size_t n;
  std::vector<formation::Letter> letters;
  formation::LetterBox box;
  // Frames not yet complete: (episode, frame) -> robot id -> position.
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::map<std::int32_t, Vec2>> open;
  std::size_t next_letter = 0;
  std::vector<std::uint32_t> formed_at;
  std::size_t frames = 0;
  double min_distance = std::numeric_limits<double>::infinity();
  std::uint32_t min_frame = 0;
  std::optional<double> start_gap;
};

TEST(FormationDemo, TenRobotsFormGistKeepingTheClearance) {
  const auto dir = TestDir("formation_demo");
  const auto config = kModeConfigs / "formation_sim.pbtxt";
  const std::vector<std::string> overrides{"runtime.domain_id=20"};
  ModeObserver obs(config, overrides);
  ASSERT_EQ(obs.cfg.config.episode().agents(), 10u);
  const std::vector<formation::Letter> letters{formation::Letter::kG, formation::Letter::kI,
                                               formation::Letter::kS, formation::Letter::kT};
  FormationWatch watch(obs, letters);
  Process sim(NodeArgv("brids_simulator", config, overrides), dir / "sim.log", dir);
  auto argv = NodeArgv("brids_formation", config, overrides);
  argv.insert(argv.end(), {"--cycles", "1"});
  Process form(argv, dir / "formation.log", dir);

  const std::optional<int> status = watch.UntilExit(form, dds::In(170s));
  ASSERT_TRUE(status) << "the formation did not finish in time\n" << form.Log();
  EXPECT_EQ(ExitCode(status), 0) << form.Log();
  ASSERT_TRUE(watch.start_gap);
  // A precondition of the shipped seed, not of the controller.
  ASSERT_GE(*watch.start_gap, kClearance) << "the start layout already breaks the clearance";
  EXPECT_EQ(watch.next_letter, letters.size()) << "letters formed: " << watch.next_letter << "\n"
                                               << form.Log();
  EXPECT_GE(watch.min_distance, kClearance) << "at frame " << watch.min_frame;
  EXPECT_GT(watch.frames, 100u);
  const std::string log = form.Log();
  EXPECT_EQ(Count(log, "formed in"), 4u) << log;
  EXPECT_EQ(Count(log, "timed out"), 0u) << log;
  watch.Print("formation");
  EXPECT_EQ(sim.Stop(dds::In(20s)), 0) << sim.Log();
  EXPECT_EQ(Count(sim.Log(), "rejected"), 0u) << sim.Log();
}

// The same demo through the bridge (deploy/config/formation_emulated.pbtxt): brids_launch runs
// 10 brids_epuck_emulator processes on real ptys, brids_bridge driving them byte for byte and
// the world-only simulator publishing the emulators' poses; brids_formation forms G, I, S, T
// once. Checked from brids/pose: every letter formed in turn (every robot within the tolerance
// of a point of its own) and no two robots ever closer than the clearance in any frame; and from
// the emulators' own true poses (brids/robot_truth, every 20 ms, between the frames): no two
// robots closer than the clearance at any sampled time either, and every robot driven.
// Domain 24.
TEST(FormationDemo, TenEmulatedRobotsFormGistThroughTheBridge) {
  const auto dir = TestDir("formation_bridge");
  const auto config = kModeConfigs / "formation_emulated.pbtxt";
  const std::vector<std::string> overrides{"runtime.domain_id=24", RobotsIn(config, dir)};
  ModeObserver obs(config, overrides);
  const std::size_t n = obs.cfg.config.episode().agents();
  ASSERT_EQ(n, 10u);
  FormationWatch watch(obs, {formation::Letter::kG, formation::Letter::kI, formation::Letter::kS,
                             formation::Letter::kT});
  dds::Reader<wire::Pose> truth(obs.participant, dds::kRobotTruthTopic, Deep());
  std::map<std::int32_t, Vec2> latest, first;
  double truth_min = std::numeric_limits<double>::infinity();
  std::size_t truth_samples = 0;
  const auto take_truth = [&] {
    for (auto& s : truth.Take()) {
      if (!s.info.valid) continue;
      latest[s.data.entity_id] = At(s.data);
      first.emplace(s.data.entity_id, At(s.data));
      if (latest.size() < n) continue;
      std::vector<Vec2> robots;
      for (auto& [id, p] : latest) robots.push_back(p);
      truth_min = std::min(truth_min, formation::MinPairwiseDistance(robots));
      ++truth_samples;
    }
  };
  Process nodes(
      NodeArgv("brids_launch", config, overrides, {"--only", "epuck_emulator,simulator,bridge"}),
      dir / "nodes.log", dir);
  auto argv = NodeArgv("brids_formation", config, overrides);
  argv.insert(argv.end(), {"--letters", "GIST", "--cycles", "1"});
  Process form(argv, dir / "formation.log", dir);

  std::optional<int> status;
  const auto deadline = dds::In(170s);
  while (!status && dds::Clock::now() < deadline) {
    status = watch.UntilExit(form, dds::In(100ms));
    take_truth();
  }
  take_truth();
  ASSERT_TRUE(status) << "the formation did not finish in time\n" << form.Log() << nodes.Log();
  EXPECT_EQ(ExitCode(status), 0) << form.Log();
  ASSERT_TRUE(watch.start_gap) << nodes.Log();
  ASSERT_GE(*watch.start_gap, kClearance) << "the start layout already breaks the clearance";
  EXPECT_EQ(watch.next_letter, watch.letters.size())
      << "letters formed: " << watch.next_letter << "\n"
      << form.Log();
  EXPECT_GE(watch.min_distance, kClearance) << "at frame " << watch.min_frame;
  EXPECT_GT(watch.frames, 20u);
  EXPECT_GT(truth_samples, 10 * watch.frames) << "too few emulator poses sampled";
  EXPECT_GE(truth_min, kClearance) << "between frames, by the emulators' true poses";
  const std::string log = form.Log();
  EXPECT_EQ(Count(log, "formed in"), 4u) << log;
  EXPECT_EQ(Count(log, "timed out"), 0u) << log;
  // Through the bridge: every robot drove (its emulator's true pose moved, the bridge says so).
  const std::string nodes_log = nodes.Log();
  for (std::int32_t id = 1; id <= static_cast<std::int32_t>(n); ++id) {
    ASSERT_EQ(latest.count(id), 1u) << "robot " << id;
    EXPECT_GT((latest.at(id) - first.at(id)).norm(), 10.0) << "robot " << id;
    EXPECT_NE(nodes_log.find("robot " + std::to_string(id) + ": driving"), std::string::npos)
        << nodes_log;
  }
  watch.Print("formation through the bridge");
  const std::regex formed("letter (.) \\(cycle 1\\) formed in ([0-9.]+) s");
  for (auto it = std::sregex_iterator(log.begin(), log.end(), formed); it != std::sregex_iterator();
       ++it) {
    std::printf("formation through the bridge: letter %s formed in %s s\n", (*it)[1].str().c_str(),
                (*it)[2].str().c_str());
  }
  std::printf("formation through the bridge: %zu emulator pose samples, closest two %.1f mm\n",
              truth_samples, truth_min);
  EXPECT_EQ(Count(nodes_log, "rejected"), 0u) << nodes_log;
  EXPECT_EQ(nodes.Stop(dds::In(30s)), 128 + SIGTERM) << nodes_log;
}

// ------------------------------------------------------------------ teleop on a pty

// brids_teleop with a pseudo-terminal as its controlling terminal; this side holds the
// master (keys in, screen out) and an open slave (to read the terminal's settings).
class PtyProcess {
 public:
  explicit PtyProcess(const std::vector<std::string>& argv) {
    winsize size{};
    size.ws_row = 30;
    size.ws_col = 120;
    if (openpty(&master_, &slave_, nullptr, nullptr, &size) != 0) {
      throw std::runtime_error("openpty failed");
    }
    tcgetattr(slave_, &before_);
    std::vector<std::string> args = argv;
    std::vector<char*> c_args;
    for (auto& a : args) c_args.push_back(a.data());
    c_args.push_back(nullptr);
    pid_ = fork();
    if (pid_ == 0) {
      close(master_);
      login_tty(slave_);  // new session, controlling terminal, stdin/stdout/stderr
      execv(c_args[0], c_args.data());
      _exit(127);
    }
    reader_ = std::thread([this] { Drain(); });
  }
  ~PtyProcess() {
    if (!status_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    stop_ = true;
    reader_.join();
    close(master_);
    close(slave_);
  }
  PtyProcess(const PtyProcess&) = delete;
  PtyProcess& operator=(const PtyProcess&) = delete;

  void Type(const std::string& keys) const {
    ASSERT_EQ(write(master_, keys.data(), keys.size()), static_cast<ssize_t>(keys.size()));
  }
  [[nodiscard]] std::string Screen() const {
    std::lock_guard lock(mutex_);
    return screen_;
  }
  bool WaitForScreen(const std::string& text, dds::Deadline deadline) const {
    return dds::internal::PollUntil([&] { return Screen().find(text) != std::string::npos; },
                                    deadline, 10ms);
  }
  [[nodiscard]] termios Settings() const {
    termios t{};
    tcgetattr(slave_, &t);
    return t;
  }
  [[nodiscard]] const termios& before() const { return before_; }
  std::optional<int> Wait(dds::Deadline deadline) {
    dds::internal::PollUntil(
        [&] {
          int s = 0;
          if (waitpid(pid_, &s, WNOHANG) == pid_) status_ = s;
          return status_.has_value();
        },
        deadline, 5ms);
    return status_;
  }
  [[nodiscard]] pid_t pid() const { return pid_; }

 private:
  void Drain() {
    while (!stop_) {
      pollfd p{master_, POLLIN, 0};
      if (poll(&p, 1, 20) <= 0) continue;
      char buf[4096];
      const ssize_t k = read(master_, buf, sizeof buf);
      if (k <= 0) continue;  // EIO while no slave is open elsewhere: keep polling
      std::lock_guard lock(mutex_);
      screen_.append(buf, static_cast<std::size_t>(k));
    }
  }

  int master_ = -1;
  int slave_ = -1;
  termios before_{};
  pid_t pid_ = -1;
  std::optional<int> status_;
  std::thread reader_;
  std::atomic<bool> stop_{false};
  mutable std::mutex mutex_;
  std::string screen_;
};

void ExpectRestored(const PtyProcess& tty) {
  const termios after = tty.Settings();
  EXPECT_FALSE(teleop::IsRaw(after));
  EXPECT_EQ(after.c_lflag, tty.before().c_lflag);
  EXPECT_EQ(after.c_iflag, tty.before().c_iflag);
  EXPECT_EQ(after.c_oflag, tty.before().c_oflag);
}

TEST(Teleop, KeysOnAPtyDriveARobotOverItsLearnerAndTheTerminalIsRestored) {
  const auto dir = TestDir("teleop_pty");
  const auto config = kModeConfigs / "sim_realtime.pbtxt";
  const std::vector<std::string> overrides{"runtime.domain_id=21", "episode.iterations=100000",
                                           "runtime.episode_timeout_s=0",
                                           "episode.end_on_arrival=false"};
  ModeObserver obs(config, overrides);
  PoseLog poses(obs.participant);
  dds::Reader<wire::Action> actions(obs.participant, dds::kActionTopic, Deep());
  dds::Reader<wire::EStop> estops(obs.participant, dds::kEStopTopic);
  Process sim(NodeArgv("brids_simulator", config, overrides), dir / "sim.log", dir);
  Process coordinator(NodeArgv("brids_coordinator", config, overrides), dir / "coordinator.log",
                      dir);
  std::vector<std::unique_ptr<Process>> agents;
  for (int id = 1; id <= 3; ++id) {
    auto argv = NodeArgv("brids_agent", config, overrides);
    argv.insert(argv.end(), {"--agent-id", std::to_string(id)});
    agents.push_back(
        std::make_unique<Process>(argv, dir / ("agent" + std::to_string(id) + ".log"), dir));
  }
  const auto logs = [&] {
    std::string all = sim.Log() + coordinator.Log();
    for (auto& a : agents) all += a->Log();
    return all;
  };

  PtyProcess tty(NodeArgv("brids_teleop", config, overrides));
  ASSERT_TRUE(
      dds::internal::PollUntil([&] { return teleop::IsRaw(tty.Settings()); }, dds::In(30s), 10ms))
      << tty.Screen();
  ASSERT_TRUE(tty.WaitForScreen("teleop ready", dds::In(30s))) << tty.Screen();

  // The operator starts the episode (s: START_EPISODE on brids/operator; the coordinator
  // starts it on brids/episode), then the learners drive: agent 2's compass actions arrive.
  ASSERT_TRUE(coordinator.WaitForLog("waiting for the operator", dds::In(60s))) << logs();
  // The console shows who reads its commands: the coordinator and the simulator.
  ASSERT_TRUE(tty.WaitForScreen("operator readers 2", dds::In(30s))) << tty.Screen();
  tty.Type("s");
  ASSERT_TRUE(tty.WaitForScreen("start of an episode requested", dds::In(10s))) << tty.Screen();
  ASSERT_TRUE(coordinator.WaitForLog("started by operator 200", dds::In(20s))) << logs();
  ASSERT_TRUE(actions.WaitFor(
      [](const wire::Action& a) { return a.agent_id == 2 && a.action_index >= 0; }, dds::In(40s)))
      << logs();

  // Bad input is named on the screen, never ignored.
  tty.Type("7");
  ASSERT_TRUE(tty.WaitForScreen("robot 7 is not in this deployment (robots 1..3)", dds::In(10s)))
      << tty.Screen();
  tty.Type("x");
  ASSERT_TRUE(tty.WaitForScreen("unknown key 'x'", dds::In(10s))) << tty.Screen();

  // Select robot 2 (it holds), full speed, then up three times.
  tty.Type("2");
  ASSERT_TRUE(tty.WaitForScreen("robot 2 selected", dds::In(10s))) << tty.Screen();
  tty.Type("+++++");
  ASSERT_TRUE(tty.WaitForScreen("speed 10/10", dds::In(10s))) << tty.Screen();
  // The first teleop sample of agent 2 marks the takeover; from then on only teleop's
  // samples (action_index -1) reach a reader, although the learner keeps publishing.
  bool taken_over = false;
  std::size_t learner_after = 0;
  std::size_t teleop_samples = 0;
  bool pump = false;
  const auto watch_actions = [&] {
    for (auto& s : actions.Take()) {
      if (!s.info.valid || s.data.agent_id != 2) continue;
      if (s.data.action_index == -1) {
        taken_over = true;
        ++teleop_samples;
        pump |= s.data.actuators.odor_pump_1;
      } else if (taken_over) {
        ++learner_after;
      }
    }
  };
  const auto actions_until = [&](const bool& flag) {
    return dds::internal::PollUntil(
        [&] {
          watch_actions();
          return flag;
        },
        dds::In(10s), 5ms);
  };
  ASSERT_TRUE(actions_until(taken_over)) << tty.Screen();
  poses.Poll();
  const Vec2 from = At(poses.latest.at(2));
  const std::size_t trail_from = poses.history.at(2).size();
  tty.Type("\x1b[A\x1b[A\x1b[A");
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        poses.Poll();
        watch_actions();
        return At(poses.latest.at(2)).y() - from.y() >= 150;
      },
      dds::In(30s), 5ms))
      << "robot 2 from (" << from.x() << ", " << from.y() << ") is at (" << poses.latest.at(2).x_mm
      << ", " << poses.latest.at(2).y_mm << ")\n"
      << tty.Screen();
  // Straight up: no sideways wandering (a learner's compass moves would show here).
  const auto& trail = poses.history.at(2);
  for (std::size_t k = trail_from; k < trail.size(); ++k) {
    EXPECT_NEAR(trail[k].x_mm, from.x(), 5) << "frame " << trail[k].frame;
    if (k > trail_from) {
      EXPECT_GE(trail[k].y_mm, trail[k - 1].y_mm - 1e-6) << "frame " << trail[k].frame;
    }
  }
  EXPECT_EQ(learner_after, 0u);
  EXPECT_GT(teleop_samples, 5u);

  // The odor pump: the flag appears in robot 2's actions.
  tty.Type("o");
  ASSERT_TRUE(actions_until(pump)) << tty.Screen();
  ASSERT_TRUE(tty.WaitForScreen("odor pump 1 ON", dds::In(10s))) << tty.Screen();

  // The e-stop: on brids/estop, from this console's source id (200).
  tty.Type("e");
  ASSERT_TRUE(estops.WaitFor([](const wire::EStop& e) { return e.source_id == 200 && e.engaged; },
                             dds::In(10s)))
      << tty.Screen();
  ASSERT_TRUE(tty.WaitForScreen("E-STOP engaged", dds::In(10s))) << tty.Screen();
  // The simulator holds every robot while the e-stop is latched: the learners' robots 1 and 3
  // too, whose actions keep coming. Watched for 'frames' more frames from the first after its
  // log line: no learner's robot moves.
  ASSERT_TRUE(sim.WaitForLog("E-STOP from source 200", dds::In(10s))) << sim.Log();
  const auto learners_held = [&](std::uint32_t frames) {
    poses.Poll();
    const std::uint32_t first = poses.latest.at(1).frame + 1;
    std::map<std::int32_t, wire::Pose> held;
    double moved = 0;
    const bool watched = dds::internal::PollUntil(
        [&] {
          poses.Poll();
          for (std::int32_t id : {1, 3}) {
            const wire::Pose& p = poses.latest.at(id);
            if (p.frame < first) continue;
            const auto [it, added] = held.emplace(id, p);
            moved = std::max(moved, std::hypot(p.x_mm - it->second.x_mm, p.y_mm - it->second.y_mm));
          }
          return poses.latest.at(1).frame >= first + frames &&
                 poses.latest.at(3).frame >= first + frames;
        },
        dds::In(20s), 2ms);
    return watched && held.size() == 2 && moved == 0.0;
  };
  EXPECT_TRUE(learners_held(15)) << sim.Log();
  // A release on brids/estop does not clear it; only the operator's CLEAR_ESTOP does.
  dds::Writer<wire::EStop> other_console(obs.participant, dds::kEStopTopic);
  // (Written until the simulator has it: a sample written before its reader matched this new
  // writer would be lost.)
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        other_console.Write({.source_id = 201, .engaged = false, .reason = "released elsewhere"});
        return sim.Log().find("estop release from source 201 ignored") != std::string::npos;
      },
      dds::In(10s), 200ms))
      << sim.Log();
  EXPECT_TRUE(learners_held(10)) << sim.Log();
  tty.Type("c");
  ASSERT_TRUE(sim.WaitForLog("e-stop cleared by operator (source 200)", dds::In(10s))) << sim.Log();
  poses.Poll();
  const wire::Pose before1 = poses.latest.at(1), before3 = poses.latest.at(3);
  EXPECT_TRUE(dds::internal::PollUntil(
      [&] {
        poses.Poll();
        return (At(poses.latest.at(1)) - At(before1)).norm() > 1.0 ||
               (At(poses.latest.at(3)) - At(before3)).norm() > 1.0;
      },
      dds::In(20s), 5ms))
      << "no learner's robot moved after CLEAR_ESTOP\n"
      << sim.Log();
  // Live poses on the screen: robot 2, selected, with its position.
  EXPECT_NE(tty.Screen().find("*2 ("), std::string::npos) << tty.Screen();
  EXPECT_NE(tty.Screen().find("beetle: ("), std::string::npos) << tty.Screen();

  // Quit: exit status 0 and the terminal as it was.
  EXPECT_TRUE(teleop::IsRaw(tty.Settings()));
  tty.Type("q");
  const auto status = tty.Wait(dds::In(20s));
  ASSERT_TRUE(status) << tty.Screen();
  EXPECT_EQ(ExitCode(status), 0) << tty.Screen();
  ExpectRestored(tty);

  EXPECT_EQ(Count(logs(), "rejected"), 0u) << logs();
  for (auto& a : agents) EXPECT_EQ(a->Stop(dds::In(20s)), 0) << a->Log();
  EXPECT_EQ(coordinator.Stop(dds::In(20s)), 0) << coordinator.Log();
  EXPECT_EQ(sim.Stop(dds::In(20s)), 0) << sim.Log();
}

TEST(Teleop, SigtermRestoresTheTerminal) {
  PtyProcess tty(
      NodeArgv("brids_teleop", kModeConfigs / "sim_realtime.pbtxt", {"runtime.domain_id=22"}));
  ASSERT_TRUE(
      dds::internal::PollUntil([&] { return teleop::IsRaw(tty.Settings()); }, dds::In(30s), 10ms))
      << tty.Screen();
  ASSERT_TRUE(tty.WaitForScreen("teleop ready", dds::In(30s))) << tty.Screen();
  kill(tty.pid(), SIGTERM);
  const auto status = tty.Wait(dds::In(20s));
  ASSERT_TRUE(status) << tty.Screen();
  EXPECT_EQ(ExitCode(status), 0) << tty.Screen();
  ExpectRestored(tty);
}

TEST(Teleop, WithoutATerminalItSaysSoInOneLine) {
  const auto dir = TestDir("teleop_no_tty");
  // Process gives the child the test's stdin; /dev/null is no terminal.
  auto argv =
      NodeArgv("brids_teleop", kModeConfigs / "sim_realtime.pbtxt", {"runtime.domain_id=23"});
  std::vector<std::string> shell{"/bin/sh", "-c", ""};
  for (const auto& a : argv) shell[2] += "'" + a + "' ";
  shell[2] += "< /dev/null";
  Process p(shell, dir / "teleop.log", dir);
  EXPECT_EQ(ExitCode(p.Wait(dds::In(30s))), 2) << p.Log();
  const std::string log = p.Log();
  EXPECT_EQ(Count(log, "stdin is not a terminal"), 1u) << log;
  EXPECT_EQ(Count(log, "error"), 1u) << log;
}

}  // namespace
}  // namespace brids::lockstep
