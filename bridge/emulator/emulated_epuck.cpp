#include "bridge/emulator/emulated_epuck.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <vector>

#include "bridge/protocol/epuck1.hpp"

namespace brids::bridge::emulator {

EmulatedEpuck::EmulatedEpuck(const sim::DiffDriveParams& params, Pose2 start, int robot_id)
    : params_(params), pose_(start), robot_id_(robot_id) {}

void EmulatedEpuck::SetSpeed(int left, int right) {
  given_left_ = std::clamp(left, -32768, 32767);
  given_right_ = std::clamp(right, -32768, 32767);
}

void EmulatedEpuck::Advance(double dt_s) {
  if (!(dt_s > 0)) return;
  const sim::WheelSpeeds w{static_cast<double>(given_left_), static_cast<double>(given_right_)};
  pose_ = sim::IntegrateWheels(pose_, w, dt_s, params_);
  const double lim = params_.max_steps_per_s;
  steps_left_ += std::clamp(w.left_steps_s, -lim, lim) * dt_s;
  steps_right_ += std::clamp(w.right_steps_s, -lim, lim) * dt_s;
}

void EmulatedEpuck::SetSteps(int left, int right) {
  steps_left_ = left;
  steps_right_ = right;
}

void EmulatedEpuck::Reset() {
  given_left_ = given_right_ = 0;
  steps_left_ = steps_right_ = 0;
  leds.fill(0);
}

namespace {
std::uint16_t Wrap16(double unwrapped) {
  const auto whole = static_cast<std::int64_t>(std::floor(unwrapped));
  return static_cast<std::uint16_t>(static_cast<std::uint64_t>(whole) & 0xFFFF);
}
void Append(Bytes& out, const std::string& s) { out.insert(out.end(), s.begin(), s.end()); }
// sscanf-like: integers after the letter, separated by commas; missing ones stay unset.
std::vector<int> Ints(const std::string& line) {
  std::vector<int> v;
  std::size_t pos = 1;
  while (pos < line.size() && line[pos] == ',') {
    ++pos;
    int x = 0;
    const auto [ptr, ec] = std::from_chars(line.data() + pos, line.data() + line.size(), x);
    if (ec != std::errc()) break;
    v.push_back(x);
    pos = static_cast<std::size_t>(ptr - line.data());
  }
  return v;
}
}  // namespace

std::uint16_t EmulatedEpuck::steps_left() const { return Wrap16(steps_left_); }
std::uint16_t EmulatedEpuck::steps_right() const { return Wrap16(steps_right_); }

std::array<std::uint16_t, 8> EmulatedEpuck::proximity() const {
  std::array<std::uint16_t, 8> p{};
  for (std::size_t i = 0; i < 8; ++i) p[i] = static_cast<std::uint16_t>(10 * robot_id_ + i);
  return p;
}

epuck2::Sensors EmulatedEpuck::Epuck2Sensors() const {
  epuck2::Sensors s;
  s.accelerometer = accelerometer();
  s.proximity = proximity();
  for (std::size_t i = 0; i < 8; ++i) s.ambient[i] = 3000;
  s.tof_mm = 500;
  s.steps = {static_cast<std::int16_t>(steps_left()), static_cast<std::int16_t>(steps_right())};
  s.battery_raw = battery_raw();
  s.selector = static_cast<std::uint8_t>(selector());
  return s;
}

// ---- SercomResponder ---------------------------------------------------------------------

const char* SercomResponder::Banner() {
  return "\f\aWELCOME to the SerCom protocol on e-Puck\r\n"
         "the EPFL education robot type \"H\" for help\r\n";
}

void SercomResponder::Ascii(const std::string& raw, EmulatedEpuck& r, Bytes& out) {
  ++commands_;
  std::string line = raw;
  line[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(line[0])));
  const std::vector<int> v = Ints(line);
  auto csv = [](char letter, std::initializer_list<int> values) {
    std::string s(1, letter);
    for (const int x : values) s += "," + std::to_string(x);
    return s + "\r\n";
  };
  switch (line[0]) {
    case 'A': {
      const auto a = r.accelerometer();
      Append(out, csv('a', {a[0], a[1], a[2]}));
      break;
    }
    case 'B':
      if (!v.empty()) r.leds[8] = v[0];
      Append(out, "b\r\n");
      break;
    case 'C':
      Append(out, csv('c', {r.selector()}));
      break;
    case 'D':
      r.SetSpeed(v.size() > 0 ? v[0] : r.given_left(), v.size() > 1 ? v[1] : r.given_right());
      Append(out, "d\r\n");
      break;
    case 'E':
      Append(out, csv('e', {r.given_left(), r.given_right()}));
      break;
    case 'F':
      if (!v.empty()) r.leds[9] = v[0];
      Append(out, "f\r\n");
      break;
    case 'L':
      if (v.size() == 2 && v[0] >= 0 && v[0] < 10) r.leds[static_cast<std::size_t>(v[0])] = v[1];
      Append(out, "l\r\n");
      break;
    case 'N': {
      const auto p = r.proximity();
      Append(out, csv('n', {p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7]}));
      break;
    }
    case 'O':
      Append(out, csv('o', {3000, 3000, 3000, 3000, 3000, 3000, 3000, 3000}));
      break;
    case 'P':
      r.SetSteps(v.size() > 0 ? v[0] : 0, v.size() > 1 ? v[1] : 0);
      Append(out, "p\r\n");
      break;
    case 'Q':
      Append(out, csv('q', {static_cast<std::int16_t>(r.steps_left()),
                            static_cast<std::int16_t>(r.steps_right())}));
      break;
    case 'R':
      Append(out, "r\r\n");
      r.Reset();
      Append(out, Banner());
      break;
    case 'S':
      r.SetSpeed(0, 0);
      for (std::size_t i = 0; i < 8; ++i) r.leds[i] = 0;
      Append(out, "s\r\n");
      break;
    case 'T':
      Append(out, "t\r\n");
      break;
    case 'U':
      Append(out, csv('u', {0, 0, 0}));
      break;
    case 'V':
      Append(out, "v,Version 2.0.0 January 2008\r\n");
      break;
    case 'W':
      break;  // sensor turret not compiled in: no reply
    default:
      Append(out, "z,Command not found\r\n");
      break;
  }
}

