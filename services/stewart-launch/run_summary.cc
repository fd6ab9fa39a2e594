#include "services/stewart-launch/run_summary.h"

#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>

#include <spdlog/spdlog.h>

#include "common/util/json_reader.h"

namespace stewart::launch {

namespace {

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

bool WriteRunSummary(const StewartConfig& config, const std::string& out_dir, bool keep_going) {
  const std::string d = out_dir + "/";
  const bool lockstep = config.service.loop == LoopMode::kLockstep;
  bool complete = true;
  std::ofstream summary(d + "summary.json");
  summary << "{";
  bool first = true;
  for (const char* n : {"controller", "plant", "cueing", "recorder", "drive-sim"}) {
    const std::string text = ReadFile(d + n + ".json");
    if (text.empty()) continue;
    summary << (first ? "" : ",") << "\"" << n << "\":" << text;
    first = false;
  }
  summary << "}\n";
  summary.close();
  auto load = [&](const char* n) -> std::optional<JsonValue> {
    const std::string text = ReadFile(d + n + ".json");
    if (text.empty()) return std::nullopt;
    try {
      return JsonValue::Parse(text);
    } catch (const std::exception& e) {
      spdlog::error("{}{}.json: {}", d, n, e.what());
      return std::nullopt;
    }
  };
  const auto tracking = load("controller");
  const auto plant = load("plant");
  const auto rec = load("recorder");
  std::printf("stewart-launch summary (%s, domain %u, platform %u)\n",
              lockstep ? "lockstep" : "real time", config.service.domain,
              config.service.platform_id);
  if (tracking) {
    const auto& t = *tracking;
    std::printf("  tracking over t >= %.1f s: %lld states\n", config.metrics_start,
                static_cast<long long>(t["steps"].number()));
    std::printf("  axis    rms error      max error\n");
    const char* names[] = {"x", "y", "z", "roll", "pitch", "yaw"};
    for (size_t i = 0; i < 6; ++i) {
      std::printf("  %-6s  %.6e   %.6e %s\n", names[i], t["rms_error"].array()[i].number(),
                  t["max_error"].array()[i].number(), i < 3 ? "m" : "rad");
    }
    std::printf("  peak leg force %.1f N\n", t["peak_leg_force"].number());
  } else {
    std::printf("  tracking: no controller statistics\n");
  }
  if (plant) {
    const auto& p = *plant;
    std::printf(
        "  plant: %lld steps, %lld commands, fault bits 0x%llx, missed deadlines (DDS) "
        "%lld, overruns %lld, jitter p99 %.1f us\n",
        static_cast<long long>(p["steps"].number()), static_cast<long long>(p["commands"].number()),
        static_cast<long long>(p["fault_bits"].number()),
        static_cast<long long>(p["dds_missed_deadlines"].number()),
        static_cast<long long>(p["overruns"].number()), p["jitter_us"]["p99"].number());
  } else {
    std::printf("  plant: no statistics\n");
    complete = false;
  }
  if (rec) {
    std::printf("  samples per topic (lost):\n");
    for (const auto& [topic, t] : (*rec)["topics"].object()) {
      std::printf("    %-26s %8lld (%lld)\n", topic.c_str(),
                  static_cast<long long>(t["samples"].number()),
                  static_cast<long long>(t["lost"].number()));
    }
  } else {
    std::printf("  recorder: no statistics\n");
    complete = false;
  }
  if (!tracking && !keep_going) complete = false;
  std::printf("  outputs: %s\n", out_dir.c_str());
  return complete;
}

}  // namespace stewart::launch
