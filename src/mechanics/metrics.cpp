#include "graspeval/mechanics/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/SVD>

#include "graspeval/mechanics/grasp_matrix.hpp"
#include "graspeval/socp/dense_solver.hpp"

namespace graspeval::mechanics {
namespace {

using Triplet = Eigen::Triplet<double, int>;

// Metric keys of the workspace.
constexpr int kRequiredForceKey = 0;
constexpr int kForceClosureKey = 1;

// Position of f_n inside beta_i.
int NormalIndex(ContactModelType type) { return type == ContactModelType::kFrictionless ? 0 : 2; }

// Appends the triplets of `g` (dense, every entry kept so the pattern does not
// depend on the numbers) at row offset `row0`.
void AppendDense(const SparseMatrix& g, int row0, std::vector<Triplet>* out) {
  for (int col = 0; col < g.outerSize(); ++col) {
    for (SparseMatrix::InnerIterator it(g, col); it; ++it) {
      out->emplace_back(row0 + static_cast<int>(it.row()), col, it.value());
    }
  }
}

SparseMatrix FromTriplets(int rows, int cols, const std::vector<Triplet>& triplets) {
  SparseMatrix m(rows, cols);
  m.setFromTriplets(triplets.begin(), triplets.end());
  m.makeCompressed();
  return m;
}

// The cone rows shared by both SOCPs. Row r of the conic constraint reads
// h_r - G_r x in K. `extra` is the column of the last variable (s or t) and
// `sign_extra` its coefficient pattern:
//   required force: normal rows are  s - f_n >= 0,  f_n >= 0, [F - f_n >= 0],
//                   soft torsion gamma f_n -+ tau_n >= 0, cone (mu f_n, ...).
//   force closure:  f_n - t >= 0, gamma f_n -+ tau_n - t >= 0, cone (mu f_n - t, ...).
struct ConeBuilder {
  std::vector<Triplet> g_nonneg, g_soc;
  std::vector<double> h_nonneg, h_soc;
  std::vector<int> soc_sizes;
  int nonneg_rows = 0;
  int soc_rows = 0;

  void Nonneg(std::initializer_list<std::pair<int, double>> entries, double h) {
    for (const auto& [col, v] : entries) g_nonneg.emplace_back(nonneg_rows, col, v);
    h_nonneg.push_back(h);
    ++nonneg_rows;
  }
  void SocRow(std::initializer_list<std::pair<int, double>> entries) {
    for (const auto& [col, v] : entries) g_soc.emplace_back(soc_rows, col, v);
    h_soc.push_back(0.0);
    ++soc_rows;
  }

