// DDS Security over real processes: the deployment's files come from
// deploy/security/make_certs.sh, the nodes from brids_launch with security on (domain ids
// 145..148 and 159, loopback only). Checked: an authenticated run completes and gives exactly the
// in-process run's numbers while intruders — a participant without credentials and one whose
// certificate comes from another CA — publish episode control, merged tables and actions that
// outrank the learners; neither intruder receives anything of the deployment's; tampered
// permissions and a node without an identity are refused at start-up with one line naming the
// file; through a secured bridge, the intruders' actions never move an emulated e-puck; the
// whole "emulated real" deployment (emulators, world-only simulator, tracker, bridge, agents,
// coordinator) runs secured while the intruders try to stop, end and steer it; the live view
// (brids_web, identity "web") shows a secured run and nothing of it without credentials.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <thread>

#include "bridge/emulator/emulator_server.hpp"
#include "deploy/launcher/supervisor.hpp"
#include "idl/config/config_loader.hpp"
#include "idl/dds/cyclone_xml.hpp"
#include "tests/integration/lockstep/mode_test_support.hpp"

namespace brids::lockstep {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

const fs::path kSource = fs::path(BRIDS_SOURCE_DIR);
const fs::path kConfig = kSource / "deploy" / "config" / "sim_local.pbtxt";

// Runs make_certs.sh into 'out' for robots (agents, emulators) 1..agents; its exit code.
int MakeCerts(const fs::path& out, const fs::path& dir, const std::string& org, int agents = 2) {
  Process p({(kSource / "deploy" / "security" / "make_certs.sh").string(), "--out", out.string(),
             "--agents", std::to_string(agents), "--org", org},
            dir / ("make_certs_" + org + ".log"), dir);
  return ExitCode(p.Wait(dds::In(120s)));
}

std::vector<std::string> Secured(int domain, const fs::path& keys) {
  return {"runtime.domain_id=" + std::to_string(domain),
          "episode.agents=2",
          "episode.episodes=2",
          "episode.iterations=80",
          "security.enabled=true",
          "security.dir=\"" + keys.string() + "\""};
}

// The two intruders: brids_dds_probe processes without credentials ('unsecured': security
// off) and with another CA's identity ('foreign': the files in 'other'), each writing every
// topic every 5 ms for 'linger_s' — episode 1 END, an operator ABORT, an engaged e-stop, a
// terminated frame, merged tables, and actions for robot 1 at an ownership strength (100000)
// far above everyone's.
struct Intruders {
  Intruders(const fs::path& config, const std::vector<std::string>& sets, const fs::path& other,
            const fs::path& dir, int linger_s)
      : unsecured(With(sets, "security.enabled=false")),
        foreign(With(sets, "security.dir=\"" + other.string() + "\"")),
        probe_a(Probe(config, unsecured, linger_s), dir / "probe_unsecured.log", dir),
        probe_b(Probe(config, foreign, linger_s), dir / "probe_foreign.log", dir) {}
  // True once both have published everything (else their logs are in 'why').
  bool Up(std::string& why) const {
    const bool up = probe_a.WaitForLog("published every topic", dds::In(30s)) &&
                    probe_b.WaitForLog("published every topic", dds::In(30s));
    if (!up) why = probe_a.Log() + probe_b.Log();
    return up;
  }
  static std::vector<std::string> With(std::vector<std::string> sets, const std::string& extra) {
    sets.push_back(extra);
    return sets;
  }
  static std::vector<std::string> Probe(const fs::path& config,
                                        const std::vector<std::string>& sets, int linger_s) {
    return NodeArgv("brids_dds_probe", config, sets,
                    {"--publish-all", "1", "--repeat-ms", "5", "--action-strength", "100000",
                     "--linger", std::to_string(linger_s)});
  }
  std::vector<std::string> unsecured, foreign;  // the intruders' overrides
  Process probe_a, probe_b;
};

TEST(Security, AuthenticatedRunIsExactAndIntrudersGetNothingAndChangeNothing) {
  const fs::path dir = TestDir("security_run");
  ASSERT_EQ(MakeCerts(dir / "keys", dir, "BRIDS"), 0);
  ASSERT_EQ(MakeCerts(dir / "other", dir, "Elsewhere"), 0);
  // The collector sees the run from its first sample: the nodes wait for it (an extra reader,
  // runtime.observers) before their first write. A run of 2 x 80 lockstep frames lasts about
  // a second, less than a secured handshake can take on a loaded machine (a lost handshake
  // message is resent after 1 s), so without the wait the collector could match after the end.
  auto sets = Secured(145, dir / "keys");
  sets.push_back("runtime.observers=1");

  // Intruders, up before the run, and two spies with the same credentials collecting what
  // they can (never matched by the deployment: no observer of its).
  const Intruders intruders(kConfig, sets, dir / "other", dir, 3600);
  const auto& unsecured = intruders.unsecured;
  const auto& foreign = intruders.foreign;
  Process spy_a(NodeArgv("brids_lockstep_collector", kConfig, unsecured,
                         {"--out", (dir / "spy_unsecured.txt").string(), "--timeout-s", "100"}),
                dir / "spy_unsecured.log", dir);
  Process spy_b(NodeArgv("brids_lockstep_collector", kConfig, foreign,
                         {"--out", (dir / "spy_foreign.txt").string(), "--timeout-s", "100"}),
                dir / "spy_foreign.log", dir);
  std::string why;
  ASSERT_TRUE(intruders.Up(why)) << why;

  const fs::path result = dir / "collected.txt";
  const auto start_collector = [&](int n) {
    auto p = std::make_unique<Process>(
        NodeArgv("brids_lockstep_collector", kConfig, sets,
                 {"--out", result.string(), "--timeout-s", "100", "--observe"}),
        dir / ("collector" + std::to_string(n) + ".log"), dir);
    EXPECT_TRUE(p->WaitForLog("up: domain", dds::In(30s))) << p->Log();
    return p;
  };
  auto collector = start_collector(1);
  Process launch(NodeArgv("brids_launch", kConfig, sets), dir / "launch.log", dir);
  // The launcher starts a node again that reports the Cyclone handshake race while joining
  // (launcher::kHandshakeRace); this process does the same for its collector, which the nodes
  // wait for (runtime.observers) before their first write.
  std::optional<int> collected;
  for (int n = 1; !collected; ++n) {
    const bool last = n == 3;  // the last one is waited for whatever its log says
    ASSERT_TRUE(dds::internal::PollUntil(
        [&] {
          collected = collector->Wait(dds::In(0s));
          return collected ||
                 (!last && collector->Log().find(launcher::kHandshakeRace) != std::string::npos);
        },
        dds::In(110s), 20ms))
        << collector->Log() << launch.Log();
    if (!collected) {
      std::printf("collector: the Cyclone DDS handshake race; starting collector %d\n", n + 1);
      collector->Stop(dds::In(10s));
      collector = start_collector(n + 1);
    }
  }
  ASSERT_EQ(ExitCode(collected), 0) << collector->Log() << launch.Log();
  EXPECT_EQ(ExitCode(launch.Wait(dds::In(30s))), 0) << launch.Log();

  // Exactly the in-process numbers: no intruder sample was applied anywhere.
  const Collected got = Deserialize(ReadFile(result));
  EXPECT_TRUE(got.Complete(2, 2));
  EXPECT_EQ(CompareWithInProcess(got, kConfig, sets), "");
  // The comparison sees a difference when there is one.
  auto other_seed = sets;
  other_seed.push_back("run.seed=2");
  EXPECT_NE(CompareWithInProcess(got, kConfig, other_seed), "");

  // The spies stop (the run is over) and report what arrived: only their fellow intruder's
  // samples (strategy "brids-1", which shows the spies do receive what reaches them), nothing
  // of the deployment's.
  for (Process* spy : {&spy_a, &spy_b}) spy->Stop(dds::In(20s));
  for (const char* name : {"spy_unsecured.txt", "spy_foreign.txt"}) {
    const Collected spied = Deserialize(ReadFile(dir / name));
    EXPECT_FALSE(spied.records.empty()) << name << ": not even the fellow intruder's record";
    for (const auto& [episode, r] : spied.records) {
      EXPECT_EQ(r.strategy, "brids-1")
          << name << ": the deployment's record of episode " << episode;
    }
    for (const auto& [key, m] : spied.merged) {
      EXPECT_EQ(m.strategy, "brids-1")
          << name << ": the deployment's merged table for agent " << key.first;
    }
  }
  EXPECT_NE(launch.Log().find("BRIDS distributed run"), std::string::npos) << launch.Log();
}

TEST(Security, TamperedPermissionsAndMissingIdentitiesAreRefusedAtStartup) {
  const fs::path dir = TestDir("security_refused");
  ASSERT_EQ(MakeCerts(dir / "keys", dir, "BRIDS"), 0);
  // One changed byte inside the signed permissions: the signature no longer verifies.
  std::string permissions = ReadFile(dir / "keys" / "permissions.p7s");
  const auto at = permissions.find("<topic>brids/pose</topic>");
  ASSERT_NE(at, std::string::npos);
  permissions[at + 13] = 'X';
  std::ofstream(dir / "keys" / "permissions.p7s") << permissions;

  Process tampered(NodeArgv("brids_simulator", kConfig, Secured(146, dir / "keys")),
                   dir / "tampered.log", dir);
  EXPECT_EQ(ExitCode(tampered.Wait(dds::In(30s))), 2) << tampered.Log();
  EXPECT_NE(tampered.Log().find("refused by DDS Security"), std::string::npos) << tampered.Log();
  EXPECT_NE(tampered.Log().find("permissions.p7s"), std::string::npos) << tampered.Log();

  Process stranger(
      NodeArgv("brids_simulator", kConfig, Secured(147, dir / "keys"), {"--node-name", "stranger"}),
      dir / "stranger.log", dir);
  EXPECT_EQ(ExitCode(stranger.Wait(dds::In(30s))), 2) << stranger.Log();
  EXPECT_NE(stranger.Log().find("identities/stranger.cert.pem does not exist"), std::string::npos)
      << stranger.Log();
}

// A real robot's view: a secured brids_bridge drives an emulated e-puck over a real pty. The
// two intruders write actions for it (strength 100000), an engaged e-stop and poses every
// 5 ms for 2 s while the bridge's link is up and its poses flow: the robot never moves. Then
// the deployment's own operator (identity "probe", which may write every topic) sends one
// target and the robot drives there, so the chain the intruders tried was live. Domain 148.
TEST(Security, IntrudersNeverMoveARobotThroughTheBridgeWhileTheOperatorDoes) {
  constexpr int kDomain = 148;
  const fs::path dir = TestDir("security_bridge");
  ASSERT_EQ(MakeCerts(dir / "keys", dir, "BRIDS"), 0);
  ASSERT_EQ(MakeCerts(dir / "other", dir, "Elsewhere"), 0);
  bridge::emulator::EmulatorOptions o;
  o.pty_link = (dir / "epuck1").string();
  o.start = Pose2{{400, 400}, 0};
  bridge::emulator::EmulatorServer robot(o);
  const fs::path cfg = dir / "bridge.pbtxt";
  std::ofstream(cfg)
      << "base: \"" << kConfig.string() << "\"\n"
      << "bridge { robot { robot_id: 1 device: \"epuck1\" protocol: EPUCK1_ASCII } }\n";
  const std::vector<std::string> sets{"runtime.domain_id=" + std::to_string(kDomain),
                                      "security.enabled=true",
                                      "security.dir=\"" + (dir / "keys").string() + "\""};
  const auto loaded = config::LoadConfig(cfg, sets);
  dds::Domain domain(kDomain, dds::CycloneXml(loaded.config.runtime().network(),
                                              dds::SecurityFilesFor(loaded, "probe")));
  dds::Participant participant(domain, "probe");
  dds::QosOptions qos;
  dds::Writer<wire::Pose> poses(participant, dds::kPoseTopic, qos);
  qos.ownership_strength = dds::kOperatorStrength;
  dds::Writer<wire::Action> actions(participant, dds::kActionTopic, qos);
  dds::Reader<wire::Telemetry> telemetry(participant, dds::kTelemetryTopic, {});
  Process bridge(NodeArgv("brids_bridge", cfg, sets), dir / "bridge.log", dir);
  ASSERT_TRUE(poses.WaitForReaders(1, dds::In(30s))) << bridge.Log();
  ASSERT_TRUE(actions.WaitForReaders(1, dds::In(10s))) << bridge.Log();

  const Intruders intruders(cfg, sets, dir / "other", dir, 60);
  std::string why;
  ASSERT_TRUE(intruders.Up(why)) << why;

  const auto publish_pose = [&] {
    const Pose2 p = robot.true_pose();
    poses.Write({.entity_id = 1,
                 .x_mm = p.position.x(),
                 .y_mm = p.position.y(),
                 .theta_rad = p.theta,
                 .source = wire::PoseSource::kTracker});
  };
  // The bridge has the robot's link up and takes its poses.
  bool link_up = false;
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        publish_pose();
        for (const auto& t : telemetry.Take()) {
          link_up = link_up || (t.info.valid && t.data.robot_id == 1 &&
                                t.data.link_state == wire::LinkState::kUp);
        }
        return link_up;
      },
      dds::In(20s), 20ms))
      << bridge.Log();
  // 100 pose periods (2 s) of intruders: the wheels never turn, the robot stays put.
  const Vec2 start = robot.true_pose().position;
  for (int i = 0; i < 100; ++i) {
    publish_pose();
    ASSERT_EQ(robot.wheel_speeds(), (std::pair<int, int>(0, 0))) << "period " << i;
    std::this_thread::sleep_for(20ms);  // the camera's pace, not a wait for something
  }
  EXPECT_LT((robot.true_pose().position - start).norm(), 0.5);
  EXPECT_EQ(bridge.Log().find("E-STOP"), std::string::npos) << bridge.Log();

  // The operator's target moves it (the live chain the intruders could not use).
  const Vec2 target(600, 400);
  const bool arrived = dds::internal::PollUntil(
      [&] {
        publish_pose();
        actions.Write({.agent_id = 1,
                       .action_index = -1,
                       .target_x_mm = target.x(),
                       .target_y_mm = target.y()});
        return (robot.true_pose().position - target).norm() < 15.0;
      },
      dds::In(30s), 20ms);
  EXPECT_TRUE(arrived) << (robot.true_pose().position - target).norm() << "\n" << bridge.Log();
  EXPECT_EQ(bridge.Stop(dds::In(15s)), 0) << bridge.Log();
}

