#include "bridge/protocol/epuck1.hpp"

#include <cctype>
#include <charconv>
#include <cstdio>

namespace brids::bridge::epuck1 {

std::string EncodeSetSpeed(int left, int right) {
  return "D," + std::to_string(left) + "," + std::to_string(right) + "\r";
}
std::string EncodeLed(int led, int state) {
  return "L," + std::to_string(led) + "," + std::to_string(state) + "\r";
}
std::string EncodeSimple(char letter) { return std::string(1, letter) + "\r"; }

int ReplyArity(char letter) {
  switch (letter) {
    case 'd':
    case 'l':
    case 's':
    case 'r':
      return 0;
    case 'e':
    case 'q':
      return 2;
    case 'a':
      return 3;
    case 'n':
      return 8;
    case 'v':
    case 'z':
      return -1;
    default:
      return -2;
  }
}

std::variant<AsciiReply, std::string> ParseAsciiReply(std::string_view line) {
  if (line.empty()) return std::string("empty reply line");
  AsciiReply reply;
  reply.letter = line[0];
  const int arity = ReplyArity(reply.letter);
  if (arity == -2) {
    return "unknown reply letter 0x" +
           [&] {
             char buf[3];
             std::snprintf(buf, sizeof buf, "%02X", static_cast<unsigned char>(line[0]));
             return std::string(buf);
           }() +
           " in '" + std::string(line.substr(0, 32)) + "'";
  }
  std::string_view rest = line.substr(1);
  if (arity == -1) {
    if (rest.empty() || rest[0] != ',') return "text reply '" + std::string(line) + "' lacks ','";
    reply.text = std::string(rest.substr(1));
    return reply;
  }
  while (!rest.empty()) {
    if (rest[0] != ',') {
      return "reply '" + std::string(line) + "': expected ',' at column " +
             std::to_string(line.size() - rest.size() + 1);
    }
    rest.remove_prefix(1);
    int value = 0;
    const auto [ptr, ec] = std::from_chars(rest.data(), rest.data() + rest.size(), value);
    if (ec != std::errc() || ptr == rest.data()) {
      return "reply '" + std::string(line) + "': not an integer at column " +
             std::to_string(line.size() - rest.size() + 1);
    }
    if (value < -32768 || value > 65535) {
      return "reply '" + std::string(line) + "': " + std::to_string(value) +
             " is not a 16-bit value";
    }
    reply.values.push_back(value);
    rest.remove_prefix(static_cast<std::size_t>(ptr - rest.data()));
  }
  if (static_cast<int>(reply.values.size()) != arity) {
    return "reply '" + std::string(line) + "' has " + std::to_string(reply.values.size()) +
           " values, '" + std::string(1, reply.letter) + "' carries " + std::to_string(arity);
  }
  return reply;
}

void LineSplitter::Feed(std::span<const std::uint8_t> bytes, std::vector<std::string>& lines,
                        Rejections& rejects) {
  for (const std::uint8_t b : bytes) {
    if (b == '\r' || b == '\n') {
      if (overflow_) {
        overflow_ = false;
      } else if (!current_.empty()) {
        lines.push_back(std::move(current_));
      }
      current_.clear();
      continue;
    }
    if (overflow_) continue;
    if (current_.size() >= max_line_) {
      rejects.Add("line longer than " + std::to_string(max_line_) + " bytes dropped up to its end");
      overflow_ = true;
      current_.clear();
      continue;
    }
    current_.push_back(static_cast<char>(b));
  }
}

void LineSplitter::Clear() {
  current_.clear();
  overflow_ = false;
}

int BinaryReplySize(char letter) {
  switch (letter) {
    case 'D':
    case 'L':
      return 0;
    case 'E':
    case 'Q':
      return 4;
    case 'N':
    case 'O':
      return 16;
    case 'a':
    case 'u':
      return 6;
    case 'A':
      return 12;
    default:
      return -1;
  }
}

int BinaryArgumentSize(char letter) {
  switch (letter) {
    case 'D':
      return 4;
    case 'L':
      return 2;
    default:
      return 0;
  }
}

BinaryChain& BinaryChain::SetSpeed(int left, int right) {
  bytes_.push_back(Negated('D'));
  PutLe16(bytes_, left);
  PutLe16(bytes_, right);
  return *this;
}

BinaryChain& BinaryChain::SetLed(int led, int state) {
  bytes_.push_back(Negated('L'));
  bytes_.push_back(static_cast<std::uint8_t>(led));
  bytes_.push_back(static_cast<std::uint8_t>(state));
  return *this;
}

BinaryChain& BinaryChain::Get(char letter) {
  const int size = BinaryReplySize(letter);
  bytes_.push_back(Negated(letter));
  if (size > 0) reply_size_ += static_cast<std::size_t>(size);
  return *this;
}

Bytes BinaryChain::Build() const {
  Bytes out = bytes_;
  out.push_back(0x00);
  return out;
}

// ---- AsciiCodec --------------------------------------------------------------------------

Bytes AsciiCodec::EncodeCycle(WheelCommand command) {
  if (active_ && !expected_.empty()) Abandon();
  splitter_.Clear();
  draining_ = Drain::kNone;
  expected_ = {'d', 'q', 'n'};
  partial_ = {};
  active_ = true;
  const std::string text =
      EncodeSetSpeed(command.left, command.right) + EncodeSimple('Q') + EncodeSimple('N');
  return Bytes(text.begin(), text.end());
}

Bytes AsciiCodec::EncodeStop() const {
  const std::string text = EncodeSimple('S');
  return Bytes(text.begin(), text.end());
}

void AsciiCodec::Abandon() {
  if (active_ && !expected_.empty()) {
    rejections_.Add(std::string("reply truncated: '") + expected_.front() + "' never arrived");
    draining_ = Drain::kLate;  // the rest may still come, up to its 'n' line
  }
  expected_.clear();
  active_ = false;
}

FeedResult AsciiCodec::Reject(std::string reason, const std::string& line) {
  rejections_.Add(std::move(reason));
  // The reply ended if this line was its last one (expected or recognisably 'n').
  const bool ended = expected_.size() <= 1 || (!line.empty() && line[0] == 'n');
  draining_ = ended ? Drain::kNone : Drain::kRejected;
  expected_.clear();
  active_ = false;
  return FeedResult::kFailed;
}

FeedResult AsciiCodec::Feed(std::span<const std::uint8_t> bytes, SensorSnapshot& out) {
  std::vector<std::string> lines;
  const std::uint64_t splitter_rejections = rejections_.count();
  splitter_.Feed(bytes, lines, rejections_);
  FeedResult result = FeedResult::kPending;
  if (active_ && rejections_.count() != splitter_rejections) {
    result = Reject(rejections_.last(), "");  // an overlong line: this reply is garbled
  }
  for (const std::string& line : lines) {
    if (draining_ != Drain::kNone) {
      // The rest of a rejected or late reply: discarded up to its last line.
      if (line[0] == 'n' && std::holds_alternative<AsciiReply>(ParseAsciiReply(line))) {
        if (draining_ == Drain::kLate) ++late_replies_;
        draining_ = Drain::kNone;
      }
      continue;
    }
    if (!active_ || expected_.empty()) {
      rejections_.Add("unsolicited line '" + line.substr(0, 32) + "'");
      continue;
    }
    auto parsed = ParseAsciiReply(line);
    if (auto* why = std::get_if<std::string>(&parsed)) {
      result = Reject(*why, line);  // garbled: the cycle fails now, not at the timeout
      continue;
    }
    const AsciiReply& r = std::get<AsciiReply>(parsed);
    if (r.letter == 'z') {
      result = Reject(std::string("robot answered 'z,") + r.text + "' where '" + expected_.front() +
                          "' was expected",
                      line);
      continue;
    }
    if (r.letter != expected_.front()) {
      result = Reject(std::string("expected reply '") + expected_.front() + "', got '" +
                          line.substr(0, 32) + "'",
                      line);
      continue;
    }
    expected_.erase(expected_.begin());
    if (r.letter == 'q') {
      partial_.steps = {static_cast<std::uint16_t>(r.values[0]),
                        static_cast<std::uint16_t>(r.values[1])};
    } else if (r.letter == 'n') {
      std::array<std::uint16_t, 8> p{};
      for (std::size_t i = 0; i < 8; ++i) {
        p[i] = static_cast<std::uint16_t>(r.values[i] < 0 ? 0 : r.values[i]);
      }
      partial_.proximity = p;
    }
    if (expected_.empty()) {
      out = partial_;
      active_ = false;
      result = FeedResult::kComplete;
    }
  }
  return result;
}

// ---- BinaryCodec -------------------------------------------------------------------------

Bytes BinaryCodec::EncodeCycle(WheelCommand command) {
  if (active_) Abandon();
  buffer_.clear();
  drain_left_ = 0;
  active_ = true;
  return BinaryChain().SetSpeed(command.left, command.right).Get('Q').Get('N').Build();
}

Bytes BinaryCodec::EncodeStop() const { return BinaryChain().SetSpeed(0, 0).Build(); }

void BinaryCodec::Abandon() {
  if (active_) {
    rejections_.Add("binary reply truncated: " + std::to_string(buffer_.size()) + " of " +
                    std::to_string(kReplySize) + " bytes");
    drain_left_ = kReplySize - buffer_.size();  // the rest may still come, late
  }
  buffer_.clear();
  active_ = false;
}

FeedResult BinaryCodec::Feed(std::span<const std::uint8_t> bytes, SensorSnapshot& out) {
  if (drain_left_ > 0) {
    const std::size_t n = std::min(drain_left_, bytes.size());
    drain_left_ -= n;
    if (drain_left_ == 0) ++late_replies_;
    bytes = bytes.subspan(n);
    if (bytes.empty()) return FeedResult::kPending;
  }
  if (!active_) {
    if (!bytes.empty()) {
      rejections_.Add(std::to_string(bytes.size()) + " unsolicited bytes outside a cycle");
    }
    return FeedResult::kPending;
  }
  const std::size_t want = kReplySize - buffer_.size();
  const std::size_t take = std::min(want, bytes.size());
  buffer_.insert(buffer_.end(), bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(take));
  if (bytes.size() > take) {
    rejections_.Add(std::to_string(bytes.size() - take) +
                    " bytes beyond the 20-byte reply (garbage or a late reply)");
  }
  if (buffer_.size() < kReplySize) return FeedResult::kPending;
  active_ = false;
  SensorSnapshot s;
  s.steps = {ReadLe16(buffer_, 0), ReadLe16(buffer_, 2)};
  std::array<std::uint16_t, 8> p{};
  for (std::size_t i = 0; i < 8; ++i) {
    p[i] = ReadLe16(buffer_, 4 + 2 * i);
    if (p[i] > 4095) {
      rejections_.Add("binary reply rejected: proximity " + std::to_string(i) + " = " +
                      std::to_string(p[i]) + " at byte offset " + std::to_string(4 + 2 * i) +
                      " exceeds 4095 (misaligned reply)");
      buffer_.clear();
      return FeedResult::kFailed;
    }
  }
  s.proximity = p;
  out = s;
  buffer_.clear();
  return FeedResult::kComplete;
}

}  // namespace brids::bridge::epuck1
