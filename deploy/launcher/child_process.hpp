// What the launcher's child processes (the nodes, iceoryx's RouDi) share: how a child is set up
// between fork and exec, and how its wait status reads in a log line.
#pragma once

#include <string>
#include <vector>

namespace brids::launcher {

// In the child, after fork (and after its stdout and stderr are redirected): never outlive the
// launcher (PR_SET_PDEATHSIG), default SIGINT/SIGTERM/SIGPIPE, nothing blocked, then exec
// 'argv' (PATH lookup). If exec fails: "cannot execute <argv[0]>: <reason>" on stderr, exit 127.
[[noreturn]] void ExecChild(std::vector<std::string>& argv);

// A waitpid status as "exited with status N", "killed by signal <name>" or "stopped".
std::string DescribeStatus(int status);

}  // namespace brids::launcher
