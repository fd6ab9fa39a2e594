#include "services/stewart-telemetry/csv_export.h"

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <map>
#include <memory>
#include <stdexcept>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/dynamic_message.h>
#include <google/protobuf/message.h>

#include "common/mcap/mcap_reader.h"
#include "common/util/durations.h"

namespace stewart::telemetry {

namespace {

const auto& kAxes = kPoseAxisNames;

// CSV column names of one message type, arrays expanded using the first message's sizes.
std::vector<std::string> Columns(const google::protobuf::Message& m) {
  std::vector<std::string> cols{"log_time_s"};
  const auto* d = m.GetDescriptor();
  const auto* r = m.GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const auto* f = d->field(i);
    if (!f->is_repeated()) {
      cols.push_back(f->name());
      continue;
    }
    const int n = r->FieldSize(m, f);
    const bool legs = f->name().find("leg") != std::string::npos;
    for (int k = 0; k < n; ++k) {
      if (!legs && n == 6) {
        cols.push_back(f->name() + "_" + kAxes[k]);
      } else if (!legs && n == 3) {
        cols.push_back(f->name() + "_" + "xyz"[k]);
      } else {
        cols.push_back(f->name() + "_" + std::to_string(k + 1));
      }
    }
  }
  return cols;
}

void AppendValue(std::string* line, const google::protobuf::Message& m,
                 const google::protobuf::FieldDescriptor* f, int index) {
  using FD = google::protobuf::FieldDescriptor;
  const auto* r = m.GetReflection();
  const bool rep = f->is_repeated();
  char buf[40];
  switch (f->cpp_type()) {
    case FD::CPPTYPE_DOUBLE:
      std::snprintf(buf, sizeof buf, "%.17g",
                    rep ? r->GetRepeatedDouble(m, f, index) : r->GetDouble(m, f));
      break;
    case FD::CPPTYPE_FLOAT:
      std::snprintf(
          buf, sizeof buf, "%.9g",
          static_cast<double>(rep ? r->GetRepeatedFloat(m, f, index) : r->GetFloat(m, f)));
      break;
    case FD::CPPTYPE_UINT64:
      std::snprintf(buf, sizeof buf, "%" PRIu64,
                    rep ? r->GetRepeatedUInt64(m, f, index) : r->GetUInt64(m, f));
      break;
    case FD::CPPTYPE_INT64:
      std::snprintf(buf, sizeof buf, "%" PRId64,
                    rep ? r->GetRepeatedInt64(m, f, index) : r->GetInt64(m, f));
      break;
    case FD::CPPTYPE_UINT32:
      std::snprintf(buf, sizeof buf, "%" PRIu32,
                    rep ? r->GetRepeatedUInt32(m, f, index) : r->GetUInt32(m, f));
      break;
    case FD::CPPTYPE_INT32:
      std::snprintf(buf, sizeof buf, "%" PRId32,
                    rep ? r->GetRepeatedInt32(m, f, index) : r->GetInt32(m, f));
      break;
    case FD::CPPTYPE_BOOL:
      std::snprintf(buf, sizeof buf, "%d",
                    (rep ? r->GetRepeatedBool(m, f, index) : r->GetBool(m, f)) ? 1 : 0);
      break;
    case FD::CPPTYPE_ENUM:  // a name of any length
      line->append((rep ? r->GetRepeatedEnum(m, f, index) : r->GetEnum(m, f))->name());
      return;
    default:
      buf[0] = '\0';
      break;
  }
  line->append(buf);
}

}  // namespace