  void Finish(int num_vars, socp::Problem* p) {
    std::vector<Triplet> all = g_nonneg;
    for (const Triplet& t : g_soc) all.emplace_back(nonneg_rows + t.row(), t.col(), t.value());
    p->G = FromTriplets(nonneg_rows + soc_rows, num_vars, all);
    p->h.resize(nonneg_rows + soc_rows);
    for (int i = 0; i < nonneg_rows; ++i) p->h[i] = h_nonneg[i];
    for (int i = 0; i < soc_rows; ++i) p->h[nonneg_rows + i] = h_soc[i];
    p->cones.nonneg = nonneg_rows;
    p->cones.soc = soc_sizes;
  }
};

// Adds the cone of contact i (variables at `base`), tightened by the variable
// `t_col` with coefficient `t_coef` (0 for the plain cone, 1 for "tightened by t").
void AddContactCones(const ContactModel& model, int base, int t_col, double t_coef,
                     ConeBuilder* cb) {
  const double mu = model.friction_coefficient;
  switch (model.type) {
    case ContactModelType::kFrictionless:
      break;
    case ContactModelType::kPointFriction:
    case ContactModelType::kSoftFinger:
      cb->SocRow({{base + 2, -mu}, {t_col, t_coef}});
      cb->SocRow({{base + 0, -1.0}});
      cb->SocRow({{base + 1, -1.0}});
      cb->soc_sizes.push_back(3);
      break;
    case ContactModelType::kEllipticSoftFinger:
      cb->SocRow({{base + 2, -mu}, {t_col, t_coef}});
      cb->SocRow({{base + 0, -1.0 / model.ellipse_e_t}});
      cb->SocRow({{base + 1, -1.0 / model.ellipse_e_o}});
      cb->SocRow({{base + 3, -1.0 / model.ellipse_e_n_m}});
      cb->soc_sizes.push_back(4);
      break;
  }
}

void AddTorsionRows(const ContactModel& model, int base, int t_col, double t_coef,
                    ConeBuilder* cb) {
  if (model.type != ContactModelType::kSoftFinger) return;
  const double gamma = model.torsional_friction_coefficient_m;
  cb->Nonneg({{base + 2, -gamma}, {base + 3, 1.0}, {t_col, t_coef}}, 0.0);
  cb->Nonneg({{base + 2, -gamma}, {base + 3, -1.0}, {t_col, t_coef}}, 0.0);
}

// Whether b lies in the range of a (dense, few rows). When it does not, *orth
// receives minus the unit component of b orthogonal to the range: y with
// a'y = 0 and b'y < 0 (the solver's sign convention), an infeasibility
// certificate of a x = b that needs no solver (rank deficient, inconsistent
// equality constraints are where interior-point methods are least reliable).
bool InRange(const Eigen::MatrixXd& a, const Eigen::VectorXd& b, Eigen::VectorXd* orth) {
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullU);
  const Eigen::VectorXd& sv = svd.singularValues();
  int rank = 0;
  for (int i = 0; i < sv.size(); ++i) rank += sv[i] > kRankRelativeTolerance * sv[0];
  const Eigen::MatrixXd u = svd.matrixU().leftCols(rank);
  const Eigen::VectorXd r = b - u * (u.transpose() * b);
  if (r.norm() <= 1e-9 * (1.0 + b.norm())) return true;
  *orth = -r.normalized();
  return false;
}

bool Succeeded(socp::Status s) {
  return s == socp::Status::kSolved || s == socp::Status::kAlmostSolved;
}
bool PrimalInfeasible(socp::Status s) {
  return s == socp::Status::kPrimalInfeasible || s == socp::Status::kAlmostPrimalInfeasible;
}

socp::Result SolveWith(MetricsWorkspace* ws, int key, const GraspInput& grasp,
                       const socp::Problem& problem) {
  if (ws) return ws->Solve(key, grasp.model, static_cast<int>(grasp.contacts.size()), problem);
  return socp::Solve(problem);
}

// sigma_min^2 / sigma_max^2 above which CertainlyFullRowRank answers true: a
// ratio of 1e-6 in singular values, a thousand times kRankRelativeTolerance.
constexpr double kCertainRankSquaredRatio = 1e-12;

// Full row rank of the first R rows of `a`, decided without an SVD when it is
// clear. With M = A A' = L L' (R x R): lambda_min(M) >= 1 / trace(M^-1) =
// 1 / ||L^-1||_F^2 and lambda_max(M) <= trace(M). When these bounds put
// sigma_min / sigma_max above 1e-6 (the rounding of forming M is about 1e-15
// of lambda_max, far below), the SVD would count R singular values above
// kRankRelativeTolerance and every right-hand side is in the range. false
// means "not certain": the caller runs the SVD.
template <int R>
bool CertainlyFullRowRank(const SparseMatrix& a) {
  using Matrix = Eigen::Matrix<double, R, R>;
  Matrix m = Matrix::Zero();
  Eigen::Matrix<double, R, 1> col;
  for (int j = 0; j < a.outerSize(); ++j) {
    col.setZero();
    for (SparseMatrix::InnerIterator it(a, j); it; ++it) {
      if (it.row() < R) col[it.row()] = it.value();
    }
    m.noalias() += col * col.transpose();
  }
  const double trace = m.trace();
  if (!(trace > 0.0) || !std::isfinite(trace)) return false;
  const Eigen::LLT<Matrix> llt(m);
  if (llt.info() != Eigen::Success) return false;
  // ||L^-1||_F^2 column by column by forward substitution (the generic
  // triangular solve is slower at this size).
  const Matrix& l = llt.matrixLLT();
  double inverse_trace = 0.0;
  for (int j = 0; j < R; ++j) {
    Eigen::Matrix<double, R, 1> x = Eigen::Matrix<double, R, 1>::Zero();
    for (int i = j; i < R; ++i) {
      double sum = i == j ? 1.0 : 0.0;
      for (int q = j; q < i; ++q) sum -= l(i, q) * x[q];
      x[i] = sum / l(i, i);
      inverse_trace += x[i] * x[i];
    }
  }
  return std::isfinite(inverse_trace) && 1.0 / inverse_trace >= kCertainRankSquaredRatio * trace;
}

// Overwrites the grasp-matrix columns (the first k nc columns, rows 0..5) of
// `a`, whose pattern stores every entry of each 6 x k block first in its
// column, with the numbers GraspMatrix would store (both from
// ContactGraspColumns); torque rows times `torque_scale`. No allocation.
void FillGraspColumns(const GraspInput& grasp, double torque_scale, SparseMatrix* a) {
  const int k = NumWrenchCoordinates(grasp.model.type);
  const int* outer = a->outerIndexPtr();
  double* values = a->valuePtr();
  for (size_t i = 0; i < grasp.contacts.size(); ++i) {
    const Eigen::Matrix<double, 6, 4> gi =
        ContactGraspColumns(grasp.contacts[i], grasp.model.type, grasp.center, torque_scale);
    for (int j = 0; j < k; ++j) {
      const int col = static_cast<int>(i) * k + j;
      eigen_assert(outer[col + 1] - outer[col] >= 6 && a->innerIndexPtr()[outer[col] + 5] == 5);
      for (int r = 0; r < 6; ++r) values[outer[col] + r] = gi(r, j);
    }
  }
}

bool SameCoefficients(const ContactModel& a, const ContactModel& b) {
  return a.type == b.type && a.friction_coefficient == b.friction_coefficient &&
         a.torsional_friction_coefficient_m == b.torsional_friction_coefficient_m &&
         a.ellipse_e_t == b.ellipse_e_t && a.ellipse_e_o == b.ellipse_e_o &&
         a.ellipse_e_n_m == b.ellipse_e_n_m;
}

void CheckWrench(const ExternalWrench& wrench) {
  if (!wrench.force_n.allFinite() || !wrench.torque_nm.allFinite()) {
    throw std::invalid_argument("RequiredForceProblem: wrench '" + wrench.name + "' is not finite");
  }
}

// The SOCPs on validated input.
socp::Problem BuildRequiredForceProblem(const GraspInput& grasp, const ExternalWrench& wrench);
socp::Problem BuildForceClosureProblem(const GraspInput& grasp);

// Brings the cone rows of a kept problem (required force or force closure,
// built by AddContactCones and AddTorsionRows) from the coefficients of `from`
// to those of `to` in place, when only mu and gamma differ: in the column of
// each f_n, the entry in the first row of its second-order cone is -mu and the
// entries in the rows that also hold tau_n (soft finger torsion) are -gamma.
// The pattern is that of a fresh build (explicit zeros kept), so Update()
// accepts it. false (nothing changed) when another coefficient differs.
bool SetConeCoefficients(const ContactModel& from, const ContactModel& to, int num_contacts, socp::Problem* p) {
  if (SameCoefficients(from, to)) return true;
  if (from.type != to.type || from.ellipse_e_t != to.ellipse_e_t || from.ellipse_e_o != to.ellipse_e_o ||
      from.ellipse_e_n_m != to.ellipse_e_n_m || to.type == ContactModelType::kFrictionless) {
    return false;
  }
  const int k = to.NumWrenchCoordinates();
  const int in = NormalIndex(to.type);
  const int nonneg = p->cones.nonneg;
  SparseMatrix& g = p->G;
  for (int i = 0; i < num_contacts; ++i) {
    const int base = i * k;
    int torsion_rows[2] = {-1, -1};
    if (to.type == ContactModelType::kSoftFinger) {
      int t = 0;
      for (SparseMatrix::InnerIterator it(g, base + 3); it && t < 2; ++it) {
        if (it.row() < nonneg) torsion_rows[t++] = static_cast<int>(it.row());
      }
      if (t != 2) return false;
    }
    for (SparseMatrix::InnerIterator it(g, base + in); it; ++it) {
      const int row = static_cast<int>(it.row());
      if (row >= nonneg) {
        it.valueRef() = -to.friction_coefficient;
        break;   // the first cone row; the cone's other rows hold no f_n
      }
      if (row == torsion_rows[0] || row == torsion_rows[1]) it.valueRef() = -to.torsional_friction_coefficient_m;
    }
  }
  return true;
}

}  // namespace

