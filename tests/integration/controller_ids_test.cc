// The plant's controller ids (common/dds/participant_ids.h) over DDS on loopback
// (domain 114): controllers that come and go get fresh ids for as long as the plant runs, and a
// table full of controllers still on the domain refuses the newcomer (id 0) rather than reuse
// an id a binding may still hold.

#include "common/dds/participant_ids.h"

#include <chrono>
#include <memory>
#include <set>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "common/dds/topics.h"
#include "tests/integration/process.h"  // the loopback Cyclone configuration

namespace stewart {
namespace {

using namespace std::chrono_literals;

constexpr uint32_t kDomain = 114;

// A controller: its own participant with a command writer.
struct FakeController {
  dds::Participant participant{kDomain};
  dds::Topics topics{participant};
  dds::Writer<stewart_msg_ActuatorCommand> writer{
      participant, topics.actuator_command,
      dds::TopicQos(dds::kActuatorCommandTopic, dds::Role::kWriter)};
};

// The handle, on `reader`, of the one matched writer not in `known`; 0 after 10 s.
dds_instance_handle_t NewWriter(const dds::Reader<stewart_msg_ActuatorCommand>& reader,
                                const std::set<dds_instance_handle_t>& known) {
  for (int i = 0; i < 1000; ++i) {
    for (const auto h : reader.MatchedWriterHandles(64)) {
      if (!known.contains(h)) return h;
    }
    std::this_thread::sleep_for(10ms);
  }
  return 0;
}

void WaitForMatched(const dds::Reader<stewart_msg_ActuatorCommand>& reader, uint32_t n) {
  for (int i = 0; i < 1000 && reader.MatchedWriters() != n; ++i) std::this_thread::sleep_for(10ms);
  ASSERT_EQ(reader.MatchedWriters(), n);
}

class ControllerIdsTest : public ::testing::Test {
 protected:
  dds::Participant plant_{kDomain};
  dds::Topics topics_{plant_};
  dds::Reader<stewart_msg_ActuatorCommand> reader_{
      plant_, topics_.actuator_command,
      dds::TopicQos(dds::kActuatorCommandTopic, dds::Role::kControl)};
  dds::ParticipantIds ids_;
  std::set<dds_instance_handle_t> seen_;
  dds_instance_handle_t last_ = 0;

  void SetUp() override { ids_.Watch(reader_.get()); }

  // Starts a controller and returns the id the plant gives its command writer.
  dds::ParticipantId Arrive(std::vector<std::unique_ptr<FakeController>>* live) {
    live->push_back(std::make_unique<FakeController>());
    const dds_instance_handle_t h = NewWriter(reader_, seen_);
    EXPECT_NE(h, 0u);
    seen_.insert(h);
    last_ = h;
    return ids_.Of(reader_.get(), h, true);
  }
};

// Forty controllers, one after another (restarts): every one identified, never an id twice.
TEST_F(ControllerIdsTest, RestartedControllersGetFreshIdsPastTheTableSize) {
  std::set<dds::ParticipantId> given;
  for (int i = 0; i < 40; ++i) {
    std::vector<std::unique_ptr<FakeController>> live;
    const dds::ParticipantId id = Arrive(&live);
    ASSERT_NE(id, 0u) << "controller " << i;
    EXPECT_TRUE(given.insert(id).second) << "id " << id << " given twice";
    const dds::ParticipantIds::Entry* e = ids_.Find(id);
    ASSERT_NE(e, nullptr);
    EXPECT_TRUE(e->command_writer);
    EXPECT_EQ(e->writer_hex, reader_.WriterGuid(last_));
    live.clear();
    WaitForMatched(reader_, 0);
    EXPECT_LE(ids_.size(), dds::ParticipantIds::kMaxParticipants);
  }
}

// Sixteen controllers all still on the domain fill the table: the seventeenth is unknown (0),
// and once one of the sixteen leaves, a newcomer is identified again.
TEST_F(ControllerIdsTest, AFullTableOfLiveControllersRefusesTheNewcomer) {
  std::vector<std::unique_ptr<FakeController>> live;
  std::set<dds::ParticipantId> given;
  for (std::size_t i = 0; i < dds::ParticipantIds::kMaxParticipants; ++i) {
    const dds::ParticipantId id = Arrive(&live);
    ASSERT_NE(id, 0u);
    given.insert(id);
  }
  EXPECT_EQ(given.size(), dds::ParticipantIds::kMaxParticipants);
  EXPECT_EQ(Arrive(&live), 0u);
  // The ids already given stay as they were.
  for (const dds::ParticipantId id : given) EXPECT_NE(ids_.Find(id), nullptr);
  live.erase(live.begin());  // the first controller leaves
  WaitForMatched(reader_, static_cast<uint32_t>(live.size()));
  const dds::ParticipantId id = Arrive(&live);
  EXPECT_NE(id, 0u);
  EXPECT_FALSE(given.contains(id));
  EXPECT_EQ(ids_.size(), dds::ParticipantIds::kMaxParticipants);
}

}  // namespace
}  // namespace stewart
