// Tables and CSV files of a study (thesis tables 3.4 and 3.5 with intervals, success rates,
// paired comparisons), and the single-run traces the figures need (trajectory, learned greedy
// policy). Every file and table starts with its provenance: config, commit, seed list.
#pragma once

#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include "agents/learning/q_table.hpp"
#include "deploy/experiment/study.hpp"
#include "idl/core/geometry.hpp"

namespace brids::deploy {

struct StudyProvenance {
  std::string config_file;
  std::string commit;  // from BRIDS_COMMIT, "unknown" otherwise
  std::vector<std::uint64_t> seeds;
  std::vector<std::string> overrides;  // applied to the base config for every arm
  // Reads BRIDS_COMMIT from the environment.
  static StudyProvenance Of(const std::string& config_file, std::vector<std::uint64_t> seeds,
                            std::vector<std::string> overrides);
  // "# key=value" lines.
  [[nodiscard]] std::string CommentLines() const;
};

// "1-100" / "1-3,7,9-10": a seed list in ranges.
std::string SeedListText(const std::vector<std::uint64_t>& seeds);

// The pairs compared: every pair of learned arms with the same reward suffix, fuzzy vs normal
// for each strategy, and every learned arm against the herder.
std::vector<std::pair<std::size_t, std::size_t>> ComparisonPairs(const StudyResult& r);

// Tables 3.4 / 3.5 (mean +- 95 % CI, success rate) and the last episode's paired
// comparisons of the thesis ordering.
void PrintStudy(std::ostream& out, const StudyResult& r, const StudyProvenance& p);

// Writes runs.csv (every arm, seed, episode), agents.csv (every learned arm, seed, episode and
// agent: expertise score, merge weight, reward statistics), agent_scores.csv (their means with
// intervals per arm, episode and agent), arrival.csv (table 3.4), distance.csv
// (table 3.5), paired.csv (every comparison pair and episode), per_iteration.csv (mean
// distance per iteration over seeds) into 'dir'. Throws std::runtime_error naming the file.
void WriteStudyCsvs(const std::filesystem::path& dir, const StudyResult& r,
                    const StudyProvenance& p);

// One traced run of an arm (figs. 3.8-3.9, the policy picture).
struct TracedRun {
  std::string arm;
  std::uint64_t seed = 0;
  struct Frame {
    std::uint32_t episode, iteration;
    Vec2 insect;
    std::vector<Vec2> robots;
    double distance;
  };
  std::vector<Frame> frames;
  std::vector<agents::QTable> final_tables;
};

TracedRun TraceRun(const config::LoadedConfig& base, const Arm& arm, std::uint64_t seed);

// trajectory.csv: arm, seed, episode, iteration, insect x/y, robot x/y..., distance.
void WriteTrajectoryCsv(const std::filesystem::path& file, const std::vector<TracedRun>& runs,
                        const StudyProvenance& p);

// policy.csv: the greedy action of agent 1's final table over the states with the goal
// bearing bin 0 (goal straight ahead, +x): one arrow per (distance bin, robot bearing bin) at
// the robot's place relative to the insect, with its visit count.
void WritePolicyCsv(const std::filesystem::path& file, const TracedRun& run,
                    const config::LoadedConfig& base, const StudyProvenance& p);

}  // namespace brids::deploy
