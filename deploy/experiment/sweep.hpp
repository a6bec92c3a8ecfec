// The sensitivity sweep: which reconstruction choices decide the outcome. Each variant (config
// overrides on the base) runs the thesis arms none / equal / score_weighted (fuzzy reward) and
// the herder on seeds that are NOT the evaluation seeds; a row reports the last episode.
#pragma once

#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include "deploy/experiment/study.hpp"
#include "deploy/experiment/study_report.hpp"

namespace brids::deploy {

struct SweepVariant {
  std::string name;
  std::vector<std::string> overrides;
};

// Bearing frame, initial Q, credit, step, alpha/gamma/epsilon (and decay), insect model
// parameters and noise, ending on arrival, sharing period, reward kind.
std::vector<SweepVariant> DefaultSweep();

struct SweepRow {
  SweepVariant variant;
  EpisodeSummary none, equal, score_weighted, herder;  // at the last episode
  PairedComparison sw_vs_equal, equal_vs_none;         // at the last episode
};

std::vector<SweepRow> RunSweep(const config::LoadedConfig& base,
                               const std::vector<SweepVariant>& variants,
                               const std::vector<std::uint64_t>& seeds, unsigned jobs);

void PrintSweep(std::ostream& out, const std::vector<SweepRow>& rows, const StudyProvenance& p);
void WriteSweepCsv(const std::filesystem::path& file, const std::vector<SweepRow>& rows,
                   const StudyProvenance& p);

}  // namespace brids::deploy
