// brids_study: the thesis protocol over many seeds for every merge strategy and reward, with
// reference policies, tables 3.4/3.5 with intervals, paired comparisons, CSVs and figures; and
// (--sweep) the sensitivity sweep over the reconstruction choices on separate seeds; and
// (--tune GRID) the tuning search that freezes a study config (--freeze FILE) on such seeds.
//
// Exit codes: 0 success; 2 bad command line or configuration; 1 other failure.
#include <CLI/CLI.hpp>
#include <chrono>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "agents/fuzzy/fuzzy_system.hpp"
#include "coordinator/merge.hpp"
#include "deploy/experiment/study.hpp"
#include "deploy/experiment/study_report.hpp"
#include "deploy/experiment/sweep.hpp"
#include "deploy/experiment/tune.hpp"
#include "deploy/plots/plots.hpp"
#include "idl/config/command_line.hpp"

namespace {

using namespace brids;

std::vector<deploy::Arm> SelectArms(const std::string& filter) {
  std::vector<deploy::Arm> all = deploy::DefaultArms();
  if (filter.empty()) return all;
  std::vector<deploy::Arm> out;
  std::stringstream s(filter);
  std::string name;
  while (std::getline(s, name, ',')) {
    bool found = false;
    for (const auto& a : all) {
      // "*/fuzzy" selects every arm with that reward suffix.
      if (a.name == name || (name.starts_with("*/") && a.name.ends_with(name.substr(1)))) {
        out.push_back(a);
        found = true;
      }
    }
    if (!found) throw config::ConfigError("--arms: unknown arm '" + name + "'");
  }
  return out;
}

std::string Today() {
  const std::time_t now = std::time(nullptr);
  char text[16];
  std::strftime(text, sizeof text, "%Y-%m-%d", std::gmtime(&now));
  return text;
}

template <typename Elapsed>
int Tune(const config::LoadedConfig& base, const std::string& grid_file,
         const std::string& freeze_file, const std::string& config_file,
         const std::vector<std::uint64_t>& seeds, unsigned jobs,
         const std::vector<std::string>& overrides, const deploy::StudyProvenance& prov,
         const std::string& out_dir, bool quiet, const Elapsed& elapsed) {
  const deploy::TuneGrid grid = deploy::LoadTuneGrid(grid_file);
  for (const auto s : seeds) {
    if (s >= 1 && s <= 100) {
      std::cerr << "warning: tuning seed " << s
                << " is one of the default evaluation seeds 1-100\n";
      break;
    }
  }
  const auto r = deploy::RunTune(base, grid, seeds, jobs, quiet ? nullptr : &std::cout);
  auto p = prov;
  p.overrides.push_back("tune grid " + grid_file);
  deploy::WriteTuneCsv(std::filesystem::path(out_dir) / "tune.csv", grid, r, p);
  deploy::PrintTune(std::cout, grid, r, p);
  std::cout << "tune: " << r.evaluations.size() << " candidates x " << seeds.size() << " seeds in "
            << std::fixed << std::setprecision(1) << elapsed() << " s (--jobs " << jobs
            << "); wrote " << out_dir << "/tune.csv\n";
  if (freeze_file.empty()) return 0;
  const std::filesystem::path freeze(freeze_file);
  const auto base_rel = std::filesystem::path(config_file)
                            .lexically_normal()
                            .lexically_relative(freeze.parent_path().empty()
                                                    ? std::filesystem::path(".")
                                                    : freeze.parent_path().lexically_normal());
  std::ostringstream header;
  header << "# Frozen study model, written by the tuning search:\n"
         << "#   brids_study --config " << config_file << " --tune " << grid_file
         << " --first-seed " << seeds.front() << " --seeds " << seeds.size();
  for (const auto& o : overrides) header << " --set " << o;
  header << " --freeze " << freeze_file << "\n"
         << "# coordinate descent over the grid's factors on seeds " << deploy::SeedListText(seeds)
         << " (not the evaluation seeds 1-100), " << r.evaluations.size() << " candidates, "
         << r.passes_run << " passes; objective: mean over {";
  for (std::size_t a = 0; a < grid.arms.size(); ++a) header << (a ? ", " : "") << grid.arms[a];
  header << "} of the last episode's mean arrival (non-arrivals = the cap) = " << std::fixed
         << std::setprecision(1) << r.best_objective << " on those seeds.\n"
         << "# commit " << prov.commit << ", " << Today()
         << ". Insect model and herder untouched (they come from the base).\n"
         << "# Chosen:";
  for (std::size_t f = 0; f < grid.factors.size(); ++f) {
    header << " " << grid.factors[f].name << "=" << r.best[f];
  }
  header << " (alternative indices, 0-based, in the grid's order).\n\n";
  const std::string text =
      deploy::FrozenConfigText(grid, r.best, overrides, base_rel.string(), header.str());
  std::ofstream out(freeze);
  if (!(out << text)) throw std::runtime_error(freeze_file + ": cannot write");
  out.close();
  config::LoadConfig(freeze, {}, config::Deployment::kInProcess);  // it must load on its own
  std::cout << "froze the chosen parameters into " << freeze_file << "\n";
  return 0;
}

int Run(int argc, char** argv) {
  CLI::App app{"Run the thesis protocol over many seeds for every merge strategy and reward kind."};
  brids::config::SetHelpFooter(
      app,
      "brids_study --config deploy/config/study_thesis.pbtxt --seeds 100 --jobs 2 --figures "
      "docs/figures\n"
      "brids_study --config deploy/config/study_thesis.pbtxt --seeds 30 --arms "
      "none,score_weighted\n"
      "brids_study --config deploy/config/study_thesis.pbtxt --sweep --jobs 2\n"
      "brids_study --config deploy/config/study_thesis.pbtxt --tune "
      "deploy/experiment/tune_grid.txt --jobs 2 --freeze deploy/config/study_frozen.pbtxt\n"
      "brids_study --config deploy/config/study_frozen.pbtxt --set episode.episodes=30 --arms "
      "'*/fuzzy'",
      "0 ok; 1 runtime failure; 2 bad flags or config (one line naming the file:line:col or "
      "flag).");
  std::string config_file;
  std::string out_dir = "out/study";
  std::string figures_dir;
  std::string arms_filter;
  std::vector<std::string> overrides;
  std::uint64_t seeds = 100;
  std::uint64_t first_seed = 1;
  unsigned jobs = 1;
  bool sweep = false;
  bool quiet = false;
  std::string tune_grid;
  std::string freeze_file;
  std::vector<std::string> variants;
  bool greedy = false;
  std::uint32_t share_every = 0;
  double herder_factor = 1.1;
  double success_aim = 0.97;
  app.add_option("--config", config_file, "base config (protobuf text)")->required();
  app.add_option("--seeds", seeds, "number of run seeds (default 100; sweep: 50)");
  app.add_option("--first-seed", first_seed,
                 "first run seed (default 1; sweep: 1001, disjoint from the evaluation seeds)");
  app.add_option("--jobs", jobs, "worker threads (results do not depend on it)");
  app.add_option("--set", overrides, "override a base config field: dotted.path=value");
  app.add_option("--arms", arms_filter,
                 "comma-separated arm names, '*/fuzzy' for every fuzzy-reward arm (default: all)");
  app.add_option("--out", out_dir, "directory for the CSVs (default out/study)");
  app.add_option("--figures", figures_dir, "also draw the figures (PNG) into this directory");
  app.add_option("--variant", variants,
                 "a learner variant crossed with every arm, 'NAME:dotted.path=value;...' "
                 "(repeatable; arms are named stem/reward+NAME)");
  app.add_flag("--greedy", greedy,
               "greedy evaluation episode after every training episode "
               "(learning.evaluation.greedy_after_episode): arms 'A@greedy' beside every arm A");
  app.add_option("--share-every", share_every,
                 "also score and merge every K iterations within an episode, expertise on the "
                 "window (sharing.every_iterations=K)");
  app.add_flag("--sweep", sweep, "run the sensitivity sweep instead of the study");
  app.add_option("--tune", tune_grid,
                 "run the tuning search of this grid file instead of the study (seeds default "
                 "1001-1100, disjoint from the evaluation seeds)");
  app.add_option("--freeze", freeze_file,
                 "with --tune: write the chosen parameters as a config file amending --config");
  app.add_option("--herder-factor", herder_factor,
                 "learned arrival is compared with this times the hand-coded reference's "
                 "(default 1.1, the issue's aim)");
  app.add_option("--success-aim", success_aim,
                 "report the first episode whose success rate reaches this (default 0.97)");
  app.add_flag("--quiet", quiet, "no tables on stdout");
  if (const auto status = brids::config::ParseCommandLine(app, argc, argv)) return *status;
  if (sweep || !tune_grid.empty()) {
    if (app.count("--seeds") == 0) seeds = sweep ? 50 : 100;
    if (app.count("--first-seed") == 0) first_seed = 1001;
  }
  if (sweep && !tune_grid.empty())
    throw config::ConfigError("--sweep and --tune exclude each other");
  if (!freeze_file.empty() && tune_grid.empty()) throw config::ConfigError("--freeze needs --tune");
  if (greedy) overrides.push_back("learning.evaluation.greedy_after_episode=true");
  if (share_every > 0) overrides.push_back("sharing.every_iterations=" + std::to_string(share_every));
  const config::LoadedConfig base =
      config::LoadConfig(config_file, overrides, config::Deployment::kInProcess);
  const auto seed_list = deploy::SeedRange(first_seed, seeds);
  const auto prov = deploy::StudyProvenance::Of(config_file, seed_list, overrides);
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };

