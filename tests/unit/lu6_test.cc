// The hand-written 6×6 LU (common/math/lu6.h) against Eigen's PartialPivLU on random
// matrices: the same solutions of A·x = b and Aᵀ·x = b, and singular matrices reported by a
// zero pivot ratio.

#include "common/math/lu6.h"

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

}  // namespace
}  // namespace stewart
