// Printing and writing the results of a run: the per-episode table and CSV, with provenance.
#pragma once

#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include "coordinator/coordinator.hpp"

namespace brids::coordinator {

struct Provenance {
  std::string config_file;
  std::string commit;  // from BRIDS_COMMIT (set by ./brids), "unknown" otherwise
  std::uint64_t seed = 0;
  std::vector<std::string> overrides;
  static Provenance Of(const std::string& config_file, std::uint64_t seed,
                       const std::vector<std::string>& overrides);
};

// A row per episode (arrival, mean distance, each agent's score / weight or "absent"), then a
// line for each episode with absent agents (and why) or interrupted attempts, naming them.
void PrintEpisodeTable(std::ostream& out, const std::vector<EpisodeRecord>& episodes,
                       std::uint32_t iterations_cap);
// One row per episode and scored agent, with its unobserved frames and remark, and the
// episode's absent agents with their reasons ("3 (why); 4 (why)"; text cells quoted); '#'
// comment lines carry the provenance. Throws
// std::runtime_error naming the file if it cannot be written.
void WriteEpisodeCsv(const std::filesystem::path& file, const Provenance& p,
                     const std::vector<EpisodeRecord>& episodes);
// The run summary as one JSON object (for --json).
std::string EpisodesJson(const Provenance& p, const std::vector<EpisodeRecord>& episodes);

}  // namespace brids::coordinator