  if (sweep) {
    const auto rows = deploy::RunSweep(base, deploy::DefaultSweep(), seed_list, jobs);
    deploy::WriteSweepCsv(std::filesystem::path(out_dir) / "sweep.csv", rows, prov);
    if (!quiet) deploy::PrintSweep(std::cout, rows, prov);
    std::cout << "sweep: " << rows.size() << " variants x " << seeds << " seeds in " << std::fixed
              << std::setprecision(1) << elapsed() << " s (--jobs " << jobs << "); wrote "
              << out_dir << "/sweep.csv\n";
    return 0;
  }

  if (!tune_grid.empty())
    return Tune(base, tune_grid, freeze_file, config_file, seed_list, jobs, overrides, prov,
                out_dir, quiet, elapsed);

  deploy::StudyOptions options;
  options.seeds = seed_list;
  options.jobs = jobs;
  std::vector<deploy::Variant> parsed;
  for (const auto& v : variants) parsed.push_back(deploy::ParseVariant(v));
  const deploy::StudyResult result =
      deploy::RunStudy(base, deploy::CrossVariants(SelectArms(arms_filter), parsed), options);
  const double study_s = elapsed();
  deploy::WriteStudyCsvs(out_dir, result, prov);

  // Single traced runs for the trajectory figures and the policy picture: the first seed,
  // score-weighted sharing with the fuzzy and with the normal reward.
  std::vector<deploy::TracedRun> traced;
  for (const auto& a : deploy::DefaultArms()) {
    if (a.name == "score_weighted/fuzzy" || a.name == "score_weighted/normal") {
      traced.push_back(deploy::TraceRun(base, a, seed_list.front()));
    }
  }
  deploy::WriteTrajectoryCsv(std::filesystem::path(out_dir) / "trajectory.csv", traced, prov);
  if (!traced.empty()) {
    deploy::WritePolicyCsv(std::filesystem::path(out_dir) / "policy.csv", traced.front(), base,
                           prov);
  }
  const auto reference = deploy::ReferenceName(deploy::HandCodedReference(base.config.world()));
  const auto match = deploy::MatchHerder(result, reference, herder_factor);
  deploy::WriteHerderMatchCsv(std::filesystem::path(out_dir) / "herder_match.csv", match,
                              herder_factor, prov);
  if (!quiet) {
    deploy::PrintStudy(std::cout, result, prov);
    deploy::PrintHerderMatch(std::cout, match, herder_factor, success_aim);
  }
  std::cout << "\nstudy: " << result.arms.size() << " arms x " << seeds << " seeds in "
            << std::fixed << std::setprecision(2) << study_s << " s wall time (--jobs " << jobs
            << "); wrote " << out_dir << "/{runs,agents,agent_scores,arrival,distance,paired,"
            << "per_iteration,herder_match,trajectory,policy}.csv\n";
  if (!figures_dir.empty()) {
    const auto written = plots::PlotStudy(out_dir, figures_dir);
    for (const auto& f : written) std::cout << "figure " << f.string() << "\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  brids::coordinator::KeepFreedHeap();
  try {
    return Run(argc, argv);
  } catch (const brids::config::ConfigError& e) {  // a bad .fis too (fuzzy::FuzzyError)
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}
