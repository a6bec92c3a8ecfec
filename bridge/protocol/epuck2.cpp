#include "bridge/protocol/epuck2.hpp"

#include <algorithm>

namespace brids::bridge::epuck2 {
namespace {
std::int16_t ReadS16(std::span<const std::uint8_t> b, std::size_t o) {
  return static_cast<std::int16_t>(ReadLe16(b, o));
}
void Put16At(Bytes& out, std::size_t o, std::int32_t v) {
  const auto u = static_cast<std::uint16_t>(v);
  out[o] = static_cast<std::uint8_t>(u & 0xFF);
  out[o + 1] = static_cast<std::uint8_t>(u >> 8);
}
bool PlausibleBlock(std::span<const std::uint8_t> b, std::string& why) {
  for (std::size_t i = 0; i < 8; ++i) {
    for (const std::size_t base : {offset::kProximity, offset::kAmbient}) {
      const std::uint16_t v = ReadLe16(b, base + 2 * i);
      if (v > 4095) {
        why = "sensor block rejected: value " + std::to_string(v) + " at byte offset " +
              std::to_string(base + 2 * i) + " exceeds 4095 (misaligned reply)";
        return false;
      }
    }
  }
  return true;
}
}  // namespace

Bytes EncodeActuators(const Actuators& a) {
  Bytes out(kActuatorBytes, 0);
  out[0] = a.settings;
  Put16At(out, 1, a.left);
  Put16At(out, 3, a.right);
  out[5] = a.leds;
  std::copy(a.rgb.begin(), a.rgb.end(), out.begin() + 6);
  out[18] = a.sound;
  return out;
}

Actuators DecodeActuators(std::span<const std::uint8_t> b) {
  Actuators a;
  a.settings = b[0];
  a.left = ReadS16(b, 1);
  a.right = ReadS16(b, 3);
  a.leds = b[5];
  std::copy(b.begin() + 6, b.begin() + 18, a.rgb.begin());
  a.sound = b[18];
  return a;
}

Bytes EncodeSensors(const Sensors& s) {
  Bytes out(kSensorBytes, 0);
  for (std::size_t i = 0; i < 3; ++i)
    Put16At(out, offset::kAccelerometer + 2 * i, s.accelerometer[i]);
  for (std::size_t i = 0; i < 8; ++i) {
    Put16At(out, offset::kProximity + 2 * i, s.proximity[i]);
    Put16At(out, offset::kAmbient + 2 * i, s.ambient[i]);
  }
  Put16At(out, offset::kTof, s.tof_mm);
  Put16At(out, offset::kSteps, s.steps[0]);
  Put16At(out, offset::kSteps + 2, s.steps[1]);
  Put16At(out, offset::kBattery, s.battery_raw);
  out[offset::kSelector] = s.selector;
  out[offset::kButton] = s.button;
  return out;
}

Sensors DecodeSensors(std::span<const std::uint8_t> b) {
  Sensors s;
  for (std::size_t i = 0; i < 3; ++i)
    s.accelerometer[i] = ReadS16(b, offset::kAccelerometer + 2 * i);
  for (std::size_t i = 0; i < 8; ++i) {
    s.proximity[i] = ReadLe16(b, offset::kProximity + 2 * i);
    s.ambient[i] = ReadLe16(b, offset::kAmbient + 2 * i);
  }
  s.tof_mm = ReadLe16(b, offset::kTof);
  s.steps = {ReadS16(b, offset::kSteps), ReadS16(b, offset::kSteps + 2)};
  s.battery_raw = ReadLe16(b, offset::kBattery);
  s.selector = b[offset::kSelector];
  s.button = b[offset::kButton];
  return s;
}

Bytes EncodeSercomCycle(const Actuators& a) {
  Bytes out{kSetActuators};
  const Bytes act = EncodeActuators(a);
  out.insert(out.end(), act.begin(), act.end());
  out.push_back(kGetSensors);
  out.push_back(0x00);
  return out;
}

Bytes EncodeWifiCommand(std::uint8_t request, const Actuators& a) {
  Bytes out{kWifiCommand, request};
  const Bytes act = EncodeActuators(a);
  out.insert(out.end(), act.begin(), act.end());
  return out;
}

SensorSnapshot ToSnapshot(const Sensors& s) {
  SensorSnapshot snap;
  snap.steps = {static_cast<std::uint16_t>(s.steps[0]), static_cast<std::uint16_t>(s.steps[1])};
  snap.proximity = s.proximity;
  snap.accelerometer = s.accelerometer;
  snap.battery_raw = s.battery_raw;
  return snap;
}

// ---- SercomV2Codec -----------------------------------------------------------------------

Bytes SercomV2Codec::EncodeCycle(WheelCommand command) {
  if (active_) Abandon();
  buffer_.clear();
  active_ = true;
  Actuators a;
  a.left = command.left;
  a.right = command.right;
  return EncodeSercomCycle(a);
}

Bytes SercomV2Codec::EncodeStop() const {
  Bytes out{kSetActuators};
  const Bytes act = EncodeActuators(Actuators{});
  out.insert(out.end(), act.begin(), act.end());
  out.push_back(0x00);
  return out;
}

void SercomV2Codec::Abandon() {
  if (active_) {
    rejections_.Add("sensor block truncated: " + std::to_string(buffer_.size()) + " of " +
                    std::to_string(kSensorBytes) + " bytes");
  }
  buffer_.clear();
  active_ = false;
}

FeedResult SercomV2Codec::Feed(std::span<const std::uint8_t> bytes, SensorSnapshot& out) {
  if (!active_) {
    if (!bytes.empty()) {
      rejections_.Add(std::to_string(bytes.size()) + " unsolicited bytes outside a cycle");
    }
    return FeedResult::kPending;
  }
  const std::size_t take = std::min(kSensorBytes - buffer_.size(), bytes.size());
  buffer_.insert(buffer_.end(), bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(take));
  if (bytes.size() > take) {
    rejections_.Add(std::to_string(bytes.size() - take) + " bytes beyond the 103-byte block");
  }
  if (buffer_.size() < kSensorBytes) return FeedResult::kPending;
  active_ = false;
  std::string why;
  if (!PlausibleBlock(buffer_, why)) {
    rejections_.Add(why);
    buffer_.clear();
    return FeedResult::kFailed;
  }
  out = ToSnapshot(DecodeSensors(buffer_));
  buffer_.clear();
  return FeedResult::kComplete;
}

// ---- WifiCodec ---------------------------------------------------------------------------

Bytes WifiCodec::EncodeCycle(WheelCommand command) {
  if (active_) Abandon();
  active_ = true;
  Actuators a;
  a.left = command.left;
  a.right = command.right;
  return EncodeWifiCommand(kRequestSensors, a);
}

Bytes WifiCodec::EncodeStop() const { return EncodeWifiCommand(0, Actuators{}); }

void WifiCodec::Abandon() {
  if (active_) {
    rejections_.Add("WiFi reply truncated: " + std::to_string(buffer_.size()) +
                    " bytes of a packet pending");
  }
  buffer_.clear();
  active_ = false;
}

FeedResult WifiCodec::Feed(std::span<const std::uint8_t> bytes, SensorSnapshot& out) {
  buffer_.insert(buffer_.end(), bytes.begin(), bytes.end());
  FeedResult result = FeedResult::kPending;
  std::size_t pos = 0;
  std::size_t skipped = 0;
  while (pos < buffer_.size()) {
    const std::uint8_t id = buffer_[pos];
    if (id == kWifiAck) {
      ++pos;
      continue;
    }
    const std::size_t body = id == kWifiSensors ? kWifiSensorBytes
                             : id == kWifiImage ? kWifiImageBytes
                                                : 0;
    if (body == 0) {
      ++skipped;  // not a packet id: resynchronise one byte at a time
      ++pos;
      continue;
    }
    if (buffer_.size() - pos < 1 + body) break;  // wait for the rest
    if (id == kWifiSensors) {
      const std::span<const std::uint8_t> block(buffer_.data() + pos + 1, kSensorBytes);
      std::string why;
      if (!active_) {
        rejections_.Add("unsolicited sensor packet");
      } else if (!PlausibleBlock(block, why)) {
        rejections_.Add(why);
        active_ = false;
        result = FeedResult::kFailed;
      } else {
        out = ToSnapshot(DecodeSensors(block));
        active_ = false;
        result = FeedResult::kComplete;
      }
    }
    pos += 1 + body;
  }
  if (skipped > 0) {
    rejections_.Add(std::to_string(skipped) + " bytes that start no WiFi packet skipped");
  }
  buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(pos));
  return result;
}

}  // namespace brids::bridge::epuck2
