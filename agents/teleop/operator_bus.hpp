// What an operator console publishes for the requests of its state machine (operator.hpp):
// the e-stop on brids/estop (keyed by the console's source id: engaged on kEStopEngage,
// released on kEStopClear) and the commands on brids/operator (START_EPISODE, ABORT_EPISODE,
// and CLEAR_ESTOP with every clear). brids_teleop's keys and brids_web's dashboard buttons
// both go through it, so a button acts exactly as its key.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "agents/teleop/operator.hpp"
#include "idl/dds/node_runtime.hpp"
#include "idl/dds/topics.hpp"

namespace brids::teleop {

class OperatorBus {
 public:
  // 'console' names the console in the e-stop reasons ("operator e-stop (teleop)").
  OperatorBus(const dds::NodeContext& ctx, std::int32_t source_id, std::string console);

  // The reaction's message, with a warning when it asks something of brids/operator and
  // nobody (no coordinator, no simulator) reads that topic yet.
  [[nodiscard]] std::string Describe(const Reaction& r) const;
  // Publishes each request in order (kQuit publishes nothing).
  void Send(const std::vector<Request>& requests);
  [[nodiscard]] std::uint32_t operator_readers() const { return operator_.Matched().current; }

 private:
  std::int32_t source_id_;
  std::string console_;
  dds::Writer<wire::EStop> estop_;
  dds::Writer<wire::OperatorCommand> operator_;
};

}  // namespace brids::teleop
