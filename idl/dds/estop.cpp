#include "idl/dds/estop.hpp"

namespace brids::dds {

void EStopLatch::Engage(std::int32_t source_id, const std::string& reason) {
  if (!engaged_) reason_ = "e-stop from source " + std::to_string(source_id) + ": " + reason;
  engaged_ = true;
}

bool EStopLatch::Clear() {
  const bool was = engaged_;
  engaged_ = false;
  reason_.clear();
  return was;
}

EStopWatch::EStopWatch(const NodeContext& ctx, std::string stopped_what)
    : ctx_(ctx),
      stopped_what_(std::move(stopped_what)),
      estops_(ctx.MakeReader(kEStopTopic)),
      operator_(ctx.MakeReader(kOperatorTopic)) {}

void EStopWatch::AttachTo(WaitSet& waitset) const {
  waitset.AttachData(estops_);
  waitset.AttachData(operator_);
}

std::vector<wire::OperatorCommand> EStopWatch::Update() {
  for (auto& s : estops_.Take()) {
    if (!s.info.valid) continue;
    if (s.data.engaged) {
      if (!latch_.engaged()) {
        ctx_.log().warn("E-STOP from source {}: {} — {} stopped until CLEAR_ESTOP",
                        s.data.source_id, s.data.reason, stopped_what_);
      }
      latch_.Engage(s.data.source_id, s.data.reason);
    } else {
      latch_.IgnoredRelease();
      ctx_.log().warn("estop release from source {} ignored: only an operator CLEAR_ESTOP clears",
                      s.data.source_id);
    }
  }
  std::vector<wire::OperatorCommand> commands;
  for (auto& s : operator_.Take()) {
    if (!s.info.valid) continue;
    if (s.data.command == wire::OperatorCommandKind::kClearEstop && latch_.Clear()) {
      ctx_.log().info("e-stop cleared by operator (source {})", s.data.source_id);
    }
    commands.push_back(s.data);
  }
  return commands;
}

}  // namespace brids::dds
