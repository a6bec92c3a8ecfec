// Learning is real on the reconstructed model: over 30 seeds, the insect-goal distance at
// episode 5 is lower than at episode 1, and the arrival earlier, each with a 95 % interval of
// the paired difference that excludes zero. This fails if the learner, reward, sharing or
// simulator stop working.
#include <gtest/gtest.h>

#include <iostream>

#include "deploy/experiment/statistics.hpp"
#include "deploy/runner/episode_runner.hpp"

namespace brids::deploy {
namespace {

TEST(Learning, EpisodeFiveBeatsEpisodeOneOverThirtySeeds) {
  std::vector<double> first_dist;
  std::vector<double> last_dist;
  std::vector<double> first_arrival;
  std::vector<double> last_arrival;
  for (std::uint64_t seed = 1001; seed <= 1030; ++seed) {
    const auto cfg =
        config::LoadConfig(std::string(BRIDS_SOURCE_DIR) + "/deploy/config/sim_local.pbtxt",
                           {"run.seed=" + std::to_string(seed)});
    InProcessRun run(cfg);
    const RunResult r = run.Run();
    const auto arrival = [&](const coordinator::EpisodeRecord& e) {
      return static_cast<double>(e.arrival_iteration.value_or(cfg.config.episode().iterations()));
    };
    first_dist.push_back(r.episodes.front().mean_goal_distance_mm);
    last_dist.push_back(r.episodes.back().mean_goal_distance_mm);
    first_arrival.push_back(arrival(r.episodes.front()));
    last_arrival.push_back(arrival(r.episodes.back()));
  }
  const Interval dist = PairedDifference(first_dist, last_dist);
  const Interval arr = PairedDifference(first_arrival, last_arrival);
  std::cout << "episode1 - episode5 mean goal distance: " << dist.mean << " mm, 95% CI ["
            << dist.lo() << ", " << dist.hi() << "]\n"
            << "episode1 - episode5 arrival iteration: " << arr.mean << ", 95% CI [" << arr.lo()
            << ", " << arr.hi() << "]\n";
  EXPECT_GT(dist.lo(), 0.0) << "mean distance did not improve from episode 1 to 5";
  // Arrival comes earlier too (non-arrivals counted as the iteration cap): measured
  // 127.0 [82.3, 171.6] iterations at 2026-12-23; the whole interval must stay above zero.
  EXPECT_GT(arr.lo(), 0.0) << "arrival did not come earlier from episode 1 to 5";
}

}  // namespace
}  // namespace brids::deploy
