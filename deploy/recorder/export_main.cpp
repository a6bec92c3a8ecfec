// brids_export LOG OUT_DIR: a session log as CSV, one file per topic (log_export.hpp).
#include <CLI/CLI.hpp>
#include <iostream>

#include "deploy/recorder/log_export.hpp"
#include "idl/config/command_line.hpp"

int main(int argc, char** argv) {
  CLI::App app("brids_export: a BRIDS session log (brids_recorder) as CSV, one file per topic");
  std::string log, out_dir;
  std::vector<std::string> topics;
  bool quiet = false;
  app.add_option("log", log, "the session log")->required()->check(CLI::ExistingFile);
  app.add_option("out_dir", out_dir, "directory for the CSV files")->required();
  app.add_option("--topics", topics, "export only these topics (default: all)")->delimiter(',');
  app.add_flag("-q,--quiet", quiet, "print nothing but errors");
  brids::config::SetHelpFooter(
      app,
      "brids_export out/session.log out/session\n"
      "brids_export out/session.log out/poses --topics brids/pose,brids/frame",
      "0 written; 1 a file could not be written; 2 bad command line or not a BRIDS log.",
      "Damaged frames are skipped with a warning naming the file and byte offset.");
  if (const auto status = brids::config::ParseCommandLine(app, argc, argv)) return *status;
  brids::record::LogContents contents;
  try {
    contents = brids::record::ReadLog(
        log, [](const std::string& w) { std::cerr << "warning: " << w << "\n"; });
  } catch (const brids::record::LogError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  if (const std::string bad =
          brids::record::CheckTopicSelection(topics, brids::record::TopicNames(contents.header));
      !bad.empty()) {
    std::cerr << "error: --topics: " << bad << " in " << log << "\n";
    return 2;
  }
  try {
    for (const auto& f : brids::record::ExportCsv(contents, log, out_dir, topics)) {
      if (!quiet) std::cout << "wrote " << f.string() << "\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
