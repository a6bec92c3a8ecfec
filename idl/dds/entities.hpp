// The typed C++ layer over the Cyclone DDS C API: RAII Domain / Participant / Reader<T> /
// Writer<T> / GuardCondition / WaitSet for the message types of messages.hpp.
//
// Ownership: every class owns one dds_entity_t and deletes it (dds_delete) on destruction.
// Deleting a DDS entity deletes its children, so destroy children first: declare a Domain
// before the Participants in it, a Participant before its Readers/Writers/WaitSets.
// Samples: Take/Read copy received samples into owning values and free the C contents (the
// only place sequences are touched; nothing is truncated, nothing leaks).
// Errors: every failing dds_* call throws DdsError naming the call, the topic and
// dds_strretcode().
#pragma once

#include <dds/dds.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "idl/dds/qos_profiles.hpp"
#include "idl/dds/topics.hpp"
#include "idl/dds/wire_traits.hpp"

namespace brids::dds {

using Clock = std::chrono::steady_clock;
using Deadline = Clock::time_point;

// A deadline 'timeout' from now.
inline Deadline In(std::chrono::nanoseconds timeout) { return Clock::now() + timeout; }

// The steady clock in seconds (of an arbitrary epoch): node time handed to the plain
// libraries that take time as an argument.
inline double ClockSeconds() {
  return std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
}

// The wall clock in ns since the Unix epoch: the stamp_ns of every sample (for logs and
// viewers; frame numbers, not stamps, order a run).
inline std::int64_t StampNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

class DdsError : public std::runtime_error {
 public:
  DdsError(const std::string& where, dds_return_t code);
  [[nodiscard]] dds_return_t code() const { return code_; }

 private:
  dds_return_t code_;
};

// Returns 'rc' if it is >= 0, else throws DdsError("<where>: <dds_strretcode(rc)>").
dds_return_t Check(dds_return_t rc, const std::string& where);
// The same for a call on a topic, building the message "<call>(<topic>)" only on failure
// (the hot path writes and takes thousands of samples a second).
inline dds_return_t CheckCall(dds_return_t rc, const char* call, std::string_view topic) {
  if (rc < 0) [[unlikely]] {
    throw DdsError(std::string(call) + "(" + std::string(topic) + ")", rc);
  }
  return rc;
}

// Relative DDS timeout until 'deadline' (0 if it passed; DDS_INFINITY for Deadline::max()).
dds_duration_t TimeoutUntil(Deadline deadline);

// Owns one DDS entity handle. Move-only.
class Entity {
 public:
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  Entity(Entity&& other) noexcept : handle_(std::exchange(other.handle_, 0)) {}
  Entity& operator=(Entity&& other) noexcept;
  [[nodiscard]] dds_entity_t handle() const { return handle_; }

 protected:
  explicit Entity(dds_entity_t handle) : handle_(handle) {}
  ~Entity();

 private:
  dds_entity_t handle_ = 0;
};

// A DDS domain created in this process from an explicit Cyclone XML configuration
// (cyclone_xml.hpp). The XML given here wins over CYCLONEDDS_URI. At most one Domain per
// domain id per process (Cyclone rule): a second one throws DdsError.
class Domain : public Entity {
 public:
  Domain(std::uint32_t domain_id, const std::string& cyclone_xml);
  [[nodiscard]] std::uint32_t id() const { return id_; }

 private:
  std::uint32_t id_;
};

// A participant in 'domain'. 'node_name' is published in the participant's USER_DATA
// ("brids:<wire schema version>:<node_name>") for tools and logs.
class Participant : public Entity {
 public:
  Participant(const Domain& domain, std::string_view node_name);
  [[nodiscard]] std::uint32_t domain_id() const { return domain_id_; }
  [[nodiscard]] const std::string& node_name() const { return node_name_; }

