#pragma once

// Smooth blends between references: the mode changes of the plant and of the cueing.

#include "common/trajectory/reference.h"

namespace stewart {

// Quintic smoothstep σ(u) = 10u³ − 15u⁴ + 6u⁵ on [0, 1] with its first two derivatives in u;
// σ', σ'' vanish at both ends, so a blend starts and ends with continuous acceleration.
struct Smoothstep {
  double value, d1, d2;
};
Smoothstep CalcSmoothstep(double u);

// from + σ(u)·(to − from) with u = (t − t0)/duration, derivatives by the chain rule (both
// references may move). u is clamped to [0, 1].
PoseReference BlendReferences(const PoseReference& from, const PoseReference& to, double t,
                              double t0, double duration);

// A still reference at `pose`.
PoseReference StillReference(const Vector6d& pose);

}  // namespace stewart
