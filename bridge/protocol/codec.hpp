// The client side of a robot protocol as a plain codec (no I/O, no clock): one "cycle" sets
// the wheel speeds and asks for a sensor snapshot; its reply is parsed from a byte stream that
// may contain garbage, truncated or overlong replies. The link worker (bridge/link) owns the
// I/O and the timing; the codecs of every protocol implement RobotCodec.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "idl/config/bridge.pb.h"

namespace brids::bridge {

using Bytes = std::vector<std::uint8_t>;

// Wheel speeds in motor steps/s as sent to the robot (e-puck: +-1000 steps/s = +-12.9 cm/s).
struct WheelCommand {
  std::int16_t left = 0;
  std::int16_t right = 0;
  friend bool operator==(const WheelCommand&, const WheelCommand&) = default;
};

// What one cycle's reply carried; fields the protocol does not provide stay empty.
struct SensorSnapshot {
  std::optional<std::array<std::uint16_t, 2>> steps;  // raw 16-bit counters (left, right), wrap
  std::optional<std::array<std::uint16_t, 8>> proximity;
  std::optional<std::array<std::int16_t, 3>> accelerometer;
  std::optional<std::uint16_t> battery_raw;  // ADC value (e-puck2 only)
};

// Counts rejected input and keeps the last reason (for logs and telemetry).
class Rejections {
 public:
  void Add(std::string reason) {
    ++count_;
    last_ = std::move(reason);
  }
  [[nodiscard]] std::uint64_t count() const { return count_; }
  [[nodiscard]] const std::string& last() const { return last_; }

 private:
  std::uint64_t count_ = 0;
  std::string last_;
};

enum class FeedResult {
  kPending,   // the reply is not complete yet
  kComplete,  // the reply is complete and 'out' holds it
  kFailed,    // the reply was rejected (reason in rejections().last()); the cycle is over
};

class RobotCodec {
 public:
  RobotCodec() = default;
  RobotCodec(const RobotCodec&) = delete;
  RobotCodec& operator=(const RobotCodec&) = delete;
  virtual ~RobotCodec() = default;

  [[nodiscard]] virtual std::string_view name() const = 0;
  // The bytes of one cycle with wheel speeds 'command'. Starts a new expected reply; a partial
  // reply of the previous cycle is discarded.
  virtual Bytes EncodeCycle(WheelCommand command) = 0;
  // Bytes that stop the motors (shutdown, watchdog on a dying link); the reply is not awaited.
  [[nodiscard]] virtual Bytes EncodeStop() const = 0;
  // Feeds received bytes of the current cycle's reply. Bytes that fit no reply are rejected
  // and counted; bytes after a completed reply are rejected as unsolicited.
  virtual FeedResult Feed(std::span<const std::uint8_t> bytes, SensorSnapshot& out) = 0;
  // The current cycle timed out: drop partial state (counted as a rejection "truncated").
  // The rest of its reply may still come, late: see Draining().
  virtual void Abandon() = 0;
  // After a cycle ended without its reply (Abandon() on a timeout, or a reply rejected with
  // kFailed before its end), the rest of that reply may still arrive. While Draining(), Feed()
  // takes bytes as that rest and discards them (returning kPending), until the codec has seen
  // where that reply ends; so a late reply is never taken for the next cycle's. The next
  // EncodeCycle() ends draining in any case. Protocols without this knowledge: never draining.
  [[nodiscard]] virtual bool Draining() const { return false; }
  // Replies of given-up (timed-out) cycles seen to their end while draining, and discarded.
  [[nodiscard]] std::uint64_t late_replies() const { return late_replies_; }
  [[nodiscard]] const Rejections& rejections() const { return rejections_; }

 protected:
  Rejections rejections_;
  std::uint64_t late_replies_ = 0;
};

// The codec of 'protocol'.
std::unique_ptr<RobotCodec> MakeCodec(config::RobotLink::Protocol protocol);

// Little-endian 16-bit helpers shared by the binary protocols.
inline std::uint16_t ReadLe16(std::span<const std::uint8_t> b, std::size_t offset) {
  return static_cast<std::uint16_t>(b[offset] | (b[offset + 1] << 8));
}
inline void PutLe16(Bytes& out, std::int32_t value) {
  const auto v = static_cast<std::uint16_t>(value);
  out.push_back(static_cast<std::uint8_t>(v & 0xFF));
  out.push_back(static_cast<std::uint8_t>(v >> 8));
}

}  // namespace brids::bridge
