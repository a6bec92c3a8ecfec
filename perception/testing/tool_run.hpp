// Test helper: the perception tools (brids_render, brids_calibrate, brids_track_offline) run as
// a user runs them, each test process in a scratch directory of its own (CTest runs each case
// as its own process, possibly in parallel).
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "idl/core/file_bytes.hpp"

namespace brids::perception::testing {

// BRIDS_BINARY_DIR/test_tmp/<prefix>_<pid>, created.
inline std::filesystem::path ScratchDir(const std::string& prefix) {
  const auto d = std::filesystem::path(BRIDS_BINARY_DIR) / "test_tmp" /
                 (prefix + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d;
}

struct ToolRun {
  int status = -1;     // exit status, -1 when killed
  std::string output;  // stdout and stderr
};

// Runs the program 'path' with 'args' (a shell command line), its output to 'log'.
inline ToolRun RunProgram(const std::filesystem::path& path, const std::string& args,
                          const std::filesystem::path& log) {
  const std::string cmd = path.string() + " " + args + " > " + log.string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, ReadFileBytes(log).value_or("")};
}

// Runs BRIDS_BINARY_DIR/bin/'tool' 'args', its output to 'log'.
inline ToolRun RunTool(const std::string& tool, const std::string& args,
                       const std::filesystem::path& log) {
  return RunProgram(std::filesystem::path(BRIDS_BINARY_DIR) / "bin" / tool, args, log);
}

}  // namespace brids::perception::testing
