#include "idl/dds/writer_liveness.hpp"

#include <algorithm>
#include <charconv>

#include "idl/core/id_runs.hpp"

namespace brids::dds {

std::optional<std::int32_t> AgentOfLabel(std::string_view label) {
  constexpr std::string_view kPrefix = "agent ";
  if (label.substr(0, kPrefix.size()) != kPrefix) return std::nullopt;
  const std::string_view digits = label.substr(kPrefix.size());
  std::int32_t id = 0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), id);
  if (ec != std::errc{} || end != digits.data() + digits.size() || digits.empty()) {
    return std::nullopt;
  }
  if (AgentLabel(id) != label) return std::nullopt;  // "agent +1", "agent 01"
  return id;
}

std::string AgentsLabel(const std::vector<std::int32_t>& ids) {
  if (ids.size() == 1) return AgentLabel(ids.front());
  return ids.empty() ? std::string() : "agents " + IdRuns(ids);
}

std::vector<std::int32_t> AgentsOfLabel(std::string_view label) {
  if (const auto one = AgentOfLabel(label)) return {*one};
  constexpr std::string_view kPrefix = "agents ";
  if (label.substr(0, kPrefix.size()) != kPrefix) return {};
  std::vector<std::int32_t> ids;
  std::string_view runs = label.substr(kPrefix.size());
  constexpr std::int32_t kMaxRun = 100000;  // a label cannot make a reader enumerate 2^31 ids
  while (!runs.empty()) {
    const std::string_view item = runs.substr(0, runs.find('+'));
    runs.remove_prefix(std::min(runs.size(), item.size() + 1));
    std::int32_t first = 0, last = 0;
    const char* end = item.data() + item.size();
    auto [p, ec] = std::from_chars(item.data(), end, first);
    if (ec != std::errc{}) return {};
    last = first;
    if (p != end && *p == '-') {
      auto [q, ec2] = std::from_chars(p + 1, end, last);
      if (ec2 != std::errc{}) return {};
      p = q;
    }
    if (p != end || first < 1 || last < first || last - first > kMaxRun) return {};
    if (!ids.empty() && first <= ids.back()) return {};  // ascending, no repeats
    for (std::int32_t id = first; id <= last; ++id) ids.push_back(id);
  }
  // Only the form AgentsLabel writes ("agents 1-3", not "agents 1+2+3", "agents 3+1", "agents 1").
  if (AgentsLabel(ids) != label) return {};
  return ids;
}

WriterLiveness::WriterLiveness(
    std::int32_t first_key, std::int32_t last_key,
    std::function<std::vector<std::int32_t>(std::string_view)> keys_of)
    : first_key_(first_key), last_key_(last_key), keys_of_(std::move(keys_of)) {}

void WriterLiveness::Relabel() {
  std::map<dds_instance_handle_t, std::vector<std::int32_t>> own;
  for (const auto& [h, label] : live_.labels()) {
    std::vector<std::int32_t> keys = keys_of_(label);
    std::erase_if(keys, [&](std::int32_t k) { return k < first_key_ || k > last_key_; });
    if (!keys.empty()) own.emplace(h, std::move(keys));
  }
  std::lock_guard<std::mutex> lock(mutex_);
  own_.swap(own);
}

bool WriterLiveness::Owns(dds_instance_handle_t publication, std::int32_t key) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = own_.find(publication);
  return it != own_.end() && std::binary_search(it->second.begin(), it->second.end(), key);
}

void WriterLiveness::Keep(dds_instance_handle_t publication, std::any sample) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (refused_.size() >= kMaxRefused) {
    ++refused_dropped_;
    return;
  }
  refused_.emplace_back(publication, std::move(sample));
}

std::optional<std::int32_t> WriterLiveness::KeyOf(dds_instance_handle_t publication) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = own_.find(publication);
  if (it == own_.end() || it->second.size() != 1) return std::nullopt;
  return it->second.front();
}

bool WriterLiveness::Alive(dds_instance_handle_t publication) const {
  return live_.Alive(publication);
}

std::vector<dds_instance_handle_t> WriterLiveness::WritersOf(std::int32_t key) const {
  std::vector<dds_instance_handle_t> out;
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& [h, keys] : own_) {
    if (std::binary_search(keys.begin(), keys.end(), key)) out.push_back(h);
  }
  return out;
}

bool WriterLiveness::AnyAlive(std::int32_t key) const {
  for (dds_instance_handle_t h : WritersOf(key)) {
    if (live_.Alive(h)) return true;
  }
  return false;
}

std::size_t WriterLiveness::foreign_count() const {
  std::size_t n = 0;
  std::lock_guard<std::mutex> lock(mutex_);
  for (dds_instance_handle_t h : live_.alive()) n += own_.count(h) == 0 ? 1 : 0;
  return n;
}

bool WriterLiveness::Wrote(dds_instance_handle_t publication) {
  return written_.insert(publication).second;
}

std::vector<dds_instance_handle_t> WriterLiveness::TakeLost() {
  std::vector<dds_instance_handle_t> lost;
  for (auto it = written_.begin(); it != written_.end();) {
    if (live_.Alive(*it)) {
      ++it;
    } else {
      lost.push_back(*it);
      it = written_.erase(it);
    }
  }
  return lost;
}

}  // namespace brids::dds
