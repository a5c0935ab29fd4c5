// Grasp metrics (DESIGN.md "Metrics"): required force, force closure,
// antipodal (Nguyen) and Ferrari-Canny epsilon.
//
// Inputs are contacts in {B} (metres, inward unit normals), a contact model and
// the reference point c about which torques are taken. The SOCP metrics use the
// exact second-order cones and graspeval::socp; epsilon uses linearised cones
// and a convex hull (Qhull).
//
// Errors: a bad input (NaN, zero normal, negative coefficient, too few contacts
// for a metric) throws std::invalid_argument naming the field. Outcomes (an
// infeasible wrench, a solver failure) are statuses in the results.
//
// Thread safety: the free functions are thread-safe; a MetricsWorkspace is not
// (use one per thread).
#pragma once

#include <Eigen/Core>

#include <array>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "graspeval/mechanics/contact.hpp"
#include "graspeval/socp/solver.hpp"

namespace graspeval::mechanics {

/// One grasp to evaluate.
struct GraspInput {
  std::vector<Contact> contacts;                ///< >= 1 contact, in {B}
  ContactModel model;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  ///< c, p_B, metres
  /// rho, metres, > 0: torque rows are divided by it in force closure and
  /// epsilon. Default (nullopt): the largest distance from c to a contact (1 m
  /// if every contact is at c).
  std::optional<double> torque_reference_length_m;
  /// Edges per linearised friction cone for epsilon, >= 3.
  int friction_cone_edges = 8;
  /// Upper bound on every normal force in required force, newtons, > 0. None: unbounded.
  std::optional<double> max_normal_force_n;

  /// Throws std::invalid_argument naming the field ("contacts[1].inward_normal", ...).
  void Validate() const;
  /// rho as used: the given value or the default above.
  double TorqueReferenceLength() const;
};

/// An external wrench on the object, about c, in {B}.
struct ExternalWrench {
  std::string name;
  Eigen::Vector3d force_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d torque_nm = Eigen::Vector3d::Zero();
};

enum class RequiredForceStatus {
  kSolved,        ///< optimum found and G beta* = -w_e verified
  kInfeasible,    ///< the contacts cannot resist w_e (within max_normal_force if given)
  kSolverFailed,  ///< anything else; see solver_status
};
/// "solved", "infeasible", "solver_failed".
std::string_view ToString(RequiredForceStatus status);

/// Required force for one external wrench: min s s.t. G beta = -w_e,
/// f_n,i <= s, beta_i in the exact cone, f_n,i <= max_normal_force.
struct RequiredForceResult {
  std::string name;                               ///< the wrench's name
  RequiredForceStatus status = RequiredForceStatus::kSolverFailed;
  socp::Status solver_status = socp::Status::kNumericalError;
  /// s* (N) when solved; +infinity when infeasible; NaN on solver failure.
  double max_normal_force_n = std::numeric_limits<double>::quiet_NaN();
  /// sum_i f_n,i (N) when solved, else NaN.
  double total_normal_force_n = std::numeric_limits<double>::quiet_NaN();
  /// beta*_i per contact in {C_i} (size k each) when solved, else empty.
  std::vector<Eigen::VectorXd> contact_forces;
  /// ||G beta* + w_e||_inf / (1 + ||w_e||_inf) when solved, else NaN.
  double wrench_residual = std::numeric_limits<double>::quiet_NaN();
  /// When infeasible: a certificate y (6 entries, one per wrench row of
  /// G beta = -w_e) with w_e'y > 0: either the solver's dual certificate
  /// (socp::Result::y), or, when -w_e is outside the range of G altogether, the
  /// unit y with G'y = 0 (checked before any solve). Empty otherwise.
  Eigen::VectorXd infeasibility_certificate;
};

/// Force closure: rank of the torque-scaled G and the margin
/// max t s.t. G beta = 0, sum f_n,i = 1, every cone tightened by t.
struct ForceClosureResult {
  bool value = false;       ///< rank == 6 && margin > kForceClosureMarginTolerance
  /// t* (N per unit total normal force; tau_n terms in N m). -infinity when
  /// G beta = 0, sum f_n = 1 has no solution at all; NaN on solver failure.
  double margin = std::numeric_limits<double>::quiet_NaN();
  int rank = 0;             ///< numerical rank of the torque-scaled G (0..6)
  socp::Status solver_status = socp::Status::kNumericalError;
};
inline constexpr double kForceClosureMarginTolerance = 1e-7;
inline constexpr double kRankRelativeTolerance = 1e-9;

/// Nguyen's antipodal test for two contacts: the angle between the contact line
/// (p_2 - p_1 for contact 1, p_1 - p_2 for contact 2) and each inward normal is
/// at most atan(mu) (+1e-9 rad). Coincident contacts: value false, angles NaN.
struct AntipodalResult {
  bool value = false;
  std::array<double, 2> angles_rad{{0.0, 0.0}};
};

/// Ferrari-Canny L1 epsilon of the linearised cones (k edges with unit normal
/// component: n + mu (cos th_j t + sin th_j o), th_j = 2 pi j / k), torques
/// divided by rho. soft_finger: every edge with tau_n = +gamma and with -gamma
/// (2k primitive wrenches: the vertices of polygon x interval). elliptic:
/// the k edges n + mu (e_t cos th_j t + e_o sin th_j o) and n +- mu e_n torsion
/// (k + 2 primitive wrenches). frictionless: the normal alone.
/// The pyramids follow the tangents of ContactFrame(), so with friction epsilon
/// is invariant under a rigid transform only up to the linearisation (exactly
/// for frictionless contacts; the difference vanishes as k grows).
/// Cost: a 6-D convex hull of nc x (k or 2k) points (Qhull, joggled input):
/// about 2-4 ms for 4 point contacts with k = 8, growing quickly with the count
/// (about 1 s for 512 points). More than 1024 primitive wrenches is rejected
/// (std::invalid_argument) rather than left to run for minutes.
struct EpsilonResult {
  double value = 0.0;       ///< >= 0; 0 when the origin is not strictly inside
  int rank = 0;             ///< rank of the primitive wrench set (6 needed for > 0)
};

/// Which metrics to compute.
struct MetricSelection {
  bool force_closure = true;
  bool required_force = true;
  bool antipodal = true;    ///< only applies (and only allowed) with exactly 2 contacts
  bool epsilon = true;
  /// All that apply to `num_contacts` (antipodal only for 2 contacts).
  static MetricSelection AllThatApply(int num_contacts);
  /// All that apply to `grasp`: as above, and epsilon only while its hull is
  /// within kMaxEpsilonPrimitiveWrenches.
  static MetricSelection AllThatApply(const GraspInput& grasp);
};

/// Results of ScoreGrasp, one field per metric of the JSON output.
struct GraspScores {
  std::optional<ForceClosureResult> force_closure;
  std::optional<AntipodalResult> antipodal;
  std::optional<EpsilonResult> epsilon;
  std::vector<RequiredForceResult> required_force;  ///< one per external wrench, in order
};

/// Keeps one socp::Solver per (contact model, contact count, metric) and, when
/// the next problem has the same sparsity pattern, updates its numbers instead
/// of a fresh symbolic setup. Not thread-safe: one per thread.
///
/// With reuse_solvers, EvaluateRequiredForce and EvaluateForceClosure also keep
/// the SOCP itself per (metric, model type, contact count, bounded normal force)
/// and, for a later grasp of that shape, overwrite only the numbers that change
/// in the problem's fixed sparsity pattern: A from the contacts, b from the
/// wrench, and G, h only when the model's coefficients (or max_normal_force)
/// differ from the last grasp's. The answers are those of a fresh build. The
/// kept problems are separate from the solvers used by Solve() below.
class MetricsWorkspace {
 public:
  struct Options {
    /// false: every solve is a fresh Setup (for measuring the reuse).
    bool reuse_solvers = true;
    socp::Settings solver_settings;
    /// Kept problems with at most this many variables (two contacts of any
    /// model: 7 to 9; 12, the default, takes them all) go to
    /// socp::DenseSolver first, which is faster on them; a result it neither
    /// solved nor proved infeasible is solved again by socp::Solver. The
    /// answers agree with Solver's within the tolerances, not bit for bit.
    /// 0: Solver only. Needs reuse_solvers.
    int dense_max_variables = 12;
  };
  MetricsWorkspace();
  explicit MetricsWorkspace(Options options);
  ~MetricsWorkspace();
  MetricsWorkspace(MetricsWorkspace&&) noexcept;
  MetricsWorkspace& operator=(MetricsWorkspace&&) noexcept;
  MetricsWorkspace(const MetricsWorkspace&) = delete;
  MetricsWorkspace& operator=(const MetricsWorkspace&) = delete;

