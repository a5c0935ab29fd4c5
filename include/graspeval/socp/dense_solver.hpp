// graspeval::socp::DenseSolver: an interior-point method for small SOCPs (a
// grasp's required-force or force-closure problem: tens of variables and cone
// rows), where the sparse Solver's per-iteration machinery (equilibration,
// sparse LDL' with its slot maps, refinement) costs more than the arithmetic.
//
// Same Problem, Settings and Result as Solver (solver.hpp). The method:
//   1. the equalities A x = b are eliminated once per Setup/Update: a QR
//      factorisation of A' with column pivoting gives x = x0 + N u with N an
//      orthonormal basis of the null space of A (rank-deficient A allowed; an
//      inconsistent b is reported as primal infeasible with its certificate);
//   2. the reduced problem  min (N'c)'u  s.t.  (h - G x0) - (G N) u in K  runs
//      the homogeneous self-dual embedding with Nesterov-Todd scaling and
//      Mehrotra's predictor-corrector, as Solver does; each Newton system is
//      solved through a Householder QR of W^-1 G N (the normal equations'
//      factor without squaring their condition number);
//   3. x, s, z and y (y from the least-squares solve of A'y = -(c + G'z)) are
//      returned on the original problem, and the status is judged by the
//      residuals recomputed there, exactly as Result documents.
// No equilibration: meant for problems whose rows are within a few orders of
// magnitude of each other. A caller that needs a verdict on anything harder
// should fall back to Solver whenever the status is not kSolved or
// kPrimalInfeasible (mechanics::MetricsWorkspace does).
//
// Settings used: max_iterations, max_time_s, tol_gap_abs, tol_gap_rel,
// tol_feas, tol_infeas, tol_almost_factor, static_regularization. Not
// thread-safe: one DenseSolver per thread.
#pragma once

#include <memory>

#include "graspeval/socp/solver.hpp"

namespace graspeval::socp {

class DenseSolver {
 public:
  /// The largest problem the dense method takes: n variables, m cone rows.
  static constexpr int kMaxVariables = 64;
  static constexpr int kMaxConeRows = 512;
  /// True when `problem` is within kMaxVariables and kMaxConeRows.
  static bool Suits(const Problem& problem);

  explicit DenseSolver(Settings settings = {});
  ~DenseSolver();
  DenseSolver(DenseSolver&&) noexcept;
  DenseSolver& operator=(DenseSolver&&) noexcept;
  DenseSolver(const DenseSolver&) = delete;
  DenseSolver& operator=(const DenseSolver&) = delete;

  /// Throws std::invalid_argument on dimension mismatch, NaN/Inf, bad cone
  /// sizes, or a problem larger than Suits() allows.
  void Setup(const Problem& problem);
  /// True when `problem` has the sizes and cones of the last Setup (the
  /// patterns of A and G do not matter to the dense method).
  bool SameShape(const Problem& problem) const;
  /// A problem of the same shape (else std::invalid_argument); allocates nothing.
  void Update(const Problem& problem);
  Result Solve();
  const Settings& settings() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace graspeval::socp
