// Figures of a recorded session (a brids_recorder MCAP recording): the recording is turned into the
// CSVs the study's figures are drawn from (trajectory.csv, policy.csv, same columns) and drawn with
// the same plotting code (plots.hpp), so a live run and a study look alike.
#pragma once

#include <filesystem>
#include <optional>
#include <vector>

#include "deploy/plots/plots.hpp"
#include "deploy/recorder/session.hpp"

namespace brids::plots {

struct LogFigureOptions {
  std::optional<std::uint32_t> episode;  // trajectory and distance figures; default the last
  std::int32_t policy_agent = 1;         // whose merged table the policy picture shows
};

// trajectory.csv (every recorded frame of brids/pose: insect, robots 1..N, insect-goal
// distance from the recorded config's goal) and, when a merged table of 'policy_agent' was
// recorded, policy.csv (its last one, with that agent's visit counts if recorded), into
// 'dir'; then trajectory.png, distance_trace.png and policy.png. Returns the files written.
// Throws std::runtime_error (record::SessionError) naming the recording or the figure.
std::vector<std::filesystem::path> PlotLog(const std::filesystem::path& log,
                                           const std::filesystem::path& dir,
                                           const LogFigureOptions& options = {});

}  // namespace brids::plots
