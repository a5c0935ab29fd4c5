// graspeval::socp: a sparse primal-dual interior-point solver for second-order
// cone programs. Depends on Eigen and SuiteSparse only; knows nothing of grasps.
//
// Problem (primal):   minimize    c'x + objective_constant
//                     subject to  A x = b
//                                 h - G x in K
// Dual:               maximize    -b'y - h'z + objective_constant
//                     subject to  c + A'y + G'z = 0,  z in K
//
// K = R+^l x Q^q1 x ... x Q^qN with Q^q = {(t, u) in R x R^(q-1) : ||u|| <= t}.
// The rows of G and h are ordered as the cones: first the l nonnegative rows,
// then each second-order cone's rows (its first row is the cone's t).
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace graspeval::socp {

using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

/// The cone K = R+^nonneg x Q^soc[0] x ... x Q^soc[N-1].
struct Cones {
  int nonneg = 0;             ///< l: number of nonnegative-orthant rows
  std::vector<int> soc;       ///< size of each second-order cone (each >= 1)
  int Dimension() const;      ///< l + sum(soc)
};

/// One SOCP instance. A may have zero rows; G may have zero rows (then Cones is empty).
struct Problem {
  Eigen::VectorXd c;          ///< n
  SparseMatrix A;             ///< p x n
  Eigen::VectorXd b;          ///< p
  SparseMatrix G;             ///< m x n, m = cones.Dimension()
  Eigen::VectorXd h;          ///< m
  Cones cones;
  double objective_constant = 0.0;
};

/// What a solve ended with. Only kSolved and kAlmostSolved carry an optimal x.
enum class Status {
  kSolved,                    ///< all residuals and the gap within the tolerances
  kAlmostSolved,              ///< within the reduced ("almost") tolerances
  kPrimalInfeasible,          ///< certificate (y, z) with A'y + G'z = 0, b'y + h'z < 0
  kAlmostPrimalInfeasible,
  kDualInfeasible,            ///< certificate x with A x = 0, -G x in K, c'x < 0 (primal unbounded)
  kAlmostDualInfeasible,
  kMaxIterations,
  kMaxTime,
  kNumericalError,            ///< the KKT factorisation failed beyond repair
  kInsufficientProgress,      ///< iterations stalled before reaching a tolerance
};

/// "solved", "almost_solved", "primal_infeasible", "almost_primal_infeasible",
/// "dual_infeasible", "almost_dual_infeasible", "max_iterations", "max_time",
/// "numerical_error", "insufficient_progress".
std::string_view ToString(Status status);

/// Solver settings. Every field has its default here; Validate() throws
/// std::invalid_argument naming the first bad field.
struct Settings {
  int max_iterations = 100;                 ///< >= 1
  double max_time_s = std::numeric_limits<double>::infinity();  ///< > 0, wall-clock
  double tol_gap_abs = 1e-8;                ///< absolute duality gap, > 0
  double tol_gap_rel = 1e-8;                ///< relative duality gap, > 0
  double tol_feas = 1e-8;                   ///< relative primal/dual residual, > 0
  double tol_infeas = 1e-8;                 ///< infeasibility certificate tolerance, > 0
  double tol_almost_factor = 1e4;           ///< "almost" tolerances = tol * this, >= 1
  bool equilibrate = true;                  ///< Ruiz equilibration of [A; G]
  int equilibration_iterations = 10;        ///< >= 0
  double static_regularization = 1e-8;      ///< delta added to the KKT diagonal, >= 0
  double dynamic_regularization_eps = 1e-13;///< pivots below this are bumped, >= 0
  double dynamic_regularization_delta = 2e-7; ///< bumped pivots become +-delta, > 0
  /// Max iterative-refinement steps per KKT solve, >= 0. Refinement (against the
  /// matrix without static regularisation) runs near convergence and only once
  /// a step's linear residuals have missed the exact Newton prediction by more
  /// than 2x (plus 1% of tol_feas): on well-conditioned problems it never runs.
  int iterative_refinement_steps = 10;
  double iterative_refinement_tol = 1e-12;  ///< stop refining below this residual, > 0
  int dense_cone_max_size = 32;             ///< cones up to this size use a dense scaling block; larger use the sparse expansion
  bool verbose = false;                     ///< the library never prints unless this is set (to stderr)
  void Validate() const;
};

/// Outcome of one solve. Residuals are measured on the original (unscaled) data:
///   primal_residual = max(||A x - b||_inf / (1 + ||b||_inf), ||G x + s - h||_inf / (1 + ||h||_inf))
///   dual_residual   = ||c + A'y + G'z||_inf / (1 + ||c||_inf)
/// For infeasibility statuses the vectors hold the certificate (normalised) and
/// the residuals are those of the certificate:
///   kPrimalInfeasible: (y, z) with b'y + h'z = -1, z in K; x and s are NaN;
///     primal_residual = dual_residual = ||A'y + G'z||_inf; objectives +inf.
///   kDualInfeasible: (x, s) with c'x = -1, s = -G x in K; y and z are NaN;
///     primal_residual = dual_residual = max(||A x||_inf, ||G x + s||_inf); objectives -inf.
/// kSolved is reported only when these residuals, recomputed on the original data
/// after unscaling, meet tol_feas and the gap meets tol_gap_abs or tol_gap_rel;
/// otherwise the best iterate is returned as kAlmostSolved (within the tolerances
/// times tol_almost_factor) or with the status that stopped the iterations.
struct Result {
  Status status = Status::kNumericalError;
  Eigen::VectorXd x, y, z, s;
  double primal_objective = std::numeric_limits<double>::quiet_NaN();
  double dual_objective = std::numeric_limits<double>::quiet_NaN();
  double primal_residual = std::numeric_limits<double>::quiet_NaN();
  double dual_residual = std::numeric_limits<double>::quiet_NaN();
  double gap = std::numeric_limits<double>::quiet_NaN();   ///< s'z on the original data
  int iterations = 0;
  double setup_time_s = 0.0;  ///< symbolic analysis (0 when reused)
  double solve_time_s = 0.0;  ///< the interior-point iterations
};

/// A reusable solver. Setup() validates the problem, equilibrates it and runs the
/// symbolic analysis of the KKT system (AMD ordering, elimination tree, row
/// patterns of L, and the map from every matrix entry to its slot in the permuted
/// KKT matrix). The KKT matrix has n + p + m rows plus two per second-order cone
/// larger than Settings::dense_cone_max_size (whose scaling enters as a diagonal
/// plus two rank-one terms, so a large cone never densifies the factor). Update()
/// replaces the numbers of a problem with the same sparsity pattern and the same
/// cones, keeping the symbolic analysis: the batch path (many grasp candidates
/// with the same contact model and contact count). Solve() allocates nothing
/// once set up.
///
/// Not thread-safe: use one Solver per thread.
class Solver {
 public:
  explicit Solver(Settings settings = {});
  ~Solver();
  Solver(Solver&&) noexcept;
  Solver& operator=(Solver&&) noexcept;
  Solver(const Solver&) = delete;
  Solver& operator=(const Solver&) = delete;

  /// Throws std::invalid_argument on dimension mismatch, NaN/Inf, bad cone sizes.
  void Setup(const Problem& problem);
  /// Same pattern required (A, G structure; cones; n): else std::invalid_argument.
  /// The pattern is the stored entries of the compressed matrices (an explicitly
  /// stored zero counts as an entry), so a batch should build its matrices with a
  /// fixed pattern. Re-runs the equilibration; the ordering and elimination tree
  /// are kept.
  void Update(const Problem& problem);
  /// True when Update() would accept `problem` (same sizes, cones and patterns).
  bool SamePattern(const Problem& problem) const;
  Result Solve();

  const Settings& settings() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One-shot convenience: Setup + Solve.
Result Solve(const Problem& problem, const Settings& settings = {});

}  // namespace graspeval::socp