 private:
  std::uint32_t domain_id_;
  std::string node_name_;
};

enum class InstanceState { kAlive, kDisposed, kNoWriters };

struct SampleInfo {
  bool valid = false;  // false: no data, only the key fields and the state are meaningful
  InstanceState instance_state = InstanceState::kAlive;
  bool new_instance = false;  // the first sample of this instance the reader has seen
  dds_instance_handle_t instance = 0;
  dds_instance_handle_t publication = 0;  // the writer (compare with LivelinessStatus)
  std::int64_t source_timestamp_ns = 0;
};

template <typename T>
struct Sample {
  T data;
  SampleInfo info;
};

struct MatchedStatus {
  std::uint32_t current = 0;  // matched right now
  std::uint32_t total = 0;    // ever matched
  dds_instance_handle_t last_handle = 0;
};

struct LivelinessStatus {
  std::uint32_t alive = 0;      // writers currently alive
  std::uint32_t not_alive = 0;  // writers that lost liveliness and are still matched
  std::int32_t alive_change = 0;
  std::int32_t not_alive_change = 0;
  dds_instance_handle_t last_publication = 0;
};

namespace internal {
dds_entity_t CreateTopic(dds_entity_t participant, const dds_topic_descriptor_t* descriptor,
                         std::string_view name, QosProfile profile, const QosOptions& options);
// Sets 'filter' (when not null) on 'topic' and returns 'topic'. Throws DdsError.
dds_entity_t WithFilter(dds_entity_t topic, const dds_topic_filter* filter, std::string_view name);
SampleInfo ConvertInfo(const dds_sample_info_t& info);
MatchedStatus PublicationMatched(dds_entity_t writer, std::string_view topic);
MatchedStatus SubscriptionMatched(dds_entity_t reader, std::string_view topic);
LivelinessStatus LivelinessChanged(dds_entity_t reader, std::string_view topic);
// The publication handles of the writers matched by 'reader' right now.
std::vector<dds_instance_handle_t> MatchedPublications(dds_entity_t reader, std::string_view topic);
// Waits until 'condition' triggers or 'deadline'; true if it triggered.
bool WaitOn(dds_entity_t participant, dds_entity_t condition, Deadline deadline);
// Polls 'predicate' every 'period' until it holds or 'deadline'.
bool PollUntil(const std::function<bool()>& predicate, Deadline deadline,
               std::chrono::milliseconds period);
class OwnedHandle : public Entity {
 public:
  explicit OwnedHandle(dds_entity_t handle) : Entity(handle) {}
};
// What Reader<T>::OnDataAvailable registers: called from Cyclone's on_data_available.
struct DataCallback {
  std::string topic;
  std::function<void()> call;
  std::function<void(const std::string&)> on_error;  // "<topic>: <what>"
};
// Sets (or, 'callback' null, removes) the on_data_available listener of 'reader'. Removing waits
// until a call in progress has returned (Cyclone's dds_set_listener). Throws DdsError.
void SetDataCallback(dds_entity_t reader, DataCallback* callback);
// True when 'writer' keeps the last samples per instance (KEEP_LAST history). Cyclone never
// throttles such a writer (its WHC has no high-water mark: whc_low = whc_high = INT32_MAX in
// new_writer_guid_common), so a write on it does not wait for acknowledgements.
bool KeepsLast(dds_entity_t writer);
// Per-thread pointer and sample-info arrays for Reader<T>::Fetch, with room for 'max' samples.
struct FetchScratch {
  std::vector<void*> samples;
  std::vector<dds_sample_info_t> infos;
};
FetchScratch& Scratch(std::size_t max);
}  // namespace internal

// Writes 'T' samples on one topic with the topic's QoS profile.
// Destruction (or shutdown of the participant) unregisters and disposes every instance it
// wrote (auto-dispose), so readers see InstanceState::kDisposed.
// In a process whose Cyclone XML batches writes (Internal/WriteBatch, CycloneXml's
// 'batch_writes': every writer of the process queues its writes until Flush), 'flush_each_write'
// makes Write and Dispose send at once (NodeContext::MakeWriter sets it there; its
// MakeQueuedWriter does not, for the writers whose samples a node sends together).
template <WireType T>
class Writer {
 public:
  Writer(const Participant& participant, const TopicDef<T>& topic, const QosOptions& options = {},
         bool flush_each_write = false)
      : name_(topic.name),
        flush_each_write_(flush_each_write),
        topic_(internal::CreateTopic(participant.handle(), WireTraits<T>::Descriptor(), topic.name,
                                     topic.profile, options)),
        writer_(Check(
            dds_create_writer(participant.handle(), topic_.handle(),
                              MakeQos(topic.profile, WriterOptions(topic.profile, options)).get(),
                              nullptr),
            "dds_create_writer(" + name_ + ")")) {}