// The secured "emulated real" deployment (deploy/config/emulated_real.pbtxt, security on, every
// node with its own identity: epuck_emulator-1..3, simulator, tracker, bridge, agent-1..3,
// coordinator) runs one real-time episode under brids_launch while the two intruders publish
// every topic every 5 ms: an engaged e-stop, episode 1 END, an operator ABORT, a terminated
// frame 2 of episode 1, and actions for robot 1 (target (1.5, 3) mm) at strength 100000. The
// episode runs to its iteration cap with all three agents (no END, ABORT or final frame of
// theirs reached the coordinator, the simulator or the tracker), the bridge never latched an
// e-stop, each robot drove under its own agent's actions (the emulators' true poses moved; on
// the bus only the agents' actions, never the intruders' target). Domain 159.
TEST(Security, SecuredEmulatedRealRunsAndIntrudersNeitherStopNorSteerItsRobots) {
  constexpr int kDomain = 159;
  constexpr std::uint32_t kIterations = 40;
  const fs::path dir = TestDir("security_emulated_real");
  ASSERT_EQ(MakeCerts(dir / "keys", dir, "BRIDS", 3), 0);
  ASSERT_EQ(MakeCerts(dir / "other", dir, "Elsewhere", 3), 0);
  const fs::path config = kModeConfigs / "emulated_real.pbtxt";
  const auto sets = OneEmulatedEpisode(
      config, kDomain, kIterations, dir,
      {"security.enabled=true", "security.dir=\"" + (dir / "keys").string() + "\""});
  const Intruders intruders(config, sets, dir / "other", dir, 150);
  std::string why;
  ASSERT_TRUE(intruders.Up(why)) << why;

  // This process watches as the deployment's "probe" identity (it may read every topic).
  const auto loaded = config::LoadConfig(config, sets);
  dds::Domain domain(kDomain, dds::CycloneXml(loaded.config.runtime().network(),
                                              dds::SecurityFilesFor(loaded, "probe")));
  dds::Participant participant(domain, "probe");
  Collector collector(participant);
  dds::Reader<wire::Pose> robot_truth(participant, dds::kRobotTruthTopic, DeepHistory());
  dds::Reader<wire::Action> actions(participant, dds::kActionTopic, DeepHistory());
  std::map<std::int32_t, std::vector<Vec2>> paths;
  std::map<std::int32_t, std::size_t> agent_actions;
  std::size_t foreign_actions = 0;
  const auto poll = [&] {
    collector.Poll();
    for (const auto& t : robot_truth.Take()) {
      if (t.info.valid) paths[t.data.entity_id].emplace_back(t.data.x_mm, t.data.y_mm);
    }
    for (const auto& a : actions.Take()) {
      if (!a.info.valid) continue;
      if (a.data.target_x_mm == 1.5 && a.data.target_y_mm == 3.0) {
        ++foreign_actions;
      } else if (a.data.episode == 1) {
        ++agent_actions[a.data.agent_id];
      }
    }
  };
  Process launch(NodeArgv("brids_launch", config, sets), dir / "launch.log", dir);
  std::optional<int> ended;  // the launcher ends the run early if a node cannot start
  ASSERT_TRUE(dds::internal::PollUntil(
      [&] {
        poll();
        ended = launch.Wait(dds::In(0s));
        return collector.collected().records.count(1) != 0 || ended;
      },
      dds::In(150s), 5ms))
      << launch.Log();
  ASSERT_EQ(collector.collected().records.count(1), 1u) << launch.Log();
  EXPECT_EQ(ExitCode(ended ? ended : launch.Wait(dds::In(30s))), 0) << launch.Log();
  poll();
  const std::string log = launch.Log();
  const wire::EpisodeRecord& record = collector.collected().records.at(1);
  EXPECT_GE(record.iterations, kIterations);  // not ended by the intruders' frame, END or ABORT
  EXPECT_EQ(record.live_agent_ids, (std::vector<std::int32_t>{1, 2, 3}));
  EXPECT_NE(record.strategy, "brids-1");  // the intruders' record never arrived
  EXPECT_EQ(log.find("E-STOP"), std::string::npos) << log;
  EXPECT_EQ(log.find("aborted"), std::string::npos) << log;
  EXPECT_EQ(foreign_actions, 0u);
  for (std::int32_t id = 1; id <= 3; ++id) {
    SCOPED_TRACE("robot " + std::to_string(id));
    EXPECT_GE(agent_actions[id], 3u);
    const auto& path = paths[id];
    ASSERT_GE(path.size(), 10u);
    double moved = 0;
    for (const Vec2& p : path) moved = std::max(moved, (p - path.front()).norm());
    EXPECT_GT(moved, 5.0);
    EXPECT_NE(log.find("robot " + std::to_string(id) + ": driving"), std::string::npos) << log;
  }
  EXPECT_EQ(Count(log, "] rejected "), 0u) << log;
}

