// The e-puck emulator's robot side without I/O: the robot state (wheels integrated with
// brids_kinematics, 16-bit step counters, sensors) and one responder per firmware that turns
// received bytes into the bytes the firmware would answer. Time is passed in.
//
// SercomResponder is BTcom 2.0.0 (ASCII and binary modes, as one firmware serves both) and,
// with 'epuck2' set, adds the advanced sercom v2 commands 0xF7 / 0xF8. WifiResponder is the
// e-puck2 WiFi packet server. Sources checked: see bridge/protocol/epuck1.hpp, epuck2.hpp.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "bridge/protocol/codec.hpp"
#include "bridge/protocol/epuck2.hpp"
#include "idl/core/geometry.hpp"
#include "simulator/kinematics/diff_drive.hpp"

namespace brids::bridge::emulator {

class EmulatedEpuck {
 public:
  EmulatedEpuck(const sim::DiffDriveParams& params, Pose2 start, int robot_id);

  // Wheel speeds as the firmware stores them (E echoes these, unclamped).
  void SetSpeed(int left, int right);
  // Integrates 'dt_s' seconds: pose by sim::IntegrateWheels (speeds clamped to the wheel
  // limit there), step counters by the same clamped speeds.
  void Advance(double dt_s);
  void SetSteps(int left, int right);
  // Reboot ('R'): speeds and counters to zero, LEDs off; the pose stays (the robot sits still).
  void Reset();

  [[nodiscard]] const Pose2& pose() const { return pose_; }
  [[nodiscard]] int given_left() const { return given_left_; }
  [[nodiscard]] int given_right() const { return given_right_; }
  [[nodiscard]] std::uint16_t steps_left() const;
  [[nodiscard]] std::uint16_t steps_right() const;
  [[nodiscard]] std::array<std::uint16_t, 8> proximity() const;
  [[nodiscard]] std::array<std::int16_t, 3> accelerometer() const { return {2000, 2100, 2600}; }
  [[nodiscard]] std::uint16_t battery_raw() const { return 3600; }
  [[nodiscard]] int selector() const { return robot_id_ % 16; }
  std::array<int, 10> leds{};  // 0..7 ring, 8 body, 9 front
  [[nodiscard]] epuck2::Sensors Epuck2Sensors() const;

 private:
  sim::DiffDriveParams params_;
  Pose2 pose_;
  int robot_id_;
  int given_left_ = 0;
  int given_right_ = 0;
  double steps_left_ = 0;  // unwrapped, fractional
  double steps_right_ = 0;
};

// Interface of a firmware's byte handler.
class Responder {
 public:
  Responder() = default;
  Responder(const Responder&) = delete;
  Responder& operator=(const Responder&) = delete;
  virtual ~Responder() = default;
  // Consumes received bytes; returns the reply bytes.
  virtual Bytes Feed(std::span<const std::uint8_t> in, EmulatedEpuck& robot) = 0;
  // Commands executed so far (ASCII lines, binary commands, packets).
  [[nodiscard]] std::uint64_t commands() const { return commands_; }

 protected:
  std::uint64_t commands_ = 0;
};

class SercomResponder final : public Responder {
 public:
  explicit SercomResponder(bool epuck2) : epuck2_(epuck2) {}
  Bytes Feed(std::span<const std::uint8_t> in, EmulatedEpuck& robot) override;
  static const char* Banner();

 private:
  void Ascii(const std::string& line, EmulatedEpuck& robot, Bytes& out);
  void BinaryCommand(std::uint8_t c, EmulatedEpuck& robot, Bytes& chain_reply);
  void BinaryByte(std::uint8_t b, EmulatedEpuck& robot, Bytes& out);
  bool epuck2_;
  enum class Mode { kIdle, kAscii, kBinaryCommand, kBinaryArgs } mode_ = Mode::kIdle;
  std::string line_;
  std::uint8_t command_ = 0;
  Bytes args_;
  std::size_t args_needed_ = 0;
  Bytes chain_reply_;
};

class WifiResponder final : public Responder {
 public:
  Bytes Feed(std::span<const std::uint8_t> in, EmulatedEpuck& robot) override;

 private:
  Bytes buffer_;
};

}  // namespace brids::bridge::emulator