  // Publishes 'value'. Throws DdsError (e.g. DDS_RETCODE_TIMEOUT when reliable readers
  // do not keep up).
  void Write(const T& value) {
    typename WireTraits<T>::CType c{};
    WireTraits<T>::ToC(value, c);
    CheckCall(dds_write(writer_.handle(), &c), "dds_write", name_);
    if (flush_each_write_) Flush();
  }
  // Sends the samples queued by batched writes (a process whose Cyclone XML batches writes,
  // see CycloneXml); without batching every Write has already sent its sample.
  void Flush() { dds_write_flush(writer_.handle()); }
  // Disposes the instance whose key fields are those of 'key'.
  void Dispose(const T& key) {
    typename WireTraits<T>::CType c{};
    WireTraits<T>::ToC(key, c);
    CheckCall(dds_dispose(writer_.handle(), &c), "dds_dispose", name_);
    if (flush_each_write_) Flush();
  }
  [[nodiscard]] MatchedStatus Matched() const {
    return internal::PublicationMatched(writer_.handle(), name_);
  }
  // Waits until every matched reliable reader has acknowledged everything written so far;
  // false at 'deadline' (a reader that is gone or far behind).
  bool WaitForAcks(Deadline deadline) const {
    const auto left = std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - Clock::now());
    return dds_wait_for_acks(writer_.handle(), std::max<std::int64_t>(0, left.count())) ==
           DDS_RETCODE_OK;
  }
  // Waits until at least 'count' readers are matched; false at 'deadline'.
  bool WaitForReaders(std::uint32_t count, Deadline deadline) const {
    return internal::PollUntil([&] { return Matched().current >= count; }, deadline,
                               std::chrono::milliseconds(5));
  }
  [[nodiscard]] dds_entity_t handle() const { return writer_.handle(); }
  [[nodiscard]] dds_instance_handle_t instance_handle() const {
    dds_instance_handle_t h = 0;
    CheckCall(dds_get_instance_handle(writer_.handle(), &h), "dds_get_instance_handle", name_);
    return h;
  }
  [[nodiscard]] const std::string& topic_name() const { return name_; }
  // A write never waits for readers' acknowledgements (internal::KeepsLast): what a write from
  // a listener needs.
  [[nodiscard]] bool NeverThrottles() const { return internal::KeepsLast(writer_.handle()); }

 private:
  std::string name_;
  bool flush_each_write_;
  internal::OwnedHandle topic_;
  internal::OwnedHandle writer_;
};

// Reads 'T' samples of one topic with the topic's QoS profile.
template <WireType T>
class Reader {
 public:
  // 'filter' (optional; it and its argument must outlive the reader): a Cyclone topic filter,
  // set on this reader's own topic entity before the reader exists (WriterLiveness::FilterFor).
  Reader(const Participant& participant, const TopicDef<T>& topic, const QosOptions& options = {},
         const dds_topic_filter* filter = nullptr)
      : name_(topic.name),
        participant_(participant.handle()),
        topic_(internal::WithFilter(
            internal::CreateTopic(participant.handle(), WireTraits<T>::Descriptor(), topic.name,
                                  topic.profile, options),
            filter, topic.name)),
        reader_(Check(dds_create_reader(participant.handle(), topic_.handle(),
                                        MakeQos(topic.profile, options).get(), nullptr),
                      "dds_create_reader(" + name_ + ")")),
        unread_(Check(dds_create_readcondition(reader_.handle(), DDS_NOT_READ_SAMPLE_STATE |
                                                                     DDS_ANY_VIEW_STATE |
                                                                     DDS_ANY_INSTANCE_STATE),
                      "dds_create_readcondition(" + name_ + ")")) {}

