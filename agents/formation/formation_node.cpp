#include "agents/formation/formation_node.hpp"

#include <chrono>
#include <cmath>

#include "simulator/kinematics/diff_drive.hpp"

namespace brids::formation {

using namespace std::chrono_literals;

namespace {

FormationParams Params(const dds::NodeContext& ctx, const FormationNode::Flags& f) {
  const config::World& world = ctx.config().world();
  FormationParams p;
  try {
    p.letters = ParseLetters(f.letters);
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(std::string("--letters: ") + e.what());
  }
  const double radius = world.robot().body_radius_mm();
  try {
    p.box = BoxInArena(world.arena().width_mm(), world.arena().height_mm(), 2.0 / 3.0, 2 * radius);
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(std::string("world.arena: ") + e.what());
  }
  if (f.height_mm != 0) {
    const double fits = std::min(world.arena().height_mm() - 2 * radius,
                                 (world.arena().width_mm() - 2 * radius) / kLetterAspect);
    if (!(std::isfinite(f.height_mm) && f.height_mm > 0 && f.height_mm <= fits)) {
      throw config::ConfigError("--height-mm " + std::to_string(f.height_mm) +
                                " does not fit the arena (0 < height <= " + std::to_string(fits) +
                                " mm)");
    }
    p.box.height_mm = f.height_mm;
  }
  p.tolerance_mm = f.tolerance_mm;
  p.hold_periods = f.hold_frames;
  p.timeout_s = f.timeout_s;
  p.cycles = f.cycles;
  // One frame of travel at the wheel limit sets the step sizes.
  const double step = sim::DiffDriveParams::FromConfig(world.robot()).max_speed_mm_s() *
                      ctx.config().runtime().frame_period_s();
  p.separation.clearance_mm = f.clearance_mm;
  p.separation.lookahead_mm = 2 * step;
  p.separation.sidestep_mm = step;
  p.separation.obstacle_clearance_mm = radius + world.insect().body_radius_mm() + 20;
  try {
    CheckFormationParams(p);
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(e.what());
  }
  if (f.clearance_mm < 2 * radius) {
    throw config::ConfigError("--clearance-mm " + std::to_string(f.clearance_mm) +
                              " is less than a robot's diameter (" + std::to_string(2 * radius) +
                              " mm)");
  }
  const auto n = static_cast<std::size_t>(ctx.config().episode().agents());
  for (Letter l : p.letters) {
    const double gap = MinPairwiseDistance(LetterPoints(l, n, p.box));
    const double need = p.separation.clearance_mm + p.separation.margin_mm;
    if (gap < need) {
      throw config::ConfigError(std::string("letter ") + LetterChar(l) + " with " +
                                std::to_string(n) + " robots in a " +
                                std::to_string(p.box.height_mm) + " mm box puts two points " +
                                std::to_string(gap) + " mm apart, under the clearance + margin (" +
                                std::to_string(need) + " mm): fewer robots or a taller letter");
    }
  }
  return p;
}

}  // namespace

void FormationNode::AddFlags(CLI::App& app, Flags& f) {
  app.add_option("--letters", f.letters, "the letters to form in turn (of G, I, S, T)");
  app.add_option("--cycles", f.cycles, "cycles through the letters, then exit 0 (0 = for ever)");
  app.add_option("--tolerance-mm", f.tolerance_mm,
                 "a letter is formed when every robot is this close to its point");
  app.add_option("--hold-frames", f.hold_frames, "frames a formed letter is held");
  app.add_option("--timeout-s", f.timeout_s, "a letter not formed in this time is given up");
  app.add_option("--clearance-mm", f.clearance_mm,
                 "robots keep at least this distance centre to centre");
  app.add_option("--height-mm", f.height_mm, "letter height (0 = two thirds of the arena)");
}

FormationNode::FormationNode(dds::NodeContext& ctx, const Flags& flags)
    : ctx_(ctx),
      robots_(ctx.config().episode().agents()),
      controller_(Params(ctx, flags), robots_),
      poses_(ctx.MakeReader(dds::kPoseTopic)),
      frames_(ctx.MakeReader(dds::kFrameTopic)),
      actions_(ctx.MakeWriter(dds::kActionTopic, dds::kFormationStrength)),
      waitset_(ctx.MakeWaitSet()),
      start_(std::chrono::steady_clock::now()) {
  waitset_.AttachData(poses_);
  waitset_.AttachData(frames_);
}

void FormationNode::Log(const Event& e) {
  const char letter = LetterChar(e.letter);
  switch (e.kind) {
    case EventKind::kLetterStarted:
      ctx_.log().info("letter {} (cycle {}) begins: farthest robot {:.0f} mm from its point",
                      letter, e.cycle, e.max_error_mm);
      break;
    case EventKind::kLetterFormed:
      ctx_.log().info("letter {} (cycle {}) formed in {:.1f} s: every robot within {:.1f} mm",
                      letter, e.cycle, e.elapsed_s, e.max_error_mm);
      break;
    case EventKind::kLetterTimedOut:
      ctx_.log().warn(
          "letter {} (cycle {}) timed out after {:.1f} s: a robot is still {:.0f} mm from its "
          "point; next letter",
          letter, e.cycle, e.elapsed_s, e.max_error_mm);
      break;
    case EventKind::kFinished:
      ctx_.log().info("formation finished after {} cycle(s)", e.cycle);
      break;
  }
}

bool FormationNode::Step(const wire::Frame& frame) {
  std::vector<Vec2> robots(robots_);
  for (std::size_t i = 0; i < robots_; ++i) {
    const auto it = latest_.find(static_cast<std::int32_t>(i + 1));
    if (it == latest_.end() || it->second.episode != frame.episode ||
        it->second.frame != frame.number) {
      return false;
    }
    robots[i] = Vec2(it->second.x_mm, it->second.y_mm);
  }
  std::vector<Vec2> obstacles;
  const auto beetle = latest_.find(wire::kInsectEntityId);
  if (beetle != latest_.end()) obstacles.emplace_back(beetle->second.x_mm, beetle->second.y_mm);
  const double now_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const Output out = controller_.Update(robots, obstacles, now_s);
  for (const Event& e : out.events) Log(e);
  for (std::size_t i = 0; i < robots_; ++i) {
    wire::Action a;
    a.agent_id = static_cast<std::int32_t>(i + 1);
    a.episode = frame.episode;
    a.frame = frame.number;
    a.action_index = -1;
    a.target_x_mm = out.targets[i].x();
    a.target_y_mm = out.targets[i].y();
    a.stamp_ns = dds::StampNowNs();
    actions_.Write(a);
  }
  if (out.finished) ctx_.RequestStop();
  return true;
}

int FormationNode::Run() {
  ctx_.log().info(
      "formation ready: {} robots, letters {}, clearance {:.0f} mm", robots_,
      [&] {
        std::string s;
        for (Letter l : controller_.params().letters) s += LetterChar(l);
        return s;
      }(),
      controller_.params().separation.clearance_mm);
  while (!ctx_.StopRequested()) {
    waitset_.Wait(dds::In(1s));
    for (auto& s : poses_.Take()) {
      if (!s.info.valid) continue;
      const wire::Pose& p = s.data;
      if (!std::isfinite(p.x_mm) || !std::isfinite(p.y_mm)) {
        ctx_.log().warn("rejected pose of entity {} (frame {}): non-finite position [{} rejected]",
                        p.entity_id, p.frame, ++rejected_);
        continue;
      }
      latest_[p.entity_id] = p;
    }
    for (auto& s : frames_.Take()) {
      if (s.info.valid) pending_ = s.data;  // the newest frame only: never act on stale ones
    }
    if (pending_ && Step(*pending_)) pending_.reset();
  }
  return 0;
}

}  // namespace brids::formation