void SercomResponder::BinaryCommand(std::uint8_t c, EmulatedEpuck& r, Bytes& reply) {
  ++commands_;
  const auto letter = static_cast<char>(-static_cast<int>(c) & 0xFF);
  switch (letter) {
    case 'a': {
      for (const auto x : r.accelerometer()) PutLe16(reply, x);
      break;
    }
    case 'A':
      reply.insert(reply.end(), 12, 0);  // three floats (not modelled)
      break;
    case 'E':
      PutLe16(reply, r.given_left());
      PutLe16(reply, r.given_right());
      break;
    case 'N':
      for (const auto x : r.proximity()) PutLe16(reply, x);
      break;
    case 'O':
      for (int i = 0; i < 8; ++i) PutLe16(reply, 3000);
      break;
    case 'Q':
      PutLe16(reply, r.steps_left());
      PutLe16(reply, r.steps_right());
      break;
    case 'u':
      reply.insert(reply.end(), 6, 0);
      break;
    case '\x08':  // e-puck2 0xF8: all sensors
      if (epuck2_) {
        const Bytes block = epuck2::EncodeSensors(r.Epuck2Sensors());
        reply.insert(reply.end(), block.begin(), block.end());
      }
      break;
    default:
      break;  // BTcom ignores unknown binary commands silently
  }
}

