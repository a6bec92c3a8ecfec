// Where a node runs the step that moves a lockstep frame on (runtime.delivery): on its main
// thread after a WaitSet wake-up (WAITSET), or inside Cyclone's on_data_available of the reader
// whose sample calls for it, on Cyclone's receive thread (LISTENER). One implementation for
// every node; the node's step (its phase machine's decisions) is the same code either way.
//
//   StepDelivery delivery(ctx, listen);
//   delivery.AttachTo(waitset);                     // the hand-off guard
//   delivery.Listen(frames_, [this] { Step(); });   // LISTENER only (no-op for WAITSET)
//   while (!ctx.StopRequested()) {
//     waitset.Wait(...);
//     auto lock = delivery.Lock();                   // the node's state is the main thread's
//     delivery.TakeHandOff();
//     ... HandleControl(); Step(); ...
//   }
//   delivery.Stop();                                 // no call after this returns
//
// The node's state is guarded by one mutex. The listener only ever tries it: when the main
// thread holds it (handling control, merged tables, or waiting for readers), the listener does
// not wait but hands the step to the main thread (HandOff: a guard condition wakes it), which
// runs it once it is done. So the receive thread never waits on the node. Within the step,
// OnReceiveThread() tells the node that it must not do anything that may wait (the run's first
// write, which waits for its readers; a file written at an episode's end; a wait for a sample
// not in yet): it calls HandOff() and leaves that to the main thread.
//
// A listener call that throws is caught: one error line naming the topic, the node stops
// (RequestStop) and failed() is true, so the node's Run returns 1.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include "idl/dds/node_runtime.hpp"

namespace brids::dds {

class StepDelivery {
 public:
  // 'listen': LISTENER delivery; false: WAITSET (Listen does nothing, the main thread does all).
  StepDelivery(NodeContext& ctx, bool listen);
  StepDelivery(const StepDelivery&) = delete;
  StepDelivery& operator=(const StepDelivery&) = delete;
  ~StepDelivery();

  [[nodiscard]] bool listening() const { return listen_; }
  // The hand-off guard: attach it to the main thread's WaitSet.
  void AttachTo(WaitSet& waitset) const { waitset.Attach(handoff_); }

  // LISTENER: runs 'step' in 'reader''s on_data_available, holding the node's state (else
  // handing it off). WAITSET: nothing.
  template <WireType T>
  void Listen(Reader<T>& reader, std::function<void()> step) {
    if (!listen_) return;
    reader.OnDataAvailable([this, step = std::move(step)] { RunListened(step); },
                           [this](const std::string& what) { Failed(what); });
    clear_.push_back([&reader] { reader.ClearCallback(); });
  }
  // Removes every listener (waits for a call in progress); idempotent. Call before the state
  // the steps touch is destroyed.
  void Stop();

  // The main thread's hold on the node's state.
  [[nodiscard]] std::unique_lock<std::mutex> Lock() { return std::unique_lock(mutex_); }
  // Main thread, holding Lock(): resets the hand-off guard; true if a step was handed off since.
  bool TakeHandOff();
  // Inside a listener's step: leave the rest to the main thread (it runs the step again).
  void HandOff();
  // True inside a listener's step (on Cyclone's thread): nothing that may wait.
  [[nodiscard]] static bool OnReceiveThread();
  // The name of the thread the listener last ran on (Cyclone's "recvUC", ...; "" before).
  [[nodiscard]] std::string listener_thread() const;
  // A listener threw: the node was asked to stop and exits 1.
  [[nodiscard]] bool failed() const { return failed_.load(); }

 private:
  void RunListened(const std::function<void()>& step);
  void Failed(const std::string& what);

  NodeContext& ctx_;
  bool listen_;
  std::mutex mutex_;
  GuardCondition handoff_;
  std::vector<std::function<void()>> clear_;
  std::atomic<bool> failed_{false};
  mutable std::mutex name_mutex_;
  std::string thread_name_;
};

}  // namespace brids::dds
