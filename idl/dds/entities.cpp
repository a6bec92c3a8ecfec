#include "idl/dds/entities.hpp"

#include <iterator>
#include <thread>

namespace brids::dds {

DdsError::DdsError(const std::string& where, dds_return_t code)
    : std::runtime_error(where + ": " + dds_strretcode(code)), code_(code) {}

dds_return_t Check(dds_return_t rc, const std::string& where) {
  if (rc < 0) throw DdsError(where, rc);
  return rc;
}

dds_duration_t TimeoutUntil(Deadline deadline) {
  if (deadline == Deadline::max()) return DDS_INFINITY;
  const auto left = deadline - Clock::now();
  if (left <= Clock::duration::zero()) return 0;
  return std::chrono::duration_cast<std::chrono::nanoseconds>(left).count();
}

Entity& Entity::operator=(Entity&& other) noexcept {
  if (this != &other) {
    if (handle_ > 0) dds_delete(handle_);
    handle_ = std::exchange(other.handle_, 0);
  }
  return *this;
}

Entity::~Entity() {
  // Already deleted with its parent is fine (DDS_RETCODE_BAD_PARAMETER / ALREADY_DELETED).
  if (handle_ > 0) dds_delete(handle_);
}

Domain::Domain(std::uint32_t domain_id, const std::string& cyclone_xml)
    : Entity(Check(dds_create_domain(domain_id, cyclone_xml.c_str()),
                   "dds_create_domain(domain " + std::to_string(domain_id) + ")")),
      id_(domain_id) {}

namespace {
dds_entity_t CreateParticipant(const Domain& domain, std::string_view node_name) {
  Qos qos;
  const std::string user_data =
      "brids:" + std::to_string(wire::kWireSchemaVersion) + ":" + std::string(node_name);
  dds_qset_userdata(qos.get(), user_data.data(), user_data.size());
  return Check(dds_create_participant(domain.id(), qos.get(), nullptr),
               "dds_create_participant(domain " + std::to_string(domain.id()) + ", node " +
                   std::string(node_name) + ")");
}
}  // namespace

Participant::Participant(const Domain& domain, std::string_view node_name)
    : Entity(CreateParticipant(domain, node_name)),
      domain_id_(domain.id()),
      node_name_(node_name) {}

GuardCondition::GuardCondition(const Participant& participant)
    : Entity(Check(dds_create_guardcondition(participant.handle()), "dds_create_guardcondition")) {}

void GuardCondition::Trigger() { Check(dds_set_guardcondition(handle(), true), "guard trigger"); }
void GuardCondition::Reset() { Check(dds_set_guardcondition(handle(), false), "guard reset"); }
bool GuardCondition::triggered() const {
  bool value = false;
  Check(dds_read_guardcondition(handle(), &value), "dds_read_guardcondition");
  return value;
}

WaitSet::WaitSet(const Participant& participant)
    : Entity(Check(dds_create_waitset(participant.handle()), "dds_create_waitset")) {}

void WaitSet::Attach(dds_entity_t condition) {
  Check(dds_waitset_attach(handle(), condition, condition), "dds_waitset_attach");
}

namespace {
// Reads 'reader''s listener, lets 'change' set or unset one callback of it, and sets it again:
// the reader's other callbacks stay (SetDataCallback's data-available, LiveWriters'
// liveliness-changed). dds_set_listener waits for a call in progress.
template <typename F>
dds_return_t ChangeListener(dds_entity_t reader, F change) {
  dds_listener_t* listener = dds_create_listener(nullptr);
  dds_return_t rc = dds_get_listener(reader, listener);
  if (rc == DDS_RETCODE_OK) {
    change(listener);
    rc = dds_set_listener(reader, listener);
  }
  dds_delete_listener(listener);
  return rc;
}
}  // namespace

void LiveWriters::OnLiveliness(dds_entity_t, const dds_liveliness_changed_status_t status,
                               void* arg) {
  auto* c = static_cast<Changes*>(arg);
  const std::lock_guard<std::mutex> lock(c->mutex);
  // Not reset on invoke, so the change counts add up since the last status read; the alive
  // count rises only when this writer became (or matched) alive.
  c->changes.emplace_back(status.last_publication_handle, status.alive_count > c->alive);
  c->alive = status.alive_count;
}

LiveWriters::~LiveWriters() {
  if (listening_ == 0) return;
  // The reader may be gone already (then this fails, and nothing calls back any more).
  ChangeListener(listening_, [](dds_listener_t* l) {
    dds_lset_liveliness_changed_arg(l, nullptr, nullptr, false);
  });
}

bool LiveWriters::Update(dds_entity_t reader, std::string_view topic) {
  const bool first = listening_ != reader;
  if (first) {
    // What changed before the listener: the status's last writer only (reading it resets the
    // change counts).
    const LivelinessStatus now = internal::LivelinessChanged(reader, topic);
    changes_->alive = now.alive;  // (no listener yet: nothing else touches it)
    if (now.not_alive_change > 0) {
      not_alive_.insert(now.last_publication);
    } else if (now.alive_change > 0) {
      not_alive_.erase(now.last_publication);
    }
    Check(ChangeListener(reader,
                         [&](dds_listener_t* l) {
                           dds_lset_liveliness_changed_arg(l, &LiveWriters::OnLiveliness,
                                                           changes_.get(), false);
                         }),
          "dds_set_listener(" + std::string(topic) + ", liveliness)");
    listening_ = reader;
  }
  internal::LivelinessChanged(reader, topic);  // reset, so the WaitSet does not wake again
  std::vector<std::pair<dds_instance_handle_t, bool>> changes;
  {
    const std::lock_guard<std::mutex> lock(changes_->mutex);
    changes.swap(changes_->changes);
  }
  for (const auto& [h, alive] : changes) {
    if (alive) {
      not_alive_.erase(h);
    } else {
      not_alive_.insert(h);
    }
  }
  // Reading it resets the matched status flag. Every match counts in total, every unmatch
  // lowers current: both unchanged, the set is the same.
  const MatchedStatus m = internal::SubscriptionMatched(reader, topic);
  const std::pair counts{m.total, m.current};
  if (counts_ == counts) {
    std::erase_if(not_alive_, [&](dds_instance_handle_t h) { return matched_.count(h) == 0; });
    return false;
  }
  counts_ = counts;
  const auto matched = internal::MatchedPublications(reader, topic);
  for (dds_instance_handle_t h : matched) {
    if (matched_.count(h) != 0) continue;  // known
    if (dds_builtintopic_endpoint_t* e = dds_get_matched_publication_data(reader, h)) {
      void* data = nullptr;
      std::size_t size = 0;
      if (dds_qget_userdata(e->qos, &data, &size) && size > 0) {
        labels_[h] = std::string(static_cast<const char*>(data), size);
      }
      dds_free(data);
      dds_builtintopic_free_endpoint(e);
    }
  }
  matched_ = std::set<dds_instance_handle_t>(matched.begin(), matched.end());
  std::erase_if(not_alive_, [&](dds_instance_handle_t h) { return matched_.count(h) == 0; });
  return true;
}

std::set<dds_instance_handle_t> LiveWriters::alive() const {
  std::set<dds_instance_handle_t> a;
  std::set_difference(matched_.begin(), matched_.end(), not_alive_.begin(), not_alive_.end(),
                      std::inserter(a, a.end()));
  return a;
}

std::vector<dds_instance_handle_t> LiveWriters::Labelled(std::string_view label) const {
  std::vector<dds_instance_handle_t> out;
  for (const auto& [h, l] : labels_) {
    if (l == label) out.push_back(h);
  }
  return out;
}

void WaitSet::AttachStatusOf(dds_entity_t reader) {
  Check(
      dds_set_status_mask(reader, DDS_LIVELINESS_CHANGED_STATUS | DDS_SUBSCRIPTION_MATCHED_STATUS |
                                      DDS_DATA_AVAILABLE_STATUS),
      "dds_set_status_mask");
  Attach(reader);
}

bool WaitSet::Wait(Deadline deadline) {
  return Check(dds_waitset_wait(handle(), nullptr, 0, TimeoutUntil(deadline)), "dds_waitset_wait") >
         0;
}

namespace internal {

dds_entity_t CreateTopic(dds_entity_t participant, const dds_topic_descriptor_t* descriptor,
                         std::string_view name, QosProfile profile, const QosOptions& options) {
  const std::string topic(name);
  return Check(dds_create_topic(participant, descriptor, topic.c_str(),
                                MakeQos(profile, options).get(), nullptr),
               "dds_create_topic(" + topic + ")");
}

dds_entity_t WithFilter(dds_entity_t topic, const dds_topic_filter* filter, std::string_view name) {
  if (filter != nullptr) {
    Check(dds_set_topic_filter_extended(topic, filter),
          "dds_set_topic_filter_extended(" + std::string(name) + ")");
  }
  return topic;
}

SampleInfo ConvertInfo(const dds_sample_info_t& info) {
  SampleInfo out;
  out.valid = info.valid_data;
  switch (info.instance_state) {
    case DDS_IST_ALIVE:
      out.instance_state = InstanceState::kAlive;
      break;
    case DDS_IST_NOT_ALIVE_DISPOSED:
      out.instance_state = InstanceState::kDisposed;
      break;
    case DDS_IST_NOT_ALIVE_NO_WRITERS:
      out.instance_state = InstanceState::kNoWriters;
      break;
  }
  out.new_instance = info.view_state == DDS_VST_NEW;
  out.instance = info.instance_handle;
  out.publication = info.publication_handle;
  out.source_timestamp_ns = info.source_timestamp;
  return out;
}

MatchedStatus PublicationMatched(dds_entity_t writer, std::string_view topic) {
  dds_publication_matched_status_t s{};
  CheckCall(dds_get_publication_matched_status(writer, &s), "dds_get_publication_matched_status",
            topic);
  return {s.current_count, s.total_count, s.last_subscription_handle};
}

MatchedStatus SubscriptionMatched(dds_entity_t reader, std::string_view topic) {
  dds_subscription_matched_status_t s{};
  CheckCall(dds_get_subscription_matched_status(reader, &s), "dds_get_subscription_matched_status",
            topic);
  return {s.current_count, s.total_count, s.last_publication_handle};
}

LivelinessStatus LivelinessChanged(dds_entity_t reader, std::string_view topic) {
  dds_liveliness_changed_status_t s{};
  CheckCall(dds_get_liveliness_changed_status(reader, &s), "dds_get_liveliness_changed_status",
            topic);
  return {s.alive_count, s.not_alive_count, s.alive_count_change, s.not_alive_count_change,
          s.last_publication_handle};
}

std::vector<dds_instance_handle_t> MatchedPublications(dds_entity_t reader,
                                                       std::string_view topic) {
  std::vector<dds_instance_handle_t> handles(16);
  while (true) {
    const auto n = static_cast<std::size_t>(
        CheckCall(dds_get_matched_publications(reader, handles.data(), handles.size()),
                  "dds_get_matched_publications", topic));
    if (n <= handles.size()) {
      handles.resize(n);
      return handles;
    }
    handles.resize(n);
  }
}

bool WaitOn(dds_entity_t participant, dds_entity_t condition, Deadline deadline) {
  OwnedHandle waitset(Check(dds_create_waitset(participant), "dds_create_waitset"));
  Check(dds_waitset_attach(waitset.handle(), condition, 0), "dds_waitset_attach");
  const dds_return_t rc = Check(
      dds_waitset_wait(waitset.handle(), nullptr, 0, TimeoutUntil(deadline)), "dds_waitset_wait");
  dds_waitset_detach(waitset.handle(), condition);
  return rc > 0;
}

namespace {
void CallData(dds_entity_t /*reader*/, void* arg) {
  auto* callback = static_cast<DataCallback*>(arg);
  try {
    callback->call();
  } catch (const std::exception& e) {
    callback->on_error(callback->topic + ": " + e.what());
  } catch (...) {
    callback->on_error(callback->topic + ": unknown exception");
  }
}
}  // namespace

void SetDataCallback(dds_entity_t reader, DataCallback* callback) {
  const dds_return_t rc = ChangeListener(reader, [&](dds_listener_t* l) {
    dds_lset_data_available_arg(l, callback != nullptr ? &CallData : nullptr, callback, true);
  });
  Check(rc, "dds_set_listener(" + (callback != nullptr ? callback->topic : std::string()) + ")");
}

bool KeepsLast(dds_entity_t writer) {
  Qos qos;
  Check(dds_get_qos(writer, qos.get()), "dds_get_qos");
  dds_history_kind_t kind = DDS_HISTORY_KEEP_ALL;
  std::int32_t depth = 0;
  return dds_qget_history(qos.get(), &kind, &depth) && kind == DDS_HISTORY_KEEP_LAST;
}

FetchScratch& Scratch(std::size_t max) {
  thread_local FetchScratch scratch;
  if (scratch.samples.size() < max) {
    scratch.samples.resize(max);
    scratch.infos.resize(max);
  }
  return scratch;
}

bool PollUntil(const std::function<bool()>& predicate, Deadline deadline,
               std::chrono::milliseconds period) {
  while (!predicate()) {
    if (Clock::now() >= deadline) return false;
    std::this_thread::sleep_for(period);
  }
  return true;
}

}  // namespace internal
}  // namespace brids::dds
