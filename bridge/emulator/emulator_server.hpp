// The e-puck emulator's I/O: one emulated robot behind a pseudo-terminal (posix_openpt) and/or
// a TCP port on 127.0.0.1, plus an optional actuator board on its own pty. A thread polls the
// descriptors, feeds the firmware responder, integrates the wheels on the steady clock and
// applies the configured link faults (reply delay, dropped bytes, garbage bytes; seeded).
//
// The pty's slave path changes each time a pty is made, so the server keeps a symlink at a
// stable path ('pty_link', like socat's link=) that the bridge opens; DropLink() closes the
// pty / TCP connection (the bridge sees a hang-up) and makes a new one after a while.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

#include "bridge/emulator/emulated_epuck.hpp"
#include "bridge/protocol/actuator_board.hpp"
#include "idl/config/bridge.pb.h"
#include "idl/core/random_stream.hpp"

namespace brids::bridge::emulator {

struct EmulatorOptions {
  int robot_id = 1;
  config::RobotLink::Protocol protocol = config::RobotLink::EPUCK1_ASCII;
  std::string pty_link;    // symlink to the robot pty's slave; empty = no pty
  int tcp_port = -1;       // -1 = no TCP; 0 = any free port (see tcp_port())
  std::string board_link;  // symlink to the actuator board pty's slave; empty = no board
  Pose2 start;
  sim::DiffDriveParams params;
  double reply_delay_s = 0;        // every reply byte leaves this late
  double drop_probability = 0;     // each reply byte is lost with this probability
  double garbage_probability = 0;  // a random byte is inserted before a reply byte
  std::uint64_t seed = 1;
  std::uint32_t board_timeout_ms = 1000;
};

class EmulatorServer {
 public:
  // Opens the pty / port and starts the thread. Throws std::runtime_error naming the path.
  explicit EmulatorServer(EmulatorOptions options);
  EmulatorServer(const EmulatorServer&) = delete;
  EmulatorServer& operator=(const EmulatorServer&) = delete;
  ~EmulatorServer();

  [[nodiscard]] std::string slave_path() const;
  [[nodiscard]] std::string board_slave_path() const;
  [[nodiscard]] int tcp_port() const { return tcp_port_; }

  [[nodiscard]] Pose2 true_pose() const;
  // The wheel speeds the firmware holds (as given by the last set-speed command).
  [[nodiscard]] std::pair<int, int> wheel_speeds() const;
  [[nodiscard]] board::State board_state() const;
  [[nodiscard]] std::uint64_t commands() const;
  // Moves the robot (e.g. a test placing it).
  void Place(const Pose2& p);
  // Closes the link now; a new pty (same symlink) / listening socket appears after 'down_for'.
  void DropLink(std::chrono::milliseconds down_for);
  void SetFaults(double drop_probability, double garbage_probability);

 private:
  void Run();
  void OpenPty(int& master, int& slave_hold, std::string& slave, const std::string& link);
  void ClosePty(int& master, int& slave_hold, const std::string& link);
  void OpenListener();
  Bytes Garble(const Bytes& reply);

  EmulatorOptions options_;
  mutable std::mutex mu_;
  EmulatedEpuck robot_;
  std::unique_ptr<Responder> responder_;
  board::BoardModel board_;
  RandomStream random_;

  int master_ = -1, slave_hold_ = -1;
  int board_master_ = -1, board_slave_hold_ = -1;
  std::string slave_path_, board_slave_path_;
  int listen_fd_ = -1, client_fd_ = -1;
  int tcp_port_ = -1;
  std::chrono::steady_clock::time_point reopen_at_{};
  bool down_ = false;
  std::vector<std::pair<std::chrono::steady_clock::time_point, Bytes>> outbox_;

  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace brids::bridge::emulator
