// The actuator board line protocol (ours; the thesis robot's extra microcontroller behind a
// MAX3232 drives two odor pumps, two fans and a vibration motor). Both sides live here: the
// bridge encodes commands and parses state replies; the board (BoardModel, used by the
// emulator and usable as the firmware's reference) parses commands and answers.
//
//   line     = "$" body "*" CS "\n"          ("\r\n" accepted; at most 64 bytes)
//   CS       = two uppercase hex digits, XOR of every byte of body
//   bridge -> board bodies:
//     P<n>,<on>,<ms>   odor pump n (1|2) on (1) / off (0); ms 0..600000: run time, then off
//                      by itself (0 = until changed)
//     F<n>,<on>        fan n (1|2)
//     V1,<on>          vibration motor
//     S                every output off
//     Q                query
//   board -> bridge bodies:
//     T,<p1>,<p2>,<f1>,<f2>,<v>   the state after every accepted command (0|1 each)
//     E,<reason>                  a rejected line (bad checksum, unknown command, bad field)
//   The board switches every output off after 'board_timeout_ms' without a valid line, so
//   the bridge resends the state periodically; a dead bridge cannot leave a pump running.
//   Example: "$P1,1,2000*" + XOR("P1,1,2000") = "$P1,1,2000*52\n".
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "bridge/protocol/codec.hpp"

namespace brids::bridge::board {

inline constexpr std::size_t kMaxLine = 64;
inline constexpr std::uint32_t kMaxDurationMs = 600000;

struct State {
  bool pump1 = false;
  bool pump2 = false;
  bool fan1 = false;
  bool fan2 = false;
  bool vibration = false;
  friend bool operator==(const State&, const State&) = default;
};

struct Command {
  enum class Kind { kPump, kFan, kVibration, kStop, kQuery };
  Kind kind = Kind::kQuery;
  int index = 1;  // 1 or 2 (vibration: 1)
  bool on = false;
  std::uint32_t duration_ms = 0;  // pumps only; 0 = until changed
  friend bool operator==(const Command&, const Command&) = default;
};

// XOR of the bytes of 'body'.
std::uint8_t Checksum(std::string_view body);
// "$" body "*" CS "\n".
std::string Frame(std::string_view body);

std::string EncodeCommand(const Command& c);
// The commands that bring the board to 'wanted' (pumps with duration 0).
std::vector<Command> CommandsFor(const State& wanted);
std::string EncodeState(const State& s);
std::string EncodeError(std::string_view reason);

// Splits a byte stream into checked line bodies: bytes before '$' are skipped, a line longer
// than kMaxLine or with a bad checksum is rejected with its reason; a '$' inside a line
// restarts the line (resynchronisation after truncation).
class LineParser {
 public:
  void Feed(std::span<const std::uint8_t> bytes, std::vector<std::string>& bodies);
  void Feed(std::string_view text, std::vector<std::string>& bodies);
  [[nodiscard]] const Rejections& rejections() const { return rejections_; }

 private:
  void Finish(std::vector<std::string>& bodies);
  std::string line_;
  bool in_line_ = false;
  std::size_t skipped_ = 0;
  Rejections rejections_;
};

std::variant<Command, std::string> ParseCommand(std::string_view body);
// A 'T' body gives the state; an 'E' body or anything else gives a reason.
std::variant<State, std::string> ParseReply(std::string_view body);

// The board side: applies commands, times pumps and the silence watchdog. Times are
// milliseconds of any monotonic clock, passed in.
class BoardModel {
 public:
  explicit BoardModel(std::uint32_t timeout_ms = 1000) : timeout_ms_(timeout_ms) {}
  // Feeds received bytes at 'now_ms'; returns the reply lines to send.
  std::string Receive(std::span<const std::uint8_t> bytes, std::int64_t now_ms);
  // Ends pump runs and applies the silence watchdog.
  void Tick(std::int64_t now_ms);
  [[nodiscard]] const State& state() const { return state_; }
  [[nodiscard]] const Rejections& rejections() const { return parser_.rejections(); }
  [[nodiscard]] std::uint64_t commands_rejected() const { return commands_rejected_; }

 private:
  std::uint32_t timeout_ms_;
  State state_;
  LineParser parser_;
  std::int64_t last_valid_ms_ = -1;
  std::int64_t pump_until_ms_[2] = {0, 0};  // 0 = no end
  std::uint64_t commands_rejected_ = 0;
};

}  // namespace brids::bridge::board
