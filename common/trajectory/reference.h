#pragma once

#include "common/math/types.h"

namespace stewart {

// A platform reference: P_d with the derivatives the controller's feedforward needs.
struct PoseReference {
  Vector6d pose = Vector6d::Zero();       // P_d (m, rad)
  Vector6d pose_dot = Vector6d::Zero();   // Ṗ_d (m/s, rad/s)
  Vector6d pose_ddot = Vector6d::Zero();  // P̈_d (m/s², rad/s²)
};

// The reference `r` carried `dt` seconds on at constant acceleration (dt may be negative):
// P + Ṗ·dt + P̈·dt²/2, Ṗ + P̈·dt, P̈. What the controller and the plant's ride-through use
// when the reference for a state has not arrived and the newest is at most
// service.reference_max_age away.
inline PoseReference ExtrapolateReference(const PoseReference& r, double dt) {
  PoseReference out;
  out.pose = r.pose + r.pose_dot * dt + r.pose_ddot * (0.5 * dt * dt);
  out.pose_dot = r.pose_dot + r.pose_ddot * dt;
  out.pose_ddot = r.pose_ddot;
  return out;
}

}  // namespace stewart
