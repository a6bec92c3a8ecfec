// Figures of BRIDS experiments drawn with gnuplot (pngcairo) from the CSV files the study and
// the runners write: the plotting code of the study, the main job, replay and the README.
// Each function reads CSVs (the '#' provenance lines become a label on the figure) and writes
// one PNG; gnuplot is run as a child process reading the script on its standard input.
// Errors (gnuplot missing, no pngcairo, unreadable CSV) throw std::runtime_error naming the
// figure.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace brids::plots {

// The provenance of a CSV ("config=... commit=... seeds=...") from its '#' lines.
std::string ProvenanceLabel(const std::filesystem::path& csv);

// The distinct values of the first column (arm names) of a CSV, in order of appearance.
std::vector<std::string> ArmsOf(const std::filesystem::path& csv);

// The arena drawn under trajectories (mm): its size, the goal and the arrival circle.
struct ArenaGeometry {
  double width_mm = 2200;
  double height_mm = 1800;
  double goal_x_mm = 1500;
  double goal_y_mm = 1000;
  double arrival_radius_mm = 20;
};

// Figs. 3.8-3.9: trajectories over the arena (one panel per traced arm) of 'episode'.
// trajectory.csv columns: arm, seed, episode, iteration, insect x, y, robot 1 x, y, ...,
// distance_mm (the study's and brids_plot log's format).
void PlotTrajectory(const std::filesystem::path& trajectory_csv, std::uint32_t episode,
                    const std::filesystem::path& png, const ArenaGeometry& arena = {});
// Fig. 3.9: insect-goal distance per iteration of the traced runs in 'episode'.
void PlotDistanceTrace(const std::filesystem::path& trajectory_csv, std::uint32_t episode,
                       const std::filesystem::path& png);
// Fig. 3.10: mean distance per iteration (over seeds), one panel per arm, a line per episode;
// 'reference' (e.g. "herder", may be empty) is drawn dashed in every panel.
void PlotEpisodesPerArm(const std::filesystem::path& per_iteration_csv,
                        const std::vector<std::string>& arms, const std::string& reference,
                        std::uint32_t episodes, const std::filesystem::path& png);
// Fig. 3.11: arrival iteration and mean distance per episode with 95 % CI bars.
void PlotEpisodeIntervals(const std::filesystem::path& arrival_csv,
                          const std::filesystem::path& distance_csv,
                          const std::vector<std::string>& arms, const std::filesystem::path& png);
// Each agent's expertise score (mean and 95 % CI over seeds) and merge weight per episode, a
// panel per arm (agent_scores.csv of the study): where heterogeneous agents are told apart.
void PlotAgentScores(const std::filesystem::path& agent_scores_csv,
                     const std::vector<std::string>& arms, const std::filesystem::path& png);
// The learned greedy policy over states (policy.csv of the study).
void PlotPolicy(const std::filesystem::path& policy_csv, const std::filesystem::path& png);

// One run's episodes (episodes.csv of the main job or brids_inprocess): arrival iteration and
// mean insect-goal distance per episode, and each agent's expertise score and merge weight.
void PlotRunEpisodes(const std::filesystem::path& episodes_csv, const std::filesystem::path& png);

// All figures of a study output directory ('csv_dir' as written by brids_study) into
// 'out_dir' (agent_scores_fuzzy.png when agent_scores.csv is there); returns the PNGs written.
std::vector<std::filesystem::path> PlotStudy(const std::filesystem::path& csv_dir,
                                             const std::filesystem::path& out_dir);

}  // namespace brids::plots
