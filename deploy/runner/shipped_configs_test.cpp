// Every shipped configuration loads, passes its checks and builds a runnable experiment.
#include <gtest/gtest.h>

#include <filesystem>

#include "deploy/runner/episode_runner.hpp"

namespace brids::deploy {
namespace {

TEST(ShippedConfigs, EveryConfigLoadsAndBuilds) {
  const std::filesystem::path dir = std::filesystem::path(BRIDS_SOURCE_DIR) / "deploy" / "config";
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".pbtxt") continue;
    SCOPED_TRACE(entry.path().string());
    const config::LoadedConfig cfg = config::LoadConfig(entry.path());
    EXPECT_NO_THROW(InProcessRun run(cfg));
    ++count;
  }
  EXPECT_GE(count, 1);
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
