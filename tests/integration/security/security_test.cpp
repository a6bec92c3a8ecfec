// DDS Security over real processes: the deployment's files come from
// deploy/security/make_certs.sh, the nodes from brids_launch with security on (domain ids
// 145..147, loopback only). Checked: an authenticated run completes and gives exactly the
// in-process run's numbers while intruders — a participant without credentials and one whose
// certificate comes from another CA — publish episode control, merged tables and actions that
// outrank the learners; neither intruder receives anything of the deployment's; tampered
// permissions and a node without an identity are refused at start-up with one line naming the
// file; through a secured bridge, the intruders' actions never move an emulated e-puck.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <thread>

#include "bridge/emulator/emulator_server.hpp"
#include "idl/config/config_loader.hpp"
#include "idl/dds/cyclone_xml.hpp"
#include "tests/integration/lockstep/lockstep_support.hpp"

namespace brids::lockstep {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

const fs::path kSource = fs::path(BRIDS_SOURCE_DIR);
const fs::path kConfig = kSource / "deploy" / "config" / "sim_local.pbtxt";

// Runs make_certs.sh into 'out'; its exit code.
int MakeCerts(const fs::path& out, const fs::path& dir, const std::string& org) {
  Process p({(kSource / "deploy" / "security" / "make_certs.sh").string(), "--out", out.string(),
             "--agents", "2", "--org", org},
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

TEST(Security, AuthenticatedRunIsExactAndIntrudersGetNothingAndChangeNothing) {
  const fs::path dir = TestDir("security_run");
  ASSERT_EQ(MakeCerts(dir / "keys", dir, "BRIDS"), 0);
  ASSERT_EQ(MakeCerts(dir / "other", dir, "Elsewhere"), 0);
  const auto sets = Secured(145, dir / "keys");

  // Intruders, up before the run: without credentials, and with another CA's identity. Each
  // writes every topic every 5 ms — episode 1 END, merged tables and actions for agent 1 with
  // an ownership strength far above the learners' — and collects what it can.
  auto unsecured = sets;
  unsecured.push_back("security.enabled=false");
  auto foreign = sets;
  foreign.push_back("security.dir=\"" + (dir / "other").string() + "\"");
  const std::vector<std::string> intrude{"--publish-all",     "1",     "--repeat-ms", "5",
                                         "--action-strength", "100000"};
  Process probe_a(NodeArgv("brids_dds_probe", kConfig, unsecured, intrude),
                  dir / "probe_unsecured.log", dir);
  Process probe_b(NodeArgv("brids_dds_probe", kConfig, foreign, intrude), dir / "probe_foreign.log",
                  dir);
  Process spy_a(NodeArgv("brids_lockstep_collector", kConfig, unsecured,
                         {"--out", (dir / "spy_unsecured.txt").string(), "--timeout-s", "100"}),
                dir / "spy_unsecured.log", dir);
  Process spy_b(NodeArgv("brids_lockstep_collector", kConfig, foreign,
                         {"--out", (dir / "spy_foreign.txt").string(), "--timeout-s", "100"}),
                dir / "spy_foreign.log", dir);
  ASSERT_TRUE(probe_a.WaitForLog("published every topic", dds::In(30s))) << probe_a.Log();
  ASSERT_TRUE(probe_b.WaitForLog("published every topic", dds::In(30s))) << probe_b.Log();

  const fs::path result = dir / "collected.txt";
  Process collector(NodeArgv("brids_lockstep_collector", kConfig, sets,
                             {"--out", result.string(), "--timeout-s", "100"}),
                    dir / "collector.log", dir);
  ASSERT_TRUE(collector.WaitForLog("up: domain", dds::In(30s))) << collector.Log();
  Process launch(NodeArgv("brids_launch", kConfig, sets), dir / "launch.log", dir);
  ASSERT_EQ(ExitCode(collector.Wait(dds::In(110s))), 0) << collector.Log() << launch.Log();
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

  auto unsecured = sets;
  unsecured.push_back("security.enabled=false");
  auto foreign = sets;
  foreign.push_back("security.dir=\"" + (dir / "other").string() + "\"");
  const std::vector<std::string> intrude{"--publish-all",     "1",      "--repeat-ms", "5",
                                         "--action-strength", "100000", "--linger",    "60"};
  Process probe_a(NodeArgv("brids_dds_probe", cfg, unsecured, intrude), dir / "probe_a.log", dir);
  Process probe_b(NodeArgv("brids_dds_probe", cfg, foreign, intrude), dir / "probe_b.log", dir);
  ASSERT_TRUE(probe_a.WaitForLog("published every topic", dds::In(30s))) << probe_a.Log();
  ASSERT_TRUE(probe_b.WaitForLog("published every topic", dds::In(30s))) << probe_b.Log();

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

}  // namespace
}  // namespace brids::lockstep
