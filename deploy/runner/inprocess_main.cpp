// brids_inprocess: the thesis protocol for one seed in one process (see README).
//
// Exit codes: 0 success; 2 bad command line, configuration or fuzzy system; 1 other failure.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <iostream>

#include "agents/fuzzy/fuzzy_system.hpp"
#include "agents/node/policy_file.hpp"
#include "coordinator/episode_report.hpp"
#include "deploy/runner/episode_runner.hpp"
#include "idl/config/command_line.hpp"
#include "idl/core/random_stream.hpp"

namespace {

using namespace brids;

void PrintEvaluationTable(std::ostream& out, const std::vector<coordinator::EpisodeRecord>& rows,
                          std::uint32_t cap) {
  out << "after episode  arrival  mean dist (mm)\n";
  for (const auto& r : rows) {
    char line[96];
    const std::string arrival =
        r.arrival_iteration ? std::to_string(*r.arrival_iteration) : ">" + std::to_string(cap);
    std::snprintf(line, sizeof line, "%13u  %7s  %14.1f\n", r.episode, arrival.c_str(),
                  r.mean_goal_distance_mm);
    out << line;
  }
}

// The greedy evaluation of the tables a run left in 'dir' (the distributed main job's agents
// write them after the last merge): one episode on the last training episode's seed.
int EvaluateSaved(const config::LoadedConfig& cfg, const std::string& dir, std::ostream& out) {
  const auto& ep = cfg.config.episode();
  const agents::StateSpace states(cfg.config.learning().state());
  const agents::ActionSet actions(cfg.config.learning().actions());
  std::vector<agents::QTable> tables;
  for (std::uint32_t id = 1; id <= ep.agents(); ++id) {
    tables.push_back(agents::LoadPolicy(dir + "/policy_agent" + std::to_string(id) + ".pb",
                                        states.size(), actions.size()));
  }
  std::vector<const agents::QTable*> pointers;
  for (const auto& t : tables) pointers.push_back(&t);
  deploy::GreedyEvaluator eval(cfg);
  const std::uint64_t seed = EpisodeSeed(cfg.config.run().seed(), ep.episodes());
  const auto rec = eval.Evaluate(pointers, ep.episodes(), seed);
  out << "greedy evaluation of " << dir << "/policy_agent{1.." << ep.agents()
      << "}.pb (in-process, the same simulator library; episode " << ep.episodes()
      << "'s seed and start state; no exploration, no learning)\n";
  PrintEvaluationTable(out, {rec}, ep.iterations());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Run BRIDS episodes (learners, simulator, coordinator) in one process."};
  brids::config::SetHelpFooter(
      app,
      "brids_inprocess --config deploy/config/sim_local.pbtxt\n"
      "brids_inprocess --config deploy/config/sim_local.pbtxt --seed 7 --set "
      "sharing.strategy=equal\n"
      "brids_inprocess --config deploy/config/sim_local.pbtxt --json --out /tmp/run\n"
      "brids_inprocess --config deploy/config/sim_local.pbtxt --evaluate out/main",
      "0 ok; 1 runtime failure; 2 bad flags or config (one line naming the file:line:col or "
      "flag).");
  std::string config_file;
  std::string out_dir;
  std::vector<std::string> overrides;
  std::uint64_t seed = 0;
  bool quiet = false;
  bool json = false;
  std::string evaluate_dir;
  app.add_option("--config", config_file, "deployment config (protobuf text)")->required();
  app.add_option("--out", out_dir, "directory for episodes.csv (default: run.out_dir)");
  app.add_option("--set", overrides, "override a field: dotted.path=value (repeatable)");
  app.add_option("--seed", seed, "run seed (overrides run.seed)");
  app.add_flag("--quiet", quiet, "no progress or table on stdout");
  app.add_flag("--json", json, "print a JSON summary instead of the table");
  app.add_option("--evaluate", evaluate_dir,
                 "no training: play DIR/policy_agent<N>.pb (what a run leaves) greedily for one "
                 "episode on the last training episode's seed and print it");
  if (const auto status = brids::config::ParseCommandLine(app, argc, argv)) return *status;
  try {
    if (seed != 0) overrides.push_back("run.seed=" + std::to_string(seed));
    const config::LoadedConfig cfg =
        config::LoadConfig(config_file, overrides, config::Deployment::kInProcess);
    if (out_dir.empty()) out_dir = cfg.config.run().out_dir();
    const auto& ep = cfg.config.episode();
    if (!evaluate_dir.empty()) return EvaluateSaved(cfg, evaluate_dir, std::cout);
    deploy::InProcessRun run(cfg);
    const auto start = std::chrono::steady_clock::now();
    const deploy::RunResult result = run.Run({}, [&](const coordinator::EpisodeRecord& r) {
      if (quiet || json) return;
      const double s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::cerr << "[brids] episode " << r.episode << " of " << ep.episodes() << " done (" << s
                << " s, " << (s / r.episode) * (ep.episodes() - r.episode) << " s left)\n";
    });
    const auto prov = coordinator::Provenance::Of(config_file, cfg.config.run().seed(), overrides);
    if (!out_dir.empty()) {
      coordinator::WriteEpisodeCsv(out_dir + "/episodes.csv", prov, result.episodes);
      // The final tables, as the distributed agents write them (evaluation mode reads them).
      for (std::size_t i = 0; i < result.final_tables.size(); ++i) {
        const auto id = static_cast<std::int32_t>(i + 1);
        agents::SavePolicy(out_dir + "/policy_agent" + std::to_string(id) + ".pb",
                           result.final_tables[i], agents::ProvenanceOf(cfg, id, ep.episodes()));
      }
    }
    if (json) {
      std::cout << coordinator::EpisodesJson(prov, result.episodes) << "\n";
    } else if (!quiet) {
      std::cout << "BRIDS in-process run: " << config_file << ", seed " << cfg.config.run().seed()
                << ", strategy " << cfg.config.sharing().strategy() << ", " << ep.agents()
                << " agents, " << ep.episodes() << " episodes x " << ep.iterations()
                << " iterations\n";
      coordinator::PrintEpisodeTable(std::cout, result.episodes, ep.iterations());
      if (!result.evaluations.empty()) {
        std::cout << "greedy evaluation after every episode (learning.evaluation."
                     "greedy_after_episode: same seed, no exploration, no learning)\n";
        PrintEvaluationTable(std::cout, result.evaluations, ep.iterations());
      }
      if (!out_dir.empty()) std::cout << "wrote " << out_dir << "/episodes.csv\n";
    }
    return 0;
  } catch (const config::ConfigError& e) {  // a bad .fis too (fuzzy::FuzzyError)
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}
