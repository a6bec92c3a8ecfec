#include "agents/node/agent_phase.hpp"

namespace brids::agents {

std::string_view NameOf(AgentPhase phase) {
  switch (phase) {
    case AgentPhase::kIdle:
      return "idle";
    case AgentPhase::kRunning:
      return "running";
    case AgentPhase::kFinished:
      return "finished";
    case AgentPhase::kSettled:
      return "settled";
    case AgentPhase::kAborted:
      return "aborted";
  }
  return "?";
}

AgentPhaseMachine::AgentPhaseMachine(Settings settings,
                                     std::function<void(const std::string&)> report)
    : settings_(settings), report_(std::move(report)) {}

void AgentPhaseMachine::MoveTo(AgentPhase to, const std::string& why) {
  if (report_) {
    report_("Agent " + std::to_string(settings_.agent_id) + " episode " + std::to_string(episode_) +
            ": " + std::string(NameOf(phase_)) + " -> " + std::string(NameOf(to)) + " (" + why +
            ").");
  }
  phase_ = to;
}

bool AgentPhaseMachine::Shares(std::uint32_t episode) const {
  return !settings_.evaluating && episode >= 1 && episode % settings_.share_period == 0;
}

AgentPhaseMachine::OnStart AgentPhaseMachine::Start(std::uint32_t n) {
  if (n < episode_ || (n == episode_ && phase_ != AgentPhase::kAborted)) return OnStart::kIgnore;
  if (settings_.lockstep && n > episode_ && running()) {
    MoveTo(AgentPhase::kSettled,
           "START " + std::to_string(n) + " came while it ran: the episode went on without it");
    return OnStart::kPendGoneOn;
  }
  return OnStart::kPend;
}

AgentPhaseMachine::OnAbort AgentPhaseMachine::Abort(std::uint32_t n,
                                                    std::optional<std::uint32_t> pending) {
  if (pending && *pending == n) return OnAbort::kForgetStart;
  if (n != episode_ || episode_ == 0 || phase_ == AgentPhase::kAborted) return OnAbort::kIgnore;
  MoveTo(AgentPhase::kAborted, "ABORT: the table back to its start");
  return OnAbort::kRollBack;
}

bool AgentPhaseMachine::CanBegin(std::uint32_t n) const {
  if (running()) return false;
  return !(phase_ == AgentPhase::kFinished && n == episode_ + 1);
}

AgentPhaseMachine::Begun AgentPhaseMachine::Begin(std::uint32_t n) {
  Begun b;
  b.resume = phase_ == AgentPhase::kIdle && settings_.lockstep && !settings_.evaluating;
  b.drop_attempt = !settings_.lockstep && phase_ == AgentPhase::kAborted && n == episode_;
  const std::string why = phase_ == AgentPhase::kAborted && n == episode_
                              ? "its START again, a rerun"
                              : "START " + std::to_string(n);
  episode_ = n;
  last_frame_ = 0;
  acted_in_episode_ = false;
  MoveTo(AgentPhase::kRunning, why);
  return b;
}

AgentPhaseMachine::OnFrame AgentPhaseMachine::Frame(std::uint32_t episode,
                                                    std::uint32_t number) const {
  if (!running() || episode != episode_) return OnFrame::kIgnore;
  if (!acted_in_run_ && number > 0) return OnFrame::kSitOut;
  if (number > last_frame_ || (number == 0 && !acted_in_episode_)) return OnFrame::kHandle;
  if (acted_in_episode_ && number == last_frame_) return OnFrame::kActionAgain;
  return OnFrame::kIgnore;
}

bool AgentPhaseMachine::FreshFrame(std::uint32_t frame) const {
  return !acted_in_episode_ || frame != last_frame_;
}

void AgentPhaseMachine::Acted(std::uint32_t frame) {
  last_frame_ = frame;
  acted_in_episode_ = true;
  acted_in_run_ = true;
}

void AgentPhaseMachine::SatOut(std::uint32_t frame) {
  MoveTo(AgentPhase::kSettled, "frame " + std::to_string(frame) +
                                   " came before this process acted: it sits the episode out");
}

void AgentPhaseMachine::Finished(std::uint32_t frame) {
  last_frame_ = frame;
  if (Shares(episode_)) {
    MoveTo(AgentPhase::kFinished,
           "its final frame " + std::to_string(frame) + "; its merged table is due");
  } else {
    MoveTo(AgentPhase::kSettled,
           "its final frame " + std::to_string(frame) + "; no merged table is due");
  }
}

void AgentPhaseMachine::Settled(const std::string& why) {
  if (phase_ == AgentPhase::kFinished) MoveTo(AgentPhase::kSettled, why);
}

}  // namespace brids::agents
