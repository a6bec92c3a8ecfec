#include "tests/procfs/procfs.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>

namespace brids::procfs {

namespace fs = std::filesystem;

namespace {
std::string Dir(pid_t pid) { return "/proc/" + std::to_string(pid); }
}  // namespace

std::vector<pid_t> Children(pid_t pid) {
  std::vector<pid_t> out;
  std::error_code ec;
  for (const auto& task : fs::directory_iterator(Dir(pid) + "/task", ec)) {
    std::ifstream in(task.path() / "children");
    for (pid_t child; in >> child;) out.push_back(child);
  }
  return out;
}

std::string ProgramName(pid_t pid) {
  std::ifstream cmdline(Dir(pid) + "/cmdline");
  std::string argv0;
  std::getline(cmdline, argv0, '\0');
  return fs::path(argv0).filename().string();
}

std::string NodeKind(pid_t pid) {
  const std::string name = ProgramName(pid);
  constexpr std::string_view kPrefix = "brids_";
  return name.rfind(kPrefix, 0) == 0 ? name.substr(kPrefix.size()) : name;
}

long StatusKib(pid_t pid, std::string_view field) {
  std::ifstream status(Dir(pid) + "/status");
  const std::string prefix = std::string(field) + ":";
  for (std::string line; std::getline(status, line);) {
    if (line.rfind(prefix, 0) != 0) continue;
    long kib = -1;
    std::istringstream(line.substr(prefix.size())) >> kib;
    return kib;
  }
  return -1;
}

std::array<double, 3> LoadAverage() {
  std::array<double, 3> load{};
  std::ifstream in("/proc/loadavg");
  in >> load[0] >> load[1] >> load[2];
  return in ? load : std::array<double, 3>{};
}

}  // namespace brids::procfs
