// What the benchmarks and the soak run read about running processes from Linux /proc: a
// process's children (the nodes brids_launch started), their program names and resident-set
// figures, and the machine's load average. Every function returns an empty value for a
// process that is gone; none throws.
#pragma once

#include <sys/types.h>

#include <array>
#include <string>
#include <string_view>
#include <vector>

namespace brids::procfs {

// The children of process 'pid' (/proc/<pid>/task/<tid>/children of every thread).
std::vector<pid_t> Children(pid_t pid);

// argv[0] of 'pid' without its directory; "" if the process is gone.
std::string ProgramName(pid_t pid);

// The BRIDS node kind of 'pid': its program name without the "brids_" prefix ("agent",
// "simulator", ...); other programs keep their name; "" if the process is gone.
std::string NodeKind(pid_t pid);

// A "<field>:  N kB" line of /proc/<pid>/status ('field' e.g. "VmRSS", "VmHWM") in KiB; -1 if
// the process is gone or has no such line.
long StatusKib(pid_t pid, std::string_view field);

// The 1, 5 and 15 minute load averages (/proc/loadavg); zeros if unreadable.
std::array<double, 3> LoadAverage();

}  // namespace brids::procfs
