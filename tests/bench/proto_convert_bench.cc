// IdlToProto (common/dds/proto_convert.h: the descriptor's ops and protobuf reflection) against
// the hand-written translation it replaced (services/stewart-recorder/proto_translate.h, kept
// here as the baseline), on PlatformState, the recorder's heaviest type. Each iteration is what
// the recorder does per sample: clear the reused message, convert (and, in the *Serialized
// cases, serialize into a reused string). ProtoToIdl, replay's direction, for comparison.
// Run: build/tests/bench/proto_convert_bench

#include <cstring>
#include <string>

#include <benchmark/benchmark.h>

#include "common/dds/proto_convert.h"
#include "tests/unit/hand_written_translation.h"

namespace stewart {
namespace {

using testing::HandWrittenToProto;

// A plausible engaged state: every field non-zero.
stewart_msg_PlatformState State() {
  stewart_msg_PlatformState s;
  std::memset(&s, 0, sizeof s);
  s.platform_id = 1;
  s.seq = 123456;
  s.stamp_ns = 1'700'000'000'000'000'000;
  s.platform_time = 30.125;
  for (int i = 0; i < 6; ++i) {
    s.pose[i] = 0.01 * (i + 1);
    s.pose_dot[i] = -0.02 * (i + 1);
    s.leg_length[i] = 0.9 + 0.01 * i;
    s.leg_rate[i] = 0.001 * i;
    s.leg_force[i] = 1500.0 + 10.0 * i;
  }
  s.fk_iterations = 3;
  s.fk_residual = 1e-13;
  s.mode = stewart_msg_MODE_ENGAGED;
  s.fault_bits = 0;
  s.force_source = stewart_msg_FORCE_CONTROLLER;
  s.controller_guid[0] = 0x0123456789abcdefu;
  s.controller_guid[1] = 0xfedcba9876543210u;
  return s;
}

void BM_PlatformStateHandWritten(benchmark::State& state) {
  const stewart_msg_PlatformState s = State();
  msg::PlatformState p;
  for (auto _ : state) {
    p.Clear();
    HandWrittenToProto(s, &p);
    benchmark::DoNotOptimize(p);
  }
}
BENCHMARK(BM_PlatformStateHandWritten);

void BM_PlatformStateConverter(benchmark::State& state) {
  const stewart_msg_PlatformState s = State();
  msg::PlatformState p;
  for (auto _ : state) {
    p.Clear();
    dds::IdlToProto(s, &p);
    benchmark::DoNotOptimize(p);
  }
}
BENCHMARK(BM_PlatformStateConverter);

void BM_PlatformStateHandWrittenSerialized(benchmark::State& state) {
  const stewart_msg_PlatformState s = State();
  msg::PlatformState p;
  std::string buffer;
  for (auto _ : state) {
    p.Clear();
    HandWrittenToProto(s, &p);
    p.SerializeToString(&buffer);
    benchmark::DoNotOptimize(buffer.data());
  }
}
BENCHMARK(BM_PlatformStateHandWrittenSerialized);

void BM_PlatformStateConverterSerialized(benchmark::State& state) {
  const stewart_msg_PlatformState s = State();
  msg::PlatformState p;
  std::string buffer;
  for (auto _ : state) {
    p.Clear();
    dds::IdlToProto(s, &p);
    p.SerializeToString(&buffer);
    benchmark::DoNotOptimize(buffer.data());
  }
}
BENCHMARK(BM_PlatformStateConverterSerialized);

void BM_PlatformStateProtoToIdl(benchmark::State& state) {
  const stewart_msg_PlatformState s = State();
  msg::PlatformState p;
  dds::IdlToProto(s, &p);
  stewart_msg_PlatformState out;
  std::memset(&out, 0, sizeof out);
  for (auto _ : state) {
    dds::ProtoToIdl(p, &out);
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_PlatformStateProtoToIdl);

}  // namespace
}  // namespace stewart

BENCHMARK_MAIN();