// The kept-problem path of MetricsWorkspace: a later grasp of the same shape
// overwrites numbers in the kept problem's fixed pattern.
struct MetricsWorkspace::Impl {
  // One kept SOCP with its solver: the pattern is fixed once built, later
  // grasps of the same shape overwrite numbers in place.
  struct KeptProblem {
    explicit KeptProblem(const socp::Settings& settings) : solver(settings), dense(settings) {}
    socp::Problem problem;
    socp::Solver solver;
    socp::DenseSolver dense;
    bool dense_set_up = false;    // dense.Setup(problem) has run
    bool built = false;           // problem holds a full build (pattern fixed)
    bool solver_set_up = false;   // solver.Setup(problem) has run
    ContactModel cone_model;      // the coefficients G and h were built from
    std::optional<double> cone_max_normal_force_n;
  };

  explicit Impl(Options o) : options(std::move(o)) {}

  Options options;
  // Key: (metric, model type, contact count): the solvers of Solve().
  std::map<std::tuple<int, int, int>, socp::Solver> solvers;
  // Key: (metric, model type, contact count, max_normal_force given).
  std::map<std::tuple<int, int, int, bool>, KeptProblem> kept;
  int setups = 0;
  int updates = 0;
  int dense_solves = 0;
  int dense_fallbacks = 0;
};

