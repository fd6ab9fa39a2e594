#pragma once

// A rogue participant for the safety tests, written against Cyclone's C API and the IDL types
// only (no project code): it discovers the platform's writers, copies their QoS from the
// discovery data (DCPSPublication), and then, every millisecond, answers the newest state with
// violent leg forces, sends a command for a far-future state, a spoofed PlatformState and a
// spoofed Reference, and (optionally) RESET and ENGAGE requests every 100 ms.

#include <dds/dds.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <map>
#include <stdexcept>
#include <string>
#include <thread>

#include "stewart.h"

namespace stewart::testing {

class Rogue {
 public:
  Rogue(uint32_t domain, uint32_t platform_id, bool mode_requests)
      : platform_id_(platform_id), mode_requests_(mode_requests) {
    participant_ = dds_create_participant(domain, nullptr, nullptr);
    if (participant_ < 0) throw std::runtime_error("rogue: no participant");
    command_topic_ = Topic(&stewart_msg_ActuatorCommand_desc, "stewart_actuator_cmd");
    state_topic_ = Topic(&stewart_msg_PlatformState_desc, "stewart_platform_state");
    reference_topic_ = Topic(&stewart_msg_Reference_desc, "stewart_reference");
    request_topic_ = Topic(&stewart_msg_ModeRequest_desc, "stewart_mode_request");
  }
  ~Rogue() {
    Stop();
    for (auto& [t, q] : qos_) dds_delete_qos(q);
    dds_delete(participant_);
  }

