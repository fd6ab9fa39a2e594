#include "services/stewart-telemetry/plot.h"

#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "common/service/service.h"
#include "services/stewart-telemetry/csv_export.h"

namespace stewart::telemetry {
namespace {

// Columns of JoinedCsvWriter (1-based): t, seq, pose 3-8, pose_ref 9-14, error 15-20,
// sliding 21-26, command 27-32, applied 33-38, leg_length 39-44, has_reference 45,
// has_status 46, has_command 47.
constexpr int kPose = 3, kRef = 9, kError = 15, kSliding = 21, kCommand = 27, kLegLength = 39;
constexpr int kHasRef = 45, kHasStatus = 46, kHasCommand = 47;

}  // namespace

std::vector<std::string> PlotJoinedCsv(const std::vector<ModeChange>& modes, const std::string& dir,
                                       const std::string& prefix, const std::string& title,
                                       double window_start, double t_first, double t_last) {
  const std::string csv = dir + "/" + prefix + ".csv";
  std::ostringstream gp;
  gp << "# Written by stewart-telemetry plot; run with: gnuplot " << prefix << ".gp\n"
     << "set datafile separator ','\nset datafile columnheaders\n"
     << "set terminal pngcairo size 1400,900 font 'DejaVu Sans,11' noenhanced\n"
     << "set grid\nset key outside right top\n"
     << "data = " << GnuplotQuote(csv) << "\n";
  // Mode changes and faults as labelled dashed lines (the first entry is the initial mode).
  std::ostringstream marks;
  for (std::size_t i = 1; i < modes.size(); ++i) {
    const auto& m = modes[i];
    const std::string name = PlatformModeName(m.mode);
    const bool fault = m.fault_bits != 0;
    marks << "set arrow from " << m.platform_time << ", graph 0 to " << m.platform_time
          << ", graph 1 nohead dt 2 lw 1.5 lc rgb '" << (fault ? "red" : "gray40") << "'\n";
    char faults[32] = "";
    if (fault) std::snprintf(faults, sizeof faults, " (faults 0x%x)", m.fault_bits);
    marks << "set label " << GnuplotQuote(name + faults) << " at " << m.platform_time
          << ", graph 0.98 rotate by 90 right offset -0.8,0 font ',9' tc rgb '"
          << (fault ? "red" : "gray30") << "'\n";
  }
  const std::string mark_text = marks.str();
  const std::string clear = "unset arrow\nunset label\n";
  std::vector<std::string> pngs;
  auto figure = [&](const std::string& name) {
    const std::string png = dir + "/" + prefix + "_" + name + ".png";
    pngs.push_back(png);
    gp << "\nset output " << GnuplotQuote(png) << "\n";
  };
  auto col = [](int c) { return "$" + std::to_string(c); };
  auto bare = [&](int c) { return "(" + col(c) + ")"; };
  auto when = [&](int flag, const std::string& expr) {
    return "(" + col(flag) + " == 1 ? " + expr + " : 1/0)";
  };
  const auto& axes = kPoseAxisNames;

  // 1. Reference and actual x, y, z.
  figure("position");
  gp << "set multiplot layout 3,1 title " << GnuplotQuote(title + ": reference and actual position")
     << "\n";
  for (int i = 0; i < 3; ++i) {
    gp << clear << mark_text << "set ylabel " << GnuplotQuote(std::string(axes[i]) + " (m)") << "\n"
       << (i == 2 ? "set xlabel 'platform time (s)'\n" : "unset xlabel\n")
       << "plot data using 1:" << when(kHasRef, col(kRef + i))
       << " with lines lw 2 dt 2 lc rgb 'black' title 'reference', "
       << "data using 1:" << bare(kPose + i)
       << " with lines lw 1.5 lc rgb '#1f77b4' title 'actual (forward kinematics)'\n";
  }
  gp << "unset multiplot\n";

  // 2. Tracking errors: the whole run, then the metrics window (after the initial transient).
  auto errors = [&](const std::string& name, const std::string& what, double from) {
    figure(name);
    const std::string range =
        from > 0 ? "set xrange [" + std::to_string(from) + ":*]\n" : "set xrange [*:*]\n";
    gp << "set multiplot layout 2,1 title "
       << GnuplotQuote(title + ": tracking error e = P - P_d" + what) << "\n"
       << range << clear << mark_text << "unset xlabel\nset ylabel 'position error (mm)'\n"
       << "plot ";
    for (int i = 0; i < 3; ++i) {
      gp << (i ? ", " : "") << "data using 1:" << when(kHasStatus, col(kError + i) + "*1000")
         << " with lines lw 1.5 title " << GnuplotQuote(std::string("e ") + axes[i]);
    }
    gp << "\n"
       << clear << mark_text
       << "set xlabel 'platform time (s)'\nset ylabel 'angle error (mrad)'\nplot ";
    for (int i = 3; i < 6; ++i) {
      gp << (i > 3 ? ", " : "") << "data using 1:" << when(kHasStatus, col(kError + i) + "*1000")
         << " with lines lw 1.5 title " << GnuplotQuote(std::string("e ") + axes[i]);
    }
    gp << "\nunset multiplot\nset xrange [*:*]\n";
  };
  errors("tracking_error", "", 0.0);
  if (window_start > t_first && window_start < t_last) {
    char what[64];
    std::snprintf(what, sizeof what, ", t >= %.1f s", window_start);
    errors("tracking_error_window", what, window_start);
  }

  // 3. Leg lengths, 4. leg forces, 5. sliding variables.
  struct Six {
    const char* name;
    std::string title, ylabel;
    int first, flag;
    const char* label;
  };
  const Six six[3] = {
      {"leg_lengths", title + ": leg lengths (encoders)", "leg length (m)", kLegLength, 0, "L_%d"},
      {"leg_forces", title + ": commanded leg forces", "leg force (N)", kCommand, kHasCommand,
       "F_%d"},
      {"sliding", title + ": sliding variables s = Lambda e + de/dt",
       "s (m/s for x y z, rad/s for angles)", kSliding, kHasStatus, "s %s"},
  };
  for (const Six& f : six) {
    figure(f.name);
    gp << clear << mark_text << "set title " << GnuplotQuote(f.title) << "\nset ylabel "
       << GnuplotQuote(f.ylabel) << "\nset xlabel 'platform time (s)'\nplot ";
    for (int i = 0; i < 6; ++i) {
      char label[16];
      if (f.label[0] == 's') {
        std::snprintf(label, sizeof label, "s %s", axes[i]);
      } else {
        std::snprintf(label, sizeof label, f.label, i + 1);
      }
      const std::string y = f.flag ? when(f.flag, col(f.first + i)) : bare(f.first + i);
      gp << (i ? ", " : "") << "data using 1:" << y << " with lines lw 1.2 title "
         << GnuplotQuote(label);
    }
    gp << "\nunset title\n";
  }
  gp << "unset output\n";
  RunGnuplotScript(dir + "/" + prefix + ".gp", gp.str());
  return pngs;
}

}  // namespace stewart::telemetry
