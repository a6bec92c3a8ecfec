#include "agents/teleop/operator_bus.hpp"

#include <algorithm>

namespace brids::teleop {

OperatorBus::OperatorBus(const dds::NodeContext& ctx, std::int32_t source_id, std::string console)
    : source_id_(source_id),
      console_(std::move(console)),
      estop_(ctx.MakeWriter(dds::kEStopTopic)),
      operator_(ctx.MakeWriter(dds::kOperatorTopic)) {}

std::string OperatorBus::Describe(const Reaction& r) const {
  const bool to_operator = std::any_of(r.requests.begin(), r.requests.end(), [](Request q) {
    return q == Request::kStartEpisode || q == Request::kAbortEpisode || q == Request::kEStopClear;
  });
  if (to_operator && operator_.Matched().current == 0) {
    return "nobody reads brids/operator yet (no coordinator or simulator): " + r.message +
           ", but nobody got it";
  }
  return r.message;
}

void OperatorBus::Send(const std::vector<Request>& requests) {
  for (Request q : requests) {
    switch (q) {
      case Request::kEStopEngage:
        estop_.Write({.source_id = source_id_,
                      .engaged = true,
                      .reason = "operator e-stop (" + console_ + ")",
                      .stamp_ns = dds::StampNowNs()});
        break;
      case Request::kEStopClear:
        estop_.Write({.source_id = source_id_,
                      .engaged = false,
                      .reason = "cleared by the operator (" + console_ + ")",
                      .stamp_ns = dds::StampNowNs()});
        operator_.Write({.command = wire::OperatorCommandKind::kClearEstop,
                         .source_id = source_id_,
                         .stamp_ns = dds::StampNowNs()});
        break;
      case Request::kStartEpisode:
        operator_.Write({.command = wire::OperatorCommandKind::kStartEpisode,
                         .source_id = source_id_,
                         .stamp_ns = dds::StampNowNs()});
        break;
      case Request::kAbortEpisode:
        operator_.Write({.command = wire::OperatorCommandKind::kAbortEpisode,
                         .source_id = source_id_,
                         .stamp_ns = dds::StampNowNs()});
        break;
      case Request::kQuit:
        break;
    }
  }
}

}  // namespace brids::teleop
