#include "coordinator/coordinator_phase.hpp"

namespace brids::coordinator {

std::string_view NameOf(CoordinatorPhase phase) {
  switch (phase) {
    case CoordinatorPhase::kDeploying:
      return "deploying";
    case CoordinatorPhase::kStarting:
      return "starting";
    case CoordinatorPhase::kRunning:
      return "running";
    case CoordinatorPhase::kCollecting:
      return "collecting";
    case CoordinatorPhase::kInterrupted:
      return "interrupted";
    case CoordinatorPhase::kEnded:
      return "ended";
    case CoordinatorPhase::kFailed:
      return "failed";
    case CoordinatorPhase::kStopped:
      return "stopped";
  }
  return "?";
}

CoordinatorPhaseMachine::CoordinatorPhaseMachine(std::uint32_t episodes,
                                                 std::function<void(const std::string&)> report)
    : episodes_(episodes), report_(std::move(report)) {}

void CoordinatorPhaseMachine::MoveTo(CoordinatorPhase to, const std::string& why) {
  if (report_) {
    report_("Coordinator episode " + std::to_string(episode_) + ": " + std::string(NameOf(phase_)) +
            " -> " + std::string(NameOf(to)) + " (" + why + ").");
  }
  phase_ = to;
}

int CoordinatorPhaseMachine::exit_code() const {
  switch (phase_) {
    case CoordinatorPhase::kEnded:
    case CoordinatorPhase::kStopped:
      return 0;
    case CoordinatorPhase::kFailed:
      return 1;
    default:
      return -1;
  }
}

void CoordinatorPhaseMachine::DeploymentUp(std::uint32_t first) {
  if (phase_ != CoordinatorPhase::kDeploying) return;
  first_ = first;
  episode_ = first;
  if (first > episodes_) {
    MoveTo(CoordinatorPhase::kEnded, "the deployment is up and every episode is recorded");
  } else {
    MoveTo(CoordinatorPhase::kStarting, "the deployment is up");
  }
}

void CoordinatorPhaseMachine::DeploymentMissing() {
  if (phase_ == CoordinatorPhase::kDeploying) {
    MoveTo(CoordinatorPhase::kFailed, "the deployment was not up within runtime.start_timeout_s");
  }
}

void CoordinatorPhaseMachine::Started() {
  if (phase_ != CoordinatorPhase::kStarting) return;
  stalled_ = false;
  MoveTo(CoordinatorPhase::kRunning, "its START is written");
}

CoordinatorPhaseMachine::OnCollection CoordinatorPhaseMachine::Collection(
    EpisodeCollection::Phase p, bool any_frame) {
  using P = EpisodeCollection::Phase;
  if (phase_ != CoordinatorPhase::kRunning && phase_ != CoordinatorPhase::kCollecting) {
    return OnCollection::kWait;
  }
  switch (p) {
    case P::kRunning:
      return OnCollection::kWait;
    case P::kCollecting:
      if (phase_ == CoordinatorPhase::kRunning) {
        MoveTo(CoordinatorPhase::kCollecting, "its final frame is in");
      }
      return OnCollection::kWait;
    case P::kComplete:
    case P::kTimedOut:
      if (phase_ == CoordinatorPhase::kRunning) {
        MoveTo(CoordinatorPhase::kCollecting, "its final frame is in");
      }
      return OnCollection::kRecord;
    case P::kStalled:
      if (stalled_before_ && !any_frame) {
        MoveTo(CoordinatorPhase::kFailed,
               "it stalled before its first frame right after the last episode stalled");
        return OnCollection::kFramesGone;
      }
      stalled_ = true;
      return OnCollection::kRecord;
  }
  return OnCollection::kWait;
}

void CoordinatorPhaseMachine::Recorded() {
  if (phase_ != CoordinatorPhase::kRunning && phase_ != CoordinatorPhase::kCollecting) return;
  const std::string why = stalled_ ? "recorded stalled" : "recorded";
  stalled_before_ = stalled_;
  interrupted_ = 0;
  if (episode_ >= episodes_) {
    MoveTo(CoordinatorPhase::kEnded, why + ", the last episode");
    return;
  }
  MoveTo(CoordinatorPhase::kStarting, why);
  ++episode_;
}

void CoordinatorPhaseMachine::SimulatorLost() {
  if (phase_ != CoordinatorPhase::kRunning) return;
  ++interrupted_;
  MoveTo(CoordinatorPhase::kInterrupted, "the simulator was lost before its final frame (ABORT)");
}

void CoordinatorPhaseMachine::SimulatorBack() {
  if (phase_ == CoordinatorPhase::kInterrupted) {
    MoveTo(CoordinatorPhase::kStarting, "a simulator is back: it runs again from its start");
  }
}

void CoordinatorPhaseMachine::SimulatorMissing() {
  if (phase_ == CoordinatorPhase::kInterrupted) {
    MoveTo(CoordinatorPhase::kFailed, "no simulator came back within runtime.start_timeout_s");
  }
}

void CoordinatorPhaseMachine::OperatorAbort() {
  if (phase_ != CoordinatorPhase::kRunning) return;
  ++aborted_;
  MoveTo(CoordinatorPhase::kStarting, "the operator aborted it: the next START runs it again");
}

void CoordinatorPhaseMachine::Stop() {
  if (phase_ == CoordinatorPhase::kEnded || phase_ == CoordinatorPhase::kFailed ||
      phase_ == CoordinatorPhase::kStopped) {
    return;
  }
  MoveTo(CoordinatorPhase::kStopped, "stop requested");
}

}  // namespace brids::coordinator
