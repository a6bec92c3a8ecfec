// The independent test equipment of tests/equipment (epuck_btcom.py, an e-puck1 with GCtronic's
// BTcom firmware, behind pty_relay.py, a fault-injecting relay; Python 3, nothing shared with
// bridge/) as a test rig, and the helpers the tests in this folder share: child processes,
// scratch directories, the equipment's event logs.
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace brids::bridge::equipment {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

inline const std::string kEquipment = std::string(BRIDS_SOURCE_DIR) + "/tests/equipment/";

// Polls 'pred' every 5 ms until it holds or 'within' has passed.
template <typename Pred>
inline bool WaitUntil(Pred pred, std::chrono::milliseconds within) {
  for (const auto end = Clock::now() + within; !pred();) {
    if (Clock::now() >= end) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

// A scratch directory of this test, removed with its contents.
struct Scratch {
  std::filesystem::path root = [] {
    std::string t = (std::filesystem::temp_directory_path() / "brids_faults_XXXXXX").string();
    return std::filesystem::path(::mkdtemp(t.data()));
  }();
  Scratch() = default;
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
  ~Scratch() {
    std::error_code ec;
    std::filesystem::remove_all(root, ec);
  }
  [[nodiscard]] std::string File(const std::string& name) const { return (root / name).string(); }
};

// A child process; SIGTERM (then SIGKILL after 3 s) and reaped when destroyed.
class Child {
 public:
  explicit Child(std::vector<std::string> args, const std::string& output = "") {
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    if (!output.empty()) {
      posix_spawn_file_actions_addopen(&fa, 1, output.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      posix_spawn_file_actions_adddup2(&fa, 1, 2);
    }
    if (::posix_spawnp(&pid_, argv[0], &fa, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  ~Child() { Terminate(); }
  int Terminate() {
    if (pid_ <= 0) return -1;
    ::kill(pid_, SIGTERM);
    int status = 0;
    const auto deadline = Clock::now() + 3s;
    while (::waitpid(pid_, &status, WNOHANG) == 0) {
      if (Clock::now() > deadline) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &status, 0);
        break;
      }
      std::this_thread::sleep_for(5ms);
    }
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  [[nodiscard]] bool running() const { return pid_ > 0; }

 private:
  pid_t pid_ = -1;
};

inline std::vector<std::vector<std::string>> Lines(const std::string& file,
                                                   const std::string& kind) {
  std::vector<std::vector<std::string>> out;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::vector<std::string> w;
    for (std::string t; s >> t;) w.push_back(t);
    if (!w.empty() && w[0] == kind) out.push_back(w);
  }
  return out;
}

// epuck_btcom.py behind pty_relay.py with 'relay_args'; the bridge side is link().
// 'emulator_args' are added to epuck_btcom.py's (e.g. its start pose: --x, --y, --theta).
struct Rig {
  explicit Rig(const std::vector<std::string>& relay_args,
               const std::vector<std::string>& emulator_args = {})
      : emulator([&] {
          std::vector<std::string> a{
              "python3", kEquipment + "epuck_btcom.py", "--link",      dir.File("epuck"),
              "--log",   dir.File("epuck.log"),         "--echo-prox", "--state-period-ms",
              "5"};
          a.insert(a.end(), emulator_args.begin(), emulator_args.end());
          return a;
        }()),
        relay([&] {
          if (!WaitUntil([&] { return std::filesystem::exists(dir.File("epuck")); }, 5s)) {
            ADD_FAILURE() << "epuck_btcom.py made no pty";
          }
          std::vector<std::string> a{"python3", kEquipment + "pty_relay.py",
                                     "--robot", dir.File("epuck"),
                                     "--link",  dir.File("robot1"),
                                     "--log",   dir.File("relay.log"),
                                     "--seed",  "7"};
          a.insert(a.end(), relay_args.begin(), relay_args.end());
          return a;
        }()) {
    ready = WaitUntil([&] { return !Lines(dir.File("relay.log"), "ready").empty(); }, 5s);
  }
  [[nodiscard]] std::string link() const { return dir.File("robot1"); }
  [[nodiscard]] std::string emulator_log() const { return dir.File("epuck.log"); }
  [[nodiscard]] std::string relay_log() const { return dir.File("relay.log"); }
  Scratch dir;
  Child emulator;
  Child relay;
  bool ready = false;
};

// epuck_btcom.py's log read as it grows: its 'state' lines (its own kinematics and clock,
// CLOCK_MONOTONIC, which is std::chrono::steady_clock's) and 'cmd' lines (each wheel command
// the firmware applied).
class BtcomLog {
 public:
  struct State {
    double t = 0, x = 0, y = 0, theta = 0;
    int left = 0, right = 0;
  };
  struct Command {
    double t = 0;
    int left = 0, right = 0;
  };
  explicit BtcomLog(std::string file) : file_(std::move(file)) {}
  // Reads the lines written since the last call (complete lines only).
  void Poll() {
    std::ifstream in(file_);
    in.seekg(static_cast<std::streamoff>(offset_));
    std::string line;
    while (std::getline(in, line)) {
      if (in.eof()) break;  // a line still being written: read it next time
      offset_ += line.size() + 1;
      std::istringstream s(line);
      std::string kind;
      s >> kind;
      if (kind == "state") {
        State st;
        s >> st.t >> st.x >> st.y >> st.theta >> st.left >> st.right;
        if (s) states.push_back(st);
      } else if (kind == "cmd") {
        Command c;
        std::string mode, what;
        s >> c.t >> mode >> what >> c.left >> c.right;
        if (s) commands.push_back(c);
      }
    }
  }
  [[nodiscard]] bool has_state() const { return !states.empty(); }
  [[nodiscard]] const State& latest() const { return states.back(); }
  std::vector<State> states;
  std::vector<Command> commands;

 private:
  std::string file_;
  std::size_t offset_ = 0;
};

// Seconds on CLOCK_MONOTONIC, the equipment's clock.
inline double MonotonicS() {
  return std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
}

}  // namespace brids::bridge::equipment
