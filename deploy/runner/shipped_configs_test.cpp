// Every shipped configuration loads, passes its checks and builds a runnable experiment.
#include <gtest/gtest.h>

#include <filesystem>

#include "deploy/runner/episode_runner.hpp"

namespace brids::deploy {
namespace {

// The study configs (study_*.pbtxt) are brids_study's, loaded for the in-process runner (they
// may share within an episode, sharing.every_iterations); every other one is a deployment and
// must load for the distributed nodes.
TEST(ShippedConfigs, EveryConfigLoadsAndBuilds) {
  const std::filesystem::path dir = std::filesystem::path(BRIDS_SOURCE_DIR) / "deploy" / "config";
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".pbtxt") continue;
    SCOPED_TRACE(entry.path().string());
    const bool study = entry.path().filename().string().rfind("study_", 0) == 0;
    const config::LoadedConfig cfg = config::LoadConfig(
        entry.path(), {},
        study ? config::Deployment::kInProcess : config::Deployment::kDistributed);
    EXPECT_NO_THROW(InProcessRun run(cfg));
    ++count;
  }
  EXPECT_GE(count, 1);
}

// The config without its backend section (runtime.launch, bridge, perception) and base.
config::Config WithoutBackend(const std::string& name) {
  const auto dir = std::filesystem::path(BRIDS_SOURCE_DIR) / "deploy" / "config";
  config::Config c = config::LoadConfig(dir / name).config;
  c.mutable_runtime()->clear_launch();
  c.clear_bridge();
  c.clear_perception();
  c.clear_base();
  return c;
}

TEST(ShippedConfigs, RealAndEmulatedRealDifferFromSimRealtimeOnlyInTheBackend) {
  const std::string sim = WithoutBackend("sim_realtime.pbtxt").DebugString();
  EXPECT_EQ(WithoutBackend("real.pbtxt").DebugString(), sim);
  EXPECT_EQ(WithoutBackend("emulated_real.pbtxt").DebugString(), sim);
  const auto dir = std::filesystem::path(BRIDS_SOURCE_DIR) / "deploy" / "config";
  const config::Config real = config::LoadConfig(dir / "real.pbtxt").config;
  const config::Config emulated = config::LoadConfig(dir / "emulated_real.pbtxt").config;
  EXPECT_EQ(real.runtime().mode(), config::Runtime::REAL_TIME);
  EXPECT_EQ(real.bridge().robot_size(), static_cast<int>(real.episode().agents()));
  EXPECT_EQ(emulated.bridge().robot_size(), static_cast<int>(emulated.episode().agents()));
  EXPECT_EQ(real.perception().source().kind(), config::CameraSource::V4L2);
  EXPECT_FALSE(real.perception().in_the_loop());
  EXPECT_TRUE(emulated.perception().in_the_loop());
}

TEST(ShippedConfigs, FormationThroughTheBridgeDiffersFromTheSimulatedOneOnlyInTheBackend) {
  EXPECT_EQ(WithoutBackend("formation_emulated.pbtxt").DebugString(),
            WithoutBackend("formation_sim.pbtxt").DebugString());
  const auto dir = std::filesystem::path(BRIDS_SOURCE_DIR) / "deploy" / "config";
  const config::Config c = config::LoadConfig(dir / "formation_emulated.pbtxt").config;
  EXPECT_EQ(c.bridge().robot_size(), static_cast<int>(c.episode().agents()));
  EXPECT_FALSE(c.perception().in_the_loop());  // the world-only simulator publishes the poses
  int emulators = 0;
  for (const auto& node : c.runtime().launch().node()) emulators += node.kind() == "epuck_emulator";
  EXPECT_EQ(emulators, static_cast<int>(c.episode().agents()));
}

TEST(ShippedConfigs, BadInputGivesErrorsThatNameThePlace) {
  const std::string cfg = std::string(BRIDS_SOURCE_DIR) + "/deploy/config/sim_local.pbtxt";
  EXPECT_THROW(config::LoadConfig(cfg, {"world.insect.speed_mm=nan"}), config::ConfigError);
  try {
    const auto loaded = config::LoadConfig(cfg, {"sharing.strategy=nope"});
    InProcessRun run(loaded);
    FAIL();
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("nope"), std::string::npos);
  }
  try {
    const auto loaded = config::LoadConfig(cfg, {"learning.reward.fis_file=missing.fis"});
    InProcessRun run(loaded);
    FAIL();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("missing.fis"), std::string::npos);
  }
}

}  // namespace
}  // namespace brids::deploy
