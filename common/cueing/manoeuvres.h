#pragma once

// Canned flight manoeuvres as the aircraft's specific force and angular velocity at the
// pilot's reference point, in body axes (x forward, y right, z down; f = a − g, so level
// flight is [0 0 −g]). Deterministic (turbulence is a fixed sum of sines), for the host
// stand-in, the washout tests and the fidelity table. Pure.

#include <string>
#include <vector>

#include "common/cueing/washout.h"

namespace stewart {

enum class Manoeuvre { kTakeoff, kClimb, kCoordinatedTurn, kTurbulence, kTouchdown };

// "takeoff", "climb", "turn", "turbulence", "touchdown"; throws std::invalid_argument.
Manoeuvre ParseManoeuvre(const std::string& name);
const char* ToString(Manoeuvre m);
std::vector<std::string> ManoeuvreNames();

// Length of the manoeuvre (s); level flight before and after.
double ManoeuvreDuration(Manoeuvre m);

// The aircraft's motion t seconds into the manoeuvre (level flight outside [0, duration]).
VehicleMotionSample ManoeuvreAt(Manoeuvre m, double t, double gravity = kStandardGravity);

}  // namespace stewart
