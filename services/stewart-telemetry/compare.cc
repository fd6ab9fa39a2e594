#include "services/stewart-telemetry/compare.h"

#include <atomic>
#include <exception>
#include <future>
#include <limits>
#include <thread>
#include <utility>

#include "common/util/bounded_queue.h"

namespace stewart::telemetry {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Rows in flight per recording (≈ 0.4 kB each).
constexpr std::size_t kRowsQueued = 4096;

struct PlatformRow {
  std::uint32_t platform_id = 0;
  JoinedRow row;
};

// Forwards every sample; tells once the platform of the first state.
class FirstStateSink final : public SampleSink {
 public:
  FirstStateSink(SampleSink* inner, std::function<void(std::uint32_t)> first)
      : inner_(inner), first_(std::move(first)) {}
  FirstStateSink(const FirstStateSink&) = delete;
  FirstStateSink& operator=(const FirstStateSink&) = delete;
  void Metadata(const std::string& name,
                const std::map<std::string, std::string>& entries) override {
    inner_->Metadata(name, entries);
  }
  void State(const msg::PlatformState& s, const SampleTime& when) override {
    if (first_) {
      first_(s.platform_id());
      first_ = nullptr;
    }
    inner_->State(s, when);
  }
  void Status(const msg::ControllerStatus& s) override { inner_->Status(s); }
  void Command(const msg::ActuatorCommand& c) override { inner_->Command(c); }
  void Reference(const msg::Reference& r) override { inner_->Reference(r); }
  void VehicleMotion(const msg::VehicleMotion& m, const SampleTime& when) override {
    inner_->VehicleMotion(m, when);
  }

 private:
  SampleSink* inner_;
  std::function<void(std::uint32_t)> first_;
};

// One recording read on its own thread: its rows (of `platform`, or all when < 0) into a
// bounded queue, its analyses kept, the platform of its first state told to `first_state`.
class RowReader {
 public:
  RowReader(long long platform, AnalysisSink::WindowOf window_of,
            std::function<void(std::uint32_t)> first_state)
      : analysis_(std::move(window_of), platform),
        join_([this, platform](std::uint32_t id, const JoinedRow& r) {
          if (platform < 0 || id == static_cast<std::uint32_t>(platform)) queue_.Push({id, r});
        }),
        tee_(&analysis_, &join_),
        sink_(&tee_, std::move(first_state)) {}
  RowReader(const RowReader&) = delete;
  RowReader& operator=(const RowReader&) = delete;
  ~RowReader() {
    queue_.Cancel();
    if (thread_.joinable()) thread_.join();
  }

  // `done` runs on the thread once the recording is read (or failed).
  void Start(const std::string& path, const RecordingLoader& load, Recording* rec,
             std::function<void()> done) {
    thread_ = std::thread([this, path, load, rec, done = std::move(done)] {
      try {
        loaded_ = load({path}, rec, &sink_);
        if (loaded_) join_.Finish();
      } catch (...) {
        error_ = std::current_exception();
      }
      queue_.Close();
      if (done) done();
    });
  }
  BoundedQueue<PlatformRow>& queue() { return queue_; }
  // Waits for the thread; rethrows what it threw.
  bool Join() {
    if (thread_.joinable()) thread_.join();
    if (error_) std::rethrow_exception(error_);
    return loaded_;
  }
  std::vector<PlatformAnalysis> Analyses() { return analysis_.Finish(); }

 private:
  BoundedQueue<PlatformRow> queue_{kRowsQueued};
  AnalysisSink analysis_;
  JoinSink join_;
  TeeSink tee_;
  FirstStateSink sink_;
  std::thread thread_;
  bool loaded_ = false;
  std::exception_ptr error_;
};

std::optional<PlatformAnalysis> Find(std::vector<PlatformAnalysis>* all, std::uint32_t id) {
  for (PlatformAnalysis& p : *all) {
    if (p.platform_id == id) return std::move(p);
  }
  return std::nullopt;
}

}  // namespace

StreamedComparison CompareRecordings(
    const std::string& a, const std::string& b, long long platform,
    const std::function<double(const std::string&)>& window_start_of, const RecordingLoader& load,
    Recording* rec_a, Recording* rec_b) {
  // A's tracking window serves both analyses: B's waits for A's config.
  std::promise<double> a_start;
  const std::shared_future<double> a_start_known = a_start.get_future().share();
  std::atomic<bool> a_start_set{false};
  auto set_a_start = [&](double start) {
    if (!a_start_set.exchange(true)) a_start.set_value(start);
  };
  // The platform compared: known before any of A's rows (a row needs a state).
  std::atomic<long long> chosen{platform};

  RowReader reader_a(
      platform,
      [&](const std::string& toml) {
        const double start = window_start_of(toml);
        set_a_start(start);
        return std::make_pair(start, kInf);
      },
      [&](std::uint32_t id) {
        long long none = -1;
        chosen.compare_exchange_strong(none, static_cast<long long>(id));
      });
  RowReader reader_b(
      platform, [&](const std::string&) { return std::make_pair(a_start_known.get(), kInf); },
      nullptr);
  // Whatever way this ends, neither thread waits on a queue no one reads.
  struct CancelBoth {
    RowReader &a, &b;
    ~CancelBoth() {
      a.queue().Cancel();
      b.queue().Cancel();
    }
  } cancel_both{reader_a, reader_b};
  reader_a.Start(a, load, rec_a, [&] {
    // A had no sample to analyse, or failed: B's analysis is told A's window all the same.
    double start = 0.0;
    try {
      start = window_start_of(rec_a->config_toml);
    } catch (...) {  // A's failure is reported by its Join
    }
    set_a_start(start);
  });
  reader_b.Start(b, load, rec_b, nullptr);

  auto next_of = [&chosen](RowReader& reader) {
    return [&reader, &chosen](JoinedRow* r) {
      for (;;) {
        std::optional<PlatformRow> next = reader.queue().Pop();
        if (!next) return false;
        if (static_cast<long long>(next->platform_id) != chosen.load()) continue;
        *r = std::move(next->row);
        return true;
      }
    };
  };
  StreamedComparison out;
  // A's rows are asked for first: its first row comes after its first state, so `chosen` is
  // set before B's rows are sorted.
  out.comparison = CompareRowStreams(next_of(reader_a), next_of(reader_b));
  const bool loaded_a = reader_a.Join();
  const bool loaded_b = reader_b.Join();
  out.loaded = loaded_a && loaded_b;
  if (!out.loaded || chosen.load() < 0) return out;
  const auto id = static_cast<std::uint32_t>(chosen.load());
  out.platform_id = id;
  std::vector<PlatformAnalysis> analyses_a = reader_a.Analyses(), analyses_b = reader_b.Analyses();
  for (const PlatformAnalysis& p : analyses_a) out.platforms_a.push_back(p.platform_id);
  out.a = Find(&analyses_a, id);
  out.b = Find(&analyses_b, id);
  return out;
}

}  // namespace stewart::telemetry
