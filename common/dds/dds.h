#pragma once

// Small RAII C++ types over the Cyclone DDS C API (0.10). Every dds_entity_t has one owner;
// deleting a participant deletes its children, so children are declared after (and destroyed
// before) the participant that created them. Every failing call throws DdsError carrying
// dds_strretcode, except on hot paths (Write, Take), which return a status instead.

#include <dds/dds.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace stewart::dds {

class DdsError : public std::runtime_error {
 public:
  DdsError(const std::string& what, dds_return_t rc)
      : std::runtime_error(what + ": " + dds_strretcode(rc)), rc_(rc) {}
  dds_return_t code() const { return rc_; }

 private:
  dds_return_t rc_;
};

// Returns rc when it is not an error; throws DdsError naming `what` otherwise.
dds_return_t Check(dds_return_t rc, const char* what);

// Owns one dds_entity_t.
class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t handle) : handle_(handle) {}
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  Entity(Entity&& other) noexcept : handle_(std::exchange(other.handle_, 0)) {}
  Entity& operator=(Entity&& other) noexcept {
    if (this != &other) {
      Reset();
      handle_ = std::exchange(other.handle_, 0);
    }
    return *this;
  }
  ~Entity() { Reset(); }
  dds_entity_t get() const { return handle_; }
  explicit operator bool() const { return handle_ > 0; }

 private:
  void Reset() {
    if (handle_ > 0) dds_delete(handle_);
    handle_ = 0;
  }
  dds_entity_t handle_ = 0;
};

// A QoS builder that owns its dds_qos_t.
class Qos {
 public:
  Qos() : qos_(dds_create_qos()) {}
  Qos(const Qos& other) : qos_(dds_create_qos()) { dds_copy_qos(qos_, other.qos_); }
  Qos& operator=(const Qos&) = delete;
  ~Qos() { dds_delete_qos(qos_); }

