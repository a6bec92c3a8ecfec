// One robot's link worker: its own thread runs command cycles (set wheel speeds + read
// sensors) over the robot's link, so a slow or dead robot never stalls another. It reconnects
// with exponential backoff after a failure or after 'timeouts_until_down' consecutive reply
// timeouts, and drives the optional actuator board on its own serial link.
//
// Safety inside the worker (independent of the control loop): the wheel command sent is zero
// when the latest Command() is older than the watchdog time (a hung or crashed control loop
// stops the robot); the first bytes after every (re)connection stop the motors, and so does
// every cycle until a complete reply confirms the link (after kTimeoutsUntilStop reply
// timeouts in a row too: the first command a robot gets after a silent outage is a stop);
// the speed sent is capped by
// bridge.control.max_blind_travel_mm (BlindWheelLimit); Stop() and the destructor send the
// protocol's stop bytes and switch the board off before closing.
//
// Replies are matched to their command: after a timeout the late rest of that reply is
// drained (up to resync_settle_s) before the next command, a garbled reply fails its cycle
// at once and its rest is drained; the link is DEGRADED while cycles time out or are
// rejected, UP again after kCleanCyclesForUp complete cycles in a row. Rejected replies,
// timeouts, late replies and reconnects are counted (RobotStatus) and logged: the first of
// each cause with its reason, then a summary every link_log_period_s (TakeLog()).
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "bridge/link/byte_link.hpp"
#include "bridge/protocol/actuator_board.hpp"
#include "bridge/protocol/codec.hpp"
#include "idl/config/bridge.pb.h"
#include "simulator/kinematics/diff_drive.hpp"

namespace brids::bridge {

enum class LinkState { kDown = 0, kConnecting = 1, kUp = 2, kDegraded = 3 };
const char* ToString(LinkState s);

struct RobotStatus {
  LinkState state = LinkState::kDown;
  double reply_latency_ms = 0;  // last complete cycle: write -> reply complete
  std::optional<SensorSnapshot> sensors;
  std::chrono::steady_clock::time_point sensors_time{};
  WheelCommand sent;  // last wheel command written
  std::uint64_t cycles_ok = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t failed_replies = 0;
  std::uint64_t connects = 0;
  std::uint64_t rejections = 0;    // codec rejections (garbage, truncation, ...)
  std::uint64_t late_replies = 0;  // replies of timed-out cycles drained and discarded
  std::uint64_t unsolicited_bytes = 0;
  std::string last_error;
  std::optional<board::State> board_state;  // as last confirmed by the board
  std::uint64_t board_rejections = 0;
};

// The wheel speed cap (steps/s) that keeps a robot's blind travel within
// bridge.control.max_blind_travel_mm: during an outage of design_outage_s the robot drives on
// its last command, and after the link returns the worker's next bytes (a stop) come within
// max(reply_timeout + resync_settle, reconnect_backoff) + cycle_period. 0 = no cap.
double BlindWheelLimit(const config::Bridge& bridge, double mm_per_step);

class RobotWorker {
 public:
  static constexpr std::uint32_t kCleanCyclesForUp = 5;
  static constexpr std::uint32_t kTimeoutsUntilStop = 2;
  // 'link' must have a robot_id; device paths are used as given (resolve them first).
  // 'mm_per_step': the robot's wheel travel per motor step (world.robot; the e-puck's by default).
  RobotWorker(const config::RobotLink& link, const config::Bridge& bridge,
              double mm_per_step = sim::DiffDriveParams{}.mm_per_step());
  RobotWorker(const RobotWorker&) = delete;
  RobotWorker& operator=(const RobotWorker&) = delete;
  ~RobotWorker();

  void Start();
  // The wheel speeds to send from now on (latest wins). Thread-safe.
  void Command(WheelCommand command);
  // The actuator board outputs wanted from now on. Thread-safe.
  void SetActuators(const board::State& wanted);
  // Stops the motors and the board, closes the links, joins the thread. Idempotent.
  void Stop();
  [[nodiscard]] RobotStatus status() const;
  // Log lines since the last call (first of each cause, summaries), oldest first.
  [[nodiscard]] std::vector<std::string> TakeLog();
  [[nodiscard]] int robot_id() const { return static_cast<int>(link_config_.robot_id()); }
  [[nodiscard]] const std::string& where() const { return where_; }
  [[nodiscard]] std::string_view protocol_name() const { return codec_->name(); }

 private:
  void Run();
  void Connect();
  void Cycle();
  void ServiceBoard(std::chrono::steady_clock::time_point now);
  void Disconnect(const std::string& why);
  void SleepUntil(std::chrono::steady_clock::time_point t);
  enum Cause { kRejected, kTimeout, kLate, kReconnect, kCauses };
  // Counts one event of 'cause'; the first of each is logged with 'reason'. mu_ held.
  void Note(Cause cause, const std::string& reason);
  // Logs the summary of the last link_log_period_s if anything happened in it. mu_ held.
  void Summarise(std::chrono::steady_clock::time_point now);

  config::RobotLink link_config_;
  config::Bridge bridge_config_;
  std::string where_;
  std::unique_ptr<RobotCodec> codec_;
  std::unique_ptr<ByteLink> link_;
  std::unique_ptr<ByteLink> board_link_;
  board::LineParser board_parser_;
  std::chrono::steady_clock::time_point board_last_sent_{};
  board::State board_sent_;
  bool board_sent_valid_ = false;

  mutable std::mutex mu_;
  std::condition_variable wake_;
  bool stop_ = false;
  WheelCommand wanted_;
  std::chrono::steady_clock::time_point wanted_time_{};
  board::State board_wanted_;
  RobotStatus status_;

  std::chrono::duration<double> backoff_{0};
  std::chrono::steady_clock::time_point next_attempt_{};
  std::uint32_t consecutive_timeouts_ = 0;
  bool confirmed_ = false;          // a complete reply since the last (re)connect / timeout
  std::uint32_t clean_needed_ = 0;  // complete cycles still needed to be UP again
  double blind_limit_ = 0;          // BlindWheelLimit(), steps/s
  std::array<std::uint64_t, kCauses> cause_total_{};
  std::array<std::uint64_t, kCauses> cause_window_{};
  std::chrono::steady_clock::time_point window_start_{};
  std::vector<std::string> log_;  // under mu_
  std::thread thread_;
};

}  // namespace brids::bridge