namespace {

// The dense method takes the problems within options.dense_max_variables.
bool UseDense(const MetricsWorkspace::Options& o, const socp::Problem& p) {
  return o.reuse_solvers && p.c.size() <= o.dense_max_variables && socp::DenseSolver::Suits(p);
}

// A dense result the metrics keep: solved or proved infeasible, both judged by
// residuals on the original data inside DenseSolver. Anything else goes to the
// sparse Solver.
bool DenseVerdict(const socp::Result& r) {
  return r.status == socp::Status::kSolved || r.status == socp::Status::kPrimalInfeasible;
}

}  // namespace

struct WorkspaceAccess {
  using Kept = MetricsWorkspace::Impl::KeptProblem;

  static Kept& Find(MetricsWorkspace& ws, int metric, const GraspInput& grasp, bool bounded) {
    const auto key = std::make_tuple(metric, static_cast<int>(grasp.model.type),
                                     static_cast<int>(grasp.contacts.size()), bounded);
    return ws.impl_->kept.try_emplace(key, ws.impl_->options.solver_settings).first->second;
  }

  // Brings kept.problem to the numbers of (grasp, wrench).
  static void PrepareRequiredForce(const GraspInput& grasp, const ExternalWrench& wrench,
                                   Kept* kept) {
    if (!kept->built) {
      kept->problem = BuildRequiredForceProblem(grasp, wrench);
    } else {
      FillGraspColumns(grasp, 1.0, &kept->problem.A);
      kept->problem.b << -wrench.force_n, -wrench.torque_nm;
      if (kept->cone_max_normal_force_n == grasp.max_normal_force_n &&
          SetConeCoefficients(kept->cone_model, grasp.model, static_cast<int>(grasp.contacts.size()), &kept->problem)) {
        kept->cone_model = grasp.model;
        return;
      }
      socp::Problem fresh = BuildRequiredForceProblem(grasp, wrench);
      kept->problem.G = std::move(fresh.G);
      kept->problem.h = std::move(fresh.h);
    }
    kept->built = true;
    kept->cone_model = grasp.model;
    kept->cone_max_normal_force_n = grasp.max_normal_force_n;
  }

  static void PrepareForceClosure(const GraspInput& grasp, Kept* kept) {
    if (!kept->built) {
      kept->problem = BuildForceClosureProblem(grasp);
    } else {
      FillGraspColumns(grasp, 1.0 / grasp.TorqueReferenceLength(), &kept->problem.A);
      if (SetConeCoefficients(kept->cone_model, grasp.model, static_cast<int>(grasp.contacts.size()), &kept->problem)) {
        kept->cone_model = grasp.model;
        return;
      }
      socp::Problem fresh = BuildForceClosureProblem(grasp);
      kept->problem.G = std::move(fresh.G);
      kept->problem.h = std::move(fresh.h);
    }
    kept->built = true;
    kept->cone_model = grasp.model;
  }

