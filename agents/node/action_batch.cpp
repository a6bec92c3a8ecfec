#include "agents/node/action_batch.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "idl/dds/qos_profiles.hpp"
#include "idl/dds/step_delivery.hpp"
#include "idl/dds/writer_liveness.hpp"

namespace brids::agents {

ActionBatch::ActionBatch(const dds::NodeContext& host, const std::vector<std::int32_t>& ids)
    : writer_(host.MakeQueuedWriter(dds::kActionTopic, dds::kLearnerStrength,
                                    dds::AgentsLabel(ids))) {
  if (!writer_.NeverThrottles()) {
    throw std::logic_error(std::string(dds::kActionTopic.name) +
                           ": a listener writes it, its writer must keep last");
  }
}

void ActionBatch::Owes(std::int32_t id, std::uint32_t episode) {
  std::lock_guard lock(mutex_);
  const auto it = owes_.find(id);
  if (it != owes_.end() && it->second == episode) return;
  owes_[id] = episode;
  FlushIfAnswered();  // one fewer to wait for
}

void ActionBatch::Write(const wire::Action& a) {
  std::lock_guard lock(mutex_);
  const std::pair frame{a.episode, a.frame};
  if (frame != frame_) {
    SendQueued();  // another frame's: never held back behind this one
    frame_ = frame;
    answered_.clear();
  }
  writer_.Write(a);
  ++queued_;
  ++actions_;
  if (!dds::StepDelivery::OnReceiveThread()) {
    SendQueued();
    return;
  }
  answered_.insert(a.agent_id);
  FlushIfAnswered();
}

void ActionBatch::Pass(std::int32_t id, std::uint32_t episode, std::uint32_t frame) {
  std::lock_guard lock(mutex_);
  if (std::pair{episode, frame} != frame_) {
    SendQueued();
    frame_ = {episode, frame};
    answered_.clear();
  }
  answered_.insert(id);
  FlushIfAnswered();
}

void ActionBatch::Flush() {
  std::lock_guard lock(mutex_);
  SendQueued();
}

std::pair<std::uint64_t, std::uint64_t> ActionBatch::sent() const {
  std::lock_guard lock(mutex_);
  return {flushes_, actions_};
}

void ActionBatch::SendQueued() {
  if (queued_ == 0) return;
  writer_.Flush();
  queued_ = 0;
  ++flushes_;
}

void ActionBatch::FlushIfAnswered() {
  if (queued_ == 0) return;
  for (const auto& [id, episode] : owes_) {
    if (episode == frame_.first && answered_.count(id) == 0) return;  // still owes one
  }
  SendQueued();
}

}  // namespace brids::agents