std::vector<std::string> ExportTopics(const std::vector<std::string>& paths, const std::string& dir,
                                      const std::vector<std::string>& topics, double start_s,
                                      double end_s) {
  struct Out {
    std::unique_ptr<std::ofstream> file;
    std::size_t columns = 0;
  };
  std::map<std::pair<std::string, std::uint32_t>, Out> outs;
  std::vector<std::string> written;
  const auto* pool = google::protobuf::DescriptorPool::generated_pool();
  auto* factory = google::protobuf::MessageFactory::generated_factory();
  std::map<std::string, std::unique_ptr<google::protobuf::Message>> prototypes;  // by type
  std::uint64_t first = 0;
  bool have_first = false;
  for (const std::string& path : paths) {
    const mcap::ReadResult r =
        mcap::ReadMcapFile(path, [&](const mcap::Channel& ch, const mcap::Message& m) {
          if (!have_first) {
            first = m.log_time;
            have_first = true;
          }
          const double t = NsToSeconds(m.log_time - first);
          if (t < start_s || t > end_s) return;
          if (!topics.empty() && std::find(topics.begin(), topics.end(), ch.topic) == topics.end())
            return;
          auto it = ch.metadata.find("proto_type");
          const std::string type = it == ch.metadata.end() ? "" : it->second;
          auto& proto = prototypes[type];
          if (!proto) {
            const auto* d = pool->FindMessageTypeByName(type);
            if (d == nullptr) return;  // not one of ours: skipped
            proto.reset(factory->GetPrototype(d)->New());
          }
          if (!proto->ParseFromString(m.data)) return;
          const auto* d = proto->GetDescriptor();
          const auto* pid_field = d->FindFieldByName("platform_id");
          const std::uint32_t pid =
              pid_field ? proto->GetReflection()->GetUInt32(*proto, pid_field) : 0;
          Out& out = outs[{ch.topic, pid}];
          if (!out.file) {
            const std::string name = dir + "/" + ch.topic + "_p" + std::to_string(pid) + ".csv";
            out.file = std::make_unique<std::ofstream>(name);
            if (!*out.file) throw std::runtime_error(name + ": cannot write");
            written.push_back(name);
            const auto cols = Columns(*proto);
            out.columns = cols.size();
            std::string header;
            for (std::size_t i = 0; i < cols.size(); ++i) header += (i ? "," : "") + cols[i];
            *out.file << header << "\n";
          }
          std::string line;
          char buf[32];
          std::snprintf(buf, sizeof buf, "%.9f", t);
          line = buf;
          for (int i = 0; i < d->field_count(); ++i) {
            const auto* f = d->field(i);
            const int n = f->is_repeated() ? proto->GetReflection()->FieldSize(*proto, f) : 1;
            for (int k = 0; k < n; ++k) {
              line.push_back(',');
              AppendValue(&line, *proto, f, f->is_repeated() ? k : -1);
            }
          }
          *out.file << line << "\n";
        });
    if (!r.ok) throw std::runtime_error(path + ": " + r.error);
  }
  return written;
}

JoinedCsvWriter::JoinedCsvWriter(const std::string& file, double start_s, double end_s)
    : file_(file), start_s_(start_s), end_s_(end_s), out_(file) {
  if (!out_) throw std::runtime_error(file + ": cannot write");
  out_ << "t_s,seq";
  for (const char* group : {"pose", "pose_ref", "error", "sliding"}) {
    for (const char* a : kAxes) out_ << "," << group << "_" << a;
  }
  for (const char* group : {"command_force", "applied_force", "leg_length"}) {
    for (int i = 1; i <= 6; ++i) out_ << "," << group << "_" << i;
  }
  out_ << ",has_reference,has_status,has_command,mode,fault_bits\n";
}

void JoinedCsvWriter::Add(const JoinedRow& r) {
  if (r.t < start_s_ || r.t > end_s_) return;
  t_min_ = std::min(t_min_, r.t);
  t_max_ = std::max(t_max_, r.t);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9f", r.t);
  out_ << buf << "," << r.seq;
  for (const Vector6d* v :
       {&r.pose, &r.pose_ref, &r.error, &r.sliding, &r.command, &r.applied, &r.leg_length}) {
    for (int i = 0; i < 6; ++i) {
      std::snprintf(buf, sizeof buf, ",%.17g", (*v)[i]);
      out_ << buf;
    }
  }
  out_ << "," << r.has_reference << "," << r.has_status << "," << r.has_command << ","
       << PlatformModeName(r.mode) << "," << r.fault_bits << "\n";
}

void JoinedCsvWriter::Close() {
  out_.close();
  if (!out_) throw std::runtime_error(file_ + ": write failed (disk full?)");
}

std::string JoinedTables::Name(std::uint32_t platform_id) {
  return "platform_" + std::to_string(platform_id);
}

JoinedCsvWriter& JoinedTables::Of(std::uint32_t platform_id) {
  auto& w = tables_[platform_id];
  if (!w) {
    w = std::make_unique<JoinedCsvWriter>(dir_ + "/" + Name(platform_id) + ".csv", start_s_,
                                          end_s_);
  }
  return *w;
}

}  // namespace stewart::telemetry
