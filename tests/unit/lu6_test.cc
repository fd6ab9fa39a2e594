// The hand-written 6×6 LU (common/math/lu6.h) against Eigen's PartialPivLU on random
// matrices: the same solutions of A·x = b and Aᵀ·x = b, and singular matrices reported by a
// zero pivot ratio; and AllFinite (common/math/types.h) against Eigen's allFinite.

#include "common/math/lu6.h"

#include <iterator>
#include <limits>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/LU>

namespace stewart {
namespace {

Matrix6d RandomMatrix(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  Matrix6d a;
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) a(i, j) = u(rng);
  }
  return a;
}

TEST(Lu6Test, SolvesAsEigensPartialPivLuOnRandomMatrices) {
  std::mt19937 rng(90);
  for (int n = 0; n < 2000; ++n) {
    const Matrix6d a = RandomMatrix(rng, n % 2 == 0 ? 1.0 : 1e3);
    const Vector6d b = RandomMatrix(rng, 1.0).col(0);
    Lu6 lu;
    ASSERT_GT(lu.Factor(a), 0.0);
    const Eigen::PartialPivLU<Matrix6d> reference(a);
    const Eigen::PartialPivLU<Matrix6d> transposed(a.transpose());
    const double cond_scale = (a.inverse().norm() * a.norm()) * 1e-13;
    const Vector6d x = lu.Solve(b);
    EXPECT_LT((x - reference.solve(b)).norm(), cond_scale * (1.0 + x.norm())) << n;
    EXPECT_LT((a * x - b).norm(), 1e-9 * a.norm() * (1.0 + x.norm())) << n;
    const Vector6d xt = lu.SolveTransposed(b);
    EXPECT_LT((xt - transposed.solve(b)).norm(), cond_scale * (1.0 + xt.norm())) << n;
    EXPECT_LT((a.transpose() * xt - b).norm(), 1e-9 * a.norm() * (1.0 + xt.norm())) << n;
  }
}

TEST(Lu6Test, PivotRatioIsZeroForSingularMatrices) {
  std::mt19937 rng(91);
  for (int n = 0; n < 200; ++n) {
    Matrix6d a = RandomMatrix(rng, 1.0);
    a.row(n % 6).setZero();  // rank 5
    Lu6 lu;
    EXPECT_LT(lu.Factor(a), 1e-12) << n;
    a = RandomMatrix(rng, 1.0);
    a.col(5) = 2.0 * a.col(1) - a.col(3);  // dependent columns
    EXPECT_LT(lu.Factor(a), 1e-12) << n;
  }
  Lu6 lu;
  EXPECT_EQ(lu.Factor(Matrix6d::Zero()), 0.0);
  EXPECT_EQ(lu.Factor(Matrix6d::Identity()), 1.0);
}

// AllFinite (common/math/types.h) says what Eigen's allFinite says, on vectors with NaN, ±inf,
// the largest and smallest doubles, subnormals and signed zeros in random places.
TEST(AllFiniteTest, AgreesWithEigenOnHostileVectors) {
  std::mt19937 rng(91);
  const double specials[] = {std::numeric_limits<double>::quiet_NaN(),
                             -std::numeric_limits<double>::quiet_NaN(),
                             std::numeric_limits<double>::infinity(),
                             -std::numeric_limits<double>::infinity(),
                             std::numeric_limits<double>::max(),
                             -std::numeric_limits<double>::max(),
                             std::numeric_limits<double>::min(),
                             std::numeric_limits<double>::denorm_min(),
                             -std::numeric_limits<double>::denorm_min(),
                             0.0,
                             -0.0,
                             1e308,
                             -1e-308};
  std::uniform_int_distribution<int> pick(0, static_cast<int>(std::size(specials)) - 1);
  std::uniform_int_distribution<int> how_many(0, 3), where(0, 5);
  std::uniform_real_distribution<double> u(-1e6, 1e6);
  int non_finite = 0;
  for (int n = 0; n < 20000; ++n) {
    Vector6d v;
    for (int i = 0; i < 6; ++i) v[i] = u(rng);
    for (int k = how_many(rng); k > 0; --k) v[where(rng)] = specials[pick(rng)];
    ASSERT_EQ(AllFinite(v), v.allFinite()) << v.transpose();
    const Eigen::Vector3d head = v.head<3>();
    ASSERT_EQ(AllFinite(head), head.allFinite()) << head.transpose();
    non_finite += v.allFinite() ? 0 : 1;
  }
  EXPECT_GT(non_finite, 5000);  // both answers were exercised
  EXPECT_LT(non_finite, 15000);
}

}  // namespace
}  // namespace stewart
