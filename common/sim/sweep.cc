#include "common/sim/sweep.h"

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <condition_variable>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "common/plant/platform_effects.h"
#include "common/sim/summary_json.h"
#include "common/util/json_writer.h"

namespace stewart {
namespace {

constexpr std::int64_t kMaxCases = 10'000'000;

void SetAll(Vector6d* v, double value) { v->setConstant(value); }

const std::vector<SweepParameter> kParameters = {
    {"mass_scale", "", "plant's true mass over the controller's model", false,
     [](StewartConfig* c, double v) { c->scaling.mass_scale = v; }},
    {"inertia_scale", "", "plant's true inertia over the model", false,
     [](StewartConfig* c, double v) { c->scaling.inertia_scale = v; }},
    {"mass_inertia_scale", "", "mass_scale and inertia_scale together", false,
     [](StewartConfig* c, double v) { c->scaling.mass_scale = c->scaling.inertia_scale = v; }},
    {"payload_mass", "kg", "payload on the true platform (unknown to the controller)", false,
     [](StewartConfig* c, double v) { c->payload.mass = v; }},
    {"payload_com_x", "m", "payload centre of mass from Po, x of P", false,
     [](StewartConfig* c, double v) { c->payload.p_PoPc_P.x() = v; }},
    {"payload_com_y", "m", "payload centre of mass from Po, y of P", false,
     [](StewartConfig* c, double v) { c->payload.p_PoPc_P.y() = v; }},
    {"payload_com_z", "m", "payload centre of mass from Po, z of P", false,
     [](StewartConfig* c, double v) { c->payload.p_PoPc_P.z() = v; }},
    {"actuator_bandwidth", "Hz", "first-order force lag of the legs (0: none)", false,
     [](StewartConfig* c, double v) { c->effects.actuator_bandwidth = v; }},
    {"delay_periods", "periods", "transport delay between state and applied command", true,
     [](StewartConfig* c, double v) { c->effects.delay_periods = static_cast<int>(v); },
     kMaxDelayPeriods},
    {"encoder_resolution", "m", "leg-length quantisation step (0: exact)", false,
     [](StewartConfig* c, double v) { c->effects.encoder_resolution = v; }},
    {"encoder_noise", "m", "leg-length noise, standard deviation", false,
     [](StewartConfig* c, double v) { c->effects.encoder_noise = v; }},
    {"encoder_rate_noise", "m/s", "leg-rate noise, standard deviation", false,
     [](StewartConfig* c, double v) { c->effects.encoder_rate_noise = v; }},
    {"noise_seed", "", "seed of the encoder noise", true,
     [](StewartConfig* c, double v) { c->effects.noise_seed = static_cast<std::uint64_t>(v); },
     9007199254740992.0},  // 2^53: every integer a double holds exactly
    {"friction_coulomb", "N", "Coulomb friction of each leg", false,
     [](StewartConfig* c, double v) { c->friction.coulomb = v; }},
    {"friction_viscous", "N·s/m", "viscous friction of each leg", false,
     [](StewartConfig* c, double v) { c->friction.viscous = v; }},
    {"disturbance_z", "N", "constant external force along z of B", false,
     [](StewartConfig* c, double v) { c->disturbance.force_B.z() = v; }},
    {"omega", "rad/s", "reference angular frequency", false,
     [](StewartConfig* c, double v) { c->trajectory.omega = v; }},
    {"lambda", "1/s", "surface slope Λ, every axis", false,
     [](StewartConfig* c, double v) { SetAll(&c->gains.lambda, v); }},
    {"k", "m/s²", "switching gain K, every axis", false,
     [](StewartConfig* c, double v) { SetAll(&c->gains.k, v); }},
    {"phi", "m/s", "boundary layer φ, every axis", false,
     [](StewartConfig* c, double v) { SetAll(&c->gains.phi, v); }},
    {"integral_rate", "1/s", "integral law's second error pole μ", false,
     [](StewartConfig* c, double v) { SetAll(&c->gains.integral_rate, v); }},
    {"twisting_k1", "m^½/s^{3/2}", "super-twisting k₁", false,
     [](StewartConfig* c, double v) { SetAll(&c->gains.twisting_k1, v); }},
    {"twisting_k2", "m/s³", "super-twisting k₂", false,
     [](StewartConfig* c, double v) { SetAll(&c->gains.twisting_k2, v); }},
    {"adaptive_rate", "1/s²", "adaptive gain's growth rate γ", false,
     [](StewartConfig* c, double v) { SetAll(&c->gains.adaptive_rate, v); }},
    {"adaptive_k_max", "m/s²", "adaptive gain's bound", false,
     [](StewartConfig* c, double v) { SetAll(&c->gains.adaptive_k_max, v); }},
    {"kp", "1/s²", "computed-torque K_p", false,
     [](StewartConfig* c, double v) { SetAll(&c->gains.kp, v); }},
    {"kd", "1/s", "computed-torque K_d", false,
     [](StewartConfig* c, double v) { SetAll(&c->gains.kd, v); }},
};

[[noreturn]] void Bad(std::string_view text, const std::string& why) {
  throw std::invalid_argument("'" + std::string(text) + "': " + why);
}

double ParseNumber(std::string_view whole, std::string_view part) {
  double v = 0.0;
  const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), v);
  if (ec != std::errc() || end != part.data() + part.size() || !std::isfinite(v)) {
    Bad(whole, "'" + std::string(part) + "' is not a finite number");
  }
  return v;
}

