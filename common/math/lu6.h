#pragma once

// LU factorisation with partial pivoting of a 6×6 matrix, written out for the hot paths
// (forward kinematics, J⁻ᵀ in the controller, Ṗ = J⁻¹·L̇). Eigen's PartialPivLU is generic
// over sizes; this one costs about a third of it for 6×6 (tests/bench/model_bench).
// Cross-checked against Eigen's PartialPivLU in tests/unit/lu6_test.cc.

#include <algorithm>
#include <cmath>
#include <utility>

#include "common/math/types.h"

namespace stewart {

class Lu6 {
 public:
  // Factors A; returns PivotRatio().
  double Factor(const Matrix6d& A) {
    for (int i = 0; i < 6; ++i) {
      for (int j = 0; j < 6; ++j) a_[i][j] = A(i, j);
      perm_[i] = i;
    }
    EliminateColumn<0>();
    return PivotRatio();
  }

  // min |U_kk| / max |U_kk|: 0 for a singular matrix, a cheap conditioning indicator.
  double PivotRatio() const {
    double lo = std::abs(a_[0][0]), hi = lo;
    for (int k = 1; k < 6; ++k) {
      const double v = std::abs(a_[k][k]);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    return hi > 0.0 ? lo / hi : 0.0;
  }

  // x with Aᵀ·x = b, from the same factors: P·A = L·U, so Aᵀ = Uᵀ·Lᵀ·P; solve Uᵀ·y = b
  // (forward), Lᵀ·z = y (backward, unit diagonal), x = Pᵀ·z.
  Vector6d SolveTransposed(const Vector6d& b) const {
    double z[6];
    for (int i = 0; i < 6; ++i) {
      double v = b[i];
      for (int j = 0; j < i; ++j) v -= a_[j][i] * z[j];
      z[i] = v / a_[i][i];
    }
    for (int i = 4; i >= 0; --i) {
      for (int j = i + 1; j < 6; ++j) z[i] -= a_[j][i] * z[j];
    }
    Vector6d x;
    for (int i = 0; i < 6; ++i) x[perm_[i]] = z[i];
    return x;
  }

  // x with A·x = b.
  Vector6d Solve(const Vector6d& b) const {
    double x[6];
    for (int i = 0; i < 6; ++i) x[i] = b[perm_[i]];
    for (int i = 1; i < 6; ++i) {
      for (int j = 0; j < i; ++j) x[i] -= a_[i][j] * x[j];
    }
    for (int i = 5; i >= 0; --i) {
      for (int j = i + 1; j < 6; ++j) x[i] -= a_[i][j] * x[j];
      x[i] /= a_[i][i];
    }
    return Vector6d(x[0], x[1], x[2], x[3], x[4], x[5]);
  }

 private:
  // Column k of the elimination: the pivot (the largest |a_ik|, i >= k) swapped to row k, the
  // rows below it reduced; then column k + 1. A template per column, so that every loop has
  // constant bounds and the compiler writes the whole factorisation out (the same operations in
  // the same order as the loop over k: bit for bit the same factors).
  template <int k>
  void EliminateColumn() {
    int p = k;
    double best = std::abs(a_[k][k]);
    for (int i = k + 1; i < 6; ++i) {
      const double v = std::abs(a_[i][k]);
      if (v > best) {
        best = v;
        p = i;
      }
    }
    if (p != k) {
      for (int j = 0; j < 6; ++j) std::swap(a_[p][j], a_[k][j]);
      std::swap(perm_[p], perm_[k]);
    }
    const double pivot = a_[k][k];
    if (pivot != 0.0) {  // singular otherwise; PivotRatio() reports 0
      const double inv = 1.0 / pivot;
      for (int i = k + 1; i < 6; ++i) {
        const double l = a_[i][k] * inv;
        a_[i][k] = l;
        for (int j = k + 1; j < 6; ++j) a_[i][j] -= l * a_[k][j];
      }
    }
    if constexpr (k < 5) EliminateColumn<k + 1>();
  }

  double a_[6][6];  // row-major L (unit diagonal, below) and U (on and above)
  int perm_[6];     // row i of P·A is row perm_[i] of A
};

}  // namespace stewart
