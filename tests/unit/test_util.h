#pragma once

#include <random>

#include "common/geometry/platform_geometry.h"
#include "common/kinematics/kinematics.h"
#include "common/math/types.h"

namespace stewart::testing {

// A random pose inside a box around [0 0 h 0 0 0] (fixed seed from the caller's generator).
inline Vector6d RandomPose(std::mt19937& rng, double h = 0.55, double dx = 0.25, double dz = 0.15,
                           double angle = 0.35) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Vector6d p;
  p << dx * u(rng), dx * u(rng), h + dz * u(rng), angle * u(rng), angle * u(rng), angle * u(rng);
  return p;
}

// A random pose of RandomPose's box whose legs are all inside their stroke (rejection).
inline Vector6d RandomPoseInStroke(std::mt19937& rng, const PlatformGeometry& g, double dx = 0.25,
                                   double dz = 0.15, double angle = 0.35) {
  for (;;) {
    const Vector6d p = RandomPose(rng, g.neutral_pose[kZ], dx, dz, angle);
    const Vector6d L = CalcLegLengths(g, p);
    if (L.minCoeff() >= g.leg_length_min && L.maxCoeff() <= g.leg_length_max) return p;
  }
}

inline Vector6d RandomVector(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  Vector6d v;
  for (int i = 0; i < 6; ++i) v[i] = u(rng);
  return v;
}

}  // namespace stewart::testing
