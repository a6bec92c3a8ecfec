// Teleop library: key decoding (split reads, both arrow encodings, unknown sequences), the
// operator state machine, the status display, and raw mode on a real pseudo-terminal.
#include <gtest/gtest.h>
#include <pty.h>
#include <unistd.h>

#include "agents/teleop/keys.hpp"
#include "agents/teleop/operator.hpp"
#include "agents/teleop/terminal.hpp"

namespace brids::teleop {
namespace {

std::vector<KeyKind> Kinds(const std::vector<Key>& keys) {
  std::vector<KeyKind> out;
  for (const auto& k : keys) out.push_back(k.kind);
  return out;
}

Key Char(char c) { return {KeyKind::kChar, c, std::string(1, c)}; }
Key Arrow(KeyKind k) { return {k, 0, ""}; }

// ---------------------------------------------------------------- keys

TEST(Keys, ArrowsInBothEncodingsAndWithModifiers) {
  KeyDecoder d;
  const auto keys = d.Feed("\x1b[A\x1b[B\x1b[C\x1b[D\x1bOA\x1bOD\x1b[1;5C\t\x1b[Z");
  EXPECT_EQ(Kinds(keys), (std::vector<KeyKind>{KeyKind::kUp, KeyKind::kDown, KeyKind::kRight,
                                               KeyKind::kLeft, KeyKind::kUp, KeyKind::kLeft,
                                               KeyKind::kRight, KeyKind::kTab, KeyKind::kBackTab}));
  EXPECT_FALSE(d.pending());
}

TEST(Keys, SequenceSplitAcrossReadsAndPlainCharacters) {
  KeyDecoder d;
  EXPECT_TRUE(d.Feed("2\x1b").size() == 1);
  EXPECT_TRUE(d.pending());
  EXPECT_TRUE(d.Feed("[").empty());
  const auto keys = d.Feed("Ao");
  ASSERT_EQ(keys.size(), 2u);
  EXPECT_EQ(keys[0].kind, KeyKind::kUp);
  EXPECT_EQ(keys[1], Char('o'));
  EXPECT_EQ(d.Feed(" ")[0].ch, ' ');
}

TEST(Keys, LoneEscapeOnPauseAndUnknownSequences) {
  KeyDecoder d;
  EXPECT_TRUE(d.Feed("\x1b").empty());
  const auto lone = d.Flush();
  ASSERT_EQ(lone.size(), 1u);
  EXPECT_EQ(lone[0].kind, KeyKind::kEscape);
  EXPECT_TRUE(d.Flush().empty());

  const auto keys = d.Feed("\x1b[3~\x1bx\x1b\x1b[A\xc3\xa9q");
  ASSERT_EQ(keys.size(), 6u);
  EXPECT_EQ(keys[0].kind, KeyKind::kUnknown);
  EXPECT_EQ(Describe(keys[0]), "ESC [ 3 ~");
  EXPECT_EQ(Describe(keys[1]), "ESC x");  // Alt-x
  EXPECT_EQ(keys[2].kind, KeyKind::kEscape);
  EXPECT_EQ(keys[3].kind, KeyKind::kUp);
  EXPECT_EQ(Describe(keys[4]), "0xc3 0xa9");  // one UTF-8 character, one key
  EXPECT_EQ(keys[5], Char('q'));

  // A truncated CSI and a malformed one.
  EXPECT_TRUE(d.Feed("\x1b[1;").empty());
  EXPECT_EQ(Describe(d.Flush().at(0)), "ESC [ 1 ;");
  const auto bad = d.Feed("\x1b[1\x03");
  ASSERT_EQ(bad.size(), 2u);
  EXPECT_EQ(bad[0].kind, KeyKind::kUnknown);
  EXPECT_EQ(Describe(bad[1]), "Ctrl-C (0x03)");
  EXPECT_EQ(Describe(Char(' ')), "Space");
  EXPECT_EQ(Describe(Char('x')), "'x'");
}

// ---------------------------------------------------------------- operator

OperatorSettings Three() { return {.robots = 3, .max_speed_mm_s = 100}; }

TEST(Operator, SelectDriveStopAndHold) {
  Operator op(Three());
  EXPECT_FALSE(op.CommandFor({0, 0}, 0.1));
  auto r = op.Handle(Arrow(KeyKind::kUp));
  EXPECT_NE(r.message.find("no robot selected"), std::string::npos);

  r = op.Handle(Char('2'));
  EXPECT_EQ(op.selected(), 2);
  EXPECT_FALSE(r.released);
  // Selected: it holds where it was first seen.
  auto c = op.CommandFor({100, 100}, 0.1);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->robot, 2);
  EXPECT_EQ(c->target, Vec2(100, 100));
  EXPECT_EQ(op.CommandFor({103, 100}, 0.1)->target, Vec2(100, 100));