std::vector<std::string_view> Split(std::string_view s, char sep) {
  std::vector<std::string_view> out;
  for (std::size_t start = 0;;) {
    const std::size_t at = s.find(sep, start);
    out.push_back(
        s.substr(start, at == std::string_view::npos ? std::string_view::npos : at - start));
    if (at == std::string_view::npos) return out;
    start = at + 1;
  }
}

std::pair<std::string, std::string_view> NameAndValue(std::string_view text) {
  const std::size_t eq = text.find('=');
  if (eq == std::string_view::npos || eq == 0) Bad(text, "expected name=values");
  const std::string name(text.substr(0, eq));
  if (FindSweepParameter(name) == nullptr) {
    std::string known;
    for (const SweepParameter& p : kParameters)
      known += std::string(known.empty() ? "" : ", ") + p.name;
    Bad(text, "unknown parameter '" + name + "' (known: " + known + ")");
  }
  return {name, text.substr(eq + 1)};
}

}  // namespace

const std::vector<SweepParameter>& SweepParameters() { return kParameters; }

const SweepParameter* FindSweepParameter(std::string_view name) {
  for (const SweepParameter& p : kParameters) {
    if (name == p.name) return &p;
  }
  return nullptr;
}

SweepGridAxis ParseSweepGridAxis(std::string_view text) {
  auto [name, rest] = NameAndValue(text);
  SweepGridAxis axis{name, {}};
  const std::vector<std::string_view> range = Split(rest, ':');
  if (range.size() == 3) {
    const double lo = ParseNumber(text, range[0]), hi = ParseNumber(text, range[1]);
    const double n = ParseNumber(text, range[2]);
    if (!(n >= 2 && n <= 1e6 && n == std::floor(n)) || !(lo <= hi)) {
      Bad(text, "expected lo:hi:n with lo <= hi and an integer n >= 2");
    }
    for (int i = 0; i < static_cast<int>(n); ++i) {
      axis.values.push_back(lo + (hi - lo) * static_cast<double>(i) / (n - 1.0));
    }
  } else if (range.size() == 1) {
    for (std::string_view v : Split(rest, ',')) axis.values.push_back(ParseNumber(text, v));
  } else {
    Bad(text, "expected name=v1,v2,... or name=lo:hi:n");
  }
  return axis;
}

