// brids_plot: figures from CSV files written by BRIDS runs, or from a recording (MCAP).
//   brids_plot episodes out/main/episodes.csv out/main/episodes.png
//   brids_plot study out/study docs/figures
//   brids_plot log out/session.mcap out/figures [--episode N] [--agent A]
// Exit codes: 0 written; 2 bad command line; 1 the figure could not be drawn.
#include <CLI/CLI.hpp>
#include <iostream>
#include <string>

#include "deploy/plots/log_figures.hpp"
#include "deploy/plots/plots.hpp"
#include "idl/config/command_line.hpp"

int main(int argc, char** argv) {
  CLI::App app("brids_plot: figures (gnuplot, PNG) from BRIDS CSV files or a recording");
  app.require_subcommand(1);
  std::string in, out;
  auto* episodes = app.add_subcommand(
      "episodes", "one run's episodes (arrival, mean distance, scores and weights)");
  episodes->add_option("episodes_csv", in, "episodes.csv of the main job / brids_inprocess")
      ->required();
  episodes->add_option("png", out, "the figure to write")->required();
  auto* study = app.add_subcommand("study", "every figure of a brids_study output directory");
  study->add_option("csv_dir", in, "the study's CSV directory")->required();
  study->add_option("out_dir", out, "where the PNGs go")->required();
  auto* log = app.add_subcommand(
      "log", "trajectory, distance per iteration and policy of a recorded session");
  brids::plots::LogFigureOptions options;
  std::uint32_t episode = 0;
  log->add_option("log", in, "the MCAP recording (brids_recorder --output)")
      ->required()
      ->check(CLI::ExistingFile);
  log->add_option("out_dir", out, "where the CSVs and PNGs go")->required();
  log->add_option("--episode", episode, "the episode to draw (default: the last recorded)");
  log->add_option("--agent", options.policy_agent, "whose merged table the policy shows");
  bool quiet = false;
  app.add_flag("-q,--quiet", quiet, "print nothing but errors");
  brids::config::SetHelpFooter(app,
                               "brids_plot episodes out/main/episodes.csv out/main/episodes.png\n"
                               "brids_plot study out/study docs/figures\n"
                               "brids_plot log out/session.mcap out/figures --episode 5",
                               "0 written; 1 a figure could not be drawn (gnuplot missing, bad "
                               "input file); 2 bad command line.");
  if (const auto status = brids::config::ParseCommandLine(app, argc, argv)) return *status;
  try {
    std::vector<std::filesystem::path> written;
    if (*episodes) {
      brids::plots::PlotRunEpisodes(in, out);
      written.emplace_back(out);
    } else if (*study) {
      written = brids::plots::PlotStudy(in, out);
    } else {
      if (episode > 0) options.episode = episode;
      written = brids::plots::PlotLog(in, out, options);
    }
    if (!quiet) {
      for (const auto& f : written) std::cout << "wrote " << f.string() << "\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