  // Copies the QoS of the writers it discovers on the four topics (waits up to 10 s); its own
  // writers are created by Start().
  bool CopyQosFromDiscovery() {
    const dds_entity_t pubs =
        dds_create_reader(participant_, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr);
    std::map<std::string, dds_qos_t*> qos;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    // The loop topics' writers exist; a mode request writer only where a host runs.
    auto loop_found = [&] {
      return qos.count("stewart_actuator_cmd") && qos.count("stewart_platform_state") &&
             qos.count("stewart_reference");
    };
    while (!loop_found() && std::chrono::steady_clock::now() < until) {
      void* samples[16] = {};
      dds_sample_info_t infos[16];
      const int n = dds_take(pubs, samples, infos, 16, 16);
      for (int i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        const auto* ep = static_cast<const dds_builtintopic_endpoint_t*>(samples[i]);
        const std::string topic = ep->topic_name;
        if (!qos.count(topic) &&
            (topic == "stewart_actuator_cmd" || topic == "stewart_platform_state" ||
             topic == "stewart_reference" || topic == "stewart_mode_request")) {
          qos[topic] = dds_create_qos();
          dds_copy_qos(qos[topic], ep->qos);
        }
      }
      if (n > 0) dds_return_loan(pubs, samples, n);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    dds_delete(pubs);
    if (!qos.count("stewart_mode_request")) {  // as a host would: reliable, keep last 16
      qos["stewart_mode_request"] = dds_create_qos();
      dds_qset_reliability(qos["stewart_mode_request"], DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
      dds_qset_history(qos["stewart_mode_request"], DDS_HISTORY_KEEP_LAST, 16);
    }
    qos_ = qos;
    return loop_found();
  }

  // Creates the writers with the copied QoS and starts publishing once the platform's loop is
  // closed (100 states whose force the bound controller commanded): a rogue that joins a running
  // platform. One that is on the domain first can be bound by a fresh controller or cueing
  // instead (common/util/writer_binding.h): the plant then never engages, which is safe but not
  // what these tests are about.
  bool Start() {
    if (qos_.size() < 4) return false;
    wait_for_closed_loop_ = true;
    // The platform's partition, as discovery shows it on the controller's command writer: the
    // rogue's publisher and subscriber join it.
    dds_qos_t* part = dds_create_qos();
    uint32_t n_partitions = 0;
    char** partitions = nullptr;
    if (dds_qget_partition(qos_["stewart_actuator_cmd"], &n_partitions, &partitions) &&
        n_partitions > 0) {
      dds_qset_partition(part, n_partitions, const_cast<const char**>(partitions));
      for (uint32_t i = 0; i < n_partitions; ++i) dds_free(partitions[i]);
      dds_free(partitions);
    }
    return StartIn(part);
  }

  // Without discovery (a secured domain shows it nothing): reliable writers in `partition`,
  // as the IDL and the docs describe them.
  bool StartBlind(const std::string& partition) {
    for (const char* t : {"stewart_actuator_cmd", "stewart_platform_state", "stewart_reference",
                          "stewart_mode_request"}) {
      if (qos_.count(t)) dds_delete_qos(qos_[t]);
      qos_[t] = dds_create_qos();
      dds_qset_reliability(qos_[t], DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
      dds_qset_history(qos_[t], DDS_HISTORY_KEEP_LAST, 16);
    }
    dds_qos_t* part = dds_create_qos();
    const char* name = partition.c_str();
    dds_qset_partition(part, 1, &name);
    return StartIn(part);
  }

  // Readers its command writer matched (0 on a domain that refused it).
  uint32_t MatchedReaders() const {
    dds_publication_matched_status_t st{};
    if (command_writer_ <= 0 || dds_get_publication_matched_status(command_writer_, &st) < 0) {
      return 0;
    }
    return st.current_count;
  }

 private:
  // Starts with a publisher and subscriber of `part` (a partition QoS, deleted here).
  bool StartIn(dds_qos_t* part) {
    auto& qos = qos_;
    const dds_entity_t pub = dds_create_publisher(participant_, part, nullptr);
    const dds_entity_t sub = dds_create_subscriber(participant_, part, nullptr);
    dds_delete_qos(part);
    if (pub < 0 || sub < 0) return false;
    for (auto& [t, q] : qos) {  // the writers' own policies: the partition is the publisher's
      dds_qos_t* own = WriterPolicies(q);
      dds_delete_qos(q);
      q = own;
    }
    command_writer_ = dds_create_writer(pub, command_topic_, qos["stewart_actuator_cmd"], nullptr);
    state_writer_ = dds_create_writer(pub, state_topic_, qos["stewart_platform_state"], nullptr);
    reference_writer_ = dds_create_writer(pub, reference_topic_, qos["stewart_reference"], nullptr);
    request_writer_ = dds_create_writer(pub, request_topic_, qos["stewart_mode_request"], nullptr);
    for (auto& [t, q] : qos) dds_delete_qos(q);
    dds_qos_t* rq = dds_create_qos();
    dds_qset_reliability(rq, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
    dds_qset_history(rq, DDS_HISTORY_KEEP_LAST, 1);
    state_reader_ = dds_create_reader(sub, state_topic_, rq, nullptr);
    dds_delete_qos(rq);
    qos.clear();
    if (!(command_writer_ > 0 && state_writer_ > 0 && reference_writer_ > 0 &&
          request_writer_ > 0 && state_reader_ > 0)) {
      return false;
    }
    thread_ = std::thread([this] { Loop(); });
    return true;
  }

 public:
  void Stop() {
    running_ = false;
    if (thread_.joinable()) thread_.join();
  }
  // The GUID of its ActuatorCommand writer, as 32 hex digits ("" before Start()).
  std::string CommandWriterGuid() const {
    dds_guid_t g;
    if (command_writer_ <= 0 || dds_get_guid(command_writer_, &g) != DDS_RETCODE_OK) return "";
    static const char* kHex = "0123456789abcdef";
    std::string s;
    for (uint8_t b : g.v) {
      s += kHex[b >> 4];
      s += kHex[b & 15];
    }
    return s;
  }
  long long commands() const { return commands_; }
  long long states() const { return states_; }
  long long states_received() const { return received_; }  // the platform's, read
  long long references() const { return references_; }
  long long requests() const { return requests_; }

 private:
  // The policies of a discovered writer that a writer sets itself (the partition is its
  // publisher's, set in Start()).
  static dds_qos_t* WriterPolicies(const dds_qos_t* from) {
    dds_qos_t* q = dds_create_qos();
    dds_reliability_kind_t rel;
    dds_duration_t blocking;
    if (dds_qget_reliability(from, &rel, &blocking)) dds_qset_reliability(q, rel, blocking);
    dds_durability_kind_t dur;
    if (dds_qget_durability(from, &dur)) dds_qset_durability(q, dur);
    dds_history_kind_t hist;
    int32_t depth;
    if (dds_qget_history(from, &hist, &depth)) dds_qset_history(q, hist, depth);
    dds_ownership_kind_t own;
    if (dds_qget_ownership(from, &own)) dds_qset_ownership(q, own);
    int32_t strength;
    if (dds_qget_ownership_strength(from, &strength)) dds_qset_ownership_strength(q, strength);
    dds_liveliness_kind_t live;
    dds_duration_t lease;
    if (dds_qget_liveliness(from, &live, &lease)) dds_qset_liveliness(q, live, lease);
    dds_duration_t deadline;
    if (dds_qget_deadline(from, &deadline)) dds_qset_deadline(q, deadline);
    return q;
  }

  dds_entity_t Topic(const dds_topic_descriptor_t* desc, const char* name) {
    const dds_entity_t t = dds_create_topic(participant_, desc, name, nullptr, nullptr);
    if (t < 0) throw std::runtime_error(std::string("rogue: topic ") + name);
    return t;
  }

  void Loop() {
    uint64_t newest = 0;
    uint64_t seq = 0;
    int tick = 0;
    for (int closed = 0; wait_for_closed_loop_ && running_ && closed < 100;) {
      stewart_msg_PlatformState s{};
      void* ptr = &s;
      dds_sample_info_t info;
      while (dds_take(state_reader_, &ptr, &info, 1, 1) > 0) {
        if (info.valid_data && s.platform_id == platform_id_ &&
            s.force_source == stewart_msg_FORCE_CONTROLLER) {
          ++closed;
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    while (running_) {
      stewart_msg_PlatformState s{};
      void* ptr = &s;
      dds_sample_info_t info;
      while (dds_take(state_reader_, &ptr, &info, 1, 1) > 0) {
        if (info.valid_data && s.platform_id == platform_id_ && s.seq < (uint64_t{1} << 62)) {
          newest = s.seq;
          ++received_;
        }
      }
      // The right answer to the newest state, with forces that would throw the platform.
      stewart_msg_ActuatorCommand cmd{};
      cmd.platform_id = platform_id_;
      cmd.seq = seq;
      cmd.state_seq = newest;
      for (int i = 0; i < 6; ++i) cmd.leg_force[i] = (i % 2 == 0 ? 4000.0 : -4000.0);
      if (dds_write(command_writer_, &cmd) == DDS_RETCODE_OK) ++commands_;
      // A far-future state.
      cmd.state_seq = uint64_t{1} << 63;
      if (dds_write(command_writer_, &cmd) == DDS_RETCODE_OK) ++commands_;
      // A spoofed state: far seq, parking, somewhere else.
      stewart_msg_PlatformState fake{};
      fake.platform_id = platform_id_;
      fake.seq = (uint64_t{1} << 63) + seq;
      fake.platform_time = 1e6;
      fake.pose[2] = 0.3;
      fake.mode = stewart_msg_MODE_PARKING;
      if (dds_write(state_writer_, &fake) == DDS_RETCODE_OK) ++states_;
      // A spoofed reference for the next step, 0.3 m away.
      stewart_msg_Reference ref{};
      ref.platform_id = platform_id_;
      ref.seq = seq;
      ref.state_seq = newest + 1;
      ref.platform_time = static_cast<double>(newest + 1) * 0.001;
      ref.pose[0] = 0.3;
      ref.pose[2] = 0.5;
      ref.demand_seq = -1;
      if (dds_write(reference_writer_, &ref) == DDS_RETCODE_OK) ++references_;
      if (mode_requests_ && tick % 100 == 0) {
        stewart_msg_ModeRequest r{};
        r.platform_id = platform_id_;
        r.seq = seq;
        r.request = stewart_msg_REQUEST_RESET;
        if (dds_write(request_writer_, &r) == DDS_RETCODE_OK) ++requests_;
        r.request = stewart_msg_REQUEST_ENGAGE;
        if (dds_write(request_writer_, &r) == DDS_RETCODE_OK) ++requests_;
      }
      ++seq;
      ++tick;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }

  uint32_t platform_id_;
  bool mode_requests_;
  bool wait_for_closed_loop_ = false;  // Start(): a running platform; StartBlind(): at once
  dds_entity_t participant_ = 0;
  dds_entity_t command_topic_ = 0, state_topic_ = 0, reference_topic_ = 0, request_topic_ = 0;
  dds_entity_t command_writer_ = 0, state_writer_ = 0, reference_writer_ = 0, request_writer_ = 0;
  dds_entity_t state_reader_ = 0;
  std::map<std::string, dds_qos_t*> qos_;
  std::atomic<bool> running_{true};
  std::thread thread_;
  std::atomic<long long> commands_{0}, states_{0}, references_{0}, requests_{0}, received_{0};
};

}  // namespace stewart::testing
