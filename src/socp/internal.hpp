// Internal pieces of graspeval::socp exposed to the tests: the sparse LDL'
// factorisation with dynamic regularisation and the second-order cone helpers.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace graspeval::socp::internal {

/// Sparse expansion of one second-order cone's NT scaling: for the normalised
/// scaling point wbar = (w0, r * what) with w0^2 - r^2 = 1 and ||what|| = 1,
///   2 wbar wbar' - J = D + u u' - v v',  D = diag(d1, 1, ..., 1),
///   u = u0 e0 + u1 what,  v = v0 e0 + v1 what,
/// with D - v v' positive definite, so that the expanded KKT block
///   [[-eta^2 D, eta^2 v, eta^2 u], [eta^2 v', -eta^2, 0], [eta^2 u', 0, eta^2]]
/// keeps the quasi-definite sign pattern (negative: cone rows and the v row;
/// positive: the u row) and its Schur complement is -W'W.
struct SocExpansion {
  double d1 = 1.0;
  double u0 = 0.0, u1 = 0.0;
  double v0 = 0.0, v1 = 0.0;
};
SocExpansion ComputeSocExpansion(double w0, double r);

/// Max step alpha >= 0 keeping u + alpha du in the cone (u strictly inside);
/// returns +infinity when the ray never leaves the cone. size 1 is R+.
/// Inline: the step rule calls it for every cone several times an iteration.
inline double MaxStepSoc(const double* u, const double* du, int size) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (size == 1) return du[0] < 0.0 ? -u[0] / du[0] : kInf;
  // f(alpha) = a alpha^2 + 2 b alpha + c: the cone's J-norm along the ray.
  double a = du[0] * du[0], b = u[0] * du[0], c = u[0] * u[0];
  if (size == 3) {  // friction cones, unrolled
    a -= du[1] * du[1] + du[2] * du[2];
    b -= u[1] * du[1] + u[2] * du[2];
    c -= u[1] * u[1] + u[2] * u[2];
  } else {
    for (int i = 1; i < size; ++i) {
      a -= du[i] * du[i];
      b -= u[i] * du[i];
      c -= u[i] * u[i];
    }
  }
  if (c <= 0.0) return 0.0;
  double best = kInf;
  if (a == 0.0) {
    if (b < 0.0) best = -c / (2.0 * b);
  } else {
    const double disc = b * b - a * c;
    if (disc >= 0.0) {
      const double q = -(b + std::copysign(std::sqrt(disc), b));
      const double r1 = q / a;
      const double r2 = q != 0.0 ? c / q : kInf;
      if (r1 > 0.0) best = std::min(best, r1);
      if (r2 > 0.0) best = std::min(best, r2);
    }
  }
  // The t-component must stay non-negative too (the other sheet of f = 0).
  if (du[0] < 0.0) best = std::min(best, -u[0] / du[0]);
  return best;
}

/// Up-looking sparse LDL' of a symmetric matrix given by its upper triangle in
/// CSC form (already permuted). The elimination tree and column counts come
/// from SuiteSparse LDL's symbolic analysis, done once in Analyze().
class SparseLdl {
 public:
  void Analyze(int n, const std::vector<int>& col_ptr, const std::vector<int>& row_idx);
  /// Numeric factorisation. sign[k] is the expected sign of pivot k (+1/-1):
  /// a pivot with sign[k] * d <= eps becomes sign[k] * delta. Returns the number
  /// of such bumped pivots, or -1 if a pivot is not finite or grew beyond 1e30
  /// (then raise the regularisation and factor again).
  int Factor(const std::vector<double>& values, const std::vector<int8_t>& sign, double eps,
             double delta);
  /// x <- (L D L')^{-1} x in place.
  void Solve(double* x) const;
  /// Solve() for two right-hand sides in one pass over L.
  void Solve2(double* x, double* y) const;
  int n() const { return n_; }
  int FactorNonzeros() const { return n_ == 0 ? 0 : lp_[n_]; }

 private:
  int n_ = 0;
  const std::vector<int>* ap_ = nullptr;
  const std::vector<int>* ai_ = nullptr;
  std::vector<int> lp_, parent_, lnz_, flag_, pattern_, li_;
  std::vector<int> row_ptr_, row_pattern_, row_slot_;  // per row of L: columns and slots
  std::vector<double> lx_, d_, dinv_, y_;  // dinv_: 1 / d_
  typedef double Pair __attribute__((vector_size(16)));  // GCC/Clang vector extension
  mutable std::vector<Pair> xy_;  // Solve2's interleaved right-hand sides
};

}  // namespace graspeval::socp::internal
