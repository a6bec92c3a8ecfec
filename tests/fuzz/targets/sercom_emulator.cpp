// Fuzz target: the emulator's firmware side (BTcom ASCII + binary, e-puck2 sercom v2, WiFi
// packets) fed arbitrary command bytes, in chunks, with time advancing between them.
// Invariants: no crash; the emulated pose stays finite; the replies are bounded by the input
// (no runaway output): at most one camera image plus one sensor packet per WiFi command
// packet, at most 1 KiB per byte on the serial protocols.
#include <cmath>
#include <cstdint>
#include <memory>

#include "bridge/emulator/emulated_epuck.hpp"
#include "tests/fuzz/fuzz_input.hpp"

using brids::fuzz::Require;
namespace emu = brids::bridge::emulator;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  brids::fuzz::Input in(data, size);
  const std::uint8_t kind = in.Byte() % 3;
  std::unique_ptr<emu::Responder> firmware;
  if (kind == 2) {
    firmware = std::make_unique<emu::WifiResponder>();
  } else {
    firmware = std::make_unique<emu::SercomResponder>(kind == 1);
  }
  emu::EmulatedEpuck robot(brids::sim::DiffDriveParams{}, brids::Pose2{{1000, 900}, 0.0}, 3);
  namespace e2 = brids::bridge::epuck2;
  const std::size_t per_packet = 1 + e2::kWifiImageBytes + 2 + e2::kSensorBytes;
  std::size_t received = 0;
  std::size_t sent = 0;
  while (!in.empty()) {
    const std::uint8_t control = in.Byte();
    const auto chunk = in.Take(control % 32 + 1);
    received += chunk.size();
    sent += firmware->Feed(chunk, robot).size();
    const std::size_t bound =
        kind == 2 ? (received / (1 + e2::kWifiCommandBytes)) * per_packet : 1024 * received;
    Require(sent <= bound, "replies bounded by the input");
    robot.Advance((control >> 5) * 0.01);
    Require(std::isfinite(robot.pose().position.x()) && std::isfinite(robot.pose().position.y()) &&
                std::isfinite(robot.pose().theta),
            "emulated pose stays finite");
  }
  return 0;
}
