#include "coordinator/agent_writers.hpp"

#include <algorithm>

namespace brids::coordinator {

AgentWriters::AgentWriters(std::uint32_t agents) : agents_(agents) {}

bool AgentWriters::Announced(std::uint32_t agent, Handle writer) {
  auto& seen = live_[agent];
  if (std::find(seen.begin(), seen.end(), writer) != seen.end()) return false;
  seen.push_back(writer);
  if (waiting_.erase(agent) != 0) chosen_[agent] = writer;  // taking part, first seen now
  return seen.size() > 1;
}

std::vector<std::uint32_t> AgentWriters::Lost(const std::vector<Handle>& writers) {
  std::vector<std::uint32_t> gone;
  for (Handle w : writers) {
    for (auto& [agent, seen] : live_) std::erase(seen, w);
    for (const auto& [agent, h] : chosen_) {
      if (h == w && gone_.insert(agent).second) gone.push_back(agent);
    }
  }
  std::sort(gone.begin(), gone.end());
  return gone;
}

void AgentWriters::Begin(const std::vector<std::uint32_t>& taking_part) {
  chosen_.clear();
  waiting_.clear();
  gone_.clear();
  for (std::uint32_t id : taking_part) {
    const auto it = live_.find(id);
    if (it == live_.end() || it->second.empty()) {
      waiting_.insert(id);
    } else {
      chosen_[id] = it->second.front();  // the oldest live writer
    }
  }
}

bool AgentWriters::Vanished(std::uint32_t agent) {
  if (waiting_.erase(agent) == 0) return false;
  gone_.insert(agent);
  return true;
}

bool AgentWriters::Up(std::uint32_t agent) const {
  const auto it = live_.find(agent);
  return it != live_.end() && !it->second.empty();
}

std::vector<std::uint32_t> AgentWriters::Down() const {
  std::vector<std::uint32_t> out;
  for (std::uint32_t id = 1; id <= agents_; ++id) {
    if (!Up(id)) out.push_back(id);
  }
  return out;
}

bool AgentWriters::Gone(std::uint32_t agent) const { return gone_.count(agent) != 0; }

}  // namespace brids::coordinator
