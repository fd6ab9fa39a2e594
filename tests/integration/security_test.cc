// DDS Security through real processes on loopback (domains 134-139): a site PKI made by
// deploy/security/make-pki.sh from deploy/security/permissions.toml, the secured lockstep paper
// run (still stewart-sim bit for bit, and the recording names every writer's identity), an
// unauthenticated rogue that reaches nothing, a host identity that may demand but not command
// or engage, an operator that may, and identities that are refused: by the services (exit 2,
// naming the file) and by DDS itself for a participant that skips those checks.

#include <sys/stat.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "common/dds/topics.h"
#include "common/mcap/mcap_reader.h"
#include "common/security/identity.h"
#include "common/util/json_reader.h"
#include "stewart.pb.h"
#include "tests/integration/process.h"
#include "tests/integration/recording_helpers.h"
#include "tests/integration/rogue.h"

namespace stewart {
namespace {

using namespace std::chrono_literals;
using testing::Exe;
using testing::FreshDir;
using testing::Process;
using testing::ReadText;

const std::string kSource = STEWART_SOURCE_DIR;

// make-pki.sh OUT [ARGS...] with this build's stewart-security; returns its exit code.
int MakePki(const std::string& out, const std::vector<std::string>& args, const std::string& log) {
  setenv("STEWART_SECURITY_TOOL", Exe("stewart-security").c_str(), 1);
  std::vector<std::string> argv = {"/bin/bash", kSource + "/deploy/security/make-pki.sh", out};
  argv.insert(argv.end(), args.begin(), args.end());
  Process p(argv, log);
  return p.Wait(60s);
}

// The site PKI, and a second, foreign site (its own CAs) whose host role may also command.
struct Sites {
  std::string site, foreign;
};

Sites MakeSites(const std::string& d) {
  Sites s{d + "/pki", d + "/foreign"};
  EXPECT_EQ(MakePki(s.site, {}, d + "/pki.log"), 0) << ReadText(d + "/pki.log");
  std::string table = ReadText(kSource + "/deploy/security/permissions.toml");
  const std::string host = "publish = [\"stewart_pose_demand\", \"stewart_vehicle_motion\"]";
  const size_t at = table.find(host);
  EXPECT_NE(at, std::string::npos);
  table.replace(at, host.size(),
                "publish = [\"stewart_pose_demand\", \"stewart_vehicle_motion\", "
                "\"stewart_actuator_cmd\", \"stewart_mode_request\"]");
  std::ofstream(d + "/foreign.toml") << table;
  EXPECT_EQ(MakePki(s.foreign, {"--table", d + "/foreign.toml"}, d + "/foreign.log"), 0)
      << ReadText(d + "/foreign.log");
  return s;
}

dds::ParticipantOptions Secured(const dds::SecurityFiles& files) {
  dds::ParticipantOptions o;
  o.partitions = {security::PlatformPartition(0)};
  o.security = files;
  return o;
}

// A real-time secured deployment for `seconds` on `domain`, in DIR/run.
std::unique_ptr<Process> StartSecured(const std::string& d, const std::string& pki, int domain,
                                      int seconds) {
  auto p = std::make_unique<Process>(
      std::vector<std::string>{Exe("stewart-launch"), "--config",
                               kSource + "/deploy/config/paper-lockstep.toml", "--loop", "realtime",
                               "--domain", std::to_string(domain), "--duration",
                               std::to_string(seconds), "--out", d + "/run", "--secure", pki},
      d + "/launch.log");
  WaitForLog(d + "/run/plant.log", "running", 60);
  return p;
}

// Whether the plant of a finished run left ENGAGED only for the stop at the end of the run: its
// log says "stopping" (end of the run) before its first "engaged -> parking" (whatever platform
// time the loop had reached by then).
bool ParkedOnlyByTheEndOfTheRun(const std::string& run) {
  const std::string log = ReadText(run + "/plant.log");
  const size_t stop =
      log.find("stopping: parking on the local law, then the brakes (end of the run)");
  const size_t park = log.find("engaged -> parking");
  return stop != std::string::npos && park != std::string::npos && stop < park;
}

// The plant of a finished run: no fault, nothing foreign seen, no command refused but late ones.
void ExpectUndisturbed(const std::string& run) {
  const JsonValue plant = JsonValue::Parse(ReadText(run + "/plant.json"));
  EXPECT_EQ(plant["fault_bits"].number(), 0);
  EXPECT_EQ(plant["foreign_writers"].array().size(), 0u);
  // Commands come late now and then (refused as late, the plant rides through); nothing else.
  for (const char* reason :
       {"foreign writer", "future state", "non-finite", "over the force limit"}) {
    EXPECT_EQ(plant["refused_commands"][reason].number(), 0) << reason;
  }
  // It was commanded: every command it took was one the controller published.
  EXPECT_GT(plant["commands"].number(), 0);
  EXPECT_LE(plant["commands"].number(),
            static_cast<double>(PublishedCounts(run, {"controller"})["stewart_actuator_cmd"]));
}

// Must show: the secured lockstep run is still stewart-sim exactly, nothing is lost, and the
// recording names the identity behind every writer.
TEST(SecurityTest, SecuredLockstepRunIsStewartSimAndTheRecordingNamesEveryIdentity) {
  const std::string d = FreshDir("secure_lockstep");
  const Sites sites = MakeSites(d);
  RunPaperSimAndLockstep(d, 134, {}, {"--secure", sites.site});
  if (HasFatalFailure()) return;
  ExpectLockstepRunIsTheSim(d);
  mcap::ReadResult r;
  Messages<msg::PlatformState>(d + "/run/run.mcap", "stewart_platform_state", &r);
  ASSERT_TRUE(r.ok && r.complete) << r.error;
  std::map<std::string, std::string> identity_of_topic;
  for (const auto& [name, entries] : r.metadata) {
    if (name != "dds_writer") continue;
    identity_of_topic[entries.at("topic")] += entries.at("participant") + ";";
  }
  EXPECT_NE(identity_of_topic["stewart_platform_state"].find(
                "stewart plant identity=plant-0 subject=CN=plant-0,OU=issue-"),
            std::string::npos)
      << identity_of_topic["stewart_platform_state"];
  EXPECT_NE(identity_of_topic["stewart_actuator_cmd"].find("identity=controller-0 "),
            std::string::npos);
  EXPECT_NE(identity_of_topic["stewart_reference"].find("identity=cueing-0 "), std::string::npos);
}

// Must show: a participant without an identity discovers nothing and reaches nothing; the
// platform tracks undisturbed.
TEST(SecurityTest, AnUnauthenticatedRogueReachesNothing) {
  const std::string d = FreshDir("secure_rogue");
  const Sites sites = MakeSites(d);
  constexpr int kSeconds = 25;  // its 10 s of looking and 4 s of attack happen while engaged
  auto launch = StartSecured(d, sites.site, 135, kSeconds);
  testing::Rogue rogue(135, 0, /*mode_requests=*/true);
  EXPECT_FALSE(rogue.CopyQosFromDiscovery());  // no secured endpoint is visible to it
  ASSERT_TRUE(rogue.StartBlind(security::PlatformPartition(0)));
  std::this_thread::sleep_for(4s);
  EXPECT_EQ(rogue.MatchedReaders(), 0u);
  EXPECT_EQ(rogue.states_received(), 0);
  EXPECT_GT(rogue.commands(), 0);  // it kept trying
  rogue.Stop();
  ASSERT_EQ(launch->Wait(60s), 0) << ReadText(d + "/launch.log");
  ExpectUndisturbed(d + "/run");
  EXPECT_TRUE(ParkedOnlyByTheEndOfTheRun(d + "/run")) << ReadText(d + "/run/plant.log");
}

// Must show: a host identity may publish demands, not commands, states or mode requests; an
// operator's mode request is obeyed.
TEST(SecurityTest, AHostMayDemandButNotCommandAndTheOperatorMayPark) {
  const std::string d = FreshDir("secure_host");
  const Sites sites = MakeSites(d);
  constexpr int kSeconds = 20;
  auto launch = StartSecured(d, sites.site, 136, kSeconds);
  dds::Participant host(136, Secured(security::IdentityFiles(sites.site, "host-0")));
  dds::Topics topics(host);
  dds::Writer<stewart_msg_PoseDemand> demands(
      host, topics.pose_demand, dds::TopicQos(dds::kPoseDemandTopic, dds::Role::kWriter));
  for (int i = 0; i < 500 && demands.MatchedReaders() < 2; ++i) std::this_thread::sleep_for(10ms);
  EXPECT_GE(demands.MatchedReaders(), 2u);  // the cueing and the recorder
  auto refused = [&](auto make) {
    try {
      make();
    } catch (const dds::DdsError& e) {
      return e.code() == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY;
    }
    return false;
  };
  EXPECT_TRUE(refused([&] {
    dds::Writer<stewart_msg_ActuatorCommand> w(
        host, topics.actuator_command,
        dds::TopicQos(dds::kActuatorCommandTopic, dds::Role::kWriter));
  }));
  EXPECT_TRUE(refused([&] {
    dds::Writer<stewart_msg_PlatformState> w(
        host, topics.platform_state, dds::TopicQos(dds::kPlatformStateTopic, dds::Role::kWriter));
  }));
  EXPECT_TRUE(refused([&] {
    dds::Writer<stewart_msg_ModeRequest> w(
        host, topics.mode_request, dds::TopicQos(dds::kModeRequestTopic, dds::Role::kWriter));
  }));
  // The operator parks the platform.
  Process park(
      {Exe("stewart-host-demo"), "--domain", "136", "--secure", sites.site, "--request", "park"},
      d + "/park.log");
  EXPECT_EQ(park.Wait(30s), 0) << ReadText(d + "/park.log");
  ASSERT_EQ(launch->Wait(60s), 0) << ReadText(d + "/launch.log");
  // Parked by the request, before the end of the run would have parked it.
  EXPECT_NE(ReadText(d + "/run/plant.log").find("engaged -> parking"), std::string::npos)
      << ReadText(d + "/run/plant.log");
  EXPECT_FALSE(ParkedOnlyByTheEndOfTheRun(d + "/run")) << ReadText(d + "/run/plant.log");
}

// Must show: an identity of an untrusted CA, an expired certificate, permissions signed by the
// wrong CA and a missing key each end the service with exit 2 naming the file and the reason;
// the launcher refuses before starting anything.
TEST(SecurityTest, BadIdentityFilesEndTheServiceWithExitTwo) {
  const std::string d = FreshDir("secure_bad_files");
  const Sites sites = MakeSites(d);
  namespace fs = std::filesystem;
  struct Case {
    std::string name, expect;
    std::function<void(const std::string& pki)> spoil;
  };
  const std::string id = "/identities/plant-0/";
  const std::vector<Case> cases = {
      {"untrusted_ca", "is not signed by the identity CA",
       [&](const std::string& pki) {
         fs::copy_file(sites.foreign + id + "cert.pem", pki + id + "cert.pem",
                       fs::copy_options::overwrite_existing);
         fs::copy_file(sites.foreign + id + "key.pem", pki + id + "key.pem",
                       fs::copy_options::overwrite_existing);
       }},
      {"expired", "expired on 2020-01-02 00:00:00 UTC",
       [&](const std::string& pki) {
         ASSERT_EQ(MakePki(pki,
                           {"add", "plant-0", "--not-before", "20200101000000Z", "--not-after",
                            "20200102000000Z"},
                           pki + ".log"),
                   0)
             << ReadText(pki + ".log");
       }},
      {"foreign_permissions", "is not signed by the permissions CA",
       [&](const std::string& pki) {
         fs::copy_file(sites.foreign + id + "permissions.p7s", pki + id + "permissions.p7s",
                       fs::copy_options::overwrite_existing);
       }},
      {"missing_key", "key.pem: cannot read",
       [&](const std::string& pki) { fs::remove(pki + id + "key.pem"); }},
  };
  for (const Case& c : cases) {
    const std::string pki = d + "/" + c.name;
    fs::copy(sites.site, pki, fs::copy_options::recursive);
    c.spoil(pki);
    Process plant({Exe("stewart-plant"), "--domain", "137", "--secure", pki, "--identity",
                   "plant-0", "--loop", "realtime"},
                  d + "/" + c.name + ".log");
    EXPECT_EQ(plant.Wait(30s), 2) << c.name;
    const std::string log = ReadText(d + "/" + c.name + ".log");
    EXPECT_NE(log.find(c.expect), std::string::npos) << c.name << ": " << log;
    EXPECT_NE(log.find(pki + id), std::string::npos) << c.name << ": names the file: " << log;
    Process launch(
        {Exe("stewart-launch"), "--config", kSource + "/deploy/config/paper-lockstep.toml",
         "--domain", "137", "--out", d + "/" + c.name + "_run", "--secure", pki},
        d + "/" + c.name + "_launch.log");
    EXPECT_EQ(launch.Wait(30s), 2) << c.name;
    EXPECT_FALSE(fs::exists(d + "/" + c.name + "_run/controller.log")) << c.name;
  }
  // The second wall: DDS itself will not create a participant with the expired certificate
  // (the only participant of this process on domain 137).
  EXPECT_THROW(dds::Participant(137, Secured(security::IdentityFiles(d + "/expired", "plant-0"))),
               dds::DdsError);
}

// An attacker's participant in this process with `files` (skipping the services' checks), its
// ActuatorCommand writer in platform 0's partition, commanding 4 kN for 4 s while a secured
// deployment runs on `domain`: it must never match, and the platform runs undisturbed. (One
// attacker per process and domain: Cyclone gives every participant of a process on one domain
// the permissions of the first.)
void ExpectAttackerNeverMatches(const std::string& d, const std::string& pki, int domain,
                                const dds::SecurityFiles& files) {
  constexpr int kSeconds = 12;
  auto launch = StartSecured(d, pki, domain, kSeconds);
  dds::Participant attacker(static_cast<uint32_t>(domain), Secured(files));
  dds::Topics topics(attacker);
  dds::Writer<stewart_msg_ActuatorCommand> commands(
      attacker, topics.actuator_command,
      dds::TopicQos(dds::kActuatorCommandTopic, dds::Role::kWriter));
  for (int i = 0; i < 400; ++i) {
    stewart_msg_ActuatorCommand c{};
    c.platform_id = 0;
    c.seq = static_cast<uint64_t>(i);
    for (double& f : c.leg_force) f = 4000.0;
    static_cast<void>(commands.Write(c));  // sent or refused, it may reach no plant
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_EQ(commands.MatchedReaders(), 0u);
  ASSERT_EQ(launch->Wait(60s), 0) << ReadText(d + "/launch.log");
  ExpectUndisturbed(d + "/run");
  EXPECT_TRUE(ParkedOnlyByTheEndOfTheRun(d + "/run")) << ReadText(d + "/run/plant.log");
}

// Must show: DDS itself refuses a foreign site's identity (its own CAs, governance and
// permissions that let it command) for a participant that skips the services' checks.
TEST(SecurityTest, DdsRefusesAForeignSitesIdentity) {
  const std::string d = FreshDir("secure_foreign");
  const Sites sites = MakeSites(d);
  ExpectAttackerNeverMatches(d, sites.site, 138,
                             security::IdentityFiles(sites.foreign, "controller-0"));
}

// Must show: DDS itself refuses the site's real host-0 certificate presented with permissions
// of a foreign permissions CA that would let it command.
TEST(SecurityTest, DdsRefusesARealIdentityWithForgedPermissions) {
  const std::string d = FreshDir("secure_forged");
  const Sites sites = MakeSites(d);
  dds::SecurityFiles forged = security::IdentityFiles(sites.site, "host-0");
  const dds::SecurityFiles foreign_host = security::IdentityFiles(sites.foreign, "host-0");
  forged.permissions_ca = foreign_host.permissions_ca;
  forged.governance = foreign_host.governance;
  forged.permissions = foreign_host.permissions;  // grants it stewart_actuator_cmd
  ExpectAttackerNeverMatches(d, sites.site, 139, forged);
}

}  // namespace
}  // namespace stewart
