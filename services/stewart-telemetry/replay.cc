#include "services/stewart-telemetry/replay.h"

#include <time.h>

#include <algorithm>
#include <limits>
#include <map>
#include <set>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>

#include "common/config/stewart_config.h"
#include "common/dds/proto_convert.h"
#include "common/dds/topics.h"
#include "common/security/identity.h"
#include "common/service/clock.h"
#include "common/util/durations.h"

namespace stewart::telemetry {
namespace {

// A recorded input as the sample to publish again (every field; the caller restamps it).
template <typename Proto>
dds::IdlOf<Proto> ToIdl(const Proto& p) {
  dds::IdlOf<Proto> s{};
  dds::ProtoToIdl(p, &s);
  return s;
}

// One input to send: when (log time or platform time) and what.
struct Item {
  double when = 0.0;  // s: since the first input (real time) or platform time (lockstep)
  int kind = 0;       // 0 demand, 1 vehicle motion, 2 mode request
  std::size_t index = 0;
  std::uint32_t platform = 0;
};

// The platform time of the last state published before publish time t_ns (0 before the
// first). Publish times, not the recorder's: platform states reach it in telemetry batches.
double PlatformTimeAt(const PlatformData& p, std::uint64_t t_ns) {
  double t = 0.0;
  for (const auto& s : p.states) {
    if (s.publish_time_ns > t_ns) break;
    t = s.msg.platform_time();
  }
  return t;
}

}  // namespace

void AddReplayOptions(CLI::App* app, ReplayOptions* o) {
  app->add_option("--domain", o->domain, "DDS domain id")->check(CLI::Range(0, 230));
  app->add_option("--platform-id", o->platform_id, "publish for this platform id instead");
  app->add_flag("--lockstep", o->lockstep,
                "for a lockstep deployment with cueing.host_lockstep: exact re-run");
  app->add_option("--speed", o->speed, "real time: replay this many times faster")
      ->check(CLI::Range(1e-3, 1e3));
  app->add_option("--wait-readers", o->wait_readers,
                  "pose-demand readers to wait for before starting (cueing, recorder)")
      ->check(CLI::Range(0, 100));
  app->add_option("--wait-timeout", o->wait_timeout, "s to wait for them")
      ->check(CLI::Range(0.0, 600.0));
  app->add_option("--run-timeout", o->run_timeout, "s: lockstep replay gives up after this")
      ->check(CLI::Range(0.0, 86400.0));
  app->add_option("--secure", o->secure_dir, "DDS Security with the site PKI in DIR");
  app->add_option("--identity", o->identity,
                  "identity in it (default replay-<first platform>; its grant must cover every "
                  "platform replayed)");
}

int RunReplay(const Recording& rec, const ReplayOptions& o) {
  // The schedule.
  std::vector<Item> items;
  std::uint64_t first_ns = UINT64_MAX;
  for (const auto& [id, p] : rec.platforms) {
    for (const auto& d : p.demands) first_ns = std::min(first_ns, d.publish_time_ns);
    for (const auto& v : p.vehicle_motion) first_ns = std::min(first_ns, v.publish_time_ns);
    for (const auto& m : p.mode_requests) first_ns = std::min(first_ns, m.publish_time_ns);
  }
  long long superseded = 0;
  for (const auto& [id, p] : rec.platforms) {
    if (o.lockstep) {
      // When the recorded cueing first applied each demand.
      std::map<std::int64_t, double> applied_at;
      for (const auto& r : p.references) {
        if (r.msg.demand_seq() >= 0) applied_at.emplace(r.msg.demand_seq(), r.msg.platform_time());
      }
      for (std::size_t i = 0; i < p.demands.size(); ++i) {
        auto it = applied_at.find(static_cast<std::int64_t>(p.demands[i].msg.seq()));
        if (it == applied_at.end()) {
          ++superseded;
          continue;
        }
        items.push_back({it->second, 0, i, id});
      }
      for (std::size_t i = 0; i < p.vehicle_motion.size(); ++i) {
        items.push_back({PlatformTimeAt(p, p.vehicle_motion[i].publish_time_ns), 1, i, id});
      }
      for (std::size_t i = 0; i < p.mode_requests.size(); ++i) {
        items.push_back({PlatformTimeAt(p, p.mode_requests[i].publish_time_ns), 2, i, id});
      }
    } else {
      auto rel = [&](std::uint64_t t) { return NsToSeconds(t - first_ns) / o.speed; };
      for (std::size_t i = 0; i < p.demands.size(); ++i) {
        items.push_back({rel(p.demands[i].publish_time_ns), 0, i, id});
      }
      for (std::size_t i = 0; i < p.vehicle_motion.size(); ++i) {
        items.push_back({rel(p.vehicle_motion[i].publish_time_ns), 1, i, id});
      }
      for (std::size_t i = 0; i < p.mode_requests.size(); ++i) {
        items.push_back({rel(p.mode_requests[i].publish_time_ns), 2, i, id});
      }
    }
  }
  std::stable_sort(items.begin(), items.end(),
                   [](const Item& a, const Item& b) { return a.when < b.when; });
  if (items.empty()) {
    spdlog::error(
        "replay: the recording has no host inputs (pose demands, vehicle motion, "
        "mode requests)%s",
        o.lockstep ? " that took effect (lockstep needs Reference.demand_seq)" : "");
    return 1;
  }
  spdlog::info("replay: {} inputs over {:.3f} s ({}){}", items.size(), items.back().when,
               o.lockstep ? "platform time, lockstep" : "real time",
               superseded ? fmt::format(", {} demands superseded before use left out", superseded)
                          : std::string());

  // The partitions of the platforms it publishes for (common/security/identity.h).
  std::set<std::uint32_t> platforms;
  for (const Item& it : items) {
    platforms.insert(o.platform_id >= 0 ? static_cast<std::uint32_t>(o.platform_id) : it.platform);
  }
  dds::ParticipantOptions participant_options =
      security::PlatformsParticipantOptions({platforms.begin(), platforms.end()});
  if (!o.secure_dir.empty()) {  // the replay role: a host's inputs and an operator's requests
    participant_options.user_data = "stewart replay";
    try {
      security::Secure(&participant_options, o.secure_dir,
                       !o.identity.empty()
                           ? o.identity
                           : security::DefaultIdentity("replay", *platforms.begin()),
                       "");
    } catch (const std::runtime_error& e) {
      spdlog::error("replay: {}", e.what());
      return 2;
    }
  }
  dds::Participant participant(static_cast<uint32_t>(o.domain), participant_options);
  dds::Topics topics(participant);
  // A host's history for a recorder that joins late: recorder.catch_up (default) seconds of
  // a 1 kHz stream, of a request every 100 ms.
  const StewartConfig defaults;
  dds::Writer<stewart_msg_PoseDemand> demand_writer(
      participant, topics.pose_demand,
      dds::HostWriterQos(dds::kPoseDemandTopic, HostHistoryDepth(defaults, 1000.0)));
  dds::Writer<stewart_msg_VehicleMotion> motion_writer(
      participant, topics.vehicle_motion,
      dds::HostWriterQos(dds::kVehicleMotionTopic, HostHistoryDepth(defaults, 1000.0)));
  dds::Writer<stewart_msg_ModeRequest> request_writer(
      participant, topics.mode_request,
      dds::HostWriterQos(dds::kModeRequestTopic, HostHistoryDepth(defaults, 10.0)));
  dds::Reader<stewart_msg_PlatformState> state_reader(
      participant, topics.platform_state,
      dds::TopicQos(dds::kPlatformStateTopic, dds::Role::kControl));
  dds::WaitSet waitset(participant);
  waitset.Attach(state_reader.condition(), 1);

  const int64_t wait_end = MonotonicNs() + SecondsToNs(o.wait_timeout);
  while (demand_writer.MatchedReaders() < static_cast<uint32_t>(o.wait_readers)) {
    if (MonotonicNs() > wait_end) {
      spdlog::error("replay: {} of {} pose-demand readers after {} s",
                    demand_writer.MatchedReaders(), o.wait_readers, o.wait_timeout);
      return 1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }

  auto platform_of = [&](std::uint32_t id) {
    return o.platform_id >= 0 ? static_cast<std::uint32_t>(o.platform_id) : id;
  };
  std::map<std::uint32_t, const msg::PoseDemand*> last_demand;
  std::uint64_t seq = 0;
  std::uint64_t unwritten = 0;  // a write that failed: the replay is not the recording's
  auto written = [&](dds_return_t rc) {
    if (rc != DDS_RETCODE_OK && unwritten++ == 0) {
      spdlog::error("replay: an input not written: {}", dds_strretcode(rc));
    }
  };
  auto send = [&](const Item& it) {
    const PlatformData& p = rec.platforms.at(it.platform);
    const int64_t now = WallClockNs();
    switch (it.kind) {
      case 0: {
        stewart_msg_PoseDemand d = ToIdl(p.demands[it.index].msg);
        d.platform_id = platform_of(it.platform);
        d.stamp_ns = now;
        if (o.lockstep) d.platform_time = it.when;
        written(demand_writer.Write(d));
        last_demand[it.platform] = &p.demands[it.index].msg;
        break;
      }
      case 1: {
        stewart_msg_VehicleMotion v = ToIdl(p.vehicle_motion[it.index].msg);
        v.platform_id = platform_of(it.platform);
        v.stamp_ns = now;
        if (o.lockstep) v.platform_time = it.when;
        written(motion_writer.Write(v));
        break;
      }
      default: {
        stewart_msg_ModeRequest m = ToIdl(p.mode_requests[it.index].msg);
        m.platform_id = platform_of(it.platform);
        m.stamp_ns = now;
        m.seq = seq;
        written(request_writer.Write(m));
        break;
      }
    }
    ++seq;
  };

  std::size_t next = 0;
  if (!o.lockstep) {
    const int64_t start = MonotonicNs();
    for (; next < items.size(); ++next) {
      const int64_t at = start + SecondsToNs(items[next].when);
      while (MonotonicNs() < at) {
        const int64_t left = at - MonotonicNs();
        if (left > 0)
          std::this_thread::sleep_for(
              std::chrono::nanoseconds(std::min<int64_t>(left, 50'000'000)));
      }
      send(items[next]);
    }
    spdlog::info("replay: {} inputs sent", items.size());
    return 0;
  }

  // Lockstep: stay up to one second of platform time ahead of the platform (the writers'
  // history is 1000 samples deep), then end each platform's demand stream with +inf.
  constexpr double kLead = 1.0;
  const int64_t give_up = MonotonicNs() + SecondsToNs(o.run_timeout);
  double platform_time = 0.0;
  while (next < items.size()) {
    while (next < items.size() && items[next].when <= platform_time + kLead) send(items[next++]);
    if (next >= items.size()) break;
    waitset.Wait(std::chrono::milliseconds(100));
    stewart_msg_PlatformState s{};
    if (state_reader.TakeLatest(&s) > 0) platform_time = std::max(platform_time, s.platform_time);
    if (MonotonicNs() > give_up) {
      spdlog::error("replay: the platform reached t = {:.3f} s within {} s; {} inputs unsent",
                    platform_time, o.run_timeout, items.size() - next);
      return 1;
    }
  }
  for (const auto& [id, d] : last_demand) {
    stewart_msg_PoseDemand end = ToIdl(*d);
    end.platform_id = platform_of(id);
    end.seq = d->seq() + 1;
    end.stamp_ns = WallClockNs();
    end.platform_time = std::numeric_limits<double>::infinity();
    written(demand_writer.Write(end));
  }
  // Let reliable delivery finish before the participant goes away.
  if (demand_writer.WaitForAcks(std::chrono::seconds(5)) != DDS_RETCODE_OK) {
    spdlog::warn("replay: the demands' readers had not acknowledged them all within 5 s");
  }
  if (unwritten > 0) {
    spdlog::error("replay: {} of {} inputs not written", unwritten, items.size());
    return 1;
  }
  spdlog::info("replay: {} inputs sent, demand streams ended", items.size());
  return 0;
}

}  // namespace stewart::telemetry