  // Removes and returns every available sample (valid data and instance-state changes).
  std::vector<Sample<T>> Take() {
    std::vector<Sample<T>> out;
    while (Fetch(true, kBatch, out) == kBatch) {
    }
    return out;
  }
  // Returns up to 'max' samples (read or not) without removing them; marks them read.
  std::vector<Sample<T>> Read(std::size_t max = 1024) {
    std::vector<Sample<T>> out;
    Fetch(false, max, out);
    return out;
  }
  // Waits until an unread sample is available; false at 'deadline'.
  bool WaitForData(Deadline deadline) const {
    return internal::WaitOn(participant_, unread_.handle(), deadline);
  }
  // Takes samples until one with valid data satisfies 'predicate' and returns it; samples
  // taken on the way that do not satisfy it are dropped. nullopt at 'deadline'.
  std::optional<T> WaitFor(const std::function<bool(const T&)>& predicate, Deadline deadline) {
    do {
      for (auto& s : Take()) {
        if (s.info.valid && predicate(s.data)) return std::move(s.data);
      }
    } while (WaitForData(deadline));
    for (auto& s : Take()) {
      if (s.info.valid && predicate(s.data)) return std::move(s.data);
    }
    return std::nullopt;
  }
  [[nodiscard]] MatchedStatus Matched() const {
    return internal::SubscriptionMatched(reader_.handle(), name_);
  }
  // Reading resets the *_change counters.
  [[nodiscard]] LivelinessStatus Liveliness() const {
    return internal::LivelinessChanged(reader_.handle(), name_);
  }
  bool WaitForWriters(std::uint32_t count, Deadline deadline) const {
    return internal::PollUntil([&] { return Matched().current >= count; }, deadline,
                               std::chrono::milliseconds(5));
  }
  [[nodiscard]] dds_entity_t handle() const { return reader_.handle(); }
  // Triggers while unread samples are available (attach it to a WaitSet).
  [[nodiscard]] dds_entity_t data_condition() const { return unread_.handle(); }
  [[nodiscard]] const std::string& topic_name() const { return name_; }

  // Calls 'callback' from Cyclone's on_data_available of this reader whenever samples arrive:
  // on Cyclone's receive thread for a remote writer (on the writing thread for one in this
  // process), never two calls at once. The callback takes what it wants; it must not wait (no
  // WaitForData, AwaitReaders, WaitForAcks, no write on a writer that may throttle: see
  // Writer::NeverThrottles), because the thread it runs on also delivers everything else this
  // domain receives. An exception escaping it is caught there: 'on_error' gets
  // "<topic>: <what>". Replaces an earlier callback. Throws DdsError.
  void OnDataAvailable(std::function<void()> callback,
                       std::function<void(const std::string&)> on_error) {
    ClearCallback();
    callback_ = std::make_unique<internal::DataCallback>(
        internal::DataCallback{name_, std::move(callback), std::move(on_error)});
    internal::SetDataCallback(reader_.handle(), callback_.get());
  }
  // Removes the callback; returns once a call in progress has returned.
  void ClearCallback() {
    if (!callback_) return;
    internal::SetDataCallback(reader_.handle(), nullptr);
    callback_.reset();
  }

 private:
  static constexpr std::size_t kBatch = 64;

  // Takes/reads loaned samples (Cyclone's own buffers, sized as received: nothing is truncated
  // and only the samples that are there are touched), copies them into values and returns the
  // loan whatever happens. The pointer and info arrays are per-thread scratch space, so a
  // fetch allocates nothing but the values it returns.
  std::size_t Fetch(bool take, std::size_t max, std::vector<Sample<T>>& out) {
    using CType = typename WireTraits<T>::CType;
    internal::FetchScratch& scratch = internal::Scratch(max);
    void** samples = scratch.samples.data();
    samples[0] = nullptr;  // ask for a loan
    const auto n = static_cast<std::size_t>(
        CheckCall(take ? dds_take(reader_.handle(), samples, scratch.infos.data(), max,
                                  static_cast<uint32_t>(max))
                       : dds_read(reader_.handle(), samples, scratch.infos.data(), max,
                                  static_cast<uint32_t>(max)),
                  take ? "dds_take" : "dds_read", name_));
    struct Loan {
      dds_entity_t reader;
      void** samples;
      std::size_t n;
      ~Loan() {
        if (n > 0) dds_return_loan(reader, samples, static_cast<int32_t>(n));
      }
    } loan{reader_.handle(), samples, n};
    out.reserve(out.size() + n);
    for (std::size_t i = 0; i < n; ++i) {
      out.push_back({WireTraits<T>::FromC(*static_cast<const CType*>(samples[i])),
                     internal::ConvertInfo(scratch.infos[i])});
    }
    return n;
  }

  std::string name_;
  dds_entity_t participant_;
  // Before reader_: it outlives the reader entity, whose deletion waits for a call in progress.
  std::unique_ptr<internal::DataCallback> callback_;
  internal::OwnedHandle topic_;
  internal::OwnedHandle reader_;
  internal::OwnedHandle unread_;
};

