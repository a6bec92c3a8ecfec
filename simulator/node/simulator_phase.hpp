// The simulator node's episode cycle as one phase type and its transitions (simulator_node.hpp
// says what the node does around them). A plain library: no DDS, no clock. The node asks it what
// an arriving START, ABORT or operator command, a final frame or a frame every agent acted on
// means in the current phase, and does what the answer says; every transition is reported as
// one sentence (the node logs it at debug level).
//
// Phases (of the current episode e; own: started by this node, no coordinator on the bus):
//   kIdle      no episode yet
//   kRunning   stepping e
//   kPaused    lockstep, the e-stop latched: e's frame, acted on by every agent, is not stepped
//   kEnded     e's final frame published (the tracker's, in the loop)
//   kAborted   e stopped by an ABORT (no final frame); its START may come again
//
// What the simulator does when X arrives in phase Y (n = the START's or ABORT's episode):
//
//   X \ Y                 kIdle     kRunning        kPaused         kEnded      kAborted
//   START n               start n if n > e, or e is its own, or n = e in kAborted -> kRunning
//   ABORT n = e           -         -> kAborted     -> kAborted     -           -
//   operator START        start e+1 ignored (said)  ignored (said)  start e+1   start e+1
//   operator ABORT        -         -> kAborted     -> kAborted     -           -
//   auto_start (no coordinator): as operator START while not running, silently
//   final frame           -         -> kEnded       -> kEnded       -           -
//   all acted, e-stop on  -         -> kPaused      hold            -           -
//   all acted, e-stop off -         step            -> kRunning, step -         -
// (operator commands count only with no coordinator on the bus; the node checks that.)
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

namespace brids::sim {

enum class SimulatorPhase { kIdle, kRunning, kPaused, kEnded, kAborted };
std::string_view NameOf(SimulatorPhase phase);

class SimulatorPhaseMachine {
 public:
  // What a frame that every taking-part agent acted on calls for.
  enum class OnAllActed {
    kStep,        // step it
    kPause,       // the e-stop latched: do not step it (now kPaused; say so)
    kHold,        // still latched: do not step it
    kResumeStep,  // the e-stop cleared: step it (now kRunning; say so)
  };

  // 'report' gets one sentence per transition ("" callback: none).
  explicit SimulatorPhaseMachine(std::function<void(const std::string&)> report = {});

  [[nodiscard]] SimulatorPhase phase() const { return phase_; }
  [[nodiscard]] std::uint32_t episode() const { return episode_; }
  [[nodiscard]] bool own() const { return own_; }  // e was started by this node
  // Stepping e (kRunning or kPaused): actions count, frames are published.
  [[nodiscard]] bool running() const {
    return phase_ == SimulatorPhase::kRunning || phase_ == SimulatorPhase::kPaused;
  }

  // The coordinator's START n starts episode n now.
  [[nodiscard]] bool TakesStart(std::uint32_t n) const;
  // Starts episode 'n' ('own': by this node): kRunning.
  void Start(std::uint32_t n, bool own, const std::string& why);
  // ABORT n (the coordinator's, or the operator's of e): true if it stopped e (kAborted).
  bool Abort(std::uint32_t n, const std::string& why);
  // e's final frame is out: kEnded.
  void Ended(std::uint32_t frame);
  OnAllActed AllActed(bool estop_engaged, std::uint32_t frame);

 private:
  void MoveTo(SimulatorPhase to, const std::string& why);

  std::function<void(const std::string&)> report_;
  SimulatorPhase phase_ = SimulatorPhase::kIdle;
  std::uint32_t episode_ = 0;
  bool own_ = false;
};

}  // namespace brids::sim
