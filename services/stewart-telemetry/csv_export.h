#pragma once

// stewart-telemetry export: a recording's messages as CSV, per topic or as the joined table
// of each platform (files only).

#include <cstdint>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/telemetry/analysis.h"
#include "common/telemetry/recording.h"

namespace stewart::telemetry {

// One CSV per (topic, platform) into dir, columns from the message type (protobuf reflection):
// log_time_s (since the recording's first message), then every field, arrays expanded.
// Returns the files written.
std::vector<std::string> ExportTopics(const std::vector<std::string>& paths, const std::string& dir,
                                      const std::vector<std::string>& topics, double start_s,
                                      double end_s);

// The joined table of one platform on its own clock (platform time in [start_s, end_s]), a
// row at a time (export --joined streams a recording of any length through it). Throws
// std::runtime_error naming the file when it cannot be written.
class JoinedCsvWriter {
 public:
  JoinedCsvWriter(const std::string& file, double start_s, double end_s);
  void Add(const JoinedRow& r);
  void Close();  // flushes; throws when a write failed (a full disk)
  // The platform times of the rows written (+inf, -inf before any).
  double t_min() const { return t_min_; }
  double t_max() const { return t_max_; }

 private:
  std::string file_;
  double start_s_, end_s_;
  double t_min_ = std::numeric_limits<double>::infinity();
  double t_max_ = -std::numeric_limits<double>::infinity();
  std::ofstream out_;
};

// The joined tables of a run, DIR/platform_<id>.csv: each platform's writer opened at its first
// row (or by Of), all closed together.
class JoinedTables {
 public:
  JoinedTables(std::string dir, double start_s, double end_s)
      : dir_(std::move(dir)), start_s_(start_s), end_s_(end_s) {}
  JoinedCsvWriter& Of(std::uint32_t platform_id);
  // By platform id; Close() each before reading the files.
  const std::map<std::uint32_t, std::unique_ptr<JoinedCsvWriter>>& tables() const {
    return tables_;
  }
  static std::string Name(std::uint32_t platform_id);  // "platform_<id>"

 private:
  std::string dir_;
  double start_s_, end_s_;
  std::map<std::uint32_t, std::unique_ptr<JoinedCsvWriter>> tables_;
};

}  // namespace stewart::telemetry
