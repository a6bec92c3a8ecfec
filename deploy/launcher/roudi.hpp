// iceoryx's RouDi for a deployment with runtime.network.shared_memory (idl/dds/shared_memory.hpp):
// brids_launch starts it before the nodes, waits until it accepts clients, watches it while the
// run goes on and stops it after the last node (deploy/launcher/README.md "Shared memory").
#pragma once

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

namespace brids::launcher {

// RouDi could not be started (not installed, exited, not ready in time); what() is one line.
class RouDiError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The iox-roudi process this launcher started. Its config (dds::RouDiConfigToml) and its
// output (roudi.log) live in a scratch directory of its own under the temp directory, removed
// when it stops. The process gets PR_SET_PDEATHSIG, so it never outlives the launcher.
class RouDiProcess {
 public:
  // Starts 'program' (PATH lookup; "iox-roudi") and returns once it printed
  // dds::kRouDiReadyLine, or throws RouDiError when it exits or 'ready_wait' passes first.
  static std::unique_ptr<RouDiProcess> Start(const std::string& program,
                                             std::chrono::milliseconds ready_wait);
  ~RouDiProcess();  // Stop(kStopGrace)
  RouDiProcess(const RouDiProcess&) = delete;
  RouDiProcess& operator=(const RouDiProcess&) = delete;

  [[nodiscard]] pid_t pid() const { return pid_; }
  [[nodiscard]] const std::filesystem::path& dir() const { return dir_; }
  // nullopt while it runs; once it has exited, why ("exited with status 1; its last line: ...").
  std::optional<std::string> Exited();
  // SIGTERM, SIGKILL after 'grace'; reaps it and removes the scratch directory. Idempotent.
  void Stop(std::chrono::milliseconds grace);

  static constexpr std::chrono::milliseconds kStopGrace{5000};

 private:
  RouDiProcess(pid_t pid, std::filesystem::path dir) : pid_(pid), dir_(std::move(dir)) {}
  std::string LastLine() const;
  pid_t pid_;
  std::filesystem::path dir_;
  bool reaped_ = false;
  int status_ = 0;
};

}  // namespace brids::launcher