  static socp::Result Solve(MetricsWorkspace& ws, Kept* kept) {
    if (UseDense(ws.impl_->options, kept->problem)) {
      if (kept->dense_set_up && kept->dense.SameShape(kept->problem)) {
        kept->dense.Update(kept->problem);
      } else {
        kept->dense.Setup(kept->problem);
        kept->dense_set_up = true;
      }
      socp::Result r = kept->dense.Solve();
      ++ws.impl_->dense_solves;
      if (DenseVerdict(r)) return r;
      ++ws.impl_->dense_fallbacks;
    }
    if (kept->solver_set_up) {
      kept->solver.Update(kept->problem);
      ++ws.impl_->updates;
    } else {
      kept->solver.Setup(kept->problem);
      kept->solver_set_up = true;
      ++ws.impl_->setups;
    }
    return kept->solver.Solve();
  }
};

// ---------------------------------------------------------------------------
// Inputs.

void GraspInput::Validate() const {
  if (contacts.empty()) throw std::invalid_argument("GraspInput: field 'contacts': empty");
  for (size_t i = 0; i < contacts.size(); ++i) {
    // Built only on failure: Validate runs on every candidate of a batch.
    const auto field = [i] { return "contacts[" + std::to_string(i) + "]"; };
    if (!contacts[i].position.allFinite()) {
      throw std::invalid_argument("GraspInput: field '" + field() + ".position': not finite");
    }
    const double n = contacts[i].inward_normal.norm();
    if (!std::isfinite(n)) {
      throw std::invalid_argument("GraspInput: field '" + field() + ".inward_normal': not finite");
    }
    if (n < 1e-12) {
      throw std::invalid_argument("GraspInput: field '" + field() + ".inward_normal': zero vector");
    }
  }
  if (!center.allFinite()) throw std::invalid_argument("GraspInput: field 'center': not finite");
  model.Validate();
  if (torque_reference_length_m &&
      !(std::isfinite(*torque_reference_length_m) && *torque_reference_length_m > 0.0)) {
    throw std::invalid_argument("GraspInput: field 'torque_reference_length' must be > 0 and finite");
  }
  if (friction_cone_edges < 3 || friction_cone_edges > 256) {
    throw std::invalid_argument("GraspInput: field 'friction_cone_edges' must be in [3, 256], got " +
                                std::to_string(friction_cone_edges));
  }
  if (max_normal_force_n && !(std::isfinite(*max_normal_force_n) && *max_normal_force_n > 0.0)) {
    throw std::invalid_argument("GraspInput: field 'max_normal_force' must be > 0 and finite");
  }
}

double GraspInput::TorqueReferenceLength() const {
  if (torque_reference_length_m) return *torque_reference_length_m;
  double rho = 0.0;
  for (const Contact& c : contacts) rho = std::max(rho, (c.position - center).norm());
  return rho > 0.0 ? rho : 1.0;
}

std::string_view ToString(RequiredForceStatus status) {
  switch (status) {
    case RequiredForceStatus::kSolved: return "solved";
    case RequiredForceStatus::kInfeasible: return "infeasible";
    case RequiredForceStatus::kSolverFailed: return "solver_failed";
  }
  return "unknown";
}

MetricSelection MetricSelection::AllThatApply(int num_contacts) {
  MetricSelection s;
  s.antipodal = num_contacts == 2;
  return s;
}

MetricSelection MetricSelection::AllThatApply(const GraspInput& grasp) {
  MetricSelection s = AllThatApply(static_cast<int>(grasp.contacts.size()));
  s.epsilon = NumPrimitiveWrenches(grasp) <= kMaxEpsilonPrimitiveWrenches;
  return s;
}

// ---------------------------------------------------------------------------
// Workspace.

MetricsWorkspace::MetricsWorkspace() : MetricsWorkspace(Options{}) {}
MetricsWorkspace::MetricsWorkspace(Options options) {
  options.solver_settings.Validate();
  impl_ = std::make_unique<Impl>(std::move(options));
}
MetricsWorkspace::~MetricsWorkspace() = default;
MetricsWorkspace::MetricsWorkspace(MetricsWorkspace&&) noexcept = default;
MetricsWorkspace& MetricsWorkspace::operator=(MetricsWorkspace&&) noexcept = default;

int MetricsWorkspace::setups() const { return impl_->setups; }
int MetricsWorkspace::updates() const { return impl_->updates; }
int MetricsWorkspace::dense_solves() const { return impl_->dense_solves; }
int MetricsWorkspace::dense_fallbacks() const { return impl_->dense_fallbacks; }
const MetricsWorkspace::Options& MetricsWorkspace::options() const { return impl_->options; }

