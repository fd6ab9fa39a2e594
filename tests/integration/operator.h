#pragma once

// An operator on a test's domain (platform 0): mode requests out, the platform's mode in.

#include <chrono>
#include <cstdint>
#include <thread>

#include "common/dds/dds.h"
#include "common/dds/topics.h"
#include "common/security/identity.h"

namespace stewart::testing {

class Operator {
 public:
  explicit Operator(uint32_t domain)
      : participant_(domain, security::PlatformsParticipantOptions({0})),  // platform 0's
        topics_(participant_),
        requests_(participant_, topics_.mode_request,
                  dds::TopicQos(dds::kModeRequestTopic, dds::Role::kWriter)),
        modes_(participant_, topics_.platform_mode,
               dds::TopicQos(dds::kPlatformModeTopic, dds::Role::kRecorder)) {}

  // Sends `request` every 100 ms until the mode is `until` (true) or `seconds` pass (false).
  bool RequestUntil(int request, stewart_msg_PlatformModeKind until, double seconds) {
    for (int i = 0; i < seconds * 10; ++i) {
      if (request >= 0) {
        stewart_msg_ModeRequest r{};
        r.seq = seq_++;
        r.request = static_cast<stewart_msg_ModeRequestKind>(request);
        EXPECT_EQ(requests_.Write(r), DDS_RETCODE_OK);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      if (Mode() == until) return true;
    }
    return false;
  }
  stewart_msg_PlatformModeKind Mode() {
    modes_.TakeEach(
        [&](const stewart_msg_PlatformMode& m, const dds_sample_info_t&) { mode_ = m.mode; });
    return mode_;
  }

 private:
  dds::Participant participant_;
  dds::Topics topics_;
  dds::Writer<stewart_msg_ModeRequest> requests_;
  dds::Reader<stewart_msg_PlatformMode> modes_;
  stewart_msg_PlatformModeKind mode_ = stewart_msg_MODE_POWER_UP;
  uint64_t seq_ = 0;
};

}  // namespace stewart::testing
