#include "common/geometry/platform_geometry.h"

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace stewart {

PlatformGeometry MakeSixThreeGeometry(const SixThreeLayout& layout) {
  PlatformGeometry g;
  constexpr double kThird = 2.0 * std::numbers::pi / 3.0;
  for (int k = 0; k < 3; ++k) {
    const double centre = kThird * k;
    const Eigen::Vector3d p(layout.platform_radius * std::cos(centre),
                            layout.platform_radius * std::sin(centre), 0.0);
    for (int side = 0; side < 2; ++side) {
      const double a = centre + (side == 0 ? -1.0 : 1.0) * layout.base_half_angle;
      const int leg = 2 * k + side;
      g.p_BoBi_B.row(leg) << layout.base_radius * std::cos(a), layout.base_radius * std::sin(a),
          0.0;
      g.p_PoPi_P.row(leg) = p.transpose();
    }
  }
  g.leg_length_min = layout.leg_length_min;
  g.leg_length_max = layout.leg_length_max;
  g.neutral_pose << 0.0, 0.0, layout.nominal_height, 0.0, 0.0, 0.0;
  g.envelope = MakeDefaultEnvelope(layout.nominal_height);
  g.fk_domain.min << -1.5, -1.5, 0.0, -1.2, -1.2, -std::numbers::pi;
  g.fk_domain.max << 1.5, 1.5, 2.0 * layout.leg_length_max, 1.2, 1.2, std::numbers::pi;
  return g;
}

PoseBounds MakeDefaultEnvelope(double nominal_height) {
  PoseBounds b;
  b.min << -0.4, -0.4, nominal_height - 0.25, -0.45, -0.45, -0.5;
  b.max << 0.4, 0.4, nominal_height + 0.25, 0.45, 0.45, 0.5;
  return b;
}

namespace {

[[noreturn]] void Fail(const std::string& what) {
  throw std::invalid_argument("platform geometry: " + what);
}

double NeutralLegLength(const PlatformGeometry& g, int leg) {
  const Eigen::Vector3d c = g.neutral_pose.head<3>();
  // Neutral orientation is level, so R_BP = I.
  return (c + g.p_PoPi_P.row(leg).transpose() - g.p_BoBi_B.row(leg).transpose()).norm();
}

}  // namespace

void ValidateGeometry(const PlatformGeometry& g) {
  for (int i = 0; i < kNumLegs; ++i) {
    if (!g.p_BoBi_B.row(i).allFinite() || !g.p_PoPi_P.row(i).allFinite()) {
      Fail("joint coordinates of leg " + std::to_string(i) + " are not finite");
    }
  }
  if (!(std::isfinite(g.leg_length_min) && std::isfinite(g.leg_length_max) &&
        g.leg_length_min > 0.0 && g.leg_length_min < g.leg_length_max)) {
    std::ostringstream os;
    os << "leg length limits [" << g.leg_length_min << ", " << g.leg_length_max
       << "] m must satisfy 0 < min < max";
    Fail(os.str());
  }
  if (!g.neutral_pose.allFinite()) Fail("neutral pose is not finite");
  for (int i = 0; i < kNumLegs; ++i) {
    const double L = NeutralLegLength(g, i);
    if (L < g.leg_length_min || L > g.leg_length_max) {
      std::ostringstream os;
      os << "leg " << i << " is " << L << " m long at the neutral pose, outside its stroke ["
         << g.leg_length_min << ", " << g.leg_length_max << "] m";
      Fail(os.str());
    }
  }
  if (!(g.envelope.min.array() < g.envelope.max.array()).all()) {
    Fail("envelope min must be below max on every axis");
  }
  if (!g.envelope.Contains(g.neutral_pose)) Fail("neutral pose lies outside the envelope");
  if (!(g.fk_domain.min.array() <= g.envelope.min.array()).all() ||
      !(g.fk_domain.max.array() >= g.envelope.max.array()).all()) {
    Fail("envelope must lie inside the forward-kinematics domain");
  }
  if (g.fk_domain.max[kPitch] >= 1.5 || g.fk_domain.min[kPitch] <= -1.5) {
    Fail("pitch bounds must stay clear of ±π/2, where the Euler-angle rates are singular");
  }
}

}  // namespace stewart
