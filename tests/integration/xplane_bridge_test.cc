// stewart-xplane-bridge as a process: X-Plane DATA datagrams sent to it over loopback UDP come
// out as VehicleMotion on DDS; malformed ones are counted and dropped and the bridge carries on.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <csignal>

#include <gtest/gtest.h>

#include "common/dds/topics.h"
#include "common/security/identity.h"
#include "common/util/json_reader.h"
#include "common/xplane/xplane_data.h"
#include "tests/integration/process.h"

namespace stewart {
namespace {

using testing::Exe;
using testing::FreshDir;
using testing::Process;
using testing::ReadText;

constexpr int kPort = 49517;
constexpr uint32_t kDomain = 108;

void Send(int fd, const std::vector<std::uint8_t>& b) {
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(kPort);
  inet_pton(AF_INET, "127.0.0.1", &to.sin_addr);
  ASSERT_EQ(sendto(fd, b.data(), b.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to),
            static_cast<ssize_t>(b.size()));
}

XPlaneGroup Group(int index, std::array<float, 8> v) { return XPlaneGroup{index, v}; }

TEST(XPlaneBridgeTest, PublishesGoodDatagramsAndDropsMalformedOnes) {
  const std::string d = FreshDir("xplane_bridge");
  Process bridge({Exe("stewart-xplane-bridge"), "--domain", std::to_string(kDomain), "--port",
                  std::to_string(kPort), "--summary", d + "/bridge.json"},
                 d + "/bridge.log");
  dds::Participant participant(kDomain, security::PlatformsParticipantOptions({0}));
  dds::Topics topics(participant);
  dds::Reader<stewart_msg_VehicleMotion> reader(
      participant, topics.vehicle_motion,
      dds::TopicQos(dds::kVehicleMotionTopic, dds::Role::kRecorder));
  // Wait for the bridge's writer (it listens once its participant exists).
  for (int i = 0; i < 500 && ReadText(d + "/bridge.log").find("listening") == std::string::npos;
       ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // discovery

  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  const auto good = EncodeXPlaneData({Group(4, {0.2f, 0, 500, 0, 1.2f, 0.1f, -0.05f, 0}),
                                      Group(16, {0.05f, -0.1f, 0.02f, 0, 0, 0, 0, 0}),
                                      Group(17, {3.0f, -10.0f, 270.0f, 0, 0, 0, 0, 0})});
  std::vector<std::uint8_t> truncated(good.begin(), good.end() - 7);
  std::vector<std::uint8_t> not_data = good;
  not_data[0] = 'R';
  const auto no_rates = EncodeXPlaneData({Group(4, {0, 0, 0, 0, 1.0f, 0, 0, 0})});
  const auto nan_load = EncodeXPlaneData(
      {Group(4, {0, 0, 0, 0, std::nanf(""), 0, 0, 0}), Group(16, {0, 0, 0, 0, 0, 0, 0, 0})});
  for (int i = 0; i < 10; ++i) {
    Send(fd, good);
    if (i == 2) Send(fd, truncated);
    if (i == 4) Send(fd, not_data);
    if (i == 6) Send(fd, no_rates);
    if (i == 8) Send(fd, nan_load);
    if (i == 7) Send(fd, {});  // before the last good one: all are read by the time it is
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  close(fd);

  std::vector<stewart_msg_VehicleMotion> got, batch;
  std::vector<dds_sample_info_t> infos;
  for (int i = 0; i < 300 && got.size() < 10; ++i) {
    if (reader.Take(&batch, &infos, 64) > 0) got.insert(got.end(), batch.begin(), batch.end());
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(got.size(), 10u);
  EXPECT_NEAR(got[0].specific_force[2], -1.2 * 9.80665, 1e-5);
  EXPECT_NEAR(got[0].specific_force[0], 0.1 * 9.80665, 1e-5);
  EXPECT_NEAR(got[0].angular_velocity[0], -0.1, 1e-6);  // P
  EXPECT_NEAR(got[0].angular_velocity[1], 0.05, 1e-6);  // Q
  EXPECT_NEAR(got[0].attitude[0], -10.0 * M_PI / 180.0, 1e-6);
  EXPECT_EQ(got[9].seq, 9u);

  kill(bridge.pid(), SIGINT);
  ASSERT_EQ(bridge.Wait(std::chrono::seconds(20)), 0) << ReadText(d + "/bridge.log");
  const JsonValue stats = JsonValue::Parse(ReadText(d + "/bridge.json"));
  EXPECT_EQ(stats["datagrams"].number(), 15);
  EXPECT_EQ(stats["published"].number(), 10);
  EXPECT_EQ(stats["malformed"].number(), 5);  // cut, not DATA, no rates, empty, NaN
  // What it numbered, as the services' statistics: beside a recording, summary counts the
  // samples in no file.
  const auto& numbered = stats["telemetry_published"].array();
  ASSERT_EQ(numbered.size(), 1u);
  EXPECT_EQ(numbered[0]["topic"].string(), "stewart_vehicle_motion");
  EXPECT_EQ(numbered[0]["platform_id"].number(), 0);
  EXPECT_EQ(numbered[0]["samples"].number(), 10);
  EXPECT_NE(ReadText(d + "/bridge.log").find("dropped datagram"), std::string::npos);
}

}  // namespace
}  // namespace stewart
