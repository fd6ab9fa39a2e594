#include "common/dds/dds.h"

#include <ctime>

namespace stewart::dds {

dds_return_t Check(dds_return_t rc, const char* what) {
  if (rc < 0) throw DdsError(what, rc);
  return rc;
}

const char* DefaultSecurityPluginDir() { return STEWART_DDS_SECURITY_PLUGIN_DIR; }

namespace {

// The participant's QoS: USER_DATA and the DDS Security properties (Cyclone reads the plugins
// and the identity from these; "file:" URIs).
Qos ParticipantQos(const ParticipantOptions& o) {
  Qos qos;
  if (!o.user_data.empty()) {
    dds_qset_userdata(qos.mutable_get(), o.user_data.data(), o.user_data.size());
  }
  if (o.security) {
    const SecurityFiles& f = *o.security;
    dds_qos_t* q = qos.mutable_get();
    const std::string dir = f.plugin_dir.empty() ? DefaultSecurityPluginDir() : f.plugin_dir;
    const auto file = [](const std::string& path) { return "file:" + path; };
    dds_qset_prop(q, "dds.sec.auth.library.path", (dir + "/libdds_security_auth.so").c_str());
    dds_qset_prop(q, "dds.sec.auth.library.init", "init_authentication");
    dds_qset_prop(q, "dds.sec.auth.library.finalize", "finalize_authentication");
    dds_qset_prop(q, "dds.sec.crypto.library.path", (dir + "/libdds_security_crypto.so").c_str());
    dds_qset_prop(q, "dds.sec.crypto.library.init", "init_crypto");
    dds_qset_prop(q, "dds.sec.crypto.library.finalize", "finalize_crypto");
    dds_qset_prop(q, "dds.sec.access.library.path", (dir + "/libdds_security_ac.so").c_str());
    dds_qset_prop(q, "dds.sec.access.library.init", "init_access_control");
    dds_qset_prop(q, "dds.sec.access.library.finalize", "finalize_access_control");
    dds_qset_prop(q, "dds.sec.auth.identity_ca", file(f.identity_ca).c_str());
    dds_qset_prop(q, "dds.sec.auth.identity_certificate", file(f.identity_certificate).c_str());
    dds_qset_prop(q, "dds.sec.auth.private_key", file(f.private_key).c_str());
    dds_qset_prop(q, "dds.sec.access.permissions_ca", file(f.permissions_ca).c_str());
    dds_qset_prop(q, "dds.sec.access.governance", file(f.governance).c_str());
    dds_qset_prop(q, "dds.sec.access.permissions", file(f.permissions).c_str());
  }
  return qos;
}

Entity Partitioned(dds_entity_t participant, const std::vector<std::string>& partitions,
                   bool publisher) {
  if (partitions.empty()) return Entity();
  std::vector<const char*> names;
  for (const auto& p : partitions) names.push_back(p.c_str());
  Qos qos;
  dds_qset_partition(qos.mutable_get(), static_cast<uint32_t>(names.size()), names.data());
  return Entity(Check(publisher ? dds_create_publisher(participant, qos.get(), nullptr)
                                : dds_create_subscriber(participant, qos.get(), nullptr),
                      publisher ? "create publisher" : "create subscriber"));
}

}  // namespace

Participant::Participant(uint32_t domain, const ParticipantOptions& options)
    : entity_(Check(dds_create_participant(domain, ParticipantQos(options).get(), nullptr),
                    ("create participant on domain " + std::to_string(domain) +
                     (options.security ? " with DDS Security (identity " +
                                             options.security->identity_certificate + ")"
                                       : std::string()))
                        .c_str())),
      publisher_(Partitioned(entity_.get(), options.partitions, true)),
      subscriber_(Partitioned(entity_.get(), options.partitions, false)),
      context_(options.security ? " (identity " + options.security->identity_certificate +
                                      ", permissions " + options.security->permissions + ")"
                                : std::string()) {}

Topic::Topic(const Participant& participant, const dds_topic_descriptor_t* descriptor,
             const std::string& name)
    : participant_(participant.get()),
      descriptor_(descriptor),
      name_(name),
      context_(participant.context()) {}

dds_entity_t Topic::get() const {
  if (!entity_) {
    entity_ =
        Entity(Check(dds_create_topic(participant_, descriptor_, name_.c_str(), nullptr, nullptr),
                     ("create topic " + name_ + context_).c_str()));
  }
  return entity_.get();
}

DataListener::DataListener(std::function<void()> on_data)
    : on_data_(std::move(on_data)), listener_(dds_create_listener(this)) {
  dds_lset_data_available(listener_, &DataListener::OnDataAvailable);
}

DataListener::~DataListener() { dds_delete_listener(listener_); }

void DataListener::OnDataAvailable(dds_entity_t /*reader*/, void* arg) {
  static_cast<DataListener*>(arg)->on_data_();
}

GuardCondition::GuardCondition(const Participant& participant)
    : entity_(Check(dds_create_guardcondition(participant.get()), "create guard condition")) {}

WaitSet::WaitSet(const Participant& participant)
    : entity_(Check(dds_create_waitset(participant.get()), "create waitset")) {}

void WaitSet::Attach(dds_entity_t condition, intptr_t token) {
  Check(dds_waitset_attach(entity_.get(), condition, static_cast<dds_attach_t>(token)),
        "attach to waitset");
  triggered_.resize(triggered_.size() + 1);
}

const std::vector<intptr_t>& WaitSet::Wait(std::chrono::nanoseconds timeout) {
  tokens_.clear();
  const dds_return_t n =
      dds_waitset_wait(entity_.get(), triggered_.data(), triggered_.size(), timeout.count());
  for (dds_return_t i = 0; i < n && static_cast<size_t>(i) < triggered_.size(); ++i) {
    tokens_.push_back(static_cast<intptr_t>(triggered_[static_cast<size_t>(i)]));
  }
  return tokens_;
}

namespace {

bool MatchedWriterGuid(dds_entity_t reader, dds_instance_handle_t writer, uint8_t out[16]) {
  dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reader, writer);
  if (ep == nullptr) return false;
  std::copy(ep->key.v, ep->key.v + 16, out);
  dds_builtintopic_free_endpoint(ep);
  return true;
}

}  // namespace

