#include "common/mcap/writer_channels.h"

namespace stewart::mcap {

WriterChannels::Entry* WriterChannels::Find(std::uint64_t writer) {
  for (auto& e : channels_) {
    if (e.writer == writer) return &e;
  }
  return nullptr;
}

WriterChannels::Entry& WriterChannels::Add(std::uint64_t writer, const WriterInfo& info) {
  if (info.writer_guid != "?") {
    for (const auto& e : channels_) {
      if (e.writer_guid != info.writer_guid) continue;
      const Entry again{writer, e.channel, e.recorded_up_to, e.writer_guid, e.seen};
      channels_.push_back(again);
      return channels_.back();
    }
  }
  std::map<std::string, std::string> meta{{"dds_participant_guid", info.participant_guid}};
  meta[batched_ ? "dds_batch_writer_guid" : "dds_writer_guid"] = info.writer_guid;
  const std::uint16_t channel = make_(meta);
  std::int64_t upto = -1;
  // A writer whose identity discovery did not give ("?") is never taken for another.
  if (previous_ != nullptr && info.writer_guid != "?") {
    meta["dds_topic"] = topic_;  // as the channel's metadata says
    upto = previous_->HighestSequence(topic_, meta);
  }
  channels_.push_back({writer, channel, upto, info.writer_guid,
                       info.keeps_history ? std::make_shared<SeqWindow>() : nullptr});
  return channels_.back();
}

}  // namespace stewart::mcap
