#include "coordinator/coordinator_lines.hpp"

#include <cstdio>

namespace brids::coordinator::lines {

std::string MissingList(const std::vector<std::uint32_t>& ids,
                        const std::vector<std::string>& nodes) {
  std::vector<std::string> items;
  for (std::uint32_t id : ids) items.push_back(std::to_string(id));
  items.insert(items.end(), nodes.begin(), nodes.end());
  std::string s = ids.empty() ? "" : ids.size() == 1 ? "agent " : "agents ";
  for (std::size_t k = 0; k < items.size(); ++k) {
    if (k > 0) s += k + 1 == items.size() ? " and " : ", ";
    s += items[k];
  }
  return s;
}

std::string Seconds1(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", s);
  return b;
}

std::string Hex(std::uint64_t handle) {
  char b[32];
  std::snprintf(b, sizeof b, "%#llx", static_cast<unsigned long long>(handle));
  return b;
}

std::string DeploymentMissing(double timeout_s, const std::vector<std::uint32_t>& agents,
                              const std::vector<std::string>& nodes) {
  return "The deployment was not on the bus within runtime.start_timeout_s (" +
         Seconds1(timeout_s) + " s): " + MissingList(agents, nodes) +
         (agents.size() + nodes.size() == 1 ? " is" : " are") +
         " missing, so the coordinator exits.";
}

std::string FrameSourceLost(std::uint32_t episode, const std::string& node,
                            const std::string& writer, std::uint32_t last_frame) {
  return "episode " + std::to_string(episode) + ": the " + node + " is gone (its " + writer +
         " writer lost liveliness) after frame " + std::to_string(last_frame) +
         ": the attempt is discarded (ABORT); the episode runs again from its start when a "
         "simulator is back";
}

std::string SimulatorNotBack(std::uint32_t episode, double timeout_s, const std::string& topic) {
  return "Episode " + std::to_string(episode) +
         ": no simulator came back within runtime.start_timeout_s (" + Seconds1(timeout_s) +
         " s; no live writer of " + topic + "), so the coordinator exits.";
}

std::string Stalled(std::uint32_t episode, const std::string& topic, double timeout_s,
                    std::optional<std::uint32_t> newest, const std::string& writers) {
  return "Episode " + std::to_string(episode) + " stalled: no new frame on " + topic + " for " +
         Seconds1(timeout_s) + " s (runtime.frame_stall_timeout_s) " +
         (newest ? "after frame " + std::to_string(*newest) : std::string("since its START")) +
         " while its " + writers +
         " is alive and no e-stop is engaged, so the coordinator aborts it, records it with its "
         "agents absent and goes on.";
}

std::string FramesGone(std::uint32_t episode, const std::string& topic, double timeout_s,
                       const std::string& writers) {
  return "Episode " + std::to_string(episode) +
         " stalled before its first frame, right after episode " + std::to_string(episode - 1) +
         " stalled: " + topic + "'s " + writers + " is alive but published no frame for " +
         Seconds1(timeout_s) +
         " s (runtime.frame_stall_timeout_s), so the frame source is gone for good and the "
         "coordinator exits.";
}

std::string CollectTimedOut(std::uint32_t episode, double timeout_s) {
  return "Episode " + std::to_string(episode) + " waited runtime.collect_timeout_s (" +
         Seconds1(timeout_s) +
         " s) after its final frame and goes on without what is still missing.";
}

std::string RecordedWithout(std::uint32_t episode, std::uint32_t agent, const std::string& reason) {
  return "Episode " + std::to_string(episode) + " is recorded without agent " +
         std::to_string(agent) + ": " + reason + ".";
}

std::string ForeignWriter(const std::string& what, std::int32_t agent, std::uint64_t publication,
                          std::size_t count) {
  const std::string id = std::to_string(agent);
  return "ignored " + what + " for agent " + id + " from a writer that is not agent " + id +
         "'s own (publication " + Hex(publication) +
         "): only the agent's labelled writers count for it [" + std::to_string(count) +
         " such writers]";
}

}  // namespace brids::coordinator::lines
