#pragma once

#include "common/math/types.h"

namespace stewart {

// A platform reference: P_d with the derivatives the controller's feedforward needs.
struct PoseReference {
  Vector6d pose = Vector6d::Zero();       // P_d (m, rad)
  Vector6d pose_dot = Vector6d::Zero();   // Ṗ_d (m/s, rad/s)
  Vector6d pose_ddot = Vector6d::Zero();  // P̈_d (m/s², rad/s²)
};

}  // namespace stewart
