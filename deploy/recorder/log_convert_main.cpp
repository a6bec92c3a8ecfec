// brids_log_convert OLD.log NEW.mcap: a protobuf session log of an earlier release
// (idl/record/log.proto) as an MCAP recording that brids_replay, brids_export and brids_plot
// read (legacy_log.hpp).
#include <CLI/CLI.hpp>
#include <iostream>

#include "deploy/recorder/legacy_log.hpp"
#include "idl/config/command_line.hpp"

int main(int argc, char** argv) {
  CLI::App app("brids_log_convert: an old BRIDS session log (protobuf, BRIDSLOG) as MCAP");
  std::string in, out;
  app.add_option("log", in, "the old session log")->required()->check(CLI::ExistingFile);
  app.add_option("recording", out, "the MCAP file to write (truncated if it exists)")->required();
  brids::config::SetHelpFooter(
      app, "brids_log_convert out/session.log out/session.mcap",
      "0 converted; 1 the recording could not be written; 2 bad command line or not a BRIDS log.",
      "Damaged frames of the old log are skipped with a warning naming the file and offset.");
  if (const auto status = brids::config::ParseCommandLine(app, argc, argv)) return *status;
  const auto print = [](const std::string& w) { std::cerr << "warning: " << w << "\n"; };
  brids::record::LegacyLog log;
  try {
    log = brids::record::ReadLegacyLog(in, print);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  try {
    const auto r = brids::record::ConvertLegacyLog(log, in, out, print);
    std::cout << "converted " << r.messages << " of " << log.samples.size() << " samples of " << in
              << " to " << out << "\n";
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