void SercomResponder::BinaryByte(std::uint8_t b, EmulatedEpuck& r, Bytes& out) {
  if (mode_ == Mode::kBinaryArgs) {
    args_.push_back(b);
    if (args_.size() < args_needed_) return;
    ++commands_;
    if (command_ == epuck1::Negated('D')) {
      r.SetSpeed(static_cast<std::int16_t>(ReadLe16(args_, 0)),
                 static_cast<std::int16_t>(ReadLe16(args_, 2)));
    } else if (command_ == epuck1::Negated('L')) {
      if (args_[0] < 10) r.leds[args_[0]] = args_[1];
    } else if (command_ == epuck2::kSetActuators) {
      const epuck2::Actuators a = epuck2::DecodeActuators(args_);
      r.SetSpeed(a.left, a.right);
    }
    mode_ = Mode::kBinaryCommand;
    return;
  }
  if (b == 0) {  // end of chain: send the collected replies
    out.insert(out.end(), chain_reply_.begin(), chain_reply_.end());
    chain_reply_.clear();
    mode_ = Mode::kIdle;
    return;
  }
  const auto letter = static_cast<char>(-static_cast<int>(b) & 0xFF);
  std::size_t args = static_cast<std::size_t>(epuck1::BinaryArgumentSize(letter));
  if (epuck2_ && b == epuck2::kSetActuators) args = epuck2::kActuatorBytes;
  if (b < 0x80) args = 0;  // a positive byte inside a chain is an unknown command
  if (args > 0) {
    command_ = b;
    args_.clear();
    args_needed_ = args;
    mode_ = Mode::kBinaryArgs;
  } else {
    BinaryCommand(b, r, chain_reply_);
  }
}

Bytes SercomResponder::Feed(std::span<const std::uint8_t> in, EmulatedEpuck& r) {
  Bytes out;
  for (const std::uint8_t b : in) {
    switch (mode_) {
      case Mode::kIdle:
        if (b >= 0x80) {
          mode_ = Mode::kBinaryCommand;
          chain_reply_.clear();
          BinaryByte(b, r, out);
        } else if (b != 0 && b != '\r' && b != '\n') {  // 0 is neither mode
          line_.assign(1, static_cast<char>(b));
          mode_ = Mode::kAscii;
        }
        break;
      case Mode::kBinaryCommand:
      case Mode::kBinaryArgs:
        BinaryByte(b, r, out);
        break;
      case Mode::kAscii:
        if (b == '\r' || b == '\n') {
          Ascii(line_, r, out);
          line_.clear();
          mode_ = Mode::kIdle;
        } else if (line_.size() < 256) {
          line_.push_back(static_cast<char>(b));
        }
        break;
    }
  }
  return out;
}

// ---- WifiResponder -----------------------------------------------------------------------

Bytes WifiResponder::Feed(std::span<const std::uint8_t> in, EmulatedEpuck& r) {
  Bytes out;
  buffer_.insert(buffer_.end(), in.begin(), in.end());
  std::size_t pos = 0;
  while (pos < buffer_.size()) {
    if (buffer_[pos] != epuck2::kWifiCommand) {
      ++pos;  // not a command packet: skipped
      continue;
    }
    if (buffer_.size() - pos < 1 + epuck2::kWifiCommandBytes) break;
    ++commands_;
    const std::uint8_t request = buffer_[pos + 1];
    const epuck2::Actuators a = epuck2::DecodeActuators(
        std::span<const std::uint8_t>(buffer_.data() + pos + 2, epuck2::kActuatorBytes));
    r.SetSpeed(a.left, a.right);
    if ((request & epuck2::kRequestImage) != 0) {
      out.push_back(epuck2::kWifiImage);
      out.insert(out.end(), epuck2::kWifiImageBytes, 0);
    }
    if ((request & epuck2::kRequestSensors) != 0) {
      out.push_back(epuck2::kWifiSensors);
      const Bytes block = epuck2::EncodeSensors(r.Epuck2Sensors());
      out.insert(out.end(), block.begin(), block.end());
      out.push_back(0);  // reserved 104th byte
    }
    if ((request & (epuck2::kRequestImage | epuck2::kRequestSensors)) == 0) {
      out.push_back(epuck2::kWifiAck);
    }
    pos += 1 + epuck2::kWifiCommandBytes;
  }
  buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(pos));
  return out;
}

}  // namespace brids::bridge::emulator
