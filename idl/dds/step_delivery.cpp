#include "idl/dds/step_delivery.hpp"

#include <pthread.h>

namespace brids::dds {

namespace {
thread_local bool in_listener = false;
}  // namespace

StepDelivery::StepDelivery(NodeContext& ctx, bool listen)
    : ctx_(ctx), listen_(listen), handoff_(ctx.participant()) {}

StepDelivery::~StepDelivery() { Stop(); }

void StepDelivery::Stop() {
  for (auto& clear : clear_) {
    try {
      clear();
    } catch (const DdsError&) {
      // The reader is gone with its participant: no call can come any more.
    }
  }
  clear_.clear();
}

bool StepDelivery::TakeHandOff() {
  if (!handoff_.triggered()) return false;
  handoff_.Reset();
  return true;
}

void StepDelivery::HandOff() { handoff_.Trigger(); }

bool StepDelivery::OnReceiveThread() { return in_listener; }

std::string StepDelivery::listener_thread() const {
  std::lock_guard lock(name_mutex_);
  return thread_name_;
}

void StepDelivery::RunListened(const std::function<void()>& step) {
  std::unique_lock lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock()) {
    HandOff();  // the main thread holds the state: it runs the step when it is done
    return;
  }
  {
    std::lock_guard name(name_mutex_);
    if (thread_name_.empty()) {
      char buffer[32] = {};
      pthread_getname_np(pthread_self(), buffer, sizeof buffer);
      thread_name_ = buffer;
    }
  }
  struct Flag {
    Flag() { in_listener = true; }
    ~Flag() { in_listener = false; }
  } flag;
  step();
}

void StepDelivery::Failed(const std::string& what) {
  ctx_.log().error("listener on {}; stopping (exit 1)", what);
  failed_.store(true);
  ctx_.RequestStop();
}

}  // namespace brids::dds
