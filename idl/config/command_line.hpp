// The command-line shape of every BRIDS program (nodes through idl/dds/node_runtime, tools
// directly): --help ends with examples, one command per line, then the exit codes; a bad
// command line is one error line on stderr and status 2.
#pragma once

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>

namespace brids::config {

inline constexpr int kExitUsage = 2;

// Sets app's footer: "Examples:" with each line of 'examples' indented, then 'notes' (if
// any), then "Exit codes: " and 'exit_codes'.
inline void SetHelpFooter(CLI::App& app, std::string_view examples, std::string_view exit_codes,
                          std::string_view notes = {}) {
  std::string footer = "Examples:\n";
  for (std::size_t at = 0; at < examples.size();) {
    const auto end = std::min(examples.find('\n', at), examples.size());
    if (end > at) footer += "  " + std::string(examples.substr(at, end - at)) + "\n";
    at = end + 1;
  }
  if (!notes.empty()) footer += std::string(notes) + "\n";
  app.footer(footer + "Exit codes: " + std::string(exit_codes));
}

// Parses the command line: nullopt to go on, else the status to exit with: 0 after --help;
// kExitUsage after a bad command line, reported on stderr in one line ("brids_x: what is
// wrong (see brids_x --help)").
inline std::optional<int> ParseCommandLine(CLI::App& app, int argc, const char* const* argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string program = argc > 0 && argv[0] != nullptr ? argv[0] : "brids";
    program = program.substr(program.rfind('/') + 1);
    std::string what = e.what();
    std::replace(what.begin(), what.end(), '\n', ' ');
    std::fprintf(stderr, "%s: %s (see %s --help)\n", program.c_str(), what.c_str(),
                 program.c_str());
    return kExitUsage;
  }
  return std::nullopt;
}

}  // namespace brids::config