// Which writers of one reader's topic are alive: matched, and not reported not-alive by the
// reader's liveliness-changed status. A writer whose process was killed (SIGKILL) drops out
// when its liveliness lease ends (runtime.liveliness_lease_s: the status names it) or, at the
// latest, when its participant's lease ends and it is unmatched (runtime.network
// .lease_duration_s). Attach the reader's status to the node's WaitSet (AttachStatus) so a
// change wakes it, and call Update after every wake: it reads, and so resets, the reader's
// liveliness and matched statuses. Compare with SampleInfo::publication.
//
// The liveliness-changed status names only the last writer that changed: three writers of a
// process killed at once (a host of three learners) lost their leases together, one Update
// saw one of them, and the other two stayed "alive" until their participant's lease unmatched
// them, after the coordinator had waited out its collection (PartialSums.AHostKilled..., under
// load). So the first Update also sets an on_liveliness_changed listener on the reader, which
// Cyclone calls once per change; Update applies every change it recorded, in order. The
// listener does not reset the status, so the WaitSet still wakes on it.
class LiveWriters {
 public:
  LiveWriters() = default;
  ~LiveWriters();  // takes the listener off the reader
  LiveWriters(const LiveWriters&) = delete;
  LiveWriters& operator=(const LiveWriters&) = delete;

  // True when the set of matched writers changed (it is read again only then: the
  // subscription-matched counts tell, so a call per sample costs two status reads).
  template <typename R>
  bool Update(const R& reader) {
    return Update(reader.handle(), reader.topic_name());
  }
  [[nodiscard]] bool Alive(dds_instance_handle_t publication) const {
    return matched_.count(publication) != 0 && not_alive_.count(publication) == 0;
  }
  // How many writers are alive, and which.
  [[nodiscard]] std::size_t alive_count() const { return matched_.size() - not_alive_.size(); }
  [[nodiscard]] std::set<dds_instance_handle_t> alive() const;
  // Every writer matched at some Update whose user data (QosOptions::user_data) is 'label',
  // alive or not.
  [[nodiscard]] std::vector<dds_instance_handle_t> Labelled(std::string_view label) const;
  // Every writer matched at some Update that has a label, to its label.
  [[nodiscard]] const std::map<dds_instance_handle_t, std::string>& labels() const {
    return labels_;
  }

 private:
  bool Update(dds_entity_t reader, std::string_view topic);
  // What the listener records: each change, in order (alive or not), on Cyclone's threads.
  struct Changes {
    std::mutex mutex;
    std::uint32_t alive = 0;  // the status's alive_count at the last change
    std::vector<std::pair<dds_instance_handle_t, bool>> changes;
  };
  static void OnLiveliness(dds_entity_t reader, dds_liveliness_changed_status_t status, void* arg);
  dds_entity_t listening_ = 0;  // the reader whose listener records into changes_
  std::unique_ptr<Changes> changes_ = std::make_unique<Changes>();
  std::optional<std::pair<std::uint32_t, std::uint32_t>> counts_;  // matched total, current
  std::set<dds_instance_handle_t> matched_;
  std::set<dds_instance_handle_t> not_alive_;
  std::map<dds_instance_handle_t, std::string> labels_;  // of every writer matched, with one
};

// A condition a thread can trigger to wake a WaitSet (e.g. on shutdown).
class GuardCondition : public Entity {
 public:
  explicit GuardCondition(const Participant& participant);
  void Trigger();
  void Reset();
  [[nodiscard]] bool triggered() const;
};

// Waits on several readers (unread data), reader statuses and guard conditions at once.
class WaitSet : public Entity {
 public:
  explicit WaitSet(const Participant& participant);
  template <typename R>
  void AttachData(const R& reader) {
    Attach(reader.data_condition());
  }
  // Wakes on liveliness and subscription-matched changes of 'reader'.
  template <typename R>
  void AttachStatus(const R& reader) {
    AttachStatusOf(reader.handle());
  }
  void Attach(const GuardCondition& guard) { Attach(guard.handle()); }
  // Blocks until something attached triggers (true) or 'deadline' (false).
  bool Wait(Deadline deadline);

 private:
  void Attach(dds_entity_t condition);
  void AttachStatusOf(dds_entity_t reader);
};

}  // namespace brids::dds
