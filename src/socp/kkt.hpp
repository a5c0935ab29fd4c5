// The KKT system of graspeval::socp's interior-point method:
//   [[d I, A', G'], [A, -d I, 0], [G, 0, -W'W - d I]]
// with the W'W block of a cone larger than Settings::dense_cone_max_size
// expanded sparsely by two extra rows (see SocExpansion in internal.hpp).
// KktSystem owns everything between the iterates and the factorisation: the
// assembly into slots precomputed once by Analyze() (AMD ordering, permuted
// upper triangle), static and dynamic regularisation, the LDL' factorisation
// and iterative refinement. The solver sees only right-hand sides and
// solutions in the unpermuted (x, y, z) blocks, so another factorisation can
// replace SparseLdl behind this class.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "graspeval/socp/solver.hpp"
#include "socp/cones.hpp"
#include "socp/internal.hpp"

namespace graspeval::socp::internal {

class KktSystem {
 public:
  /// Symbolic analysis for the pattern of As and Gs (n columns, p and m rows)
  /// and the cones: the layout, AMD ordering, slot maps and elimination tree.
  void Analyze(const SparseMatrix& As, const SparseMatrix& Gs, const ConeSet& cones,
               const Settings& settings);

  int size() const { return kkt_n_; }
  int nonzeros() const { return static_cast<int>(kx_.size()); }
  int factor_nonzeros() const { return ldl_.FactorNonzeros(); }
  /// True when some cone's scaling is expanded (extra rows).
  bool any_expanded() const { return any_expanded_; }
  /// True for the second-order cones whose scaling is expanded, by cone index.
  bool expanded(int cone) const { return soc_slots_[cone].expanded; }

  /// Back to Settings::static_regularization (the level raised by Factor()
  /// holds for the rest of a solve only).
  void ResetStaticRegularization();
  /// The A and G blocks and the regularised diagonal of the x and y blocks.
  void WriteStaticValues(const SparseMatrix& As, const SparseMatrix& Gs);
  /// The -W'W block of the current scaling of `cones` (or -I when identity).
  /// The refinement's exact cone residual uses that scaling too, so `cones`
  /// must stay unchanged until the next call.
  void WriteScalingValues(const ConeSet& cones, bool identity);
  /// Numeric factorisation; on pivot growth raises the static regularisation
  /// and tries again. False when every attempt failed.
  bool Factor();

  /// K [ox; oy; oz] = [bx; by; bz], refined when `refine`.
  void Solve(const Eigen::VectorXd& bx, const Eigen::VectorXd& by, const Eigen::VectorXd& bz,
             Eigen::VectorXd& ox, Eigen::VectorXd& oy, Eigen::VectorXd& oz, bool refine);
  /// Two systems with the same factorisation, one pass over L for both. The
  /// first one's right-hand side and solution are kept as the fixed system's.
  void SolvePair(const Eigen::VectorXd& bx1, const Eigen::VectorXd& by1, const Eigen::VectorXd& bz1,
                 Eigen::VectorXd& ox1, Eigen::VectorXd& oy1, Eigen::VectorXd& oz1, bool refine1,
                 const Eigen::VectorXd& bx2, const Eigen::VectorXd& by2, const Eigen::VectorXd& bz2,
                 Eigen::VectorXd& ox2, Eigen::VectorXd& oy2, Eigen::VectorXd& oz2, bool refine2);
  /// Loads the right-hand side of the fixed system, which does not change
  /// during a solve.
  void LoadFixedRhs(const Eigen::VectorXd& bx, const Eigen::VectorXd& by,
                    const Eigen::VectorXd& bz);
  /// Solves the fixed system into (ox1, oy1, oz1) and a second system, in one
  /// pass; neither is refined.
  void SolveFixedAndSecond(Eigen::VectorXd& ox1, Eigen::VectorXd& oy1, Eigen::VectorXd& oz1,
                           const Eigen::VectorXd& bx2, const Eigen::VectorXd& by2,
                           const Eigen::VectorXd& bz2, Eigen::VectorXd& ox2, Eigen::VectorXd& oy2,
                           Eigen::VectorXd& oz2);
  /// Refines d = d0 + dtau d1, d0 the last Solve() and d1 the fixed system's
  /// solution, against its right-hand side r0 + dtau r1 (one refinement instead
  /// of one per system), into (ox, oy, oz).
  void RefineCombination(double dtau, Eigen::VectorXd& ox, Eigen::VectorXd& oy,
                         Eigen::VectorXd& oz);

 private:
  // Where one second-order cone's scaling block sits in the KKT matrix.
  struct SocSlots {
    bool expanded = false;
    int extra = -1;       // KKT index of the v row (u row is extra + 1)
    int dense_slot = -1;  // first of the size*(size-1)/2 off-diagonal slots
    int vec_slot = -1;    // first of the 2*size expansion slots (v then u)
  };

  void ScaleStaticRegularization(double factor);
  void LoadRhs(const Eigen::VectorXd& bx, const Eigen::VectorXd& by, const Eigen::VectorXd& bz,
               double* rhs) const;
  void UnloadSolution(const double* sol, Eigen::VectorXd& ox, Eigen::VectorXd& oy,
                      Eigen::VectorXd& oz) const;
  // Copies the loaded right-hand sides of the fixed and the second system into
  // their solutions and solves both in one pass over L.
  void SolveLoadedPair();
  void Refine(const double* rhs, double* sol);
  // Replaces, in the residual res of the expanded KKT system at sol, each large
  // cone's expanded terms by the exact scaling -W'W applied as an operator, and
  // zeroes the residual of the extra rows: refinement then converges to the
  // solution of the unexpanded system, which the expansion only approximates
  // near the cone boundary (cancellation in D + u u' - v v').
  void ExactConeResidual(const double* sol, double* res);

  Settings settings_;
  int n_ = 0, p_ = 0, m_ = 0;
  int nonneg_ = 0;
  std::vector<SocSlots> soc_slots_;  // per second-order cone
  bool any_expanded_ = false;
  const ConeSet* scaling_ = nullptr;        // the cones of the last WriteScalingValues()
  std::vector<double> cone_in_, cone_out_;  // one large cone's entries (work)

  // Upper triangle of the permuted matrix in CSC, and the slot maps.
  int kkt_n_ = 0;
  std::vector<int> kp_, ki_;
  std::vector<double> kx_;
  std::vector<int> perm_, pinv_;
  std::vector<int8_t> sign_;   // per permuted row
  std::vector<double> reg_;    // static regularisation per permuted row (current level)
  std::vector<char> reg_row_;  // rows that take static regularisation
  double reg_level_ = 0.0;
  std::vector<int> slot_a_, slot_g_, slot_diag_, slot_dense_, slot_vec_;
  SparseLdl ldl_;

  // Right-hand sides and solutions (permuted). _f: the fixed system's.
  std::vector<double> rhs_, sol_, rhs_f_, sol_f_, rhs2_, sol2_, res_, corr_;
};

}  // namespace graspeval::socp::internal
