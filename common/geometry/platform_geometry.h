#pragma once

// Geometry of a 6-3 Gough-Stewart platform: six base joints B_i, three platform joints each
// shared by two legs. Frames (docs/model.md):
//   B  base frame: origin Bo at the centre of the base-joint plane, z up.
//   P  platform frame: origin Po at the centre of the platform-joint plane, which is also the
//      platform's centre of mass. A payload whose centre of mass is elsewhere is modelled by
//      placing Po at the centre of mass and giving the joints a z offset in p_PoPi_P, or, in
//      the true plant, by PlantModel::payload (common/plant/platform_plant.h).
// Leg i runs from B_i to P_i; its platform joint is P_{i/2} for the 6-3 layout.

#include <array>
#include <numbers>
#include <string>

#include <Eigen/Core>

#include "common/math/types.h"

namespace stewart {

// The six legs' 3-vectors, leg i in row i: column-major, so each coordinate of the six legs
// is contiguous and the kinematics run over the legs two at a time (structure of arrays).
using LegVectors = Eigen::Matrix<double, kNumLegs, 3>;

// Axis-aligned bounds on the pose P = [x y z roll pitch yaw] (m, rad).
struct PoseBounds {
  Vector6d min;
  Vector6d max;
  bool Contains(const Vector6d& pose) const {
    return (pose.array() >= min.array()).all() && (pose.array() <= max.array()).all();
  }
};

struct PlatformGeometry {
  LegVectors p_BoBi_B;           // row i: base joint of leg i, in B (m)
  LegVectors p_PoPi_P;           // row i: platform joint of leg i, in P (m)
  double leg_length_min = 0.50;  // stroke limits (m)
  double leg_length_max = 1.30;
  Vector6d neutral_pose;  // parked/neutral pose, [0 0 h 0 0 0] by default
  // Motion envelope: what cueing may command (m, rad).
  PoseBounds envelope;
  // Domain in which forward kinematics may search; an iterate outside it is a failure.
  PoseBounds fk_domain;
};

// Parameters of the symmetric 6-3 layout. Base joints at 120°·k ± base_half_angle on
// base_radius; platform joints at 120°·k on platform_radius, each shared by the two legs whose
// base joints flank it.
struct SixThreeLayout {
  double base_radius = 1.0;                         // m
  double base_half_angle = std::numbers::pi / 4.0;  // rad (45°)
  double platform_radius = 0.6;                     // m
  double nominal_height = 0.55;                     // m (paper Table I, h)
  double leg_length_min = 0.50;                     // m
  double leg_length_max = 1.30;                     // m
};

PlatformGeometry MakeSixThreeGeometry(const SixThreeLayout& layout);

// Default envelope around a neutral height h: ±0.4 m in x and y, h-0.25 .. h+0.25 m in z,
// ±0.45 rad in roll and pitch, ±0.5 rad in yaw.
PoseBounds MakeDefaultEnvelope(double nominal_height);

// Throws std::invalid_argument naming the problem when the geometry cannot work: non-finite
// joints, stroke limits out of order, neutral pose with legs outside their stroke, envelope
// not inside the FK domain. (The Jacobian's conditioning is checked by
// ValidatePlatformKinematics in common/kinematics.)
void ValidateGeometry(const PlatformGeometry& geometry);

}  // namespace stewart
