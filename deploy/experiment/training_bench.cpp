// brids_training_bench: training throughput of the whole in-process thesis experiment —
// 3 strategies (none, equal, score_weighted; fuzzy reward) x 5 episodes x 500 iterations x 3
// agents over N seeds (default 100), on one thread, with the compiled evaluators of the reward
// and expertise systems (learning.reward.engine=COMPILED, sharing.expertise_engine=COMPILED)
// against the same run with fuzzylite as both engines (FUZZYLITE), in the same process. Not a test:
// tests/bench/run_all.sh runs it.
//
//   brids_training_bench --config deploy/config/study_thesis.pbtxt [--seeds 100]
//                        [--repeats 3] [--baseline-seeds 100]
//
// Times are process CPU seconds (the machines are shared; one thread, so CPU = the work), the
// median over --repeats runs of the compiled arm and one run of the fuzzylite arm (slow).
// The last line is machine-readable:
//   BENCH training compiled_s=... fuzzylite_s=... seeds=... agent_steps=... steps_per_s=...
#include <time.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "coordinator/merge.hpp"
#include "deploy/experiment/study.hpp"

namespace {

using namespace brids;

double CpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

std::vector<deploy::Arm> ThesisArms() {
  std::vector<deploy::Arm> arms;
  for (const deploy::Arm& a : deploy::DefaultArms()) {
    if (a.name == "none/fuzzy" || a.name == "equal/fuzzy" || a.name == "score_weighted/fuzzy") {
      arms.push_back(a);
    }
  }
  return arms;
}

// CPU seconds of one study of 'arms' on 'seeds' seeds, one thread, no reference policies;
// 'arrival_sum' gets a checksum of the results (the sum of arrival-or-cap over everything).
double TimeStudy(const config::LoadedConfig& base, const std::vector<deploy::Arm>& arms,
                 std::uint64_t seeds, double& arrival_sum) {
  deploy::StudyOptions options;
  options.seeds = deploy::SeedRange(1, seeds);
  options.jobs = 1;
  options.with_references = false;
  const double start = CpuSeconds();
  const deploy::StudyResult result = deploy::RunStudy(base, arms, options);
  const double seconds = CpuSeconds() - start;
  arrival_sum = 0.0;
  for (const auto& arm : result.arms) {
    for (const auto& run : arm.runs) {
      for (const auto& e : run) arrival_sum += deploy::ArrivalOrCap(e, result.iterations);
    }
  }
  return seconds;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"training throughput: the in-process thesis experiment, compiled vs fuzzylite"};
  std::string config_file;
  std::uint64_t seeds = 100;
  std::uint64_t baseline_seeds = 100;
  unsigned repeats = 3;
  app.add_option("--config", config_file, "base config (study_thesis.pbtxt)")->required();
  app.add_option("--seeds", seeds, "run seeds (1..N)");
  app.add_option("--baseline-seeds", baseline_seeds, "run seeds of the fuzzylite run");
  app.add_option("--repeats", repeats, "repeats of the compiled run (median)");
  CLI11_PARSE(app, argc, argv);
  coordinator::KeepFreedHeap();  // as brids_study does
  try {
    const config::LoadedConfig compiled = config::LoadConfig(
        config_file, {"learning.reward.engine=COMPILED", "sharing.expertise_engine=COMPILED"});
    const config::LoadedConfig fuzzylite = config::LoadConfig(
        config_file, {"learning.reward.engine=FUZZYLITE", "sharing.expertise_engine=FUZZYLITE"});
    const std::vector<deploy::Arm> arms = ThesisArms();
    const config::Episode& ep = compiled.config.episode();
    const double steps_per_seed =
        static_cast<double>(arms.size()) * ep.episodes() * ep.iterations() * ep.agents();

    std::vector<double> times;
    double checksum = 0.0;
    for (unsigned r = 0; r < std::max(1u, repeats); ++r) {
      times.push_back(TimeStudy(compiled, arms, seeds, checksum));
      std::printf("compiled run %u: %llu seeds in %.3f s CPU (checksum %.0f)\n", r + 1,
                  static_cast<unsigned long long>(seeds), times.back(), checksum);
      std::fflush(stdout);
    }
    std::sort(times.begin(), times.end());
    const double median = times[times.size() / 2];
    double base_scaled = NAN;
    if (baseline_seeds > 0) {
      double baseline_checksum = 0.0;
      const double base_s = TimeStudy(fuzzylite, arms, baseline_seeds, baseline_checksum);
      std::printf("fuzzylite run: %llu seeds in %.3f s CPU (checksum %.0f)\n",
                  static_cast<unsigned long long>(baseline_seeds), base_s, baseline_checksum);
      // The baseline per seed, scaled to 'seeds' (the same when baseline_seeds == seeds).
      base_scaled = base_s * static_cast<double>(seeds) / static_cast<double>(baseline_seeds);
    }
    const double steps = steps_per_seed * static_cast<double>(seeds);
    std::printf(
        "BENCH training compiled_s=%.4f fuzzylite_s=%.4f seeds=%llu baseline_seeds=%llu "
        "agent_steps=%.0f steps_per_s=%.0f fuzzylite_steps_per_s=%.0f\n",
        median, base_scaled, static_cast<unsigned long long>(seeds),
        static_cast<unsigned long long>(baseline_seeds), steps, steps / median,
        steps / base_scaled);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "brids_training_bench: %s\n", e.what());
    return 2;
  }
  return 0;
}