socp::Result MetricsWorkspace::Solve(int key_metric, const ContactModel& model, int num_contacts,
                                     const socp::Problem& problem) {
  Impl& w = *impl_;
  if (!w.options.reuse_solvers) {
    ++w.setups;
    return socp::Solve(problem, w.options.solver_settings);
  }
  const auto key = std::make_tuple(key_metric, static_cast<int>(model.type), num_contacts);
  auto it = w.solvers.find(key);
  if (it != w.solvers.end() && it->second.SamePattern(problem)) {
    it->second.Update(problem);
    ++w.updates;
    return it->second.Solve();
  }
  socp::Solver solver(w.options.solver_settings);
  solver.Setup(problem);
  ++w.setups;
  it = w.solvers.insert_or_assign(key, std::move(solver)).first;
  return it->second.Solve();
}

// ---------------------------------------------------------------------------
// The variables of the grasp SOCPs: k wrench coordinates per contact, contact
// by contact, then one scalar last (the required force's bound s, the force
// closure margin t).

namespace {

struct ForceVariables {
  explicit ForceVariables(const GraspInput& grasp)
      : k(grasp.model.NumWrenchCoordinates()),
        nc(static_cast<int>(grasp.contacts.size())),
        n(k * nc + 1),
        last(n - 1),
        normal(NormalIndex(grasp.model.type)) {}
  /// A problem over these variables with objective `sign` times the last one.
  socp::Problem Minimizing(double sign) const {
    socp::Problem p;
    p.c = Eigen::VectorXd::Zero(n);
    p.c[last] = sign;
    return p;
  }
  int k;       // wrench coordinates per contact
  int nc;      // contacts
  int n;       // variables
  int last;    // the scalar's index
  int normal;  // the normal force's index within a contact's block
};

}  // namespace

// ---------------------------------------------------------------------------
// Required force.

namespace {

socp::Problem BuildRequiredForceProblem(const GraspInput& grasp, const ExternalWrench& wrench) {
  const ForceVariables v(grasp);
  const int k = v.k, nc = v.nc, n = v.n, s = v.last, in = v.normal;
  socp::Problem p = v.Minimizing(1.0);  // min s
  std::vector<Triplet> a;
  AppendDense(GraspMatrix(grasp.contacts, grasp.model.type, grasp.center), 0, &a);
  p.A = FromTriplets(6, n, a);
  p.b.resize(6);
  p.b << -wrench.force_n, -wrench.torque_nm;

  ConeBuilder cb;
  for (int i = 0; i < nc; ++i) {
    const int base = i * k;
    cb.Nonneg({{base + in, 1.0}, {s, -1.0}}, 0.0);   // f_n <= s
    cb.Nonneg({{base + in, -1.0}}, 0.0);             // f_n >= 0 (needed when mu = 0)
    if (grasp.max_normal_force_n) cb.Nonneg({{base + in, 1.0}}, *grasp.max_normal_force_n);
    AddTorsionRows(grasp.model, base, s, 0.0, &cb);
  }
  for (int i = 0; i < nc; ++i) AddContactCones(grasp.model, i * k, s, 0.0, &cb);
  cb.Finish(n, &p);
  return p;
}

// Whether -w_e = problem.b is in the range of A; the SVD only when the rank is
// not clearly full.
bool RequiredForceInRange(const socp::Problem& problem, Eigen::VectorXd* orth) {
  if (CertainlyFullRowRank<6>(problem.A)) return true;
  return InRange(Eigen::MatrixXd(problem.A), problem.b, orth);
}

}  // namespace

socp::Problem RequiredForceProblem(const GraspInput& grasp, const ExternalWrench& wrench) {
  grasp.Validate();
  CheckWrench(wrench);
  return BuildRequiredForceProblem(grasp, wrench);
}

