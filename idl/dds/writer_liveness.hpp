// Which writers of one reader's topic are a key's own, and whether they are alive: the one
// writer-liveness bookkeeping of BRIDS (the simulator's view of the agents on brids/action).
//
// A key (an agent id) has its own writers: those whose user data (QosOptions::user_data) is a
// label naming the key, e.g. AgentLabel(n) on agent n's statistics writer, or AgentsLabel({1, 2,
// 3}) ("agents 1-3") on the one brids/action writer of a process hosting learners 1..3. Every
// other writer of the topic (unlabelled, or labelled for other keys only) is foreign to it. Only a key's own writers make
// it alive or gone: in an unsecured domain any participant can write brids/action, and a foreign
// writer that left used to make the simulator drop agents 1..3 as "gone".
//
// Alive / not alive comes from the reader's liveliness-changed and subscription-matched statuses
// (LiveWriters): attach the reader's status to the node's WaitSet (WaitSet::AttachStatus) and call
// Update after every wake.
//
// Exclusive ownership (brids/action, qos_profiles.hpp) lets the strongest live writer of an
// instance silence every other at the reader: a foreign writer with strength 1000 that wrote
// once for agent n took agent n's instance, and the agent's own samples were dropped inside
// Cyclone for as long as it stayed (the lockstep stalled). FilterFor() makes a Cyclone topic
// filter that accepts a sample only from the own writer of the key it is for, so a foreign
// writer never owns an instance at that reader; what it refused can be taken (TakeRefused) to
// be logged and counted. Set the filter on the reader's topic before the reader is created
// (dds::Reader's 'filter' argument).
#pragma once

#include <dds/dds.h>

#include <any>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "idl/dds/entities.hpp"
#include "idl/dds/wire_traits.hpp"

namespace brids::dds {

// The agent id of AgentLabel(id); nullopt for any other label.
std::optional<std::int32_t> AgentOfLabel(std::string_view label);

// The label of a writer that writes for every agent of 'ids' (ascending, no repeats; a process
// hosting them): AgentLabel(id) for one id, else "agents " + IdRuns(ids) ("agents 1-3", idl/core/id_runs.hpp).
std::string AgentsLabel(const std::vector<std::int32_t>& ids);
// The agent ids a label names: AgentLabel's and AgentsLabel's (only in the form they write it);
// empty for any other label.
std::vector<std::int32_t> AgentsOfLabel(std::string_view label);

class WriterLiveness {
 public:
  // Keys first_key..last_key; a writer is an own writer of the keys keys_of(its label) names.
  WriterLiveness(
      std::int32_t first_key, std::int32_t last_key,
      std::function<std::vector<std::int32_t>(std::string_view)> keys_of = AgentsOfLabel);
  // No keys: every writer's liveness (Alive), and the writers known from their samples
  // (Wrote, TakeLost) — e.g. the agent's view of the simulator's brids/frame writers.
  WriterLiveness() : WriterLiveness(1, 0) {}
  // The filter (FilterFor) points at this object: it is neither copied nor moved.
  WriterLiveness(const WriterLiveness&) = delete;
  WriterLiveness& operator=(const WriterLiveness&) = delete;

  // Reads (and so resets) the reader's liveliness and matched statuses and learns the labels of
  // writers matched since the last call.
  template <typename R>
  void Update(const R& reader) {
    if (live_.Update(reader)) Relabel();  // the labels change only with the matched set
  }

  // 'publication' is an own writer of 'key' (as of the last Update).
  [[nodiscard]] bool Owns(dds_instance_handle_t publication, std::int32_t key) const;
  // The key whose own writer 'publication' is, when it is the writer of one key (as of the last
  // Update); nullopt for a foreign writer, one not seen yet, or one of several keys (Owns).
  [[nodiscard]] std::optional<std::int32_t> KeyOf(dds_instance_handle_t publication) const;
  // Matched and not reported not-alive (any writer, own or foreign).
  [[nodiscard]] bool Alive(dds_instance_handle_t publication) const;
  // Key's own writers matched at some Update, alive or not.
  [[nodiscard]] std::vector<dds_instance_handle_t> WritersOf(std::int32_t key) const;
  // Some own writer of 'key' is alive.
  [[nodiscard]] bool AnyAlive(std::int32_t key) const;
  [[nodiscard]] std::size_t foreign_count() const;  // foreign writers alive right now