std::string GuidOfMatchedWriter(dds_entity_t reader, dds_instance_handle_t writer) {
  dds_guid_t g;
  if (!MatchedWriterGuid(reader, writer, g.v)) return "?";
  return GuidHex(g);
}

std::string GuidHex(const dds_guid_t& guid) {
  static const char* kHex = "0123456789abcdef";
  std::string s;
  s.reserve(32);
  for (uint8_t b : guid.v) {
    s += kHex[b >> 4];
    s += kHex[b & 15];
  }
  return s;
}

void GuidHalves(const dds_guid_t& guid, uint64_t halves[2]) {
  halves[0] = halves[1] = 0;
  for (int i = 0; i < 16; ++i) halves[i / 8] = (halves[i / 8] << 8) | guid.v[i];
}

bool MatchedWriterGuids(dds_entity_t reader, dds_instance_handle_t writer, dds_guid_t* writer_guid,
                        dds_guid_t* participant_guid) {
  dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reader, writer);
  if (ep == nullptr) return false;
  *writer_guid = ep->key;
  *participant_guid = ep->participant_key;
  dds_builtintopic_free_endpoint(ep);
  return true;
}

namespace {

WriterIdentity IdentityOf(const dds_builtintopic_endpoint_t& ep) {
  WriterIdentity id;
  id.writer_guid = GuidHex(ep.key);
  id.participant_guid = GuidHex(ep.participant_key);
  id.topic = ep.topic_name != nullptr ? ep.topic_name : "";
  id.type_name = ep.type_name != nullptr ? ep.type_name : "";
  dds_durability_kind_t durability = DDS_DURABILITY_VOLATILE;
  id.keeps_history = ep.qos != nullptr && dds_qget_durability(ep.qos, &durability) &&
                     durability != DDS_DURABILITY_VOLATILE;
  return id;
}

}  // namespace

bool MatchedWriterIdentity(dds_entity_t reader, dds_instance_handle_t writer, WriterIdentity* out) {
  dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reader, writer);
  if (ep == nullptr) return false;
  *out = IdentityOf(*ep);
  dds_builtintopic_free_endpoint(ep);
  return true;
}

PublicationWatch::PublicationWatch(dds_entity_t participant, std::string prefix)
    : reader_(
          Check(dds_create_reader(participant, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr),
                "create DCPSPublication reader")),
      participants_(
          Check(dds_create_reader(participant, DDS_BUILTIN_TOPIC_DCPSPARTICIPANT, nullptr, nullptr),
                "create DCPSParticipant reader")),
      prefix_(std::move(prefix)) {}

PublicationWatch::~PublicationWatch() {
  dds_delete(reader_);
  dds_delete(participants_);
}

int PublicationWatch::Poll(const std::function<void(const WriterIdentity&)>& visit) {
  constexpr size_t kMax = 16;
  void* samples[kMax] = {};
  dds_sample_info_t infos[kMax];
  for (;;) {  // participants first: a writer's participant is discovered before it
    const dds_return_t n = dds_take(participants_, samples, infos, kMax, kMax);
    if (n <= 0) break;
    for (dds_return_t i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      const auto* p = static_cast<const dds_builtintopic_participant_t*>(samples[i]);
      void* data = nullptr;
      size_t size = 0;
      std::string text;
      if (p->qos != nullptr && dds_qget_userdata(p->qos, &data, &size) && data != nullptr) {
        text.assign(static_cast<const char*>(data), size);
      }
      dds_free(data);
      user_data_[GuidHex(p->key)] = text;
    }
    dds_return_loan(participants_, samples, n);
    if (static_cast<size_t>(n) < kMax) break;
  }
  for (;;) {
    const dds_return_t n = dds_take(reader_, samples, infos, kMax, kMax);
    if (n <= 0) break;
    for (dds_return_t i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      const auto* ep = static_cast<const dds_builtintopic_endpoint_t*>(samples[i]);
      WriterIdentity id = IdentityOf(*ep);
      if (id.topic.compare(0, prefix_.size(), prefix_) != 0) continue;
      const auto at = std::lower_bound(seen_.begin(), seen_.end(), id.writer_guid);
      if (at != seen_.end() && *at == id.writer_guid) continue;
      seen_.insert(at, id.writer_guid);
      pending_.emplace_back(std::move(id), 0);
    }
    dds_return_loan(reader_, samples, n);
    if (static_cast<size_t>(n) < kMax) break;
  }
  int found = 0;
  std::erase_if(pending_, [&](std::pair<WriterIdentity, int>& p) {
    const auto u = user_data_.find(p.first.participant_guid);
    if (u == user_data_.end() && ++p.second < 50) return false;
    if (u != user_data_.end()) p.first.participant_user_data = u->second;
    visit(p.first);
    ++found;
    return true;
  });
  return found;
}

void GuidHalvesOfMatchedWriter(dds_entity_t reader, dds_instance_handle_t writer,
                               uint64_t halves[2]) {
  dds_guid_t g;
  halves[0] = halves[1] = 0;
  if (MatchedWriterGuid(reader, writer, g.v)) GuidHalves(g, halves);
}

}  // namespace stewart::dds