  op.Handle(Arrow(KeyKind::kUp));
  EXPECT_EQ(op.heading(), Heading::kUp);
  c = op.CommandFor({100, 100}, 0.1);
  EXPECT_EQ(c->target, Vec2(100, 105));  // speed 5/10 of 100 mm/s, 0.1 s ahead
  op.Handle(Arrow(KeyKind::kLeft));
  EXPECT_EQ(op.CommandFor({100, 105}, 0.1)->target, Vec2(95, 105));
  op.Handle(Char('+'));
  op.Handle(Char('+'));
  EXPECT_DOUBLE_EQ(op.speed_mm_s(), 70);
  r = op.Handle(Char(' '));
  EXPECT_EQ(op.heading(), Heading::kNone);
  EXPECT_EQ(op.CommandFor({90, 105}, 0.1)->target, Vec2(90, 105));
  EXPECT_EQ(op.CommandFor({91, 105}, 0.1)->target, Vec2(90, 105));

  // Selecting another releases the first.
  r = op.Handle(Char('3'));
  ASSERT_TRUE(r.released);
  EXPECT_EQ(*r.released, 2);
  r = op.Handle(Arrow(KeyKind::kTab));
  EXPECT_EQ(op.selected(), 1);  // wraps
  r = op.Handle(Arrow(KeyKind::kBackTab));
  EXPECT_EQ(op.selected(), 3);
  r = op.Handle(Char('r'));
  EXPECT_EQ(r.released, 3);
  EXPECT_EQ(op.selected(), 0);
}

TEST(Operator, UnknownRobotAndUnknownKeysAreNamed) {
  Operator op(Three());
  auto r = op.Handle(Char('7'));
  EXPECT_EQ(r.message, "robot 7 is not in this deployment (robots 1..3)");
  EXPECT_EQ(op.selected(), 0);
  r = op.Handle(Char('0'));
  EXPECT_EQ(r.message, "robot 10 is not in this deployment (robots 1..3)");
  r = op.Handle(Char('x'));
  EXPECT_EQ(r.message, "unknown key 'x': press h for the keys");
  r = op.Handle({KeyKind::kUnknown, 0, "\x1b[3~"});
  EXPECT_EQ(r.message, "unknown key ESC [ 3 ~: press h for the keys");
  r = op.Handle({KeyKind::kEscape, 0, "\x1b"});
  EXPECT_NE(r.message.find("Esc"), std::string::npos);
  EXPECT_TRUE(op.Handle(Char('o')).message.find("no robot selected") != std::string::npos);
  EXPECT_THROW(Operator({.robots = 0}), std::invalid_argument);
  EXPECT_THROW(Operator({.robots = 3, .initial_robot = 4}), std::invalid_argument);
  EXPECT_THROW(Operator({.robots = 3, .speed_levels = 10, .initial_speed = 11}),
               std::invalid_argument);
}

TEST(Operator, ActuatorsPerRobotEpisodesEStopAndQuit) {
  Operator op(Three());
  op.Handle(Char('1'));
  op.Handle(Char('o'));
  op.Handle(Char('v'));
  EXPECT_EQ(op.CommandFor({0, 0}, 0.1)->actuators,
            (Actuators{.odor_pump_1 = true, .vibration = true}));
  op.Handle(Char('2'));
  EXPECT_EQ(op.CommandFor({0, 0}, 0.1)->actuators, Actuators{});
  op.Handle(Char('p'));
  op.Handle(Char('f'));
  op.Handle(Char('g'));
  EXPECT_EQ(op.actuators(2), (Actuators{.odor_pump_2 = true, .fan_1 = true, .fan_2 = true}));
  EXPECT_EQ(op.actuators(1), (Actuators{.odor_pump_1 = true, .vibration = true}));
  op.Handle(Char('o'));
  op.Handle(Char('o'));
  EXPECT_FALSE(op.actuators(2).odor_pump_1);

  EXPECT_EQ(op.Handle(Char('s')).requests, std::vector<Request>{Request::kStartEpisode});
  EXPECT_EQ(op.Handle(Char('a')).requests, std::vector<Request>{Request::kAbortEpisode});

  op.Handle(Arrow(KeyKind::kRight));
  EXPECT_EQ(op.Handle(Char('e')).requests, std::vector<Request>{Request::kEStopEngage});
  EXPECT_TRUE(op.estop());
  EXPECT_EQ(op.heading(), Heading::kNone);
  EXPECT_EQ(op.CommandFor({5, 5}, 0.1)->target, Vec2(5, 5));  // holds
  auto r = op.Handle(Arrow(KeyKind::kUp));
  EXPECT_NE(r.message.find("e-stop engaged"), std::string::npos);
  EXPECT_EQ(op.heading(), Heading::kNone);
  EXPECT_TRUE(op.Handle(Char('s')).requests.empty());  // no start under an e-stop
  EXPECT_EQ(op.Handle(Char('c')).requests, std::vector<Request>{Request::kEStopClear});
  EXPECT_FALSE(op.estop());
  op.Handle(Arrow(KeyKind::kUp));
  EXPECT_EQ(op.heading(), Heading::kUp);

  for (char q : {'q', '\x03', '\x04'}) {
    EXPECT_EQ(op.Handle(Char(q)).requests, std::vector<Request>{Request::kQuit});
  }
  op.Handle(Char('+'));
  for (int k = 0; k < 20; ++k) op.Handle(Char('+'));
  EXPECT_EQ(op.speed_level(), 10);
  EXPECT_NE(op.Handle(Char('+')).message.find("top"), std::string::npos);
  for (int k = 0; k < 20; ++k) op.Handle(Char('-'));
  EXPECT_EQ(op.speed_level(), 1);
}

TEST(Operator, StatusLinesKeepTheirCount) {
  Operator op({.robots = 10, .max_speed_mm_s = 128.8});
  Scene scene;
  const auto empty = StatusLines(op, scene);
  scene.robots[2] = {Vec2(1234, 567), 0};
  scene.beetle = Pose2{Vec2(500, 550), 0};
  scene.goal = Vec2(1500, 1000);
  scene.message = "hello";
  op.Handle(Char('2'));
  op.Handle(Char('o'));
  const auto full = StatusLines(op, scene);
  EXPECT_EQ(empty.size(), full.size());
  EXPECT_EQ(full.size(), 2u + 3u + 3u);  // head, actuators, 10 robots 4 a line, beetle, bridge,
                                         // message
  EXPECT_EQ(empty[6], "bridge: (no telemetry)");
  scene.bridge_stops = {{1, ""}, {3, "outside the geofence"}};
  EXPECT_EQ(StatusLines(op, scene)[6], "bridge: robot 3: outside the geofence");
  scene.bridge_stops[3] = "";
  EXPECT_EQ(StatusLines(op, scene)[6], "bridge: all driven");
  std::string all;
  for (const auto& l : full) {
    EXPECT_LE(l.size(), 100u);
    all += l + "\n";
  }
  EXPECT_NE(all.find("*2 (1234, 567)"), std::string::npos) << all;
  EXPECT_NE(all.find("odor pump 1 ON"), std::string::npos) << all;
  EXPECT_NE(all.find("beetle: ( 500, 550)"), std::string::npos) << all;
  EXPECT_NE(all.find("> hello"), std::string::npos) << all;
  EXPECT_EQ(KeyHelp().size(), 7u);
}

// ---------------------------------------------------------------- terminal

TEST(Terminal, RawModeOnARealPtyAndRestored) {
  int master = -1;
  int slave = -1;
  ASSERT_EQ(openpty(&master, &slave, nullptr, nullptr, nullptr), 0);
  termios before{};
  ASSERT_EQ(tcgetattr(slave, &before), 0);
  EXPECT_FALSE(IsRaw(before));
  {
    RawTerminal raw(slave);
    termios during{};
    ASSERT_EQ(tcgetattr(slave, &during), 0);
    EXPECT_TRUE(IsRaw(during));
    // Bytes arrive one by one, without a newline and without echo.
    ASSERT_EQ(write(master, "\x1b[A", 3), 3);
    char buf[8];
    ASSERT_EQ(read(slave, buf, sizeof buf), 3);
    EXPECT_EQ(std::string(buf, 3), "\x1b[A");
  }
  termios after{};
  ASSERT_EQ(tcgetattr(slave, &after), 0);
  EXPECT_EQ(after.c_lflag, before.c_lflag);
  EXPECT_EQ(after.c_iflag, before.c_iflag);
  // Restored when an exception unwinds through it, too.
  try {
    RawTerminal raw(slave);
    throw std::runtime_error("boom");
  } catch (const std::runtime_error&) {
  }
  ASSERT_EQ(tcgetattr(slave, &after), 0);
  EXPECT_EQ(after.c_lflag, before.c_lflag);
  close(master);
  close(slave);
  // Not a terminal: a pipe.
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  EXPECT_THROW(RawTerminal{fds[0]}, NotATerminal);
  close(fds[0]);
  close(fds[1]);
}

}  // namespace
}  // namespace brids::teleop