  /// Solves `problem`, reusing the solver kept under `key` when possible.
  socp::Result Solve(int key_metric, const ContactModel& model, int num_contacts,
                     const socp::Problem& problem);

  int setups() const;     ///< symbolic setups performed
  int updates() const;    ///< numeric updates performed
  int dense_solves() const;     ///< solves by socp::DenseSolver
  int dense_fallbacks() const;  ///< of those, solved again by socp::Solver
  const Options& options() const;

 private:
  friend struct WorkspaceAccess;  // the metrics' kept-problem path (metrics.cpp)
  struct Impl;                    // the kept solvers and problems (metrics.cpp)
  std::unique_ptr<Impl> impl_;
};

/// The SOCPs, exposed so that they can be checked and benchmarked on their own.
/// Variables x = [beta_1 ... beta_nc, s]; objective s.
socp::Problem RequiredForceProblem(const GraspInput& grasp, const ExternalWrench& wrench);
/// Variables x = [beta_1 ... beta_nc, t]; objective -t; torque rows / rho.
socp::Problem ForceClosureProblem(const GraspInput& grasp);

/// Each metric on its own. `workspace` may be null (one-shot solve).
RequiredForceResult EvaluateRequiredForce(const GraspInput& grasp, const ExternalWrench& wrench,
                                          MetricsWorkspace* workspace = nullptr);
ForceClosureResult EvaluateForceClosure(const GraspInput& grasp,
                                        MetricsWorkspace* workspace = nullptr);
/// Requires exactly 2 contacts (else std::invalid_argument).
AntipodalResult EvaluateAntipodal(const GraspInput& grasp);
EpsilonResult EvaluateEpsilon(const GraspInput& grasp);

/// The primitive wrenches of the linearised cones (6 x m), torques divided by rho.
/// Throws std::invalid_argument when m would exceed kMaxEpsilonPrimitiveWrenches.
Eigen::MatrixXd PrimitiveWrenches(const GraspInput& grasp);
/// m = nc x (primitives per contact: 1, k, 2k for soft fingers with gamma > 0, k + 2 elliptic).
long NumPrimitiveWrenches(const GraspInput& grasp);
/// Epsilon's hull limit: above this many 6-D points (about 3 s at 1024) it is refused.
inline constexpr long kMaxEpsilonPrimitiveWrenches = 1024;

/// All selected metrics. Throws std::invalid_argument if antipodal is selected
/// with a contact count other than 2.
GraspScores ScoreGrasp(const GraspInput& grasp, const std::vector<ExternalWrench>& wrenches,
                       const MetricSelection& selection, MetricsWorkspace* workspace = nullptr);

}  // namespace graspeval::mechanics