SweepRandomAxis ParseSweepRandomAxis(std::string_view text) {
  auto [name, rest] = NameAndValue(text);
  const std::vector<std::string_view> range = Split(rest, ':');
  if (range.size() != 2) Bad(text, "expected name=lo:hi");
  SweepRandomAxis axis{name, ParseNumber(text, range[0]), ParseNumber(text, range[1])};
  if (!(axis.lo <= axis.hi)) Bad(text, "lo must be <= hi");
  if (FindSweepParameter(name)->integer) Bad(text, "an integer parameter cannot be drawn");
  return axis;
}

std::vector<SweepCase> MakeSweepCases(const SweepSpec& spec, ControlLaw base_law) {
  if (spec.samples < 1) throw std::invalid_argument("sweep: samples must be >= 1");
  if (spec.samples > 1 && spec.random.empty()) {
    throw std::invalid_argument("sweep: samples > 1 needs random axes (--random NAME=lo:hi)");
  }
  std::set<std::string> seen;
  for (const auto& a : spec.grid) {
    if (!seen.insert(a.name).second) throw std::invalid_argument("sweep: '" + a.name + "' twice");
    if (FindSweepParameter(a.name) == nullptr) {
      throw std::invalid_argument("sweep: unknown parameter '" + a.name + "'");
    }
    if (a.values.empty()) throw std::invalid_argument("sweep: '" + a.name + "' has no values");
    const SweepParameter* p = FindSweepParameter(a.name);
    for (double v : a.values) {
      if (p->integer && !(v == std::floor(v) && v >= 0.0 && v <= p->integer_max)) {
        std::ostringstream os;
        os << "sweep: " << a.name << " takes integers in [0, " << p->integer_max << "], not " << v;
        throw std::invalid_argument(os.str());
      }
    }
  }
  for (const auto& a : spec.random) {
    if (!seen.insert(a.name).second) throw std::invalid_argument("sweep: '" + a.name + "' twice");
  }
  const std::vector<ControlLaw> laws =
      spec.laws.empty() ? std::vector<ControlLaw>{base_law} : spec.laws;
  std::int64_t grid_points = 1;
  for (const auto& a : spec.grid) {
    grid_points *= static_cast<std::int64_t>(a.values.size());
    if (grid_points > kMaxCases) throw std::invalid_argument("sweep: more than 10^7 cases");
  }
  const std::int64_t samples = spec.random.empty() ? 1 : spec.samples;
  const std::int64_t total = static_cast<std::int64_t>(laws.size()) * grid_points * samples;
  if (total > kMaxCases) throw std::invalid_argument("sweep: more than 10^7 cases");

  std::mt19937_64 rng(spec.seed);
  std::vector<SweepCase> cases;
  cases.reserve(static_cast<std::size_t>(total));
  for (ControlLaw law : laws) {
    for (std::int64_t g = 0; g < grid_points; ++g) {
      SweepCase base;
      base.law = law;
      std::int64_t rest = g;
      // First axis slowest: decode g in mixed radix from the last axis.
      std::vector<std::pair<std::string, double>> values(spec.grid.size());
      for (std::size_t a = spec.grid.size(); a-- > 0;) {
        const auto n = static_cast<std::int64_t>(spec.grid[a].values.size());
        values[a] = {spec.grid[a].name, spec.grid[a].values[static_cast<std::size_t>(rest % n)]};
        rest /= n;
      }
      base.values = values;
      for (std::int64_t s = 0; s < samples; ++s) {
        SweepCase c = base;
        c.index = static_cast<std::int64_t>(cases.size());
        for (const auto& a : spec.random) {
          c.values.emplace_back(a.name, std::uniform_real_distribution<double>(a.lo, a.hi)(rng));
        }
        cases.push_back(std::move(c));
      }
    }
  }
  return cases;
}

StewartConfig ApplySweepCase(const StewartConfig& base, const SweepCase& sweep_case) {
  StewartConfig c = base;
  c.gains.law = sweep_case.law;
  for (const auto& [name, value] : sweep_case.values) FindSweepParameter(name)->apply(&c, value);
  ValidateConfig(c, "sweep case " + std::to_string(sweep_case.index));
  return c;
}

