// The coordinator's checkpoint (idl/record/checkpoint.proto): an append-only file of durable
// frames (idl/record/durable_file.hpp), one per completed episode — its record (outcome,
// every accounted learner's statistics, score and weight, the absent learners) and the merged
// tables published after it. Appended and fsync'ed before the episode is published, so a
// coordinator killed at any moment leaves every completed episode on disk exactly once.
// There is no random stream to keep: episode seeds are derived from (run seed, episode).
// A plain library: no DDS, no clock.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "coordinator/coordinator.hpp"

namespace brids::coordinator {

// Which run a checkpoint belongs to.
struct RunIdentity {
  std::string config_file;
  std::uint64_t seed = 0;
  std::string strategy;
  std::uint32_t agents = 0;
  std::uint32_t iterations = 0;
  std::uint32_t episodes = 0;
  static RunIdentity Of(const config::LoadedConfig& cfg);
  friend bool operator==(const RunIdentity&, const RunIdentity&) = default;
};

struct CheckpointedEpisode {
  EpisodeRecord record;
  std::vector<MergedTable> merged;  // as published after it (empty when it did not share)
};

struct Checkpoint {
  std::vector<CheckpointedEpisode> episodes;  // 1..k, in order
  std::vector<std::string> warnings;          // what was skipped, one line each
};

inline constexpr char kCheckpointMagic[8] = {'B', 'R', 'I', 'D', 'S', 'C', 'K', 'P'};

// Starts the checkpoint of a new run: 'file' replaced (atomically) by an empty checkpoint.
// Throws std::runtime_error naming the file.
void ResetCheckpoint(const std::filesystem::path& file);

// Appends 'episode' of 'run' to 'file' (durable on return). Throws std::runtime_error naming
// the file.
void AppendCheckpoint(const std::filesystem::path& file, const RunIdentity& run,
                      const CheckpointedEpisode& episode);

// Reads the checkpoint of 'run' from 'file' (a missing file: nothing). Loads the longest run of
// good records for episodes 1, 2, ...: a torn or corrupt record (a kill mid-write, a flipped
// byte), a record that does not decode, one of another run or out of order is not loaded; each
// gives a warning "FILE: offset N: why" (also to 'warn'). A file that is not a checkpoint (no
// magic) is one warning and nothing loaded.
Checkpoint LoadCheckpoint(const std::filesystem::path& file, const RunIdentity& run,
                          const std::function<void(const std::string&)>& warn = {});

}  // namespace brids::coordinator
