// Google Benchmark kernels of the telemetry path: the MCAP writer (what the recorder does per
// sample after DDS), the reader's scan (in memory and streamed from a file), and decoding a
// recording into protobuf messages.
// Run: build/tests/bench/mcap_bench

#include <benchmark/benchmark.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "common/mcap/mcap_reader.h"
#include "common/mcap/mcap_writer.h"
#include "common/telemetry/recording.h"
#include "stewart.pb.h"

namespace {

std::string StateBytes(std::uint64_t k) {
  stewart::msg::PlatformState s;
  s.set_platform_id(0);
  s.set_seq(k);
  s.set_stamp_ns(1700000000000000000LL + static_cast<long long>(k) * 1000000);
  s.set_platform_time(static_cast<double>(k) * 1e-3);
  for (int i = 0; i < 6; ++i) {
    s.add_pose(0.1 * i + 1e-3 * static_cast<double>(k));
    s.add_pose_dot(0.2);
    s.add_leg_length(0.9);
    s.add_leg_rate(0.01);
    s.add_leg_force(1500.0);
  }
  s.set_fk_iterations(2);
  s.set_fk_residual(1e-12);
  s.set_mode(stewart::msg::MODE_ENGAGED);
  return s.SerializeAsString();
}

std::string TempFile(const char* name) {
  return "/tmp/stewart-mcap-bench-" + std::to_string(getpid()) + name;
}

// Writes n PlatformState messages to path; returns the file size.
std::uint64_t WriteRecording(const std::string& path, int n) {
  stewart::mcap::McapWriter w(path, "", "bench");
  const auto schema = w.AddSchema("stewart.msg.PlatformState", "protobuf", "");
  const auto ch = w.AddChannel(schema, "stewart_platform_state", "protobuf",
                               {{"proto_type", "stewart.msg.PlatformState"}});
  for (int k = 0; k < n; ++k) {
    w.WriteMessage(ch, static_cast<std::uint32_t>(k), 1000000ULL * static_cast<std::uint64_t>(k), 0,
                   StateBytes(static_cast<std::uint64_t>(k)));
  }
  w.Close();
  return w.bytes_written();
}

long MaxRssKiB() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

// ReadMcapFile streaming a ~200 MB recording (1 MiB chunks of PlatformState messages), and how
// much that raised the process's peak RSS: bounded by a chunk, not by the file. Registered
// first, so that no other benchmark has raised the peak before it.
void BM_McapReadFile(benchmark::State& state) {
  const std::string path = TempFile("-read-file.mcap");
  const int n = 640000;
  // Written by a child process, so that the writer's memory is not in this one's peak.
  const pid_t child = fork();
  if (child == 0) _exit(WriteRecording(path, n) > 0 ? 0 : 1);
  int status = 0;
  if (child < 0 || waitpid(child, &status, 0) != child || status != 0) {
    state.SkipWithError("cannot write the recording");
    return;
  }
  const std::uint64_t size = std::filesystem::file_size(path);
  const long before = MaxRssKiB();
  for (auto _ : state) {
    std::uint64_t count = 0;
    const auto r = stewart::mcap::ReadMcapFile(
        path, [&](const stewart::mcap::Channel&, const stewart::mcap::Message&) { ++count; });
    benchmark::DoNotOptimize(count);
    if (!r.complete || count != n) state.SkipWithError("incomplete");
  }
  state.counters["file_MiB"] = static_cast<double>(size) / (1 << 20);
  state.counters["peak_rss_MiB"] = static_cast<double>(MaxRssKiB()) / 1024;
  state.counters["rss_growth_MiB"] = static_cast<double>(MaxRssKiB() - before) / 1024;
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * n);
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * size));
  std::remove(path.c_str());
}
BENCHMARK(BM_McapReadFile)->Unit(benchmark::kMillisecond);

void BM_McapWriteMessage(benchmark::State& state) {
  const std::string path = TempFile("-write.mcap");
  const std::string payload = StateBytes(7);
  {
    stewart::mcap::McapWriter w(path, "", "bench");
    const auto schema = w.AddSchema("stewart.msg.PlatformState", "protobuf", "");
    const auto ch = w.AddChannel(schema, "stewart_platform_state", "protobuf", {});
    std::uint64_t k = 0;
    for (auto _ : state) {
      w.WriteMessage(ch, static_cast<std::uint32_t>(k), k, k, payload);
      ++k;
    }
    state.SetItemsProcessed(static_cast<int64_t>(k));
    state.SetBytesProcessed(static_cast<int64_t>(k * (payload.size() + 31)));
  }
  std::remove(path.c_str());
}
BENCHMARK(BM_McapWriteMessage);

void BM_McapScan(benchmark::State& state) {
  const std::string path = TempFile("-scan.mcap");
  const int n = 100000;
  WriteRecording(path, n);
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string bytes = ss.str();
  for (auto _ : state) {
    std::uint64_t count = 0;
    const auto r = stewart::mcap::ReadMcap(
        bytes, [&](const stewart::mcap::Channel&, const stewart::mcap::Message&) { ++count; });
    benchmark::DoNotOptimize(count);
    if (!r.complete) state.SkipWithError("incomplete");
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * n);
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * bytes.size()));
  std::remove(path.c_str());
}
BENCHMARK(BM_McapScan)->Unit(benchmark::kMillisecond);

void BM_LoadRecording(benchmark::State& state) {
  const std::string path = TempFile("-load.mcap");
  const int n = 100000;
  const std::uint64_t size = WriteRecording(path, n);
  for (auto _ : state) {
    const auto rec = stewart::telemetry::LoadRecording(path);
    benchmark::DoNotOptimize(rec.platforms.size());
    if (rec.platforms.empty() || rec.platforms.begin()->second.states.size() != n) {
      state.SkipWithError("decode");
    }
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * n);
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * size));
  std::remove(path.c_str());
}
BENCHMARK(BM_LoadRecording)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