RequiredForceResult EvaluateRequiredForce(const GraspInput& grasp, const ExternalWrench& wrench,
                                          MetricsWorkspace* workspace) {
  grasp.Validate();
  CheckWrench(wrench);
  const bool keep = workspace != nullptr && workspace->options().reuse_solvers;
  socp::Problem local;
  WorkspaceAccess::Kept* kept = nullptr;
  if (keep) {
    kept = &WorkspaceAccess::Find(*workspace, kRequiredForceKey, grasp,
                                  grasp.max_normal_force_n.has_value());
    WorkspaceAccess::PrepareRequiredForce(grasp, wrench, kept);
  } else {
    local = BuildRequiredForceProblem(grasp, wrench);
  }
  const socp::Problem& problem = keep ? kept->problem : local;

  RequiredForceResult out;
  out.name = wrench.name;
  Eigen::VectorXd orth;
  if (!RequiredForceInRange(problem, &orth)) {
    // No contact forces at all, inside the cones or not, give this wrench.
    out.status = RequiredForceStatus::kInfeasible;
    out.solver_status = socp::Status::kPrimalInfeasible;
    out.max_normal_force_n = std::numeric_limits<double>::infinity();
    out.infeasibility_certificate = orth;
    return out;
  }
  const socp::Result r = keep ? WorkspaceAccess::Solve(*workspace, kept)
                              : SolveWith(workspace, kRequiredForceKey, grasp, problem);
  out.solver_status = r.status;
  if (PrimalInfeasible(r.status)) {
    out.status = RequiredForceStatus::kInfeasible;
    out.max_normal_force_n = std::numeric_limits<double>::infinity();
    out.infeasibility_certificate = r.y;
    return out;
  }
  if (!Succeeded(r.status) || r.x.size() != problem.c.size()) {
    out.status = RequiredForceStatus::kSolverFailed;
    return out;
  }
  // Judge by the residual of the physical equilibrium, not the status alone.
  const int k = grasp.model.NumWrenchCoordinates();
  const int nc = static_cast<int>(grasp.contacts.size());
  Eigen::Matrix<double, 6, 1> w;
  w << wrench.force_n, wrench.torque_nm;
  Eigen::Matrix<double, 6, 1> residual = Eigen::Matrix<double, 6, 1>::Zero();
  for (int col = 0; col < k * nc; ++col) {
    for (SparseMatrix::InnerIterator it(problem.A, col); it; ++it) {
      residual[it.row()] += it.value() * r.x[col];
    }
  }
  residual += w;
  out.wrench_residual = residual.lpNorm<Eigen::Infinity>() / (1.0 + w.lpNorm<Eigen::Infinity>());
  if (!(out.wrench_residual <= 1e-6)) {
    out.status = RequiredForceStatus::kSolverFailed;
    return out;
  }
  out.status = RequiredForceStatus::kSolved;
  const int in = NormalIndex(grasp.model.type);
  double max_fn = 0.0, total = 0.0;
  out.contact_forces.reserve(nc);
  for (int i = 0; i < nc; ++i) {
    out.contact_forces.push_back(r.x.segment(i * k, k));
    max_fn = std::max(max_fn, r.x[i * k + in]);
    total += r.x[i * k + in];
  }
  out.max_normal_force_n = max_fn;
  out.total_normal_force_n = total;
  return out;
}

// ---------------------------------------------------------------------------
// Force closure.

namespace {

socp::Problem BuildForceClosureProblem(const GraspInput& grasp) {
  const ForceVariables v(grasp);
  const int k = v.k, nc = v.nc, n = v.n, t = v.last, in = v.normal;
  socp::Problem p = v.Minimizing(-1.0);  // max t
  std::vector<Triplet> a;
  AppendDense(GraspMatrix(grasp.contacts, grasp.model.type, grasp.center,
                          grasp.TorqueReferenceLength()),
              0, &a);
  for (int i = 0; i < nc; ++i) a.emplace_back(6, i * k + in, 1.0);
  p.A = FromTriplets(7, n, a);
  p.b = Eigen::VectorXd::Zero(7);
  p.b[6] = 1.0;

  ConeBuilder cb;
  for (int i = 0; i < nc; ++i) {
    const int base = i * k;
    cb.Nonneg({{base + in, -1.0}, {t, 1.0}}, 0.0);  // f_n - t >= 0
    AddTorsionRows(grasp.model, base, t, 1.0, &cb);
  }
  for (int i = 0; i < nc; ++i) AddContactCones(grasp.model, i * k, t, 1.0, &cb);
  cb.Finish(n, &p);
  return p;
}

}  // namespace

socp::Problem ForceClosureProblem(const GraspInput& grasp) {
  grasp.Validate();
  return BuildForceClosureProblem(grasp);
}

