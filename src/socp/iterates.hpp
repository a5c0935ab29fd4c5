// The state of graspeval::socp's interior-point iterations, in the scaled
// space: the iterates of the homogeneous embedding, search directions, the
// residuals with their measures on the original scaling, and scratch vectors.
// All are sized once in Setup() so that Solve() allocates nothing.
#pragma once

#include <Eigen/Core>

#include <limits>
#include <utility>

#include "graspeval/socp/solver.hpp"
#include "socp/problem_data.hpp"

namespace graspeval::socp::internal {

/// The vectors (x, y, z, s) of an iterate or of a direction.
struct PrimalDual {
  Eigen::VectorXd x, y, z, s;
  void Resize(int n, int p, int m) {
    x.setZero(n);
    y.setZero(p);
    z.setZero(m);
    s.setZero(m);
  }
};

/// (x, y, z, s, tau, kappa) of the homogeneous self-dual embedding.
struct Iterates : PrimalDual {
  double tau = 1, kappa = 1;
};

/// A search direction (dx, dy, dz, ds, dtau, dkappa).
struct Direction : PrimalDual {
  double tau = 0, kappa = 0;
  void Swap(Direction& other) {
    x.swap(other.x);
    y.swap(other.y);
    z.swap(other.z);
    s.swap(other.s);
    std::swap(tau, other.tau);
    std::swap(kappa, other.kappa);
  }
};

/// The residuals of the embedding at an iterate,
///   rx = A'y + G'z + c tau,  ry = -A x + b tau,  rz = -G x + h tau - s,
/// and what the termination tests read of them, measured on the original
/// scaling (elementwise unscaling).
struct Residuals {
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  Eigen::VectorXd rx, ry, rz;
  // Relative primal and dual residuals, objectives and gap of x / tau, ...
  double pres = kInf, dres = kInf, pobj = 0, dobj = 0, gap = kInf;
  // ... and of the infeasibility certificates (+inf when there is none).
  double pinf = kInf, dinf = kInf;
  // Inner products of the measured iterate, reused by the step.
  double cx = 0.0, by = 0.0, hz = 0.0, sz = 0.0;
  // The linear residuals max(pres, dres) * tau, which an exact Newton step
  // scales by (1 - alpha (1 - sigma)).
  double lin_res = kInf;

  void Resize(int n, int p, int m) {
    rx.setZero(n);
    ry.setZero(p);
    rz.setZero(m);
  }
  /// The measures as before the first Measure() of a solve.
  void Reset() {
    pres = dres = gap = pinf = dinf = lin_res = kInf;
    pobj = dobj = 0.0;
    cx = by = hz = sz = 0.0;
  }
  /// The residual vectors and every measure at `it`.
  void Measure(const ProblemData& data, const Iterates& it);
  /// All residuals and the gap within the tolerances times factor.
  bool Converged(const Settings& settings, double factor) const;
  /// The largest relative residual or gap: the measure of the best iterate.
  double OptimalityScore() const;
  bool PrimalInfeasible(const Settings& settings, double factor, const Iterates& it) const {
    return pinf <= settings.tol_infeas * factor && it.tau < it.kappa;
  }
  bool DualInfeasible(const Settings& settings, double factor, const Iterates& it) const {
    return dinf <= settings.tol_infeas * factor && it.tau < it.kappa;
  }
};

/// Scratch vectors of one iteration (m-vectors unless named otherwise).
struct Workspace {
  Eigen::VectorXd ws1, ws2, ws3;           // products and scaled directions
  Eigen::VectorXd rhs_x, rhs_y, rhs_z;     // KKT right-hand sides (n, p, m)
  Eigen::VectorXd dsa, dza;                // affine W^{-1} ds and W dz
  Eigen::VectorXd cw1, cw2, cw3;           // the centrality corrector's
  Eigen::VectorXd zero_n, zero_p, neg_cs;  // constant right-hand side parts (n, p, n)
  void Resize(int n, int p, int m) {
    for (Eigen::VectorXd* v : {&ws1, &ws2, &ws3, &rhs_z, &dsa, &dza, &cw1, &cw2, &cw3})
      v->setZero(m);
    for (Eigen::VectorXd* v : {&rhs_x, &zero_n, &neg_cs}) v->setZero(n);
    for (Eigen::VectorXd* v : {&rhs_y, &zero_p}) v->setZero(p);
  }
};

}  // namespace graspeval::socp::internal