void ValidateSweepCases(const StewartConfig& base, const std::vector<SweepCase>& cases) {
  for (const SweepCase& c : cases) ApplySweepCase(base, c);
}

void RunSweep(const StewartConfig& base, const std::vector<SweepCase>& cases, int threads,
              const std::function<void(const SweepRow&)>& on_row) {
  const std::size_t n = cases.size();
  std::atomic<std::size_t> next{0};
  std::mutex mutex;
  std::condition_variable done_cv;
  std::map<std::size_t, SweepRow> done;  // finished, not yet handed to on_row
  auto worker = [&] {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= n) return;
      SweepRow row;
      row.sweep_case = cases[i];
      try {
        row.config = MakeScenarioConfig(ApplySweepCase(base, cases[i]));
        row.result = RunScenario(row.config);
      } catch (const std::exception& e) {
        row.result = ScenarioResult{};
        row.result.ok = false;
        row.result.failure = e.what();
      }
      {
        std::lock_guard<std::mutex> lock(mutex);
        done.emplace(i, std::move(row));
      }
      done_cv.notify_one();
    }
  };
  std::vector<std::thread> pool;
  auto stop_and_join = [&] {
    next.store(n);
    for (std::thread& t : pool) t.join();
  };
  const int count =
      std::max(1, std::min<int>(threads, static_cast<int>(std::max<std::size_t>(n, 1))));
  // In case order: wait for the next index, hand it over outside the lock. If a thread cannot
  // be started or on_row throws, the workers take no more cases and are joined first.
  try {
    for (int t = 0; t < count; ++t) pool.emplace_back(worker);
    for (std::size_t emit = 0; emit < n; ++emit) {
      SweepRow row;
      {
        std::unique_lock<std::mutex> lock(mutex);
        done_cv.wait(lock, [&] { return done.count(emit) != 0; });
        row = std::move(done.at(emit));
        done.erase(emit);
      }
      on_row(row);
    }
  } catch (...) {
    stop_and_join();
    throw;
  }
  stop_and_join();
}

std::string FormatSweepRowJson(const SweepRow& row) {
  JsonWriter w;
  w.BeginObject();
  w.Key("case").Value(static_cast<long long>(row.sweep_case.index));
  w.Key("law").Value(ToString(row.sweep_case.law));
  w.Key("values").BeginObject();
  for (const auto& [name, value] : row.sweep_case.values) w.Key(name).Value(value);
  w.EndObject();
  w.Key("summary").Raw(FormatSummaryJson(row.result, row.config));
  w.EndObject();
  return w.str();
}

std::string SweepCsvHeader(const SweepCase& first) {
  std::string h = "case,law";
  for (const auto& v : first.values) h += "," + v.first;
  h += ",ok";
  for (const char* group : {"rms", "max"}) {
    for (const char* a : {"x", "y", "z", "roll", "pitch", "yaw"}) {
      h += std::string(",") + group + "_" + a;
    }
  }
  h += ",peak_leg_force,force_total_variation_per_s,saturated_steps";
  return h;
}

std::string FormatSweepRowCsv(const SweepRow& row) {
  const TrackingSummary& s = row.result.summary;
  char buf[64];
  std::string line = std::to_string(row.sweep_case.index) + "," + ToString(row.sweep_case.law);
  auto num = [&](double v) {
    std::snprintf(buf, sizeof buf, ",%.9g", v);
    line += buf;
  };
  for (const auto& v : row.sweep_case.values) num(v.second);
  line += row.result.ok ? ",1" : ",0";
  for (int i = 0; i < 6; ++i) num(s.rms_error[i]);
  for (int i = 0; i < 6; ++i) num(s.max_error[i]);
  num(s.peak_leg_force);
  num(s.window_duration > 0.0 ? s.force_total_variation / s.window_duration : 0.0);
  line += "," + std::to_string(s.saturated_steps);
  return line;
}

}  // namespace stewart
