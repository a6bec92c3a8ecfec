// brids_export RECORDING OUT_DIR: an MCAP recording as CSV, one file per topic (csv_export.hpp).
#include <CLI/CLI.hpp>
#include <iostream>

#include "deploy/recorder/csv_export.hpp"
#include "idl/config/command_line.hpp"

int main(int argc, char** argv) {
  CLI::App app("brids_export: a BRIDS recording (brids_recorder, MCAP) as CSV, one file per topic");
  std::string recording, out_dir;
  std::vector<std::string> topics;
  bool quiet = false;
  app.add_option("recording", recording, "the MCAP recording")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("out_dir", out_dir, "directory for the CSV files")->required();
  app.add_option("--topics", topics, "export only these topics (default: all)")->delimiter(',');
  app.add_flag("-q,--quiet", quiet, "print nothing but errors");
  brids::config::SetHelpFooter(
      app,
      "brids_export out/session.mcap out/session\n"
      "brids_export out/session.mcap out/poses --topics brids/pose,brids/frame",
      "0 written; 1 a file could not be written; 2 bad command line or not a BRIDS recording.",
      "A recording cut by a kill is read up to its last whole chunk, with a warning.");
  if (const auto status = brids::config::ParseCommandLine(app, argc, argv)) return *status;
  brids::record::SessionContents contents;
  try {
    contents = brids::record::ReadSession(
        recording, [](const std::string& w) { std::cerr << "warning: " << w << "\n"; });
  } catch (const brids::record::SessionError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  if (const std::string bad =
          brids::record::CheckTopicSelection(topics, brids::record::TopicNames(contents));
      !bad.empty()) {
    std::cerr << "error: --topics: " << bad << " in " << recording << "\n";
    return 2;
  }
  try {
    for (const auto& f : brids::record::ExportCsv(contents, recording, out_dir, topics)) {
      if (!quiet) std::cout << "wrote " << f.string() << "\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
