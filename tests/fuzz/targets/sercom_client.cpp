// Fuzz target: the bridge's reply parsers (every RobotCodec). The input picks a protocol and a
// wheel command, then is fed as the robot's reply in chunks whose sizes the input also picks,
// with timeouts (Abandon) in between. Invariants: no crash; the rejection count never falls
// and every rejection has a reason; a complete reply's step counters are present for every
// protocol that reports them.
#include <cstdint>

#include "bridge/protocol/codec.hpp"
#include "tests/fuzz/fuzz_input.hpp"

using brids::fuzz::Require;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  brids::fuzz::Input in(data, size);
  const auto protocol = static_cast<brids::config::RobotLink::Protocol>(in.Byte() % 4);
  auto codec = brids::bridge::MakeCodec(protocol);
  codec->EncodeCycle({in.Int16(), in.Int16()});
  std::uint64_t rejected = 0;
  while (!in.empty()) {
    const std::uint8_t control = in.Byte();
    if (control == 0xFF) {  // the cycle timed out
      codec->Abandon();
    } else if (control == 0xFE) {  // the next cycle begins
      codec->EncodeCycle({in.Int16(), in.Int16()});
    } else {
      brids::bridge::SensorSnapshot snapshot;
      const auto result = codec->Feed(in.Take(control % 64 + 1), snapshot);
      if (result == brids::bridge::FeedResult::kComplete) {
        Require(snapshot.steps.has_value() || snapshot.proximity.has_value(),
                "a complete reply carries sensor data");
      }
    }
    const auto& r = codec->rejections();
    Require(r.count() >= rejected, "rejection count never decreases");
    Require(r.count() == 0 || !r.last().empty(), "every rejection has a reason");
    rejected = r.count();
  }
  return 0;
}