  // Writers known from their samples: Wrote notes the writer of a sample taken (true the first
  // time); TakeLost returns, once, those noted that are no longer alive (as of the last Update)
  // and forgets them; written_alive() counts the others.
  bool Wrote(dds_instance_handle_t publication);
  std::vector<dds_instance_handle_t> TakeLost();
  [[nodiscard]] std::size_t written_alive() const { return written_.size(); }

  // A sample refused by the filter: the writer and the sample.
  template <typename T>
  struct Refused {
    dds_instance_handle_t publication = 0;
    T data;
  };

  // A topic filter (DDS_TOPIC_FILTER_SAMPLE_SAMPLEINFO_ARG) for readers of T whose key is the
  // CType member 'Key': it accepts a sample whose writer is that key's own and refuses (and keeps
  // for TakeRefused) every other. A writer not yet seen by Update is refused too: call Update
  // before the first sample of a writer can matter (the simulator does before each episode's
  // frame 0) — a refused own writer is told apart afterwards (KeyOf).
  template <WireType T, auto Key>
  dds_topic_filter FilterFor() {
    dds_topic_filter f{};
    f.mode = DDS_TOPIC_FILTER_SAMPLE_SAMPLEINFO_ARG;
    f.f.sample_sampleinfo_arg = &Screen<T, Key>;
    f.arg = this;
    return f;
  }
  // The samples the filter refused since the last call, oldest first (at most kMaxRefused are
  // kept between calls; 'dropped' counts those beyond).
  template <WireType T>
  std::vector<Refused<T>> TakeRefused(std::uint64_t* dropped = nullptr) {
    std::vector<std::pair<dds_instance_handle_t, std::any>> taken;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      taken.swap(refused_);
      if (dropped != nullptr) *dropped = refused_dropped_;
      refused_dropped_ = 0;
    }
    std::vector<Refused<T>> out;
    out.reserve(taken.size());
    for (auto& [publication, value] : taken) {
      out.push_back({publication, std::any_cast<T>(std::move(value))});
    }
    return out;
  }
  static constexpr std::size_t kMaxRefused = 256;

 private:
  // Rebuilds own_ from the labels LiveWriters knows.
  void Relabel();
  // Called on Cyclone's receive thread (Screen, with Owns): no DDS call in here.
  void Keep(dds_instance_handle_t publication, std::any sample);
  template <WireType T, auto Key>
  static bool Screen(const void* sample, const dds_sample_info_t* info, void* arg) {
    using CType = typename WireTraits<T>::CType;
    auto* self = static_cast<WriterLiveness*>(arg);
    const auto& c = *static_cast<const CType*>(sample);
    if (self->Owns(info->publication_handle, static_cast<std::int32_t>(c.*Key))) return true;
    self->Keep(info->publication_handle, std::any(WireTraits<T>::FromC(c)));
    return false;
  }

  std::int32_t first_key_;
  std::int32_t last_key_;
  std::function<std::vector<std::int32_t>(std::string_view)> keys_of_;
  LiveWriters live_;
  mutable std::mutex mutex_;  // guards own_ and refused_: the filter runs on Cyclone's threads
  // Every own writer seen, to its keys (ascending, within first_key..last_key).
  std::map<dds_instance_handle_t, std::vector<std::int32_t>> own_;
  std::vector<std::pair<dds_instance_handle_t, std::any>> refused_;  // each a T
  std::uint64_t refused_dropped_ = 0;
  std::set<dds_instance_handle_t> written_;  // Wrote, not yet lost
};

}  // namespace brids::dds
