// What a benchmark reads about the threads of its processes: voluntary context switches (a
// thread blocked, then was woken: one wake-up) and CPU time, from /proc/<pid>/task/*/status and
// schedstat. Both hardly depend on what else the machine runs, unlike a latency. Zero for a
// process that is gone.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace brids::bench {

struct TaskUsage {
  double switches = 0;  // voluntary context switches, every thread
  double cpu_ns = 0;    // time on a CPU, every thread

  TaskUsage& operator+=(const TaskUsage& o) {
    switches += o.switches;
    cpu_ns += o.cpu_ns;
    return *this;
  }
};

inline TaskUsage UsageOf(pid_t pid) {
  TaskUsage u;
  std::error_code ec;
  for (const auto& t :
       std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/task", ec)) {
    std::ifstream status(t.path() / "status");
    for (std::string line; std::getline(status, line);) {
      if (line.rfind("voluntary_ctxt_switches:", 0) == 0) u.switches += std::stod(line.substr(24));
    }
    double ns = 0;
    if (std::ifstream(t.path() / "schedstat") >> ns) u.cpu_ns += ns;
  }
  return u;
}

inline TaskUsage UsageOf(const std::vector<pid_t>& pids) {
  TaskUsage u;
  for (const pid_t p : pids) u += UsageOf(p);
  return u;
}

}  // namespace brids::bench
