// Fuzz target: the actuator board line protocol, both sides. The bridge's LineParser and
// ParseReply and the board's BoardModel get arbitrary bytes at arbitrary times. Invariants:
// every accepted body fits a line and re-frames to a line the parser accepts again; a parsed
// command encodes back to the same command; every reply line the board sends parses.
#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "bridge/protocol/actuator_board.hpp"
#include "tests/fuzz/fuzz_input.hpp"

using brids::fuzz::Require;
namespace board = brids::bridge::board;

namespace {
std::vector<std::string> Bodies(const std::string& text) {
  board::LineParser parser;
  std::vector<std::string> bodies;
  parser.Feed(text, bodies);
  return bodies;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  brids::fuzz::Input in(data, size);
  board::BoardModel model(in.Byte() * 10 + 1);
  board::LineParser bridge_side;
  std::int64_t now_ms = 0;
  while (!in.empty()) {
    const std::uint8_t control = in.Byte();
    const auto chunk = in.Take(control % 48 + 1);
    now_ms += control * 7;

    std::vector<std::string> bodies;
    bridge_side.Feed(chunk, bodies);
    for (const auto& body : bodies) {
      Require(body.size() + 5 <= board::kMaxLine, "an accepted body fits a line");
      const auto again = Bodies(board::Frame(body));
      Require(again.size() == 1 && again[0] == body, "an accepted body re-frames to itself");
      const auto command = board::ParseCommand(body);
      if (const auto* c = std::get_if<board::Command>(&command)) {
        const auto line = board::EncodeCommand(*c);
        const auto re = Bodies(line);
        Require(re.size() == 1, "an encoded command is one line");
        const auto back = board::ParseCommand(re[0]);
        Require(
            std::holds_alternative<board::Command>(back) && std::get<board::Command>(back) == *c,
            "a parsed command encodes back to itself");
      }
      (void)board::ParseReply(body);
    }

    const std::string reply = model.Receive(chunk, now_ms);
    for (const auto& body : Bodies(reply)) {
      const auto parsed = board::ParseReply(body);
      Require(std::holds_alternative<board::State>(parsed) || body.rfind("E,", 0) == 0,
              "the board answers a state or an error");
    }
    model.Tick(now_ms);
  }
  return 0;
}