// The body of GET 'path' from 127.0.0.1:'port' (HTTP/1.0: the server closes when done), or ""
// when it does not answer within 5 s.
std::string HttpGet(int port, const std::string& path) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return "";
  timeval timeout{5, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof timeout);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  std::string reply;
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0) {
    const std::string request = "GET " + path + " HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n";
    if (::send(fd, request.data(), request.size(), MSG_NOSIGNAL) ==
        static_cast<ssize_t>(request.size())) {
      char buf[4096];
      for (ssize_t n; (n = ::recv(fd, buf, sizeof buf, 0)) > 0;) reply.append(buf, n);
    }
  }
  ::close(fd);
  const auto body = reply.find("\r\n\r\n");
  return body == std::string::npos ? "" : reply.substr(body + 4);
}

// A brids_web with 'sets' on any free port: its process and the port from its log.
struct LiveView {
  LiveView(const fs::path& config, std::vector<std::string> sets, const fs::path& dir,
           const std::string& name)
      : process(NodeArgv("brids_web", config, Intruders::With(std::move(sets), "web.port=0"), {}),
                dir / (name + ".log"), dir) {}
  // The port it serves, once it says so (0 if it did not within 30 s).
  int Port() {
    if (port == 0 && process.WaitForLog("serving http://127.0.0.1:", dds::In(30s))) {
      std::smatch m;
      const std::string log = process.Log();
      if (std::regex_search(log, m, std::regex(R"(serving http://127\.0\.0\.1:(\d+)/)"))) {
        port = std::stoi(m[1]);
      }
    }
    return port;
  }
  // /api/state, parsed (null when there is no answer or it does not parse).
  nlohmann::json State() {
    return nlohmann::json::parse(HttpGet(Port(), "/api/state"), nullptr, false);
  }
  Process process;
  int port = 0;
};

