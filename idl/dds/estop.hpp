// The e-stop as every node that moves robots keeps it — the bridge (real motors) and the
// simulator (simulated robots), so a console's 'e' stops robots on either backend:
// an engaged brids/estop sample from any source latches it; only an operator CLEAR_ESTOP on
// brids/operator releases it; a brids/estop sample with engaged=false does not (it is logged
// and counted as ignored). Engaging, clearing and ignored releases are logged with the source.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "idl/dds/node_runtime.hpp"
#include "idl/dds/topics.hpp"

namespace brids::dds {

// The latch alone (no DDS).
class EStopLatch {
 public:
  // Latches; the first engaging source's reason is kept until cleared.
  void Engage(std::int32_t source_id, const std::string& reason);
  // Returns true if the latch was engaged.
  bool Clear();
  // An EStop sample with engaged=false: ignored, counted.
  void IgnoredRelease() { ++ignored_releases_; }
  [[nodiscard]] bool engaged() const { return engaged_; }
  [[nodiscard]] const std::string& reason() const { return reason_; }
  [[nodiscard]] std::uint64_t ignored_releases() const { return ignored_releases_; }

 private:
  bool engaged_ = false;
  std::string reason_;
  std::uint64_t ignored_releases_ = 0;
};

// The latch fed from the bus: the node's brids/estop and brids/operator readers (one per
// participant: a console counts who reads its commands). 'stopped_what' names what stops in
// the log line ("all motors", "every simulated robot").
class EStopWatch {
 public:
  EStopWatch(const NodeContext& ctx, std::string stopped_what);
  // Wakes 'waitset' when an e-stop or operator command arrives.
  void AttachTo(WaitSet& waitset) const;
  // Takes what arrived and applies it; returns the operator commands taken (valid ones, in
  // order, CLEAR_ESTOP included) for a node that acts on the others.
  std::vector<wire::OperatorCommand> Update();
  [[nodiscard]] bool engaged() const { return latch_.engaged(); }
  [[nodiscard]] const EStopLatch& latch() const { return latch_; }

 private:
  const NodeContext& ctx_;
  std::string stopped_what_;
  Reader<wire::EStop> estops_;
  Reader<wire::OperatorCommand> operator_;
  EStopLatch latch_;
};

}  // namespace brids::dds