  Qos& Reliable(std::chrono::nanoseconds max_blocking = std::chrono::milliseconds(100)) {
    dds_qset_reliability(qos_, DDS_RELIABILITY_RELIABLE, max_blocking.count());
    return *this;
  }
  Qos& BestEffort() {
    dds_qset_reliability(qos_, DDS_RELIABILITY_BEST_EFFORT, 0);
    return *this;
  }
  Qos& KeepLast(int32_t depth) {
    dds_qset_history(qos_, DDS_HISTORY_KEEP_LAST, depth);
    return *this;
  }
  Qos& KeepAll() {
    dds_qset_history(qos_, DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
    return *this;
  }
  Qos& Volatile() {
    dds_qset_durability(qos_, DDS_DURABILITY_VOLATILE);
    return *this;
  }
  Qos& TransientLocal() {
    dds_qset_durability(qos_, DDS_DURABILITY_TRANSIENT_LOCAL);
    return *this;
  }
  // Transient-local, the writer keeping its last `depth` samples per instance for readers that
  // join later (Cyclone keeps what the durability service history says, not the history QoS).
  Qos& TransientLocal(int32_t depth) {
    dds_qset_durability(qos_, DDS_DURABILITY_TRANSIENT_LOCAL);
    dds_qset_durability_service(qos_, 0, DDS_HISTORY_KEEP_LAST, depth, DDS_LENGTH_UNLIMITED,
                                DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
    return *this;
  }
  Qos& Deadline(std::chrono::nanoseconds period) {
    dds_qset_deadline(qos_, period.count());
    return *this;
  }
  Qos& AutomaticLiveliness(std::chrono::nanoseconds lease) {
    dds_qset_liveliness(qos_, DDS_LIVELINESS_AUTOMATIC, lease.count());
    return *this;
  }
  // Hot standby: the strongest live writer of an instance owns it (readers see only its
  // samples); a writer silent for `lease` (it asserts liveliness by writing) loses it.
  Qos& ExclusiveOwnership(int32_t strength) {
    dds_qset_ownership(qos_, DDS_OWNERSHIP_EXCLUSIVE);
    dds_qset_ownership_strength(qos_, strength);
    return *this;
  }
  Qos& ManualByTopicLiveliness(std::chrono::nanoseconds lease) {
    dds_qset_liveliness(qos_, DDS_LIVELINESS_MANUAL_BY_TOPIC, lease.count());
    return *this;
  }
  const dds_qos_t* get() const { return qos_; }
  dds_qos_t* mutable_get() { return qos_; }

 private:
  dds_qos_t* qos_;
};

// The GUID of the writer `writer` matched by `reader`, as 32 hex digits; "?" when unknown.
std::string GuidOfMatchedWriter(dds_entity_t reader, dds_instance_handle_t writer);
// The same GUID as two big-endian 64-bit halves (SafetyEvent.writer_guid); zeros when unknown.
void GuidHalvesOfMatchedWriter(dds_entity_t reader, dds_instance_handle_t writer,
                               uint64_t halves[2]);

// A GUID as 32 lower-case hex digits (the form the reports and SafetyEvent readers print).
std::string GuidHex(const dds_guid_t& guid);
// A GUID as two big-endian 64-bit halves (SafetyEvent.writer_guid, PlatformState.controller_guid).
void GuidHalves(const dds_guid_t& guid, uint64_t halves[2]);
// The GUIDs of writer `writer` matched by `reader` and of its participant; false when it is not
// (or no longer) matched.
bool MatchedWriterGuids(dds_entity_t reader, dds_instance_handle_t writer, dds_guid_t* writer_guid,
                        dds_guid_t* participant_guid);

// Who wrote: a writer's GUID, its participant's GUID, its topic and type (as discovery tells).
struct WriterIdentity {
  std::string writer_guid, participant_guid, topic, type_name;
  std::string participant_user_data;  // its participant's USER_DATA (PublicationWatch only)
  bool keeps_history = false;         // it offers TRANSIENT_LOCAL (or stronger) durability
};
// The identity of writer `writer` matched by `reader`; false when it is not (or no longer)
// matched.
bool MatchedWriterIdentity(dds_entity_t reader, dds_instance_handle_t writer, WriterIdentity* out);

// Every writer on the domain, as discovery (the DCPSPublication built-in topic) reports it:
// Poll() calls visit(identity) once for each writer not seen before whose topic name starts
// with `prefix`. Polled, no listener: the recorder calls it on its own cadence.
class PublicationWatch {
 public:
  PublicationWatch(dds_entity_t participant, std::string prefix);
  ~PublicationWatch();
  PublicationWatch(const PublicationWatch&) = delete;
  PublicationWatch& operator=(const PublicationWatch&) = delete;
  // Visits each writer first seen since the last call, with its participant's USER_DATA (a
  // writer whose participant discovery has not reported yet waits for a later call, at most
  // 50 calls). Returns the number visited.
  int Poll(const std::function<void(const WriterIdentity&)>& visit);

 private:
  dds_entity_t reader_ = 0;
  dds_entity_t participants_ = 0;  // DCPSParticipant: USER_DATA by participant GUID
  std::string prefix_;
  std::vector<std::string> seen_;  // writer GUIDs, sorted
  std::map<std::string, std::string> user_data_;
  std::vector<std::pair<WriterIdentity, int>> pending_;  // waiting for their participant
};

// DDS Security with Cyclone's builtin plugins (authentication, access control, cryptography):
// the files of one identity, as paths. All of them or none (security off).
struct SecurityFiles {
  std::string identity_ca;           // PEM: the CA that signs every identity of the site
  std::string identity_certificate;  // PEM: this participant's certificate
  std::string private_key;           // PEM: its key (unencrypted)
  std::string permissions_ca;        // PEM: the CA that signs governance and permissions
  std::string governance;            // S/MIME signed governance document
  std::string permissions;           // S/MIME signed permissions of this identity
  std::string plugin_dir;            // where libdds_security_{auth,ac,crypto}.so are
};

struct ParticipantOptions {
  // The partitions of every writer and reader made on the participant (the platform's, or a
  // wildcard for recorders and viewers); empty: the default partition.
  std::vector<std::string> partitions;
  std::optional<SecurityFiles> security;  // none: no DDS Security
  std::string user_data;                  // USER_DATA QoS (the service and its identity)
};

// The default directory of Cyclone's security plugins on Debian 12 (libddsc0debian).
const char* DefaultSecurityPluginDir();

class Participant {
 public:
  // Joins `domain`; the Cyclone configuration comes from CYCLONEDDS_URI as usual. Writers and
  // readers made with this participant use its publisher and subscriber (options.partitions).
  explicit Participant(uint32_t domain, const ParticipantOptions& options = {});
  dds_entity_t get() const { return entity_.get(); }
  // The parents of writers and readers: the participant itself without partitions.
  dds_entity_t publisher() const { return publisher_ ? publisher_.get() : entity_.get(); }
  dds_entity_t subscriber() const { return subscriber_ ? subscriber_.get() : entity_.get(); }
  // For error messages: "" without security, else " (identity CERT, permissions FILE)", so
  // that a refusal by the permissions names what refused it.
  const std::string& context() const { return context_; }

 private:
  Entity entity_;
  Entity publisher_;
  Entity subscriber_;
  std::string context_;
};

// A topic, created on its participant when first used (by the first writer or reader made on
// it): with DDS Security a participant may create only the topics its permissions name, so the
// service's table of every topic (Topics) must not create the ones it never uses. Not
// thread-safe: writers and readers are made while a service starts, on one thread.
class Topic {
 public:
  Topic(const Participant& participant, const dds_topic_descriptor_t* descriptor,
        const std::string& name);
  // The topic's entity; creates it on first use (throws DdsError, e.g. "not allowed by
  // security" for a topic outside the permissions).
  dds_entity_t get() const;
  const std::string& name() const { return name_; }

 private:
  dds_entity_t participant_;
  const dds_topic_descriptor_t* descriptor_;
  mutable Entity entity_;
  std::string name_;
  std::string context_;  // the participant's
};

// A typed writer of an idlc-generated struct.
template <typename T>
class Writer {
 public:
  Writer(const Participant& participant, const Topic& topic, const Qos& qos)
      : entity_(Check(dds_create_writer(participant.publisher(), topic.get(), qos.get(), nullptr),
                      ("create writer for " + topic.name() + participant.context()).c_str())) {}
  // DDS_RETCODE_OK or the error (e.g. DDS_RETCODE_TIMEOUT when reliable history is full).
  [[nodiscard]] dds_return_t Write(const T& sample) { return dds_write(entity_.get(), &sample); }
  // Waits up to `timeout` until every matched reliable reader has acknowledged what was
  // written: DDS_RETCODE_OK, or DDS_RETCODE_TIMEOUT.
  dds_return_t WaitForAcks(std::chrono::nanoseconds timeout) const {
    return dds_wait_for_acks(entity_.get(), static_cast<dds_duration_t>(timeout.count()));
  }
  // Readers currently matched.
  uint32_t MatchedReaders() const {
    dds_publication_matched_status_t st{};
    Check(dds_get_publication_matched_status(entity_.get(), &st), "publication matched status");
    return st.current_count;
  }
  dds_entity_t get() const { return entity_.get(); }

 private:
  Entity entity_;
};

// Owns a dds_listener_t whose data-available callback runs a std::function.
class DataListener {
 public:
  explicit DataListener(std::function<void()> on_data);
  ~DataListener();
  DataListener(const DataListener&) = delete;
  DataListener& operator=(const DataListener&) = delete;
  const dds_listener_t* get() const { return listener_; }

 private:
  static void OnDataAvailable(dds_entity_t reader, void* arg);
  std::function<void()> on_data_;
  dds_listener_t* listener_;
};

// A typed reader with a read condition for waitsets, or a data-available listener. With a
// listener, on_data runs on Cyclone's receive thread as soon as a sample arrives (no wake-up
// of another thread, the lowest latency); it is installed at creation, since in 0.10.2 a
// listener set afterwards can miss events already pending.
template <typename T>
class Reader {
 public:
  Reader(const Participant& participant, const Topic& topic, const Qos& qos,
         std::function<void()> on_data = {})
      : listener_(on_data ? std::make_unique<DataListener>(std::move(on_data)) : nullptr),
        entity_(Check(dds_create_reader(participant.subscriber(), topic.get(), qos.get(),
                                        listener_ ? listener_->get() : nullptr),
                      ("create reader for " + topic.name() + participant.context()).c_str())),
        condition_(Check(dds_create_readcondition(entity_.get(), DDS_ANY_STATE),
                         "create read condition")) {}

  // For types without sequences. Takes up to max samples and copies the valid ones into *out
  // and *infos (cleared first; no allocation once they have grown to max). Returns the count
  // or a negative DDS return code. Samples without data (disposals) are skipped. Cyclone writes
  // into buffers sized once: resizing them per call would value-initialise max samples each time
  // (for the recorder's 256 that was most of its CPU).
  int Take(std::vector<T>* out, std::vector<dds_sample_info_t>* infos, size_t max) {
    out->clear();
    infos->clear();
    const dds_return_t n = TakeRaw(max);
    if (n < 0) return n;
    for (size_t i = 0; i < static_cast<size_t>(n); ++i) {
      if (!taken_infos_[i].valid_data) continue;
      out->push_back(taken_[i]);
      infos->push_back(taken_infos_[i]);
    }
    return static_cast<int>(out->size());
  }

  // Takes everything available and keeps the newest valid sample in *latest. Returns the
  // number of valid samples taken (0: *latest untouched).
  int TakeLatest(T* latest, dds_sample_info_t* info = nullptr) {
    return TakeEach([&](const T& sample, const dds_sample_info_t& i) {
      *latest = sample;
      if (info != nullptr) *info = i;
    });
  }

  // Takes every sample available, batch by batch, and calls visit(sample, info) for each valid
  // one in arrival order (no allocation once the buffers have grown). Returns the number.
  template <typename Visit>
  int TakeEach(Visit&& visit) {
    constexpr size_t kBatch = 16;
    int total = 0;
    for (;;) {
      const dds_return_t n = TakeRaw(kBatch);
      if (n <= 0) break;
      for (size_t i = 0; i < static_cast<size_t>(n); ++i) {
        if (!taken_infos_[i].valid_data) continue;
        visit(static_cast<const T&>(taken_[i]),
              static_cast<const dds_sample_info_t&>(taken_infos_[i]));
        ++total;
      }
      if (static_cast<size_t>(n) < kBatch) break;
    }
    return total;
  }

  // The instance handles of the writers matched now (at most max).
  std::vector<dds_instance_handle_t> MatchedWriterHandles(size_t max = 16) const {
    std::vector<dds_instance_handle_t> h(max);
    const dds_return_t n = dds_get_matched_publications(entity_.get(), h.data(), max);
    h.resize(n > 0 ? std::min(static_cast<size_t>(n), max) : 0);
    return h;
  }
  // Whether the writer with this instance handle is still matched (no allocation).
  bool IsMatchedWriter(dds_instance_handle_t writer) const {
    dds_instance_handle_t h[32];
    const dds_return_t n = dds_get_matched_publications(entity_.get(), h, 32);
    for (dds_return_t i = 0; i < std::min<dds_return_t>(n, 32); ++i) {
      if (h[i] == writer) return true;
    }
    return false;
  }
  // The 16-byte GUID of a matched writer as 32 hex digits ("?" once it is gone).
  std::string WriterGuid(dds_instance_handle_t writer) const {
    return GuidOfMatchedWriter(entity_.get(), writer);
  }

  // Takes up to max samples on loan from Cyclone and calls visit(sample, info) for each valid
  // one: for types with sequences (the telemetry batches), whose memory Cyclone owns until
  // the loan is returned. Returns the number taken or a negative DDS return code.
  template <typename Visit>
  int TakeLoaned(size_t max, Visit&& visit) {
    loan_ptrs_.assign(max, nullptr);
    loan_infos_.resize(max);
    const dds_return_t n = dds_take(entity_.get(), loan_ptrs_.data(), loan_infos_.data(), max,
                                    static_cast<uint32_t>(max));
    if (n <= 0) return n;
    struct ReturnLoan {
      Reader* r;
      int32_t n;
      ~ReturnLoan() { dds_return_loan(r->entity_.get(), r->loan_ptrs_.data(), n); }
    } guard{this, n};
    for (size_t i = 0; i < static_cast<size_t>(n); ++i) {
      if (loan_infos_[i].valid_data) visit(*static_cast<const T*>(loan_ptrs_[i]), loan_infos_[i]);
    }
    return n;
  }

  uint32_t MissedDeadlines() const {
    dds_requested_deadline_missed_status_t st{};
    Check(dds_get_requested_deadline_missed_status(entity_.get(), &st), "deadline status");
    return st.total_count;
  }
  uint32_t MatchedWriters() const {
    dds_subscription_matched_status_t st{};
    Check(dds_get_subscription_matched_status(entity_.get(), &st), "subscription status");
    return st.current_count;
  }
  dds_entity_t get() const { return entity_.get(); }
  dds_entity_t condition() const { return condition_.get(); }

 private:
  std::unique_ptr<DataListener> listener_;  // outlives entity_ (declared first)
  Entity entity_;
  Entity condition_;
  // dds_take into taken_[0, max) (grown, never shrunk: the pointers stay valid).
  dds_return_t TakeRaw(size_t max) {
    if (taken_.size() < max) {
      taken_.resize(max);
      taken_infos_.resize(max);
      ptrs_.resize(max);
      for (size_t i = 0; i < max; ++i) ptrs_[i] = &taken_[i];
    }
    return dds_take(entity_.get(), ptrs_.data(), taken_infos_.data(), max,
                    static_cast<uint32_t>(max));
  }

  std::vector<T> taken_;
  std::vector<dds_sample_info_t> taken_infos_;
  std::vector<void*> ptrs_;
  std::vector<void*> loan_ptrs_;
  std::vector<dds_sample_info_t> loan_infos_;
};

// A guard condition: another thread triggers it to wake a waitset (e.g. on SIGTERM).
class GuardCondition {
 public:
  explicit GuardCondition(const Participant& participant);
  void Trigger() { dds_set_guardcondition(entity_.get(), true); }
  dds_entity_t get() const { return entity_.get(); }

 private:
  Entity entity_;
};

// Waits on conditions; each attached entity reports its own token when triggered.
class WaitSet {
 public:
  explicit WaitSet(const Participant& participant);
  void Attach(dds_entity_t condition, intptr_t token);
  // Waits up to `timeout`; returns the tokens of the triggered conditions (empty on timeout).
  const std::vector<intptr_t>& Wait(std::chrono::nanoseconds timeout);

 private:
  Entity entity_;
  std::vector<dds_attach_t> triggered_;
  std::vector<intptr_t> tokens_;
};

}  // namespace stewart::dds
