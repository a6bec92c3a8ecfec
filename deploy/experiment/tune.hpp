// The tuning search behind the frozen study config (issue 4's aim): a coordinate descent over a
// committed grid of model choices (deploy/experiment/tune_grid.txt), run on seeds that are not
// the evaluation seeds. The objective is the mean arrival iteration at the last episode
// (non-arrivals counted as the cap), averaged over the grid's objective arms; every candidate
// runs those arms on the same seeds, so candidates are compared on paired runs.
//
// Search: start from every factor's first alternative; in each pass visit the factors in file
// order and try each other alternative with the rest held; move to a candidate when it lowers
// the objective by more than 'min_gain'; stop after a pass without a move or after 'passes'
// passes. Candidates already evaluated are not run again. A pure function of (base config,
// grid, seeds): the evaluation order and every tie-break are fixed, and RunStudy does not
// depend on the number of threads.
//
// Herder match: per arm and episode, the learned mean arrival against 1.1x the hand-coded
// herder's on the same seeds (the paired difference learned - 1.1 x herder with its interval).
#pragma once

#include <filesystem>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "deploy/experiment/study.hpp"
#include "deploy/experiment/study_report.hpp"

namespace brids::deploy {

// One factor of the grid: a name and its alternatives, each a list of config overrides.
struct TuneFactor {
  std::string name;
  std::vector<std::vector<std::string>> alternatives;
};

struct TuneGrid {
  std::vector<std::string> arms;  // objective arms (DefaultArms names), averaged
  unsigned passes = 3;
  double min_gain = 0.0;  // iterations; a move must lower the objective by more than this
  std::vector<TuneFactor> factors;
};

// Parses the grid text (see deploy/experiment/tune_grid.txt for the format). Throws
// config::ConfigError naming 'where' and the line.
TuneGrid ParseTuneGrid(const std::string& text, const std::string& where);
TuneGrid LoadTuneGrid(const std::filesystem::path& file);

// A candidate: one alternative index per factor.
using TuneChoice = std::vector<std::size_t>;

// The overrides of a choice, factors in grid order.
std::vector<std::string> ChoiceOverrides(const TuneGrid& grid, const TuneChoice& choice);

struct TuneEvaluation {
  TuneChoice choice;
  unsigned pass = 0;       // 0 = the start point
  std::string moved;       // the factor varied from the incumbent ("" for the start point)
  double objective = 0.0;  // mean over objective arms of the last episode's mean arrival
  bool accepted = false;   // became the incumbent
  std::vector<EpisodeSummary> arms;  // last episode, per objective arm
};

struct TuneResult {
  TuneChoice best;
  double best_objective = 0.0;
  std::vector<TuneEvaluation> evaluations;  // in evaluation order
  unsigned passes_run = 0;
};

// Coordinate descent with an injected evaluator (the objective of a choice; lower is better).
// 'evaluate' fills objective and arms of the evaluation it is given.
using TuneEvaluator = std::function<void(TuneEvaluation&)>;
TuneResult CoordinateDescent(const TuneGrid& grid, const TuneEvaluator& evaluate);

// The search on a study: every candidate runs grid.arms (without references) on 'seeds'.
TuneResult RunTune(const config::LoadedConfig& base, const TuneGrid& grid,
                   const std::vector<std::uint64_t>& seeds, unsigned jobs,
                   std::ostream* progress = nullptr);

void PrintTune(std::ostream& out, const TuneGrid& grid, const TuneResult& r,
               const StudyProvenance& p);
void WriteTuneCsv(const std::filesystem::path& file, const TuneGrid& grid, const TuneResult& r,
                  const StudyProvenance& p);

// The frozen config text: 'header' (comment lines), base: 'base_file', then 'base_overrides'
// (the search's --set) and every factor's chosen overrides as text-format fields. Throws
// config::ConfigError for an override that does not apply.
std::string FrozenConfigText(const TuneGrid& grid, const TuneChoice& choice,
                             const std::vector<std::string>& base_overrides,
                             const std::string& base_file, const std::string& header);

// Herder match ---------------------------------------------------------------------------------

struct HerderMatch {
  std::string arm;
  std::uint32_t episode = 0;  // 1-based
  double learned_mean = 0.0;  // mean arrival (non-arrivals = cap)
  double herder_mean = 0.0;
  double ratio = 0.0;  // learned_mean / herder_mean
  Interval excess;     // learned - factor x herder, paired over seeds
  double success_rate = 0.0;
};

// Per learned arm and episode: the comparison with 'factor' x the arm named 'herder'. Throws
// std::invalid_argument when the herder arm is missing or the seed counts differ.
std::vector<HerderMatch> MatchHerder(const StudyResult& r, const std::string& herder,
                                     double factor);

// The first episode whose learned mean is within factor x the herder's (excess.mean <= 0), the
// first where the whole interval is (excess.hi() <= 0), and the first whose success rate is at
// least 'success'; 0 when none.
struct FirstMatch {
  std::uint32_t mean_within = 0;
  std::uint32_t interval_within = 0;
  std::uint32_t success_reached = 0;
};
FirstMatch FirstHerderMatch(const std::vector<HerderMatch>& rows, const std::string& arm,
                            double success = 0.97);

// herder_match.csv: every arm and episode, with the provenance lines.
void WriteHerderMatchCsv(const std::filesystem::path& file, const std::vector<HerderMatch>& rows,
                         double factor, const StudyProvenance& p);
void PrintHerderMatch(std::ostream& out, const std::vector<HerderMatch>& rows, double factor,
                      double success = 0.97);

}  // namespace brids::deploy
