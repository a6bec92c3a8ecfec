// e-puck2 protocols (our own code). Checked with the search tool against GCtronic's public
// documentation of the e-puck2 ("e-puck2 PC side development", gctronic.com wiki, sections
// "Communication protocol: BT and USB" and "WiFi"; and its transcription of the WiFi protocol
// field list) and the advanced-sercom sources (yorkrobotlab/e-puck_mplabx_master
// program/.../Asercom.c, e-puck-library BTcom.c for the binary framing):
//  Advanced sercom v2 (Bluetooth / USB): binary commands are negated letters as in BTcom;
//   -0x09 = 0xF7 "set all actuators" reads 19 bytes:
//     [0] settings (bit0 calibrate IR, bit1 obstacle avoidance, ...)
//     [1..2] left speed, [3..4] right speed (int16 little-endian, steps/s)
//     [5] LEDs (bit0 LED1, bit1 LED3, bit2 LED5, bit3 LED7, bit4 body, bit5 front)
//     [6..17] RGB LEDs 2, 4, 6, 8 (r, g, b each 0..100)   [18] sound id
//   -0x08 = 0xF8 "get all sensors" replies 103 bytes (offsets below); 0x00 ends the chain.
//  WiFi (TCP server on port 1000): PC -> robot 0x80 + 20 bytes = [0] request (bit0 image
//   stream, bit1 sensors) then the 19 actuator bytes above. Robot -> PC: 0x01 + image
//   (QQVGA RGB565, 38400 bytes), 0x02 + 104 sensor bytes (the 103-byte block + 1 reserved),
//   0x03 alone = acknowledgement when neither image nor sensors were requested.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "bridge/protocol/codec.hpp"

namespace brids::bridge::epuck2 {

inline constexpr std::uint8_t kSetActuators = 0xF7;  // -0x09
inline constexpr std::uint8_t kGetSensors = 0xF8;    // -0x08
inline constexpr std::size_t kActuatorBytes = 19;
inline constexpr std::size_t kSensorBytes = 103;

inline constexpr std::uint8_t kWifiCommand = 0x80;
inline constexpr std::uint8_t kWifiImage = 0x01;
inline constexpr std::uint8_t kWifiSensors = 0x02;
inline constexpr std::uint8_t kWifiAck = 0x03;
inline constexpr std::size_t kWifiCommandBytes = 20;
inline constexpr std::size_t kWifiSensorBytes = 104;
inline constexpr std::size_t kWifiImageBytes = 38400;
inline constexpr std::uint8_t kRequestImage = 0x01;
inline constexpr std::uint8_t kRequestSensors = 0x02;

// Byte offsets inside the sensor block.
namespace offset {
inline constexpr std::size_t kAccelerometer = 0;  // 3 x int16
inline constexpr std::size_t kAcceleration = 6;   // float
inline constexpr std::size_t kOrientation = 10;   // float
inline constexpr std::size_t kInclination = 14;   // float
inline constexpr std::size_t kGyro = 18;          // 3 x int16
inline constexpr std::size_t kMagnetometer = 24;  // 3 x float
inline constexpr std::size_t kTemperature = 36;   // int8
inline constexpr std::size_t kProximity = 37;     // 8 x uint16
inline constexpr std::size_t kAmbient = 53;       // 8 x uint16
inline constexpr std::size_t kTof = 69;           // uint16, mm
inline constexpr std::size_t kMicrophones = 71;   // 4 x uint16
inline constexpr std::size_t kSteps = 79;         // 2 x int16 (left, right)
inline constexpr std::size_t kBattery = 83;       // uint16 ADC
inline constexpr std::size_t kSdState = 85;
inline constexpr std::size_t kTvRemote = 86;  // 3 bytes
inline constexpr std::size_t kSelector = 89;
inline constexpr std::size_t kGroundProximity = 90;  // 3 x uint16
inline constexpr std::size_t kGroundAmbient = 96;    // 3 x uint16
inline constexpr std::size_t kButton = 102;
}  // namespace offset

struct Actuators {
  std::uint8_t settings = 0;
  std::int16_t left = 0;
  std::int16_t right = 0;
  std::uint8_t leds = 0;
  std::array<std::uint8_t, 12> rgb{};
  std::uint8_t sound = 0;
  friend bool operator==(const Actuators&, const Actuators&) = default;
};

struct Sensors {
  std::array<std::int16_t, 3> accelerometer{};
  std::array<std::uint16_t, 8> proximity{};
  std::array<std::uint16_t, 8> ambient{};
  std::uint16_t tof_mm = 0;
  std::array<std::int16_t, 2> steps{};
  std::uint16_t battery_raw = 0;
  std::uint8_t selector = 0;
  std::uint8_t button = 0;
  friend bool operator==(const Sensors&, const Sensors&) = default;
};

// The 19 actuator bytes (without the 0xF7 / request prefix).
Bytes EncodeActuators(const Actuators& a);
// Decodes 19 actuator bytes ('b' must hold at least kActuatorBytes).
Actuators DecodeActuators(std::span<const std::uint8_t> b);
// The 103-byte sensor block (fields not in Sensors are zero).
Bytes EncodeSensors(const Sensors& s);
// Decodes a sensor block ('b' must hold at least kSensorBytes).
Sensors DecodeSensors(std::span<const std::uint8_t> b);

// 0xF7 + actuators + 0xF8 + 0x00.
Bytes EncodeSercomCycle(const Actuators& a);
// 0x80 + request + actuators.
Bytes EncodeWifiCommand(std::uint8_t request, const Actuators& a);

SensorSnapshot ToSnapshot(const Sensors& s);

// Advanced sercom v2 over Bluetooth/USB: a cycle is EncodeSercomCycle, the reply the 103-byte
// block. A block whose proximity or ambient values exceed 4095 is rejected as misaligned.
class SercomV2Codec final : public RobotCodec {
 public:
  [[nodiscard]] std::string_view name() const override { return "EPUCK2_SERCOM_V2"; }
  Bytes EncodeCycle(WheelCommand command) override;
  [[nodiscard]] Bytes EncodeStop() const override;
  FeedResult Feed(std::span<const std::uint8_t> bytes, SensorSnapshot& out) override;
  void Abandon() override;

 private:
  Bytes buffer_;
  bool active_ = false;
};

// WiFi TCP packets: a cycle is a 0x80 command with the sensors bit; the reply is framed by
// its id byte. Unknown id bytes are skipped one at a time (resynchronisation), acks and
// images are consumed, the cycle completes on a sensor packet.
class WifiCodec final : public RobotCodec {
 public:
  [[nodiscard]] std::string_view name() const override { return "EPUCK2_WIFI"; }
  Bytes EncodeCycle(WheelCommand command) override;
  [[nodiscard]] Bytes EncodeStop() const override;
  FeedResult Feed(std::span<const std::uint8_t> bytes, SensorSnapshot& out) override;
  void Abandon() override;

 private:
  Bytes buffer_;
  bool active_ = false;
};

}  // namespace brids::bridge::epuck2
