#include "bridge/protocol/actuator_board.hpp"

#include <charconv>
#include <cstdio>

namespace brids::bridge::board {
namespace {
std::string Hex2(std::uint8_t v) {
  char buf[3];
  std::snprintf(buf, sizeof buf, "%02X", v);
  return buf;
}
int HexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}
// Splits "a,b,c" into fields.
std::vector<std::string_view> Fields(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = s.find(',', start);
    out.push_back(s.substr(start, comma == std::string_view::npos ? s.npos : comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}
bool ParseUint(std::string_view s, std::uint32_t max, std::uint32_t& out) {
  if (s.empty()) return false;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && ptr == s.data() + s.size() && out <= max;
}
}  // namespace

std::uint8_t Checksum(std::string_view body) {
  std::uint8_t cs = 0;
  for (const char c : body) cs = static_cast<std::uint8_t>(cs ^ static_cast<std::uint8_t>(c));
  return cs;
}

std::string Frame(std::string_view body) {
  return "$" + std::string(body) + "*" + Hex2(Checksum(body)) + "\n";
}

std::string EncodeCommand(const Command& c) {
  const std::string on = c.on ? "1" : "0";
  switch (c.kind) {
    case Command::Kind::kPump:
      return Frame("P" + std::to_string(c.index) + "," + on + "," + std::to_string(c.duration_ms));
    case Command::Kind::kFan:
      return Frame("F" + std::to_string(c.index) + "," + on);
    case Command::Kind::kVibration:
      return Frame("V1," + on);
    case Command::Kind::kStop:
      return Frame("S");
    case Command::Kind::kQuery:
      return Frame("Q");
  }
  return Frame("Q");
}

std::vector<Command> CommandsFor(const State& w) {
  using K = Command::Kind;
  return {{K::kPump, 1, w.pump1, 0},
          {K::kPump, 2, w.pump2, 0},
          {K::kFan, 1, w.fan1, 0},
          {K::kFan, 2, w.fan2, 0},
          {K::kVibration, 1, w.vibration, 0}};
}

std::string EncodeState(const State& s) {
  auto b = [](bool v) { return v ? ",1" : ",0"; };
  return Frame(std::string("T") + b(s.pump1) + b(s.pump2) + b(s.fan1) + b(s.fan2) + b(s.vibration));
}

std::string EncodeError(std::string_view reason) {
  // The reason may quote rejected bytes: anything that would break the framing ('$', '*',
  // control bytes) becomes '?', and the line is cut to the line limit, so the bridge always
  // receives the error as one valid line. ('$' + body + '*' + 2 digits + '\n' <= kMaxLine.)
  std::string body = "E,";
  for (const char c : reason) {
    if (body.size() + 5 >= kMaxLine) break;
    body.push_back(c == '$' || c == '*' || c < 0x20 || c > 0x7e ? '?' : c);
  }
  return Frame(body);
}

void LineParser::Feed(std::string_view text, std::vector<std::string>& bodies) {
  Feed(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(text.data()),
                                     text.size()),
       bodies);
}

void LineParser::Feed(std::span<const std::uint8_t> bytes, std::vector<std::string>& bodies) {
  for (const std::uint8_t b : bytes) {
    const char c = static_cast<char>(b);
    if (c == '$') {
      if (skipped_ > 0) {
        rejections_.Add(std::to_string(skipped_) + " bytes before '$' skipped");
        skipped_ = 0;
      }
      if (in_line_ && !line_.empty()) {
        rejections_.Add("line '" + line_.substr(0, 20) + "' truncated by a new '$'");
      }
      in_line_ = true;
      line_.clear();
      continue;
    }
    if (!in_line_) {
      if (c != '\n' && c != '\r') ++skipped_;
      continue;
    }
    if (c == '\n') {
      Finish(bodies);
      continue;
    }
    if (line_.size() + 2 >= kMaxLine) {  // '$' and '\n' count towards the limit
      rejections_.Add("line longer than " + std::to_string(kMaxLine) + " bytes rejected");
      in_line_ = false;
      line_.clear();
      continue;
    }
    line_.push_back(c);
  }
}

void LineParser::Finish(std::vector<std::string>& bodies) {
  in_line_ = false;
  std::string line = std::move(line_);
  line_.clear();
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const std::size_t star = line.rfind('*');
  if (star == std::string::npos || star + 3 != line.size()) {
    rejections_.Add("line '" + line.substr(0, 20) + "' lacks '*' and two checksum digits");
    return;
  }
  const int hi = HexDigit(line[star + 1]);
  const int lo = HexDigit(line[star + 2]);
  if (hi < 0 || lo < 0) {
    rejections_.Add("line '" + line.substr(0, 20) + "': checksum is not two uppercase hex digits");
    return;
  }
  const std::string body = line.substr(0, star);
  const auto got = static_cast<std::uint8_t>(hi * 16 + lo);
  const std::uint8_t want = Checksum(body);
  if (got != want) {
    rejections_.Add("line '" + body.substr(0, 20) + "': checksum " + Hex2(got) + ", computed " +
                    Hex2(want));
    return;
  }
  bodies.push_back(body);
}

std::variant<Command, std::string> ParseCommand(std::string_view body) {
  if (body.empty()) return std::string("empty command");
  Command c;
  const char letter = body[0];
  if (letter == 'S' || letter == 'Q') {
    if (body.size() != 1) return "command '" + std::string(body) + "' takes no fields";
    c.kind = letter == 'S' ? Command::Kind::kStop : Command::Kind::kQuery;
    return c;
  }
  const auto f = Fields(body.substr(1));
  std::uint32_t index = 0;
  std::uint32_t on = 0;
  auto bad = [&](const std::string& what) {
    return "command '" + std::string(body) + "': " + what;
  };
  if (letter != 'P' && letter != 'F' && letter != 'V') {
    return bad("unknown command letter");
  }
  const std::size_t want = letter == 'P' ? 3 : 2;
  if (f.size() != want) return bad("expects " + std::to_string(want) + " fields");
  if (!ParseUint(f[0], 2, index) || index < 1 || (letter == 'V' && index != 1)) {
    return bad("bad output index '" + std::string(f[0]) + "'");
  }
  if (!ParseUint(f[1], 1, on)) return bad("on/off must be 0 or 1");
  c.index = static_cast<int>(index);
  c.on = on == 1;
  if (letter == 'P') {
    c.kind = Command::Kind::kPump;
    if (!ParseUint(f[2], kMaxDurationMs, c.duration_ms)) {
      return bad("duration must be 0.." + std::to_string(kMaxDurationMs) + " ms");
    }
  } else {
    c.kind = letter == 'F' ? Command::Kind::kFan : Command::Kind::kVibration;
  }
  return c;
}

std::variant<State, std::string> ParseReply(std::string_view body) {
  if (body.size() >= 2 && body[0] == 'E' && body[1] == ',') {
    return "board rejected a line: " + std::string(body.substr(2));
  }
  if (body.empty() || body[0] != 'T') return "unexpected board reply '" + std::string(body) + "'";
  const auto f = Fields(body.substr(1));
  if (f.size() != 6 || !f[0].empty()) return "state reply '" + std::string(body) + "' malformed";
  bool v[5];
  for (std::size_t i = 0; i < 5; ++i) {
    std::uint32_t x = 0;
    if (!ParseUint(f[i + 1], 1, x)) return "state reply '" + std::string(body) + "' malformed";
    v[i] = x == 1;
  }
  return State{v[0], v[1], v[2], v[3], v[4]};
}

std::string BoardModel::Receive(std::span<const std::uint8_t> bytes, std::int64_t now_ms) {
  const std::uint64_t before = parser_.rejections().count();
  std::vector<std::string> bodies;
  parser_.Feed(bytes, bodies);
  std::string reply;
  if (parser_.rejections().count() != before) reply += EncodeError(parser_.rejections().last());
  for (const std::string& body : bodies) {
    last_valid_ms_ = now_ms;
    auto parsed = ParseCommand(body);
    if (auto* why = std::get_if<std::string>(&parsed)) {
      ++commands_rejected_;
      reply += EncodeError(*why);
      continue;
    }
    const Command& c = std::get<Command>(parsed);
    switch (c.kind) {
      case Command::Kind::kPump: {
        (c.index == 1 ? state_.pump1 : state_.pump2) = c.on;
        pump_until_ms_[c.index - 1] = c.on && c.duration_ms > 0 ? now_ms + c.duration_ms : 0;
        break;
      }
      case Command::Kind::kFan:
        (c.index == 1 ? state_.fan1 : state_.fan2) = c.on;
        break;
      case Command::Kind::kVibration:
        state_.vibration = c.on;
        break;
      case Command::Kind::kStop:
        state_ = {};
        pump_until_ms_[0] = pump_until_ms_[1] = 0;
        break;
      case Command::Kind::kQuery:
        break;
    }
    reply += EncodeState(state_);
  }
  return reply;
}

void BoardModel::Tick(std::int64_t now_ms) {
  for (int i = 0; i < 2; ++i) {
    if (pump_until_ms_[i] != 0 && now_ms >= pump_until_ms_[i]) {
      (i == 0 ? state_.pump1 : state_.pump2) = false;
      pump_until_ms_[i] = 0;
    }
  }
  if (last_valid_ms_ >= 0 && now_ms - last_valid_ms_ >= timeout_ms_) {
    state_ = {};
    pump_until_ms_[0] = pump_until_ms_[1] = 0;
  }
}

}  // namespace brids::bridge::board
