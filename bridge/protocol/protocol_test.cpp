// Codecs against the emulator's firmware responders, in memory (the pty runs are in
// tests/integration/bridge).
#include <gtest/gtest.h>

#include "bridge/emulator/emulated_epuck.hpp"
#include "bridge/protocol/actuator_board.hpp"
#include "bridge/protocol/epuck1.hpp"
#include "bridge/protocol/epuck2.hpp"

namespace brids::bridge {
namespace {

Bytes B(std::string_view s) { return Bytes(s.begin(), s.end()); }
std::string S(const Bytes& b) { return std::string(b.begin(), b.end()); }

struct Rig {
  emulator::EmulatedEpuck robot{sim::DiffDriveParams{}, Pose2{}, 3};
};

TEST(Epuck1Ascii, EveryCommandAnswersAsBTcom) {
  Rig rig;
  emulator::SercomResponder fw(false);
  auto ask = [&](std::string_view cmd) { return S(fw.Feed(B(cmd), rig.robot)); };
  EXPECT_EQ(ask(epuck1::EncodeSetSpeed(1500, -200)), "d\r\n");
  EXPECT_EQ(ask(epuck1::EncodeSimple('E')), "e,1500,-200\r\n");  // as given, unclamped
  EXPECT_EQ(ask(epuck1::EncodeSimple('S')), "s\r\n");
  EXPECT_EQ(ask(epuck1::EncodeSimple('E')), "e,0,0\r\n");
  EXPECT_EQ(ask(epuck1::EncodeSimple('Q')), "q,0,0\r\n");
  EXPECT_EQ(ask(epuck1::EncodeSimple('A')), "a,2000,2100,2600\r\n");
  EXPECT_EQ(ask(epuck1::EncodeSimple('N')), "n,30,31,32,33,34,35,36,37\r\n");
  EXPECT_EQ(ask(epuck1::EncodeLed(2, 1)), "l\r\n");
  EXPECT_EQ(rig.robot.leds[2], 1);
  EXPECT_EQ(ask(epuck1::EncodeSimple('V')), "v,Version 2.0.0 January 2008\r\n");
  EXPECT_EQ(ask("Y\r"), "z,Command not found\r\n");
  EXPECT_EQ(ask("W\r"), "");
  EXPECT_EQ(ask("e\r"), "e,0,0\r\n");  // lowercase accepted
  const std::string reset = ask(epuck1::EncodeSimple('R'));
  EXPECT_EQ(reset.rfind("r\r\n", 0), 0U);
  EXPECT_NE(reset.find("WELCOME"), std::string::npos);
}

TEST(Epuck1Ascii, ParsesAndChecksReplies) {
  auto ok = epuck1::ParseAsciiReply("q,-3,65535");
  ASSERT_TRUE(std::holds_alternative<epuck1::AsciiReply>(ok));
  EXPECT_EQ(std::get<epuck1::AsciiReply>(ok).values, (std::vector<int>{-3, 65535}));
  EXPECT_TRUE(std::holds_alternative<std::string>(epuck1::ParseAsciiReply("q,1")));
  EXPECT_TRUE(std::holds_alternative<std::string>(epuck1::ParseAsciiReply("n,1,2,x")));
  EXPECT_TRUE(std::holds_alternative<std::string>(epuck1::ParseAsciiReply("q,1,70000")));
  EXPECT_TRUE(std::holds_alternative<std::string>(epuck1::ParseAsciiReply("#junk")));
  auto z = epuck1::ParseAsciiReply("z,Command not found");
  ASSERT_TRUE(std::holds_alternative<epuck1::AsciiReply>(z));
  EXPECT_EQ(std::get<epuck1::AsciiReply>(z).text, "Command not found");
}

TEST(Epuck1Ascii, CodecCycleSendsCarriageReturnsOnlyAndParses) {
  Rig rig;
  emulator::SercomResponder fw(false);
  epuck1::AsciiCodec codec;
  const Bytes cycle = codec.EncodeCycle({300, -300});
  EXPECT_EQ(S(cycle), "D,300,-300\rQ\rN\r");
  EXPECT_EQ(std::count(cycle.begin(), cycle.end(), '\n'), 0);
  rig.robot.Advance(1.0);
  const Bytes reply = fw.Feed(cycle, rig.robot);
  SensorSnapshot snap;
  // Byte-at-a-time delivery must give the same result.
  int completed = 0;
  for (const std::uint8_t b : reply) {
    completed += codec.Feed(std::span(&b, 1), snap) == FeedResult::kComplete ? 1 : 0;
  }
  ASSERT_EQ(completed, 1);
  ASSERT_TRUE(snap.steps && snap.proximity);
  EXPECT_EQ((*snap.proximity)[7], 37);
  EXPECT_EQ(codec.rejections().count(), 0U);
}

TEST(Epuck1Ascii, AGarbledLineFailsTheCycleAtOnceAndTheRestOfItsReplyIsDrained) {
  epuck1::AsciiCodec codec;
  SensorSnapshot snap;
  codec.EncodeCycle({0, 0});
  // Garbage where 'd' belongs: the cycle fails now (no waiting for the reply timeout), and the
  // rest of this reply ('q', 'n') is discarded, not taken for the next cycle's.
  EXPECT_EQ(codec.Feed(B("\x01\x7f@@\r\n"), snap), FeedResult::kFailed);
  EXPECT_TRUE(codec.Draining());
  EXPECT_EQ(codec.Feed(B("q,5,6\r\nn,1,2,3,4,5,6,7,8\r\n"), snap), FeedResult::kPending);
  EXPECT_FALSE(codec.Draining());
  EXPECT_EQ(codec.rejections().count(), 1U);
  // An overlong line and a short 'q' fail their cycles too, each with a reason.
  codec.EncodeCycle({0, 0});
  EXPECT_EQ(codec.Feed(B("d\r\n" + std::string(300, 'x') + "\r\n"), snap), FeedResult::kFailed);
  EXPECT_NE(codec.rejections().last().find("longer than"), std::string::npos);
  codec.EncodeCycle({0, 0});
  EXPECT_EQ(codec.Feed(B("d\r\nq,1\r\n"), snap), FeedResult::kFailed);
  EXPECT_NE(codec.rejections().last().find("has 1 values"), std::string::npos);
  // A garbled last line ends the reply: nothing to drain; the next cycle parses normally.
  codec.EncodeCycle({0, 0});
  EXPECT_EQ(codec.Feed(B("d\r\nq,5,6\r\nn,1,2\r\n"), snap), FeedResult::kFailed);
  EXPECT_FALSE(codec.Draining());
  codec.EncodeCycle({0, 0});
  EXPECT_EQ(codec.Feed(B("d\r\nq,5,6\r\nn,1,2,3,4,5,6,7,8\r\n"), snap), FeedResult::kComplete);
  EXPECT_EQ((*snap.steps)[0], 5);
}

TEST(Epuck1Ascii, ALateReplyIsDrainedAndCountedNotTakenForTheNextCycle) {
  epuck1::AsciiCodec codec;
  SensorSnapshot snap;
  codec.EncodeCycle({0, 0});
  EXPECT_EQ(codec.Feed(B("d\r\n"), snap), FeedResult::kPending);
  codec.Abandon();  // timeout
  EXPECT_TRUE(codec.Draining());
  EXPECT_EQ(codec.Feed(B("q,1,2\r\nn,9,9,9,9,9,9,9,9\r\n"), snap), FeedResult::kPending);
  EXPECT_FALSE(codec.Draining());
  EXPECT_EQ(codec.late_replies(), 1U);
  EXPECT_FALSE(snap.steps);
}

TEST(Epuck1Ascii, CommandNotFoundFailsTheCycleAndTruncationIsCounted) {
  epuck1::AsciiCodec codec;
  SensorSnapshot snap;
  codec.EncodeCycle({0, 0});
  EXPECT_EQ(codec.Feed(B("z,Command not found\r\n"), snap), FeedResult::kFailed);
  codec.EncodeCycle({0, 0});
  EXPECT_EQ(codec.Feed(B("d\r\nq,1,"), snap), FeedResult::kPending);
  codec.Abandon();
  EXPECT_NE(codec.rejections().last().find("truncated"), std::string::npos);
  // The next cycle starts clean although "q,1," was pending.
  codec.EncodeCycle({0, 0});
  EXPECT_EQ(codec.Feed(B("d\r\nq,1,2\r\nn,0,0,0,0,0,0,0,0\r\n"), snap), FeedResult::kComplete);
}

TEST(Epuck1Binary, ChainBytesAndLittleEndianReplies) {
  const Bytes chain = epuck1::BinaryChain().SetSpeed(-2, 0x0102).Get('Q').Get('N').Build();
  EXPECT_EQ(chain, (Bytes{0xBC, 0xFE, 0xFF, 0x02, 0x01, 0xAF, 0xB2, 0x00}));
  Rig rig;
  emulator::SercomResponder fw(false);
  epuck1::BinaryCodec codec;
  const Bytes reply = fw.Feed(codec.EncodeCycle({1000, 1000}), rig.robot);
  ASSERT_EQ(reply.size(), epuck1::BinaryCodec::kReplySize);
  EXPECT_EQ(rig.robot.given_left(), 1000);
  rig.robot.Advance(40.0);  // 40000 steps: the counter wraps
  const Bytes r2 = fw.Feed(codec.EncodeCycle({1000, 1000}), rig.robot);
  SensorSnapshot snap;
  ASSERT_EQ(codec.Feed(r2, snap), FeedResult::kComplete);
  EXPECT_EQ((*snap.steps)[0], static_cast<std::uint16_t>(40000 & 0xFFFF));
  // E echoes in binary too.
  const Bytes e = fw.Feed(epuck1::BinaryChain().Get('E').Build(), rig.robot);
  EXPECT_EQ(e, (Bytes{0xE8, 0x03, 0xE8, 0x03}));
  EXPECT_EQ(fw.Feed(epuck1::BinaryChain().Get('a').Get('A').Build(), rig.robot).size(), 18U);
}

TEST(Epuck1Binary, MisalignedAndTruncatedRepliesAreRejected) {
  epuck1::BinaryCodec codec;
  SensorSnapshot snap;
  codec.EncodeCycle({0, 0});
  Bytes bad(20, 0xFF);
  EXPECT_EQ(codec.Feed(bad, snap), FeedResult::kFailed);
  EXPECT_NE(codec.rejections().last().find("byte offset 4"), std::string::npos);
  codec.EncodeCycle({0, 0});
  EXPECT_EQ(codec.Feed(Bytes(7, 0), snap), FeedResult::kPending);
  codec.Abandon();
  EXPECT_NE(codec.rejections().last().find("7 of 20"), std::string::npos);
  // The 13 missing bytes, late, are drained and counted; the next cycle's 20 are its own.
  EXPECT_TRUE(codec.Draining());
  EXPECT_EQ(codec.Feed(Bytes(13, 0), snap), FeedResult::kPending);
  EXPECT_FALSE(codec.Draining());
  EXPECT_EQ(codec.late_replies(), 1U);
  codec.EncodeCycle({0, 0});
  EXPECT_EQ(codec.Feed(Bytes(20, 0), snap), FeedResult::kComplete);
}

TEST(Epuck2, SercomV2ActuatorsAndSensorBlock) {
  epuck2::Actuators a;
  a.left = -500;
  a.right = 700;
  a.leds = 0x05;
  a.sound = 2;
  const Bytes act = epuck2::EncodeActuators(a);
  ASSERT_EQ(act.size(), 19U);
  EXPECT_EQ(epuck2::DecodeActuators(act), a);
  const Bytes cycle = epuck2::EncodeSercomCycle(a);
  ASSERT_EQ(cycle.size(), 22U);
  EXPECT_EQ(cycle[0], 0xF7);
  EXPECT_EQ(cycle[20], 0xF8);
  EXPECT_EQ(cycle[21], 0x00);

  Rig rig;
  emulator::SercomResponder fw(true);
  epuck2::SercomV2Codec codec;
  const Bytes reply = fw.Feed(codec.EncodeCycle({-500, 700}), rig.robot);
  ASSERT_EQ(reply.size(), epuck2::kSensorBytes);
  EXPECT_EQ(rig.robot.given_right(), 700);
  EXPECT_EQ(ReadLe16(reply, epuck2::offset::kBattery), 3600);
  SensorSnapshot snap;
  ASSERT_EQ(codec.Feed(reply, snap), FeedResult::kComplete);
  EXPECT_EQ(*snap.battery_raw, 3600);
  EXPECT_EQ((*snap.proximity)[1], 31);
  // e-puck2 sercom still answers the v1 ASCII commands.
  EXPECT_EQ(S(fw.Feed(B("E\r"), rig.robot)), "e,-500,700\r\n");
}

TEST(Epuck2, WifiPacketsAndResynchronisation) {
  Rig rig;
  emulator::WifiResponder fw;
  epuck2::WifiCodec codec;
  const Bytes cmd = codec.EncodeCycle({250, 250});
  ASSERT_EQ(cmd.size(), 21U);
  EXPECT_EQ(cmd[0], 0x80);
  EXPECT_EQ(cmd[1], epuck2::kRequestSensors);
  Bytes reply = fw.Feed(cmd, rig.robot);
  ASSERT_EQ(reply.size(), 1 + epuck2::kWifiSensorBytes);
  EXPECT_EQ(reply[0], 0x02);
  EXPECT_EQ(fw.Feed(codec.EncodeStop(), rig.robot), Bytes{epuck2::kWifiAck});
  EXPECT_EQ(rig.robot.given_left(), 0);
  Bytes noisy{0x55, 0x66, epuck2::kWifiAck};
  noisy.insert(noisy.end(), reply.begin(), reply.end());
  SensorSnapshot snap;
  EXPECT_EQ(codec.Feed(Bytes(noisy.begin(), noisy.begin() + 50), snap), FeedResult::kPending);
  EXPECT_EQ(codec.Feed(Bytes(noisy.begin() + 50, noisy.end()), snap), FeedResult::kComplete);
  EXPECT_EQ(codec.rejections().count(), 1U);  // the two garbage bytes
}

TEST(ActuatorBoard, FrameChecksumAndBothSides) {
  EXPECT_EQ(board::Frame("P1,1,2000"), "$P1,1,2000*52\n");
  board::BoardModel b(1000);
  std::string reply =
      b.Receive(B(board::EncodeCommand({board::Command::Kind::kPump, 1, true, 2000})), 0);
  board::LineParser p;
  std::vector<std::string> bodies;
  p.Feed(reply, bodies);
  ASSERT_EQ(bodies.size(), 1U);
  auto st = board::ParseReply(bodies[0]);
  ASSERT_TRUE(std::holds_alternative<board::State>(st));
  EXPECT_TRUE(std::get<board::State>(st).pump1);
  b.Receive(B(board::EncodeCommand({board::Command::Kind::kQuery})), 900);  // keep-alive
  b.Receive(B(board::EncodeCommand({board::Command::Kind::kFan, 2, true, 0})), 1800);
  b.Tick(1999);
  EXPECT_TRUE(b.state().pump1);
  b.Tick(2000);
  EXPECT_FALSE(b.state().pump1);  // run time over
  EXPECT_TRUE(b.state().fan2);
  b.Tick(2799);
  EXPECT_TRUE(b.state().fan2);
  b.Tick(2800);
  EXPECT_FALSE(b.state().fan2);  // 1000 ms without a valid line
}

TEST(ActuatorBoard, RejectsWithReasonsAndResynchronises) {
  board::LineParser p;
  std::vector<std::string> bodies;
  p.Feed(
      "junk$F1,1*00\n$F1,1" + std::string("$V1,1*") +
          [] {
            char buf[3];
            std::snprintf(buf, 3, "%02X", board::Checksum("V1,1"));
            return std::string(buf);
          }() +
          "\r\n$" + std::string(80, 'P') + "\n$Q\n",
      bodies);
  ASSERT_EQ(bodies.size(), 1U);
  EXPECT_EQ(bodies[0], "V1,1");
  // junk, checksum, truncated, overlong, the overlong line's tail, no '*'
  EXPECT_EQ(p.rejections().count(), 6U);
  EXPECT_TRUE(std::holds_alternative<std::string>(board::ParseCommand("P3,1,0")));
  EXPECT_TRUE(std::holds_alternative<std::string>(board::ParseCommand("P1,2,0")));
  EXPECT_TRUE(std::holds_alternative<std::string>(board::ParseCommand("F1,1,5")));
  EXPECT_TRUE(std::holds_alternative<std::string>(board::ParseCommand("X")));
  EXPECT_TRUE(std::holds_alternative<board::Command>(board::ParseCommand("S")));
  board::BoardModel b;
  const std::string err = b.Receive(B("$Z1,1*"
                                      "00\n"),
                                    0);
  EXPECT_NE(err.find("$E,"), std::string::npos);
}

// Found by the actuator_line fuzz target: an error line that quoted the rejected bytes ('$',
// newlines) or ran past the line limit reached the bridge as garbage.
TEST(ActuatorBoard, ErrorRepliesAreAlwaysOneValidLine) {
  board::BoardModel b;
  std::string replies;
  for (const std::string& line :
       {std::string("$     ($P4,1,       *00\n"), "$" + std::string(70, '*') + "\n",
        std::string("$\x01\x7f\xff*00\n")}) {
    replies += b.Receive(B(line), 0);
  }
  board::LineParser bridge_side;
  std::vector<std::string> bodies;
  bridge_side.Feed(replies, bodies);
  EXPECT_EQ(bridge_side.rejections().count(), 0U) << bridge_side.rejections().last();
  ASSERT_GE(bodies.size(), 3U) << replies;
  for (const auto& body : bodies) {
    EXPECT_EQ(body.rfind("E,", 0), 0U) << body;
    EXPECT_EQ(body.find_first_of("$*\n"), std::string::npos) << body;
  }
}

}  // namespace
}  // namespace brids::bridge