// The strategies of the episode records a view shows.
std::vector<std::string> Strategies(const nlohmann::json& state) {
  std::vector<std::string> out;
  if (state.is_object() && state.contains("episodes")) {
    for (const auto& e : state["episodes"]) out.push_back(e.value("strategy", ""));
  }
  return out;
}

// The live view under DDS Security: a brids_web with the deployment's "web" identity shows a
// secured run (its robots and both episode records, none of the intruders'), while a brids_web
// without credentials, on the same domain, sees only the unsecured intruder's samples. The nodes
// wait for the secured view's readers (runtime.observers) before their first write. Domain 149.
TEST(Security, TheLiveViewShowsASecuredRunOnlyWithTheDeploymentsIdentity) {
  const fs::path dir = TestDir("security_web");
  ASSERT_EQ(MakeCerts(dir / "keys", dir, "BRIDS"), 0);
  ASSERT_EQ(MakeCerts(dir / "other", dir, "Elsewhere"), 0);
  auto sets = Secured(149, dir / "keys");
  sets.push_back("runtime.observers=1");
  const Intruders intruders(kConfig, sets, dir / "other", dir, 3600);
  std::string why;
  ASSERT_TRUE(intruders.Up(why)) << why;
  LiveView secured(kConfig, sets, dir, "web_secured");
  LiveView open(kConfig, intruders.unsecured, dir, "web_unsecured");
  ASSERT_GT(secured.Port(), 0) << secured.process.Log();
  ASSERT_GT(open.Port(), 0) << open.process.Log();

  Process launch(NodeArgv("brids_launch", kConfig, sets), dir / "launch.log", dir);
  EXPECT_EQ(ExitCode(launch.Wait(dds::In(150s))), 0) << launch.Log();
  // Episode records are latched: the views hold both whenever they matched the coordinator.
  nlohmann::json state;
  EXPECT_TRUE(dds::internal::PollUntil(
      [&] {
        state = secured.State();
        const auto strategies = Strategies(state);
        return std::count_if(strategies.begin(), strategies.end(),
                             [](const std::string& s) { return s != "brids-1"; }) >= 2;
      },
      dds::In(30s), 50ms))
      << state.dump() << secured.process.Log();
  for (const std::string& strategy : Strategies(state)) EXPECT_NE(strategy, "brids-1");
  ASSERT_TRUE(state.is_object());
  EXPECT_EQ(state["robots"].size(), 2u) << state.dump();  // the run's poses reached it
  for (const auto& r : state["robots"]) {
    EXPECT_GT(r["x_mm"].get<double>(), 0) << r.dump();
    EXPECT_GT(r["y_mm"].get<double>(), 0) << r.dump();
  }
  // Without credentials: the fellow intruder's record (so samples do reach it), nothing else.
  nlohmann::json seen;
  EXPECT_TRUE(dds::internal::PollUntil(
      [&] {
        seen = open.State();
        return !Strategies(seen).empty();
      },
      dds::In(30s), 50ms))
      << seen.dump() << open.process.Log();
  for (const std::string& strategy : Strategies(seen)) EXPECT_EQ(strategy, "brids-1");
  EXPECT_EQ(secured.process.Stop(dds::In(15s)), 0) << secured.process.Log();
  EXPECT_EQ(open.process.Stop(dds::In(15s)), 0) << open.process.Log();
}

}  // namespace
}  // namespace brids::lockstep
