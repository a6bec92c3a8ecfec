#include "idl/dds/writer_liveness.hpp"

#include <charconv>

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

WriterLiveness::WriterLiveness(std::int32_t first_key, std::int32_t last_key,
                               std::function<std::string(std::int32_t)> label_of)
    : first_key_(first_key), last_key_(last_key), label_of_(std::move(label_of)) {}

void WriterLiveness::Relabel() {
  std::map<dds_instance_handle_t, std::int32_t> own;
  for (std::int32_t key = first_key_; key <= last_key_; ++key) {
    for (dds_instance_handle_t h : live_.Labelled(label_of_(key))) own.emplace(h, key);
  }
  std::lock_guard<std::mutex> lock(mutex_);
  own_.swap(own);
}

bool WriterLiveness::Accepts(std::int32_t key, dds_instance_handle_t publication) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = own_.find(publication);
  return it != own_.end() && it->second == key;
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
  if (it == own_.end()) return std::nullopt;
  return it->second;
}

bool WriterLiveness::Alive(dds_instance_handle_t publication) const {
  return live_.Alive(publication);
}

std::vector<dds_instance_handle_t> WriterLiveness::WritersOf(std::int32_t key) const {
  if (key < first_key_ || key > last_key_) return {};
  return live_.Labelled(label_of_(key));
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
