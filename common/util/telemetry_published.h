#pragma once

// What a service published on each of its telemetry topics, as its statistics file says it:
// stewart-telemetry summary compares it with a recording to count what is in no file.

#include <cstdint>
#include <string>
#include <vector>

#include "common/util/json_writer.h"

namespace stewart {

// The samples a service published on one topic for one platform: seq 0 .. samples − 1 (every
// number written on the control topic, whether or not its telemetry copy was sent).
struct TelemetryPublished {
  std::string topic;  // the control topic ("stewart_platform_state"), as recordings name it
  std::uint32_t platform_id = 0;
  std::uint64_t samples = 0;
};

// `published` as the JSON array of {"topic", "platform_id", "samples"} under the key
// "telemetry_published" of the object `w` is writing.
inline void WriteTelemetryPublished(JsonWriter* w,
                                    const std::vector<TelemetryPublished>& published) {
  w->Key("telemetry_published").BeginArray();
  for (const auto& p : published) {
    w->BeginObject().Key("topic").Value(p.topic);
    w->Key("platform_id").Value(static_cast<long long>(p.platform_id));
    w->Key("samples").Value(static_cast<long long>(p.samples));
    w->EndObject();
  }
  w->EndArray();
}

}  // namespace stewart
