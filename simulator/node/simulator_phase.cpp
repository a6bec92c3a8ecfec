#include "simulator/node/simulator_phase.hpp"

namespace brids::sim {

std::string_view NameOf(SimulatorPhase phase) {
  switch (phase) {
    case SimulatorPhase::kIdle:
      return "idle";
    case SimulatorPhase::kRunning:
      return "running";
    case SimulatorPhase::kPaused:
      return "paused";
    case SimulatorPhase::kEnded:
      return "ended";
    case SimulatorPhase::kAborted:
      return "aborted";
  }
  return "?";
}

SimulatorPhaseMachine::SimulatorPhaseMachine(std::function<void(const std::string&)> report)
    : report_(std::move(report)) {}

void SimulatorPhaseMachine::MoveTo(SimulatorPhase to, const std::string& why) {
  if (report_) {
    report_("Simulator episode " + std::to_string(episode_) + ": " + std::string(NameOf(phase_)) +
            " -> " + std::string(NameOf(to)) + " (" + why + ").");
  }
  phase_ = to;
}

bool SimulatorPhaseMachine::TakesStart(std::uint32_t n) const {
  return n > episode_ || own_ || (n == episode_ && phase_ == SimulatorPhase::kAborted);
}

void SimulatorPhaseMachine::Start(std::uint32_t n, bool own, const std::string& why) {
  episode_ = n;
  own_ = own;
  MoveTo(SimulatorPhase::kRunning, why);
}

bool SimulatorPhaseMachine::Abort(std::uint32_t n, const std::string& why) {
  if (n != episode_ || !running()) return false;
  MoveTo(SimulatorPhase::kAborted, why);
  return true;
}

void SimulatorPhaseMachine::Ended(std::uint32_t frame) {
  if (running()) {
    MoveTo(SimulatorPhase::kEnded, "its final frame " + std::to_string(frame));
  }
}

SimulatorPhaseMachine::OnAllActed SimulatorPhaseMachine::AllActed(bool estop_engaged,
                                                                  std::uint32_t frame) {
  const std::string at = "frame " + std::to_string(frame);
  if (phase_ == SimulatorPhase::kRunning) {
    if (!estop_engaged) return OnAllActed::kStep;
    MoveTo(SimulatorPhase::kPaused, at + ": the e-stop is latched");
    return OnAllActed::kPause;
  }
  if (phase_ != SimulatorPhase::kPaused) return OnAllActed::kHold;  // not running: no step
  if (estop_engaged) return OnAllActed::kHold;
  MoveTo(SimulatorPhase::kRunning, at + ": the e-stop is cleared");
  return OnAllActed::kResumeStep;
}

}  // namespace brids::sim
