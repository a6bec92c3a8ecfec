#include "deploy/launcher/roudi.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include "deploy/launcher/child_process.hpp"
#include "idl/dds/shared_memory.hpp"

namespace brids::launcher {
namespace {

using Clock = std::chrono::steady_clock;

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

std::unique_ptr<RouDiProcess> RouDiProcess::Start(const std::string& program,
                                                  std::chrono::milliseconds ready_wait) {
  std::string pattern = (std::filesystem::temp_directory_path() / "brids-roudi-XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) {
    throw RouDiError("shared memory: cannot make a scratch directory for RouDi (" + pattern +
                     "): " + std::strerror(errno));
  }
  const std::filesystem::path dir = pattern;
  const auto config = dir / "roudi.toml";
  const auto log = dir / "roudi.log";
  std::ofstream(config) << dds::RouDiConfigToml();
  std::vector<std::string> args{program, "-c", config.string(), "-l", "warning"};
  const int out = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (out < 0) {
    throw RouDiError("shared memory: cannot write " + log.string() + ": " + std::strerror(errno));
  }
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(out, STDOUT_FILENO);
    dup2(out, STDERR_FILENO);
    ExecChild(args);
  }
  close(out);
  if (pid < 0) {
    std::filesystem::remove_all(dir);
    throw RouDiError(std::string("shared memory: fork: ") + std::strerror(errno));
  }
  std::unique_ptr<RouDiProcess> roudi(new RouDiProcess(pid, dir));
  const auto deadline = Clock::now() + ready_wait;
  while (ReadFile(log).find(dds::kRouDiReadyLine) == std::string::npos) {
    if (const auto why = roudi->Exited()) {
      throw RouDiError("shared memory: " + program + " " + *why +
                       " before it was ready (runtime.network.shared_memory needs iceoryx's "
                       "RouDi: apt-get install iceoryx)");
    }
    if (Clock::now() >= deadline) {
      throw RouDiError("shared memory: " + program + " (pid " + std::to_string(pid) +
                       ") not ready after " + std::to_string(ready_wait.count()) +
                       " ms; its last line: " + roudi->LastLine());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return roudi;
}

std::string RouDiProcess::LastLine() const {
  std::istringstream text(ReadFile(dir_ / "roudi.log"));
  std::string line, last;
  while (std::getline(text, line)) {
    if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
  }
  return last.empty() ? "(nothing)" : last;
}

std::optional<std::string> RouDiProcess::Exited() {
  if (!reaped_) {
    const pid_t r = waitpid(pid_, &status_, WNOHANG);
    if (r == 0) return std::nullopt;
    reaped_ = true;  // exited (r == pid_), or not ours to wait for any more (r < 0)
  }
  return DescribeStatus(status_) + "; its last line: " + LastLine();
}

void RouDiProcess::Stop(std::chrono::milliseconds grace) {
  if (!reaped_) {
    kill(pid_, SIGTERM);
    const auto kill_at = Clock::now() + grace;
    while (!Exited()) {
      if (Clock::now() >= kill_at) {
        kill(pid_, SIGKILL);
        waitpid(pid_, &status_, 0);
        reaped_ = true;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  std::error_code ignored;
  std::filesystem::remove_all(dir_, ignored);
}

RouDiProcess::~RouDiProcess() { Stop(kStopGrace); }

}  // namespace brids::launcher
