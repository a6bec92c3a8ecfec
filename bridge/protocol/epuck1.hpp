// e-puck v1 "BTcom" sercom (GCtronic e-puck-library program/BTcom/BTcom.c, version 2.0.0
// January 2008, read with the search tool; our own code). Checked there:
//  ASCII: the firmware reads up to '\r' or '\n', upper-cases the first letter, and answers
//   the lowercase letter, optional ",values", then "\r\n":
//     "D,l,r" -> "d"   "E" -> "e,l,r" (the last D values as given)   "Q" -> "q,l,r" steps
//     "A" -> "a,x,y,z"   "N" -> "n,p0,...,p7"   "L,n,s" -> "l"   "S" -> "s" (motors and ring
//     LEDs off)   "R" -> "r" then reboot + banner   "V" -> "v,Version 2.0.0 January 2008"
//     unknown -> "z,Command not found". Values print with %d of a 16-bit int.
//   We send '\r' only: a trailing '\n' would be read as the start of the next command.
//  Binary: a byte >= 0x80 is a negated command letter; commands chain until a 0x00 byte;
//   the replies of the chain are sent together, 16-bit values little-endian (lo, hi) despite
//   the file's "big endian" remark. -'D' reads 4 argument bytes (left lo/hi, right lo/hi)
//   and replies nothing; -'L' reads 2 (led, state); -'E' 4, -'Q' 4, -'N' 16, -'O' 16,
//   -'a' 6, -'A' 12 (three floats), -'u' 6 reply bytes. No binary S/R/P/V; unknown bytes are
//   silently ignored.
#pragma once

#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "bridge/protocol/codec.hpp"

namespace brids::bridge::epuck1 {

// ---- ASCII -------------------------------------------------------------------------------

std::string EncodeSetSpeed(int left, int right);  // "D,l,r\r"
std::string EncodeLed(int led, int state);        // "L,n,s\r"
std::string EncodeSimple(char letter);            // "E\r", "Q\r", "N\r", "A\r", "S\r", "V\r", "R\r"

struct AsciiReply {
  char letter = 0;          // lowercase reply letter
  std::vector<int> values;  // parsed integers (empty for text replies)
  std::string text;         // text replies ('v', 'z'): everything after the comma
};

// The number of integers reply 'letter' carries, -1 for a text reply, -2 if unknown.
int ReplyArity(char letter);

// Parses one reply line without its terminator. Returns the reply or a reason.
std::variant<AsciiReply, std::string> ParseAsciiReply(std::string_view line);

// Splits a byte stream into lines at '\r' / '\n' (empty lines skipped). A line longer than
// 'max_line' is dropped up to its terminator, with a rejection.
class LineSplitter {
 public:
  explicit LineSplitter(std::size_t max_line = 128) : max_line_(max_line) {}
  // Appends complete lines to 'lines'; rejections (overlong, NUL/control bytes) to 'rejects'.
  void Feed(std::span<const std::uint8_t> bytes, std::vector<std::string>& lines,
            Rejections& rejects);
  void Clear();
  [[nodiscard]] std::size_t pending() const { return current_.size(); }

 private:
  std::size_t max_line_;
  std::string current_;
  bool overflow_ = false;
};

// ---- binary ------------------------------------------------------------------------------

inline constexpr std::uint8_t Negated(char letter) {
  return static_cast<std::uint8_t>(-static_cast<int>(letter) & 0xFF);
}
// Reply bytes of binary command 'letter' (0 for commands without a reply), -1 if unknown.
int BinaryReplySize(char letter);
// Argument bytes binary command 'letter' reads after itself.
int BinaryArgumentSize(char letter);

// Builds one binary chain.
class BinaryChain {
 public:
  BinaryChain& SetSpeed(int left, int right);
  BinaryChain& SetLed(int led, int state);
  BinaryChain& Get(char letter);  // E, Q, N, O, a, A, u
  // The chain with its 0x00 terminator.
  [[nodiscard]] Bytes Build() const;
  [[nodiscard]] std::size_t reply_size() const { return reply_size_; }

 private:
  Bytes bytes_;
  std::size_t reply_size_ = 0;
};

// ---- codecs ------------------------------------------------------------------------------

// Cycle: "D,l,r\rQ\rN\r" (pipelined; the firmware's UART buffer holds the next commands);
// expects 'd', 'q,l,r', 'n,p0..p7' in that order. A line that is not the expected reply
// (garbled, wrong letter, 'z', or an overlong line) fails the cycle at once (kFailed); the
// rest of that reply is then drained up to its last line ('n'), as is a timed-out reply.
class AsciiCodec final : public RobotCodec {
 public:
  [[nodiscard]] std::string_view name() const override { return "EPUCK1_ASCII"; }
  Bytes EncodeCycle(WheelCommand command) override;
  [[nodiscard]] Bytes EncodeStop() const override;
  FeedResult Feed(std::span<const std::uint8_t> bytes, SensorSnapshot& out) override;
  void Abandon() override;
  [[nodiscard]] bool Draining() const override { return draining_ != Drain::kNone; }

 private:
  enum class Drain { kNone, kRejected, kLate };  // why the rest of a reply is being drained
  // A rejected line ends the cycle: the rest of the reply is drained unless 'line' ended it.
  FeedResult Reject(std::string reason, const std::string& line);
  LineSplitter splitter_;
  std::vector<char> expected_;  // reply letters still expected, in order
  SensorSnapshot partial_;
  bool active_ = false;
  Drain draining_ = Drain::kNone;
};

// Cycle: -'D' l r, -'Q', -'N', 0x00; expects 4 + 16 bytes (steps, proximity). Proximity
// values above 4095 (12-bit ADC) mark a misaligned reply, which is rejected. After a timeout
// the missing bytes of that reply are drained when they come late.
class BinaryCodec final : public RobotCodec {
 public:
  static constexpr std::size_t kReplySize = 20;
  [[nodiscard]] std::string_view name() const override { return "EPUCK1_BINARY"; }
  Bytes EncodeCycle(WheelCommand command) override;
  [[nodiscard]] Bytes EncodeStop() const override;
  FeedResult Feed(std::span<const std::uint8_t> bytes, SensorSnapshot& out) override;
  void Abandon() override;
  [[nodiscard]] bool Draining() const override { return drain_left_ > 0; }

 private:
  Bytes buffer_;
  bool active_ = false;
  std::size_t drain_left_ = 0;  // bytes of a timed-out reply still to come
};

}  // namespace brids::bridge::epuck1