ForceClosureResult EvaluateForceClosure(const GraspInput& grasp, MetricsWorkspace* workspace) {
  grasp.Validate();
  const bool keep = workspace != nullptr && workspace->options().reuse_solvers;
  socp::Problem local;
  WorkspaceAccess::Kept* kept = nullptr;
  if (keep) {
    kept = &WorkspaceAccess::Find(*workspace, kForceClosureKey, grasp, false);
    WorkspaceAccess::PrepareForceClosure(grasp, kept);
  } else {
    local = BuildForceClosureProblem(grasp);
  }
  const socp::Problem& problem = keep ? kept->problem : local;

  ForceClosureResult out;
  // The dense copy and the SVDs only when the rank is not clearly full.
  std::optional<Eigen::MatrixXd> dense;
  if (CertainlyFullRowRank<6>(problem.A)) {
    out.rank = 6;
  } else {
    dense.emplace(problem.A);
    out.rank = NumericalRank(dense->topRows(6), kRankRelativeTolerance);
  }
  Eigen::VectorXd orth;
  if (!CertainlyFullRowRank<7>(problem.A)) {
    if (!dense) dense.emplace(problem.A);
    if (!InRange(*dense, problem.b, &orth)) {
      out.solver_status = socp::Status::kPrimalInfeasible;
      out.margin = -std::numeric_limits<double>::infinity();
      return out;
    }
  }
  const socp::Result r = keep ? WorkspaceAccess::Solve(*workspace, kept)
                              : SolveWith(workspace, kForceClosureKey, grasp, problem);
  out.solver_status = r.status;
  if (PrimalInfeasible(r.status)) {
    out.margin = -std::numeric_limits<double>::infinity();
  } else if (Succeeded(r.status) && r.x.size() == problem.c.size()) {
    out.margin = r.x[problem.c.size() - 1];
  }
  out.value = out.rank == 6 && out.margin > kForceClosureMarginTolerance;
  return out;
}

// ---------------------------------------------------------------------------
// Antipodal.

AntipodalResult EvaluateAntipodal(const GraspInput& grasp) {
  grasp.Validate();
  if (grasp.contacts.size() != 2) {
    throw std::invalid_argument("EvaluateAntipodal: needs exactly 2 contacts, got " +
                                std::to_string(grasp.contacts.size()));
  }
  AntipodalResult out;
  const Eigen::Vector3d line = grasp.contacts[1].position - grasp.contacts[0].position;
  const double length = line.norm();
  if (!(length > 1e-12)) {
    out.angles_rad = {std::numeric_limits<double>::quiet_NaN(),
                      std::numeric_limits<double>::quiet_NaN()};
    return out;
  }
  const Eigen::Vector3d d = line / length;
  const Eigen::Vector3d n0 = grasp.contacts[0].inward_normal.normalized();
  const Eigen::Vector3d n1 = grasp.contacts[1].inward_normal.normalized();
  // atan2 of |cross| and dot is accurate near 0 and pi, unlike acos.
  out.angles_rad[0] = std::atan2(n0.cross(d).norm(), n0.dot(d));
  out.angles_rad[1] = std::atan2(n1.cross(-d).norm(), n1.dot(-d));
  const double limit = std::atan(grasp.model.TangentialFriction()) + 1e-9;
  out.value = out.angles_rad[0] <= limit && out.angles_rad[1] <= limit;
  return out;
}

// ---------------------------------------------------------------------------
// All metrics.

GraspScores ScoreGrasp(const GraspInput& grasp, const std::vector<ExternalWrench>& wrenches,
                       const MetricSelection& selection, MetricsWorkspace* workspace) {
  grasp.Validate();
  if (selection.antipodal && grasp.contacts.size() != 2) {
    throw std::invalid_argument("ScoreGrasp: metric 'antipodal' needs exactly 2 contacts, got " +
                                std::to_string(grasp.contacts.size()));
  }
  GraspScores out;
  if (selection.force_closure) out.force_closure = EvaluateForceClosure(grasp, workspace);
  if (selection.antipodal) out.antipodal = EvaluateAntipodal(grasp);
  if (selection.epsilon) out.epsilon = EvaluateEpsilon(grasp);
  if (selection.required_force) {
    out.required_force.reserve(wrenches.size());
    for (const ExternalWrench& w : wrenches) {
      out.required_force.push_back(EvaluateRequiredForce(grasp, w, workspace));
    }
  }
  return out;
}

}  // namespace graspeval::mechanics
