// The telemetry batches (common/dds/telemetry.h) over DDS on loopback, in one process (domains
// 110 and 112: ctest may run the two tests at once), and the services' start-up signal
// (--ready-fd) with a real stewart-controller (domain 111).

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <csignal>
#include <map>
#include <vector>

#include <gtest/gtest.h>

#include "common/dds/telemetry.h"
#include "common/dds/topics.h"
#include "tests/integration/process.h"

namespace stewart {
namespace {

using namespace std::chrono_literals;

constexpr uint32_t kDomain = 110;
constexpr uint32_t kReadyDomain = 111;
constexpr uint32_t kFullQueueDomain = 112;
constexpr uint32_t kLateJoinerDomain = 113;

struct Received {
  uint32_t batch_platform = 0;
  std::vector<stewart_msg_PlatformState> samples;
};

stewart_msg_PlatformState State(uint32_t platform, uint64_t seq) {
  stewart_msg_PlatformState s{};
  s.platform_id = platform;
  s.seq = seq;
  s.stamp_ns = 1000 + static_cast<int64_t>(seq);
  s.platform_time = 0.001 * static_cast<double>(seq);
  for (int i = 0; i < 6; ++i) s.pose[i] = static_cast<double>(seq) + 0.125 * i;
  s.mode = stewart_msg_MODE_ENGAGED;
  return s;
}

// Takes batches until `want` samples have arrived or 10 s have passed.
std::vector<Received> ReceiveBatches(dds::Reader<stewart_msg_PlatformStateBatch>* reader,
                                     size_t want) {
  std::vector<Received> got;
  size_t n = 0;
  const auto until = std::chrono::steady_clock::now() + 10s;
  while (n < want && std::chrono::steady_clock::now() < until) {
    reader->TakeLoaned(16, [&](const stewart_msg_PlatformStateBatch& b, const dds_sample_info_t&) {
      Received r;
      r.batch_platform = b.platform_id;
      r.samples.assign(b.samples._buffer, b.samples._buffer + b.samples._length);
      n += r.samples.size();
      got.push_back(std::move(r));
    });
    std::this_thread::sleep_for(2ms);
  }
  return got;
}

void WaitForMatch(const dds::TelemetryQueue<stewart_msg_PlatformState>& q) {
  for (int i = 0; i < 500 && q.MatchedReaders() < 1; ++i) std::this_thread::sleep_for(10ms);
  ASSERT_EQ(q.MatchedReaders(), 1u);
}

TEST(TelemetryBatchTest, EverySampleArrivesInOrderInBatchesOfOnePlatform) {
  dds::Participant participant(kDomain);
  dds::Topics topics(participant);
  dds::Reader<stewart_msg_PlatformStateBatch> reader(participant, topics.platform_state_telemetry,
                                                     dds::TelemetryReaderQos());
  std::vector<stewart_msg_PlatformState> pushed;
  {
    dds::TelemetryPublisher publisher(participant, 1ms, /*history_depth=*/1000);
    auto& queue = publisher.Add<stewart_msg_PlatformState>(topics.platform_state_telemetry);
    publisher.Start();
    WaitForMatch(queue);
    // Runs of two platforms, longer than a batch, pushed while the sender is running.
    uint64_t seq1 = 0, seq2 = 0;
    for (const auto& [platform, count] :
         std::vector<std::pair<uint32_t, int>>{{1, 70}, {2, 5}, {1, 33}, {2, 40}}) {
      for (int i = 0; i < count; ++i) {
        pushed.push_back(State(platform, platform == 1 ? seq1++ : seq2++));
        ASSERT_TRUE(queue.Push(pushed.back()));
        if (i % 10 == 0) std::this_thread::sleep_for(1ms);
      }
    }
    EXPECT_EQ(publisher.dropped(), 0u);
  }  // the destructor sends what is still queued
  const std::vector<Received> got = ReceiveBatches(&reader, pushed.size());
  // Per platform (a DDS instance: the order between instances is not kept), exactly the
  // samples pushed, in order.
  std::map<uint32_t, std::vector<stewart_msg_PlatformState>> want, have;
  for (const auto& s : pushed) want[s.platform_id].push_back(s);
  for (const auto& b : got) {
    ASSERT_GE(b.samples.size(), 1u);
    EXPECT_LE(b.samples.size(), dds::kTelemetryBatchMax);
    for (const auto& s : b.samples) {
      EXPECT_EQ(s.platform_id, b.batch_platform);
      have[s.platform_id].push_back(s);
    }
  }
  ASSERT_EQ(have.size(), want.size());
  for (const auto& [platform, samples] : want) {
    const auto& h = have[platform];
    ASSERT_EQ(h.size(), samples.size()) << "platform " << platform;
    for (size_t i = 0; i < h.size(); ++i) {
      EXPECT_EQ(h[i].seq, samples[i].seq) << platform << " " << i;
      EXPECT_EQ(h[i].stamp_ns, samples[i].stamp_ns) << platform << " " << i;
      for (int k = 0; k < 6; ++k) EXPECT_EQ(h[i].pose[k], samples[i].pose[k]) << i;
    }
  }
  EXPECT_LT(got.size(), pushed.size() / 2) << "samples were not batched";
}

// Must show (issue 17, catch-up): a subscriber that joins late (a restarted recorder) is sent
// the writer's history: the last history_depth batches, every sample in them in order; what is
// older than the history is gone (the recorder counts it from the sequence numbers).
TEST(TelemetryBatchTest, ALateJoinerIsSentTheLastHistoryDepthBatches) {
  dds::Participant participant(kLateJoinerDomain);
  dds::Topics topics(participant);
  constexpr int kDepth = 40;
  std::vector<uint64_t> seqs_of_batches;
  {
    // Not started: each SendAll below is one batch of 5 samples.
    dds::TelemetryPublisher publisher(participant, 1h, kDepth);
    auto& queue = publisher.Add<stewart_msg_PlatformState>(topics.platform_state_telemetry);
    uint64_t seq = 0;
    for (int batch = 0; batch < 100; ++batch) {
      for (int i = 0; i < 5; ++i) ASSERT_TRUE(queue.Push(State(3, seq++)));
      queue.Send();
    }
    // The recorder restarts now: it has seen none of them.
    dds::Reader<stewart_msg_PlatformStateBatch> late(participant, topics.platform_state_telemetry,
                                                     dds::TelemetryReaderQos());
    const std::vector<Received> got = ReceiveBatches(&late, kDepth * 5);
    ASSERT_EQ(got.size(), static_cast<size_t>(kDepth));
    uint64_t want = (100 - kDepth) * 5;  // the oldest kept
    for (const auto& b : got) {
      for (const auto& s : b.samples) EXPECT_EQ(s.seq, want++);
    }
    EXPECT_EQ(want, 500u);
    // And it goes on receiving what comes next.
    for (int i = 0; i < 5; ++i) ASSERT_TRUE(queue.Push(State(3, seq++)));
    queue.Send();
    const std::vector<Received> next = ReceiveBatches(&late, 5);
    ASSERT_EQ(next.size(), 1u);
    EXPECT_EQ(next[0].samples.front().seq, 500u);
  }
}

TEST(TelemetryBatchTest, AFullQueueDropsNewCopiesAndCountsThem) {
  dds::Participant participant(kFullQueueDomain);
  dds::Topics topics(participant);
  dds::Reader<stewart_msg_PlatformStateBatch> reader(participant, topics.platform_state_telemetry,
                                                     dds::TelemetryReaderQos());
  {
    dds::TelemetryPublisher publisher(participant, 1ms, /*history_depth=*/1000);
    auto& queue = publisher.Add<stewart_msg_PlatformState>(topics.platform_state_telemetry, 10);
    WaitForMatch(queue);
    // Not started: nothing is sent, the queue fills.
    int refused = 0;
    for (uint64_t k = 0; k < 15; ++k) refused += queue.Push(State(7, k)) ? 0 : 1;
    EXPECT_EQ(refused, 5);
    EXPECT_EQ(queue.dropped(), 5u);
    EXPECT_EQ(publisher.dropped(), 5u);
  }
  const std::vector<Received> got = ReceiveBatches(&reader, 10);
  std::vector<uint64_t> seqs;
  for (const auto& b : got) {
    for (const auto& s : b.samples) seqs.push_back(s.seq);
  }
  EXPECT_EQ(seqs, (std::vector<uint64_t>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));  // the first ten
}

// --ready-fd: one byte once the service is on the domain, then the descriptor is closed.
TEST(ServiceReadyTest, ControllerWritesOneByteThenClosesTheDescriptor) {
  const std::string d = testing::FreshDir("ready");
  int fds[2];
  ASSERT_EQ(pipe2(fds, O_CLOEXEC), 0);
  testing::Process controller({testing::Exe("stewart-controller"), "--domain",
                               std::to_string(kReadyDomain), "--ready-fd", "3"},
                              d + "/controller.log", {{fds[1], 3}});
  close(fds[1]);
  auto read_within = [&](std::chrono::milliseconds timeout, char* byte) {
    pollfd p{fds[0], POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(timeout.count())) <= 0) return -2;  // nothing in time
    return static_cast<int>(read(fds[0], byte, 1));
  };
  char byte = 0;
  EXPECT_EQ(read_within(10000ms, &byte), 1);
  EXPECT_EQ(byte, 1);
  EXPECT_EQ(read_within(10000ms, &byte), 0);  // end of file: the service closed its end
  close(fds[0]);
  kill(controller.pid(), SIGTERM);
  EXPECT_EQ(controller.Wait(10s), 0);
}

}  // namespace
}  // namespace stewart
