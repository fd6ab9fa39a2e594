#include "common/mcap/recorded_set.h"

#include <algorithm>

#include "common/mcap/file_set.h"
#include "common/mcap/mcap_reader.h"

namespace stewart::mcap {

std::int64_t RecordedSet::HighestSequence(
    const std::string& topic, const std::map<std::string, std::string>& metadata) const {
  std::int64_t upto = -1;
  for (const auto& [key, v] : highest) {
    if (key.first != topic) continue;
    bool same = true;
    for (const auto& [k, value] : metadata) {
      const auto it = key.second.find(k);
      same = same && it != key.second.end() && it->second == value;
    }
    if (same) upto = v;
  }
  return upto;
}

RecordedSet ScanRecordedSet(const std::string& base, std::uint64_t catch_up_ns) {
  RecordedSet set;
  const std::vector<int> indices = FileSetIndices(base);
  std::uint64_t newest = 0;
  for (auto it = indices.rbegin(); it != indices.rend(); ++it) {
    const std::string path = FileSetPath(base, *it);
    std::uint64_t oldest = UINT64_MAX;
    const auto r = ReadMcapFile(path, [&](const Channel& ch, const Message& m) {
      std::int64_t& v = set.highest.try_emplace({ch.topic, ch.metadata}, -1).first->second;
      v = std::max(v, static_cast<std::int64_t>(m.sequence));
      oldest = std::min(oldest, m.log_time);
      newest = std::max(newest, m.log_time);
    });
    set.files.push_back({path, r.message_count, r.ok, r.error});
    if (oldest != UINT64_MAX && newest > catch_up_ns && oldest <= newest - catch_up_ns) break;
  }
  return set;
}

}  // namespace stewart::mcap
