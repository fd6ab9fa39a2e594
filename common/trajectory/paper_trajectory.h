#pragma once

// The reference of the paper's experiment (section IV):
//   x = r·cos ωt,  y = r·sin ωt,  z = h + a·sin ωt,  angles 0
// with r = 0.3 m, h = 0.55 m, a = 0.2 m, ω = 1 rad/s. The paper prints z = 0.2 + 0.55·sin ωt,
// which swings z from −0.35 m to 0.75 m and would drive the platform through its own base
// (and contradicts its own nominal height h = 0.55 m and median position [0 0 0.55 0 0 0]);
// the project reads the two constants as swapped (docs/model.md).

#include "common/trajectory/reference.h"

namespace stewart {

struct PaperTrajectory {
  double omega = 1.0;            // rad/s
  double radius = 0.3;           // m, x-y circle
  double centre_height = 0.55;   // m
  double heave_amplitude = 0.2;  // m
};

PoseReference CalcPaperReference(const PaperTrajectory& trajectory, double t);

}  // namespace stewart
