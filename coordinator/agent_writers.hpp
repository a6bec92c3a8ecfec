// Which process stands for each agent of the deployment, from its own statistics writers: the
// coordinator's per-agent writer bookkeeping. A plain library (no DDS: a writer is its
// publication handle); the node feeds it from dds::WriterLiveness (Wrote: a writer's first
// sample, TakeLost: writers that lost liveliness), which alone decides whose writer is whose.
//
// An agent is up while one of its writers that announced itself (wrote a sample) is alive. At
// an episode's START each taking-part agent's writer is chosen: its oldest live one (of two
// processes with one id the first keeps it; the later one stops itself, see AgentNode), or,
// for one not seen yet, the first that announces itself. When the chosen writer is lost during
// the episode, the agent is gone from it (not waited for); a writer lost that was not chosen
// is only forgotten.
#pragma once

#include <cstdint>
#include <map>
#include <set>
#include <vector>

namespace brids::coordinator {

class AgentWriters {
 public:
  using Handle = std::uint64_t;  // a writer's publication handle

  explicit AgentWriters(std::uint32_t agents);

  // Agent 'agent's own writer 'writer' wrote its first sample. True when the agent already had
  // a writer (a new process announced itself).
  bool Announced(std::uint32_t agent, Handle writer);
  // Writers that lost liveliness: forgotten; the taking-part agents whose chosen writer is among
  // them are now gone, and returned (each once an episode).
  std::vector<std::uint32_t> Lost(const std::vector<Handle>& writers);
  // START: chooses the writer of each of 'taking_part' (above); nobody is gone yet.
  void Begin(const std::vector<std::uint32_t>& taking_part);
  // A taking-part agent with no writer seen yet has no own writer alive any more: a learner
  // lost after its writer matched and before its announcement came (a latched sample, up to a
  // heartbeat after the match). It is gone; true the first time this episode.
  bool Vanished(std::uint32_t agent);

  [[nodiscard]] bool Up(std::uint32_t agent) const;
  [[nodiscard]] std::vector<std::uint32_t> Down() const;  // of 1..agents, in id order
  [[nodiscard]] bool Gone(std::uint32_t agent) const;     // its chosen writer was lost

 private:
  std::uint32_t agents_;
  std::map<std::uint32_t, std::vector<Handle>> live_;  // announced, not lost, oldest first
  std::map<std::uint32_t, Handle> chosen_;             // of the taking-part agents seen
  std::set<std::uint32_t> waiting_;                    // taking part, no writer seen yet
  std::set<std::uint32_t> gone_;
};

}  // namespace brids::coordinator
