// The one brids/action writer of a brids_agent process, shared by every learner it hosts, and
// the rule that makes a lockstep frame's actions of all those learners leave as ONE datagram
// per reader (instead of one per learner: Cyclone packs only one writer's samples together).
//
// The writer is on the host's participant (with one learner, that learner's own), labelled
// dds::AgentsLabel(ids) ("agent 2", "agents 1-3"): the simulator takes an action for agent i
// only from a writer whose label names i (dds::WriterLiveness), and loses all of them when the
// process dies (the writer's liveliness), as it lost each learner's own writer before.
//
// Its writes are queued (NodeContext::MakeQueuedWriter in a process with kBatchWrites) and sent
// by these rules, the same for one learner and for fifty:
// - on a listener's receive thread (dds::StepDelivery::OnReceiveThread), an action of (episode,
//   frame) waits until every learner that owes one for that frame — those running that
//   lockstep episode (Owes) — has written it or passed (Pass: it handed the frame to its main
//   thread); then one flush sends them all. With one learner that is at once.
// - anywhere else (a learner's main thread: the run's first action, a handed-off frame, a
//   frame published again, real time, WAITSET delivery) it is sent at once, with whatever is
//   queued.
// - an action of another frame first sends what is queued; Flush() sends it too (the host's
//   main loop calls it at every wake, at most every 200 ms: the bound on a queued action whose
//   frame a learner never answers, e.g. one that stopped alone).
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <set>
#include <utility>
#include <vector>

#include "idl/dds/node_runtime.hpp"
#include "idl/dds/topics.hpp"

namespace brids::agents {

class ActionBatch {
 public:
  // 'ids': the learners 'host' hosts (ascending). Throws std::logic_error if the writer could
  // wait for acknowledgements (a listener writes it: it must keep last).
  ActionBatch(const dds::NodeContext& host, const std::vector<std::int32_t>& ids);
  ActionBatch(const ActionBatch&) = delete;
  ActionBatch& operator=(const ActionBatch&) = delete;

  // Learner 'id' runs lockstep episode 'episode' and owes an action for its frames; 0: none (idle,
  // finished, sat out, aborted, stopped, real time). Any thread.
  void Owes(std::int32_t id, std::uint32_t episode);
  // Learner a.agent_id's action (the rules above). Any thread.
  void Write(const wire::Action& a);
  // Learner 'id' will not write its action for (episode, frame) on this receive thread (it
  // handed the frame to its main thread, which sends it at once).
  void Pass(std::int32_t id, std::uint32_t episode, std::uint32_t frame);
  // Sends what is queued.
  void Flush();

  [[nodiscard]] const dds::Writer<wire::Action>& writer() const { return writer_; }
  // Flushes that sent actions (each one datagram per reader) and actions written, since the
  // start: a process's actions per datagram (logged per episode by the host).
  [[nodiscard]] std::pair<std::uint64_t, std::uint64_t> sent() const;

 private:
  // mutex_ held.
  void SendQueued();
  void FlushIfAnswered();

  mutable std::mutex mutex_;
  dds::Writer<wire::Action> writer_;
  std::map<std::int32_t, std::uint32_t> owes_;    // learner -> the lockstep episode it runs
  std::pair<std::uint32_t, std::uint32_t> frame_;  // (episode, frame) answered_ is about
  std::set<std::int32_t> answered_;               // learners that wrote (queued) or passed it
  std::size_t queued_ = 0;                        // actions written since the last flush
  std::uint64_t flushes_ = 0, actions_ = 0;
};

}  // namespace brids::agents
