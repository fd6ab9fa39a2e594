#pragma once

// IDL fixed arrays <-> Eigen vectors. Services use these in their translators.

#include <Eigen/Core>

#include "common/math/types.h"

namespace stewart::dds {

inline Vector6d FromIdl6(const double (&a)[6]) { return Eigen::Map<const Vector6d>(a); }
inline Eigen::Vector3d FromIdl3(const double (&a)[3]) {
  return Eigen::Map<const Eigen::Vector3d>(a);
}
inline void ToIdl(const Vector6d& v, double (&a)[6]) {
  Eigen::Map<Vector6d> out(a);
  out = v;
}
inline void ToIdl(const Eigen::Vector3d& v, double (&a)[3]) {
  Eigen::Map<Eigen::Vector3d> out(a);
  out = v;
}

}  // namespace stewart::dds
