// Primal-dual interior-point method on the homogeneous self-dual embedding,
// with Nesterov-Todd scaling and Mehrotra's predictor-corrector, whose
// second-order term is held in a centrality box, plus one centrality corrector
// when the combined step is short. Iterative refinement
// runs only once a step has missed its predicted residual reduction.
//
// Scaled problem (after Ruiz equilibration, x = Dc xs, y = Ea ys, z = Eg zs,
// s = Eg^{-1} ss): the iterates (x, y, z, s, tau, kappa) satisfy at the solution
//   rx = A'y + G'z + c tau = 0,   ry = -A x + b tau = 0,
//   rz = -G x + h tau - s = 0,    rt = -c'x - b'y - h'z - kappa = 0,
// with (s, z) in K and tau, kappa >= 0. Each Newton step solves the KKT system
//   [[d I, A', G'], [A, -d I, 0], [G, 0, -W'W - d I]]
// twice (one right-hand side is fixed per iteration), with the W'W block of a
// large cone expanded sparsely by two extra rows.
#include "graspeval/socp/solver.hpp"

#include <amd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include "socp/internal.hpp"

namespace graspeval::socp {

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kStepFraction = 0.99;
// Terminal phase: once the affine step reaches almost all the way (sigma below
// kTerminalSigma), a step of 0.99 of the way to the boundary would cap the
// reduction of the residuals at 100x per iteration; there the step goes to
// kTerminalStepFraction of it (2000x per iteration).
constexpr double kTerminalSigma = 1e-4;
constexpr double kTerminalStepFraction = 0.9995;
// Deeper still (sigma below 1e-8: the affine step reached 0.998 of the way),
// the prediction is nearly exact and a step of 0.9999 of the way (10^4x) can
// end the solve an iteration earlier: the 2-soft-finger benchmark problem ends
// its 5th iteration at a primal residual of 3.0e-8 with 0.9995, 5.7e-9 with 0.9999.
constexpr double kDeepTerminalSigma = 1e-8;
constexpr double kDeepTerminalStepFraction = 0.9999;
// Centrality corrector: tried when the combined step to the boundary is below
// kCorrectorBelow; aims at that step plus kCorrectorReach; kept when its step is
// at least kCorrectorGain times the combined one. kCorrectorBox (times sigma mu)
// is also the box of the combined step's second-order term outside the
// terminal phase. The corrector costs an extra solve: tried on every step short
// of a full one it saves about as many iterations as its cost (grasp-size
// families), so it runs only below 0.7.
constexpr double kCorrectorBelow = 0.7;
constexpr double kCorrectorReach = 0.3;
constexpr double kCorrectorBox[2] = {0.1, 10.0};
constexpr double kCorrectorGain = 1.0;
constexpr double kMinScale = 1e-4;  // bounds of the accumulated equilibration
constexpr double kMaxScale = 1e4;
constexpr double kInitialMargin = 1e-8;  // relative cone margin of the initial point
constexpr int kFactorAttempts = 4;         // factorisations tried per iteration
constexpr double kRegularizationRaise = 100.0;  // static regularisation factor per retry
constexpr double kMinRaisedRegularization = 1e-10;  // floor when raising a zero setting
constexpr double kRefineBelow = 1e-3;   // refine KKT solves once a residual measure is below this
constexpr double kRefineSafety = 1e-2;  // predicted refined residual must be this far below the tolerance
// Refinement is switched on for the rest of a solve once a step's linear
// residuals miss their exact Newton prediction by more than this factor plus
// kRefineMissTol times the feasibility tolerance.
constexpr double kRefineMissFactor = 2.0;
constexpr double kRefineMissTol = 1e-2;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

double InfNorm(const Eigen::VectorXd& v) { return v.size() == 0 ? 0.0 : v.lpNorm<Eigen::Infinity>(); }

bool AllFinite(const Eigen::VectorXd& v) { return v.size() == 0 || v.allFinite(); }

// The correction that moves e into [lo, hi], downwards by at most hi: the
// centrality box's rule for one eigenvalue of a complementarity product.
double BoxMove(double e, double lo, double hi) { return std::max(std::clamp(e, lo, hi) - e, -hi); }

bool AllFinite(const SparseMatrix& m) {
  if (!m.isCompressed()) {  // values of an uncompressed matrix are not contiguous
    for (int j = 0; j < m.outerSize(); ++j)
      for (SparseMatrix::InnerIterator e(m, j); e; ++e)
        if (!std::isfinite(e.value())) return false;
    return true;
  }
  for (int k = 0; k < m.nonZeros(); ++k)
    if (!std::isfinite(m.valuePtr()[k])) return false;
  return true;
}

// y += alpha * M x (CSC), no allocation.
void AddMatVec(const SparseMatrix& m, const double* x, double alpha, double* y) {
  const int* outer = m.outerIndexPtr();
  const int* inner = m.innerIndexPtr();
  const double* val = m.valuePtr();
  for (int j = 0; j < m.outerSize(); ++j) {
    const double xj = alpha * x[j];
    if (xj == 0.0) continue;
    for (int p = outer[j]; p < outer[j + 1]; ++p) y[inner[p]] += val[p] * xj;
  }
}

// y += alpha * M' x (CSC), no allocation.
void AddMatTVec(const SparseMatrix& m, const double* x, double alpha, double* y) {
  const int* outer = m.outerIndexPtr();
  const int* inner = m.innerIndexPtr();
  const double* val = m.valuePtr();
  for (int j = 0; j < m.outerSize(); ++j) {
    double acc = 0.0;
    for (int p = outer[j]; p < outer[j + 1]; ++p) acc += val[p] * x[inner[p]];
    y[j] += alpha * acc;
  }
}

// One pass over M (CSC): ax -= M x and aty += M' yz, no allocation.
void ResidualPass(const SparseMatrix& m, const double* x, const double* yz, double* ax, double* aty) {
  const int* outer = m.outerIndexPtr();
  const int* inner = m.innerIndexPtr();
  const double* val = m.valuePtr();
  for (int j = 0; j < m.outerSize(); ++j) {
    const double xj = x[j];
    double acc = 0.0;
    for (int p = outer[j]; p < outer[j + 1]; ++p) {
      const int i = inner[p];
      ax[i] -= val[p] * xj;
      acc += val[p] * yz[i];
    }
    aty[j] += acc;
  }
}

SparseMatrix Compressed(const SparseMatrix& m) {
  SparseMatrix out = m;
  out.makeCompressed();
  return out;
}

}  // namespace

int Cones::Dimension() const {
  int d = nonneg;
  for (int q : soc) d += q;
  return d;
}

std::string_view ToString(Status status) {
  switch (status) {
    case Status::kSolved: return "solved";
    case Status::kAlmostSolved: return "almost_solved";
    case Status::kPrimalInfeasible: return "primal_infeasible";
    case Status::kAlmostPrimalInfeasible: return "almost_primal_infeasible";
    case Status::kDualInfeasible: return "dual_infeasible";
    case Status::kAlmostDualInfeasible: return "almost_dual_infeasible";
    case Status::kMaxIterations: return "max_iterations";
    case Status::kMaxTime: return "max_time";
    case Status::kNumericalError: return "numerical_error";
    case Status::kInsufficientProgress: return "insufficient_progress";
  }
  return "unknown";
}

void Settings::Validate() const {
  auto fail = [](const char* field, const std::string& what) {
    throw std::invalid_argument(std::string("socp::Settings: ") + field + " " + what);
  };
  auto positive = [&](const char* field, double v) {
    if (!(v > 0.0) || std::isnan(v)) fail(field, "must be > 0, got " + std::to_string(v));
  };
  auto nonneg = [&](const char* field, double v) {
    if (!(v >= 0.0) || !std::isfinite(v)) fail(field, "must be finite and >= 0, got " + std::to_string(v));
  };
  if (max_iterations < 1) fail("max_iterations", "must be >= 1, got " + std::to_string(max_iterations));
  positive("max_time_s", max_time_s);
  positive("tol_gap_abs", tol_gap_abs);
  positive("tol_gap_rel", tol_gap_rel);
  positive("tol_feas", tol_feas);
  positive("tol_infeas", tol_infeas);
  if (!(tol_almost_factor >= 1.0) || !std::isfinite(tol_almost_factor))
    fail("tol_almost_factor", "must be finite and >= 1, got " + std::to_string(tol_almost_factor));
  if (equilibration_iterations < 0)
    fail("equilibration_iterations", "must be >= 0, got " + std::to_string(equilibration_iterations));
  nonneg("static_regularization", static_regularization);
  nonneg("dynamic_regularization_eps", dynamic_regularization_eps);
  positive("dynamic_regularization_delta", dynamic_regularization_delta);
  if (!std::isfinite(dynamic_regularization_delta)) fail("dynamic_regularization_delta", "must be finite");
  if (iterative_refinement_steps < 0)
    fail("iterative_refinement_steps", "must be >= 0, got " + std::to_string(iterative_refinement_steps));
  positive("iterative_refinement_tol", iterative_refinement_tol);
  if (dense_cone_max_size < 1)
    fail("dense_cone_max_size", "must be >= 1, got " + std::to_string(dense_cone_max_size));
}

struct Solver::Impl {
  Settings settings;
  bool is_setup = false;
  double setup_time_s = 0.0;

  // Original data.
  Problem orig;
  int n = 0, p = 0, m = 0;
  double norm_b = 0, norm_h = 0, norm_c = 0;

  // Equilibration: xs = x ./ dcol, ys = y ./ ea, zs = z ./ eg.
  Eigen::VectorXd dcol, ea, eg;
  Eigen::VectorXd inv_dcol, inv_ea, inv_eg;  // reciprocals, for the residual measures
  SparseMatrix As, Gs;
  Eigen::VectorXd cs, bs, hs;
  // Equilibration work vectors (kept so that Update() does not allocate them).
  Eigen::VectorXd eq_col_max, eq_row_a, eq_row_g, eq_fc, eq_fa, eq_fg;

  // Cone layout.
  struct Soc {
    int offset = 0;  // first row within z
    int size = 0;
    bool expanded = false;
    int extra = -1;           // KKT index of the v row (u row is extra + 1)
    int dense_slot = -1;      // first of the size*(size-1)/2 off-diagonal slots
    int vec_slot = -1;        // first of the 2*size expansion slots (v then u)
  };
  std::vector<Soc> socs;
  int nonneg = 0;
  int degree = 0;
  bool any_expanded = false;
  std::vector<double> cone_in, cone_out;  // one large cone's entries (work)

  // KKT: upper triangle of the permuted matrix in CSC, and the slot maps.
  int kkt_n = 0;
  std::vector<int> kp, ki;
  std::vector<double> kx;
  std::vector<int> perm, pinv;
  std::vector<int8_t> sign;      // per permuted row
  std::vector<double> reg;       // static regularisation per permuted row (current level)
  std::vector<char> reg_row;     // rows that take static regularisation
  double reg_level = 0.0;
  std::vector<int> slot_a, slot_g, slot_diag, slot_dense, slot_vec;
  internal::SparseLdl ldl;

  // Iterates and work (scaled space).
  Eigen::VectorXd x, y, z, s, dx, dy, dz, ds, x1, y1, z1, neg_cs;
  Eigen::VectorXd rx, ry, rz, lambda, wbar, eta, ws1, ws2, ws3, rhs_x, rhs_y, rhs_z, dsa, dza;
  Eigen::VectorXd inv_1pw0;  // per cone: 1 / (1 + wbar_0), for applying W
  // Centrality corrector work: its direction and the trial products.
  Eigen::VectorXd cx_, cy_, cz_, cs_, cw1, cw2, cw3, zero_n, zero_p;
  std::vector<double> kkt_rhs, kkt_sol, kkt_rhs_f, kkt_sol_f, kkt_rhs2, kkt_sol2, kkt_res, kkt_corr;
  double tau = 1, kappa = 1;
  // Best iterate seen (by the largest relative residual/gap), returned when the
  // iterations end without converging.
  Eigen::VectorXd best_x, best_y, best_z, best_s;
  double best_tau = 1, best_kappa = 1;

  void ValidateProblem(const Problem& prob) const;
  void Equilibrate();
  void BuildKkt();
  void WriteStaticValues();
  bool ComputeScaling();
  void WriteScalingValues(bool identity);
  bool Factor();
  void ScaleStaticRegularization(double factor);
  void ResetStaticRegularization();
  void SolveKkt(const Eigen::VectorXd& bx, const Eigen::VectorXd& by, const Eigen::VectorXd& bz,
                Eigen::VectorXd& ox, Eigen::VectorXd& oy, Eigen::VectorXd& oz, bool refine = true);
  // Two systems with the same factorisation, one pass over L for both.
  void SolveKktPair(const Eigen::VectorXd& bx1, const Eigen::VectorXd& by1, const Eigen::VectorXd& bz1,
                    Eigen::VectorXd& ox1, Eigen::VectorXd& oy1, Eigen::VectorXd& oz1, bool refine1,
                    const Eigen::VectorXd& bx2, const Eigen::VectorXd& by2, const Eigen::VectorXd& bz2,
                    Eigen::VectorXd& ox2, Eigen::VectorXd& oy2, Eigen::VectorXd& oz2, bool refine2);
  void LoadRhs(const Eigen::VectorXd& bx, const Eigen::VectorXd& by, const Eigen::VectorXd& bz,
               double* rhs) const;
  void UnloadSolution(const double* sol, Eigen::VectorXd& ox, Eigen::VectorXd& oy, Eigen::VectorXd& oz) const;
  // Solves the fixed system K [x1; y1; z1] = [-c; b; h], whose right-hand side
  // was loaded into kkt_rhs_f once per solve, and a second system, in one pass.
  void SolveFixedAndSecond(Eigen::VectorXd& ox1, Eigen::VectorXd& oy1, Eigen::VectorXd& oz1,
                           const Eigen::VectorXd& bx2, const Eigen::VectorXd& by2, const Eigen::VectorXd& bz2,
                           Eigen::VectorXd& ox2, Eigen::VectorXd& oy2, Eigen::VectorXd& oz2);
  void Refine(const double* rhs, double* sol);
  // Replaces, in the residual res of the expanded KKT system at sol, each large
  // cone's expanded terms by the exact scaling -W'W applied as an operator, and
  // zeroes the residual of the extra rows: refinement then converges to the
  // solution of the unexpanded system, which the expansion only approximates
  // near the cone boundary (cancellation in D + u u' - v v').
  void ExactConeResidual(const double* sol, double* res);
  void ApplyW(const Eigen::VectorXd& in, Eigen::VectorXd& out, bool inverse) const;
  void JordanProduct(const Eigen::VectorXd& a, const Eigen::VectorXd& b, Eigen::VectorXd& out) const;
  void JordanDivide(const Eigen::VectorXd& lam, const Eigen::VectorXd& r, Eigen::VectorXd& out) const;
  // out = (the eigenvalues of v, per cone, moved into [lo, hi], each by at most
  // hi downwards) - v.
  void BoxCorrection(const Eigen::VectorXd& v, double lo, double hi, Eigen::VectorXd& out) const;
  double MinEigen(const Eigen::VectorXd& v) const;
  void AddIdentity(Eigen::VectorXd& v, double alpha) const;
  double MaxStep(const Eigen::VectorXd& v, const Eigen::VectorXd& dv) const;
  void Residuals();
  Result Run();
  void FinalResiduals(Result& r);
};

void Solver::Impl::ValidateProblem(const Problem& prob) const {
  auto fail = [](const std::string& what) { throw std::invalid_argument("socp::Problem: " + what); };
  const long nn = prob.c.size();
  if (prob.A.cols() != nn && !(prob.A.rows() == 0 && prob.A.cols() == 0))
    fail("A has " + std::to_string(prob.A.cols()) + " columns, c has " + std::to_string(nn) + " entries");
  if (prob.G.cols() != nn && !(prob.G.rows() == 0 && prob.G.cols() == 0))
    fail("G has " + std::to_string(prob.G.cols()) + " columns, c has " + std::to_string(nn) + " entries");
  if (prob.A.rows() != prob.b.size())
    fail("A has " + std::to_string(prob.A.rows()) + " rows, b has " + std::to_string(prob.b.size()) + " entries");
  if (prob.G.rows() != prob.h.size())
    fail("G has " + std::to_string(prob.G.rows()) + " rows, h has " + std::to_string(prob.h.size()) + " entries");
  if (prob.cones.nonneg < 0) fail("cones.nonneg is negative (" + std::to_string(prob.cones.nonneg) + ")");
  for (size_t i = 0; i < prob.cones.soc.size(); ++i)
    if (prob.cones.soc[i] < 1)
      fail("cones.soc[" + std::to_string(i) + "] has size " + std::to_string(prob.cones.soc[i]) + " (< 1)");
  if (prob.cones.Dimension() != prob.G.rows())
    fail("cones have dimension " + std::to_string(prob.cones.Dimension()) + ", G has " +
         std::to_string(prob.G.rows()) + " rows");
  if (!AllFinite(prob.c)) fail("c has a NaN or Inf entry");
  if (!AllFinite(prob.b)) fail("b has a NaN or Inf entry");
  if (!AllFinite(prob.h)) fail("h has a NaN or Inf entry");
  if (!AllFinite(prob.A)) fail("A has a NaN or Inf entry");
  if (!AllFinite(prob.G)) fail("G has a NaN or Inf entry");
  if (!std::isfinite(prob.objective_constant)) fail("objective_constant is NaN or Inf");
}

void Solver::Impl::Equilibrate() {
  dcol.setOnes(n);
  ea.setOnes(p);
  eg.setOnes(m);
  // As and Gs have orig's pattern (Setup() copies it): copy the values only.
  std::copy(orig.A.valuePtr(), orig.A.valuePtr() + orig.A.nonZeros(), As.valuePtr());
  std::copy(orig.G.valuePtr(), orig.G.valuePtr() + orig.G.nonZeros(), Gs.valuePtr());
  if (settings.equilibrate) {
    Eigen::VectorXd& col_max = eq_col_max;
    Eigen::VectorXd& row_a = eq_row_a;
    Eigen::VectorXd& row_g = eq_row_g;
    col_max.resize(n);
    row_a.resize(p);
    row_g.resize(m);
    eq_fc.resize(n);
    eq_fa.resize(p);
    eq_fg.resize(m);
    for (int it = 0; it < settings.equilibration_iterations; ++it) {
      col_max.setZero();
      row_a.setZero();
      row_g.setZero();
      for (int j = 0; j < n; ++j) {
        for (SparseMatrix::InnerIterator e(As, j); e; ++e) {
          const double v = std::abs(e.value());
          col_max[j] = std::max(col_max[j], v);
          row_a[e.row()] = std::max(row_a[e.row()], v);
        }
        for (SparseMatrix::InnerIterator e(Gs, j); e; ++e) {
          const double v = std::abs(e.value());
          col_max[j] = std::max(col_max[j], v);
          row_g[e.row()] = std::max(row_g[e.row()], v);
        }
      }
      // One factor per second-order cone keeps the cone invariant.
      for (const Soc& q : socs) {
        double mx = 0.0;
        for (int i = 0; i < q.size; ++i) mx = std::max(mx, row_g[q.offset + i]);
        for (int i = 0; i < q.size; ++i) row_g[q.offset + i] = mx;
      }
      auto factor = [](double v) {
        if (v <= 0.0) return 1.0;
        return std::clamp(1.0 / std::sqrt(v), 1e-4, 1e4);
      };
      // The accumulated scaling stays within [kMinScale, kMaxScale].
      auto limit = [](double f, double total) {
        return std::clamp(f * total, kMinScale, kMaxScale) / total;
      };
      Eigen::VectorXd& fc = eq_fc;
      Eigen::VectorXd& fa = eq_fa;
      Eigen::VectorXd& fg = eq_fg;
      for (int j = 0; j < n; ++j) fc[j] = limit(factor(col_max[j]), dcol[j]);
      for (int i = 0; i < p; ++i) fa[i] = limit(factor(row_a[i]), ea[i]);
      for (int i = 0; i < m; ++i) fg[i] = limit(factor(row_g[i]), eg[i]);
      for (int j = 0; j < n; ++j) {
        for (SparseMatrix::InnerIterator e(As, j); e; ++e) e.valueRef() *= fa[e.row()] * fc[j];
        for (SparseMatrix::InnerIterator e(Gs, j); e; ++e) e.valueRef() *= fg[e.row()] * fc[j];
      }
      dcol.array() *= fc.array();
      ea.array() *= fa.array();
      eg.array() *= fg.array();
    }
  }
  cs = orig.c.cwiseProduct(dcol);
  bs = orig.b.cwiseProduct(ea);
  hs = orig.h.cwiseProduct(eg);
  inv_dcol = dcol.cwiseInverse();
  inv_ea = ea.cwiseInverse();
  inv_eg = eg.cwiseInverse();
}

void Solver::Impl::BuildKkt() {
  // Cone layout and extra rows.
  socs.clear();
  nonneg = orig.cones.nonneg;
  int offset = nonneg;
  int extra = n + p + m;
  int dense_slots = 0, vec_slots = 0;
  for (int q : orig.cones.soc) {
    Soc c;
    c.offset = offset;
    c.size = q;
    c.expanded = q > settings.dense_cone_max_size;
    if (c.expanded) {
      c.extra = extra;
      extra += 2;
      c.vec_slot = vec_slots;
      vec_slots += 2 * q;
    } else {
      c.dense_slot = dense_slots;
      dense_slots += q * (q - 1) / 2;
    }
    socs.push_back(c);
    offset += q;
  }
  degree = nonneg + static_cast<int>(socs.size());
  kkt_n = extra;
  any_expanded = false;
  int max_expanded = 0;
  for (const Soc& c : socs)
    if (c.expanded) {
      any_expanded = true;
      max_expanded = std::max(max_expanded, c.size);
    }
  cone_in.assign(max_expanded, 0.0);
  cone_out.assign(max_expanded, 0.0);
  const int nk = kkt_n;

  // Entries of the upper triangle in the original ordering, with their source.
  struct Entry { int row, col, id; };
  std::vector<Entry> entries;
  const int nnz_a = static_cast<int>(As.nonZeros()), nnz_g = static_cast<int>(Gs.nonZeros());
  entries.reserve(nk + nnz_a + nnz_g + dense_slots + vec_slots);
  // id ranges: [0, nk) diagonal, then A, G, dense, vec.
  const int id_a = nk, id_g = id_a + nnz_a, id_dense = id_g + nnz_g, id_vec = id_dense + dense_slots;
  for (int i = 0; i < nk; ++i) entries.push_back({i, i, i});
  for (int j = 0; j < n; ++j) {
    for (int k = As.outerIndexPtr()[j]; k < As.outerIndexPtr()[j + 1]; ++k)
      entries.push_back({j, n + As.innerIndexPtr()[k], id_a + k});
    for (int k = Gs.outerIndexPtr()[j]; k < Gs.outerIndexPtr()[j + 1]; ++k)
      entries.push_back({j, n + p + Gs.innerIndexPtr()[k], id_g + k});
  }
  for (const Soc& c : socs) {
    const int base = n + p + c.offset;
    if (c.expanded) {
      for (int i = 0; i < c.size; ++i) entries.push_back({base + i, c.extra, id_vec + c.vec_slot + i});
      for (int i = 0; i < c.size; ++i)
        entries.push_back({base + i, c.extra + 1, id_vec + c.vec_slot + c.size + i});
    } else {
      int k = 0;
      for (int b = 1; b < c.size; ++b)
        for (int a = 0; a < b; ++a) entries.push_back({base + a, base + b, id_dense + c.dense_slot + k++});
    }
  }

  // AMD on the symmetric pattern.
  {
    std::vector<int> cnt(nk + 1, 0);
    for (const Entry& e : entries) ++cnt[e.col + 1];
    for (int j = 0; j < nk; ++j) cnt[j + 1] += cnt[j];
    std::vector<int> ai(entries.size());
    std::vector<int> pos(cnt.begin(), cnt.end() - 1);
    for (const Entry& e : entries) ai[pos[e.col]++] = e.row;
    perm.assign(nk, 0);
    if (nk > 0) {
      double control[AMD_CONTROL], info[AMD_INFO];
      amd_defaults(control);
      const int status = amd_order(nk, cnt.data(), ai.data(), perm.data(), control, info);
      if (status != AMD_OK && status != AMD_OK_BUT_JUMBLED)
        throw std::invalid_argument("socp::Solver::Setup: AMD ordering failed (status " +
                                    std::to_string(status) + ")");
    }
  }
  pinv.assign(nk, 0);
  for (int k = 0; k < nk; ++k) pinv[perm[k]] = k;

  // Permuted upper triangle in CSC; rows sorted within a column.
  std::vector<Entry> pe(entries.size());
  for (size_t k = 0; k < entries.size(); ++k) {
    const int a = pinv[entries[k].row], b = pinv[entries[k].col];
    pe[k] = {std::min(a, b), std::max(a, b), entries[k].id};
  }
  std::sort(pe.begin(), pe.end(), [](const Entry& a, const Entry& b) {
    return a.col != b.col ? a.col < b.col : a.row < b.row;
  });
  kp.assign(nk + 1, 0);
  ki.resize(pe.size());
  kx.assign(pe.size(), 0.0);
  slot_diag.assign(nk, -1);
  slot_a.assign(nnz_a, -1);
  slot_g.assign(nnz_g, -1);
  slot_dense.assign(dense_slots, -1);
  slot_vec.assign(vec_slots, -1);
  for (size_t k = 0; k < pe.size(); ++k) {
    ++kp[pe[k].col + 1];
    ki[k] = pe[k].row;
    const int id = pe[k].id, slot = static_cast<int>(k);
    if (id < id_a) slot_diag[id] = slot;
    else if (id < id_g) slot_a[id - id_a] = slot;
    else if (id < id_dense) slot_g[id - id_g] = slot;
    else if (id < id_vec) slot_dense[id - id_dense] = slot;
    else slot_vec[id - id_vec] = slot;
  }
  for (int j = 0; j < nk; ++j) kp[j + 1] += kp[j];

  // Expected pivot signs and static regularisation (permuted order).
  sign.assign(nk, -1);
  for (int j = 0; j < n; ++j) sign[pinv[j]] = 1;
  for (const Soc& c : socs)
    if (c.expanded) sign[pinv[c.extra + 1]] = 1;
  // The expansion rows are exact by construction (pivots +-eta^2): no shift there.
  reg_row.assign(nk, 1);
  for (const Soc& c : socs)
    if (c.expanded) reg_row[pinv[c.extra]] = reg_row[pinv[c.extra + 1]] = 0;
  reg.assign(nk, 0.0);
  ResetStaticRegularization();

  ldl.Analyze(nk, kp, ki);

  // Work vectors.
  x.setZero(n); neg_cs.setZero(n); dx.setZero(n); x1.setZero(n); rx.setZero(n); rhs_x.setZero(n);
  y.setZero(p); dy.setZero(p); y1.setZero(p); ry.setZero(p); rhs_y.setZero(p);
  z.setZero(m); s.setZero(m); dz.setZero(m); ds.setZero(m); z1.setZero(m); rz.setZero(m);
  lambda.setZero(m); wbar.setZero(m); ws1.setZero(m); ws2.setZero(m); ws3.setZero(m);
  rhs_z.setZero(m); dsa.setZero(m); dza.setZero(m);
  cx_.setZero(n); cy_.setZero(p); cz_.setZero(m); cs_.setZero(m); cw1.setZero(m); cw2.setZero(m); cw3.setZero(m);
  zero_n.setZero(n); zero_p.setZero(p);
  eta.setOnes(static_cast<int>(socs.size()));
  inv_1pw0.setConstant(static_cast<int>(socs.size()), 0.5);
  best_x.setZero(n); best_y.setZero(p); best_z.setZero(m); best_s.setZero(m);
  kkt_rhs.assign(nk, 0.0);
  kkt_sol.assign(nk, 0.0);
  kkt_rhs2.assign(nk, 0.0);
  kkt_rhs_f.assign(nk, 0.0);
  kkt_sol_f.assign(nk, 0.0);
  kkt_sol2.assign(nk, 0.0);
  kkt_res.assign(nk, 0.0);
  kkt_corr.assign(nk, 0.0);
}

void Solver::Impl::WriteStaticValues() {
  for (int k = 0; k < static_cast<int>(slot_a.size()); ++k) kx[slot_a[k]] = As.valuePtr()[k];
  for (int k = 0; k < static_cast<int>(slot_g.size()); ++k) kx[slot_g[k]] = Gs.valuePtr()[k];
  for (int j = 0; j < n + p; ++j) kx[slot_diag[j]] = reg[pinv[j]];
}

void Solver::Impl::WriteScalingValues(bool identity) {
  const int zb = n + p;
  for (int i = 0; i < nonneg; ++i) {
    const double w2 = identity ? 1.0 : wbar[i] * wbar[i];
    kx[slot_diag[zb + i]] = -w2 + reg[pinv[zb + i]];
  }
  for (size_t ci = 0; ci < socs.size(); ++ci) {
    const Soc& c = socs[ci];
    const double e2 = identity ? 1.0 : eta[ci] * eta[ci];
    const double* w = wbar.data() + c.offset;
    const int base = zb + c.offset;
    if (!c.expanded) {
      // -W'W = -eta^2 (2 w w' - J).
      for (int a = 0; a < c.size; ++a) {
        const double jaa = a == 0 ? 1.0 : -1.0;
        const double v = identity ? 1.0 : e2 * (2.0 * w[a] * w[a] - jaa);
        kx[slot_diag[base + a]] = -v + reg[pinv[base + a]];
      }
      int k = c.dense_slot;
      for (int b = 1; b < c.size; ++b)
        for (int a = 0; a < b; ++a) kx[slot_dense[k++]] = identity ? 0.0 : -e2 * 2.0 * w[a] * w[b];
    } else {
      double r = 0.0;
      if (!identity) {
        for (int i = 1; i < c.size; ++i) r += w[i] * w[i];
        r = std::sqrt(r);
      }
      const internal::SocExpansion ex =
          identity ? internal::SocExpansion{} : internal::ComputeSocExpansion(w[0], r);
      const double inv_r = r > 0.0 ? 1.0 / r : 0.0;
      kx[slot_diag[base]] = -e2 * ex.d1 + reg[pinv[base]];
      for (int i = 1; i < c.size; ++i) kx[slot_diag[base + i]] = -e2 + reg[pinv[base + i]];
      kx[slot_vec[c.vec_slot]] = e2 * ex.v0;
      kx[slot_vec[c.vec_slot + c.size]] = e2 * ex.u0;
      for (int i = 1; i < c.size; ++i) {
        const double what = w[i] * inv_r;
        kx[slot_vec[c.vec_slot + i]] = e2 * ex.v1 * what;
        kx[slot_vec[c.vec_slot + c.size + i]] = e2 * ex.u1 * what;
      }
      kx[slot_diag[c.extra]] = -e2 + reg[pinv[c.extra]];
      kx[slot_diag[c.extra + 1]] = e2 + reg[pinv[c.extra + 1]];
    }
  }
}

bool Solver::Impl::Factor() {
  // On failure (pivot growth from cancellation), raise the static regularisation
  // and factor again; iterative refinement against the unregularised matrix
  // recovers the accuracy. The raised level is kept for the rest of the solve.
  for (int attempt = 0; attempt < kFactorAttempts; ++attempt) {
    const int bumped = ldl.Factor(kx, sign, settings.dynamic_regularization_eps,
                                  settings.dynamic_regularization_delta);
    if (settings.verbose && bumped != 0) std::fprintf(stderr, "    ldl: %d pivots bumped\n", bumped);
    if (bumped >= 0) return true;
    ScaleStaticRegularization(kRegularizationRaise);
  }
  return false;
}

void Solver::Impl::ScaleStaticRegularization(double factor) {
  const double level = std::max(reg_level * factor, kMinRaisedRegularization);
  for (int k = 0; k < kkt_n; ++k) {
    if (!reg_row[k]) continue;
    const double v = sign[k] * level;
    kx[slot_diag[perm[k]]] += v - reg[k];
    reg[k] = v;
  }
  reg_level = level;
  if (settings.verbose) std::fprintf(stderr, "    static regularisation raised to %g\n", level);
}

void Solver::Impl::ResetStaticRegularization() {
  reg_level = settings.static_regularization;
  for (int k = 0; k < kkt_n; ++k) reg[k] = reg_row[k] ? sign[k] * reg_level : 0.0;
}

void Solver::Impl::LoadRhs(const Eigen::VectorXd& bx, const Eigen::VectorXd& by,
                           const Eigen::VectorXd& bz, double* rhs) const {
  for (int j = 0; j < n; ++j) rhs[pinv[j]] = bx[j];
  for (int j = 0; j < p; ++j) rhs[pinv[n + j]] = by[j];
  for (int j = 0; j < m; ++j) rhs[pinv[n + p + j]] = bz[j];
  for (int j = n + p + m; j < kkt_n; ++j) rhs[pinv[j]] = 0.0;
}

void Solver::Impl::UnloadSolution(const double* sol, Eigen::VectorXd& ox, Eigen::VectorXd& oy,
                                  Eigen::VectorXd& oz) const {
  for (int j = 0; j < n; ++j) ox[j] = sol[pinv[j]];
  for (int j = 0; j < p; ++j) oy[j] = sol[pinv[n + j]];
  for (int j = 0; j < m; ++j) oz[j] = sol[pinv[n + p + j]];
}

void Solver::Impl::Refine(const double* rhs, double* sol) {
  // Iterative refinement against the matrix without static regularisation;
  // a correction that does not reduce the residual is taken back.
  const int nk = kkt_n;
  double* res = kkt_res.data();
  double* corr = kkt_corr.data();
  double rhs_norm = 0.0;
  for (int k = 0; k < nk; ++k) rhs_norm = std::max(rhs_norm, std::abs(rhs[k]));
  double prev = kInf, last_norm = -1.0;
  int steps_done = 0;
  const int max_steps = settings.iterative_refinement_steps;
  for (int step = 0; step <= max_steps; ++step) {
    for (int k = 0; k < nk; ++k) res[k] = rhs[k] + reg[k] * sol[k];
    for (int j = 0; j < nk; ++j) {
      const double sj = sol[j];
      double acc = 0.0;
      for (int q = kp[j]; q < kp[j + 1]; ++q) {
        const int i = ki[q];
        const double v = kx[q];
        res[i] -= v * sj;
        if (i != j) acc += v * sol[i];
      }
      res[j] -= acc;
    }
    if (any_expanded) ExactConeResidual(sol, res);
    double norm = 0.0;
    for (int k = 0; k < nk; ++k) norm = std::max(norm, std::abs(res[k]));
    last_norm = norm;
    if (norm >= prev) {
      for (int k = 0; k < nk; ++k) sol[k] -= corr[k];
      last_norm = prev;
      break;
    }
    if (!(norm > settings.iterative_refinement_tol * (1.0 + rhs_norm))) break;
    if (step == max_steps) break;
    prev = norm;
    std::copy(res, res + nk, corr);
    ++steps_done;
    ldl.Solve(corr);
    double corr_norm = 0.0, sol_norm = 0.0;
    for (int k = 0; k < nk; ++k) {
      sol[k] += corr[k];
      corr_norm = std::max(corr_norm, std::abs(corr[k]));
      sol_norm = std::max(sol_norm, std::abs(sol[k]));
    }
    // Refinement contracts the residual by about |corr| / |sol| per step (the
    // relative error of the regularised solve): when that predicts a residual
    // far below the tolerance, the next residual evaluation is skipped.
    if (norm * corr_norm <= kRefineSafety * settings.iterative_refinement_tol * (1.0 + rhs_norm) * sol_norm) {
      last_norm = norm * corr_norm / std::max(sol_norm, 1e-300);
      break;
    }
  }
  if (settings.verbose)
    std::fprintf(stderr, "    kkt: |rhs| %.2e refined residual %.2e steps %d\n", rhs_norm, last_norm, steps_done);
}

void Solver::Impl::SolveKkt(const Eigen::VectorXd& bx, const Eigen::VectorXd& by,
                            const Eigen::VectorXd& bz, Eigen::VectorXd& ox, Eigen::VectorXd& oy,
                            Eigen::VectorXd& oz, bool refine) {
  double* rhs = kkt_rhs.data();
  double* sol = kkt_sol.data();
  LoadRhs(bx, by, bz, rhs);
  std::copy(rhs, rhs + kkt_n, sol);
  ldl.Solve(sol);
  if (refine) Refine(rhs, sol);
  UnloadSolution(sol, ox, oy, oz);
}

void Solver::Impl::SolveKktPair(const Eigen::VectorXd& bx1, const Eigen::VectorXd& by1,
                                const Eigen::VectorXd& bz1, Eigen::VectorXd& ox1, Eigen::VectorXd& oy1,
                                Eigen::VectorXd& oz1, bool refine1, const Eigen::VectorXd& bx2,
                                const Eigen::VectorXd& by2, const Eigen::VectorXd& bz2,
                                Eigen::VectorXd& ox2, Eigen::VectorXd& oy2, Eigen::VectorXd& oz2,
                                bool refine2) {
  double* rhs1 = kkt_rhs_f.data();
  double* sol1 = kkt_sol_f.data();
  double* rhs2 = kkt_rhs2.data();
  double* sol2 = kkt_sol2.data();
  LoadRhs(bx1, by1, bz1, rhs1);
  LoadRhs(bx2, by2, bz2, rhs2);
  std::copy(rhs1, rhs1 + kkt_n, sol1);
  std::copy(rhs2, rhs2 + kkt_n, sol2);
  ldl.Solve2(sol1, sol2);
  if (refine1) Refine(rhs1, sol1);
  if (refine2) Refine(rhs2, sol2);
  UnloadSolution(sol1, ox1, oy1, oz1);
  UnloadSolution(sol2, ox2, oy2, oz2);
}

void Solver::Impl::SolveFixedAndSecond(Eigen::VectorXd& ox1, Eigen::VectorXd& oy1, Eigen::VectorXd& oz1,
                                       const Eigen::VectorXd& bx2, const Eigen::VectorXd& by2,
                                       const Eigen::VectorXd& bz2, Eigen::VectorXd& ox2, Eigen::VectorXd& oy2,
                                       Eigen::VectorXd& oz2) {
  const double* rhs1 = kkt_rhs_f.data();
  double* sol1 = kkt_sol_f.data();
  double* rhs2 = kkt_rhs2.data();
  double* sol2 = kkt_sol2.data();
  LoadRhs(bx2, by2, bz2, rhs2);
  std::copy(rhs1, rhs1 + kkt_n, sol1);
  std::copy(rhs2, rhs2 + kkt_n, sol2);
  ldl.Solve2(sol1, sol2);
  UnloadSolution(sol1, ox1, oy1, oz1);
  UnloadSolution(sol2, ox2, oy2, oz2);
}

namespace {
// o = W v (or W^{-1} v) for one second-order cone with normalised scaling point
// w and scale eta; o and v must not alias.
// inv_1pw0 = 1 / (1 + w[0]), computed once per scaling.
void ApplyWSoc(const double* w, double eta, double inv_1pw0, int size, const double* v, double* o,
               bool inverse) {
  if (size == 3 && !inverse) {  // friction cones: the common case, unrolled
    const double dot = w[1] * v[1] + w[2] * v[2];
    const double f = v[0] + dot * inv_1pw0;
    o[0] = eta * (w[0] * v[0] + dot);
    o[1] = eta * (v[1] + f * w[1]);
    o[2] = eta * (v[2] + f * w[2]);
    return;
  }
  double dot = 0.0;
  for (int i = 1; i < size; ++i) dot += w[i] * v[i];
  const double sgn = inverse ? -1.0 : 1.0;
  const double sc = inverse ? 1.0 / eta : eta;
  const double o0 = w[0] * v[0] + sgn * dot;
  const double f = sgn * v[0] + dot * inv_1pw0;
  o[0] = sc * o0;
  for (int i = 1; i < size; ++i) o[i] = sc * (v[i] + f * w[i]);
}
}  // namespace

void Solver::Impl::ExactConeResidual(const double* sol, double* res) {
  const int zb = n + p;
  for (size_t ci = 0; ci < socs.size(); ++ci) {
    const Soc& c = socs[ci];
    if (!c.expanded) continue;
    const int base = zb + c.offset;
    const double tv = sol[pinv[c.extra]], tu = sol[pinv[c.extra + 1]];
    for (int i = 0; i < c.size; ++i) {
      const int k = pinv[base + i];
      const double zi = sol[k];
      cone_in[i] = zi;
      // Take back the expanded terms (the static shift stays removed).
      res[k] += (kx[slot_diag[base + i]] - reg[k]) * zi + kx[slot_vec[c.vec_slot + i]] * tv +
                kx[slot_vec[c.vec_slot + c.size + i]] * tu;
    }
    const double* w = wbar.data() + c.offset;
    ApplyWSoc(w, eta[ci], inv_1pw0[ci], c.size, cone_in.data(), cone_out.data(), false);
    ApplyWSoc(w, eta[ci], inv_1pw0[ci], c.size, cone_out.data(), cone_in.data(), false);
    for (int i = 0; i < c.size; ++i) res[pinv[base + i]] += cone_in[i];  // row: G x - W'W z
    res[pinv[c.extra]] = 0.0;
    res[pinv[c.extra + 1]] = 0.0;
  }
}

// out = W in (or W^{-1} in).
void Solver::Impl::ApplyW(const Eigen::VectorXd& in, Eigen::VectorXd& out, bool inverse) const {
  const double* w = wbar.data();
  const double* v = in.data();
  double* o = out.data();
  if (inverse) {
    for (int i = 0; i < nonneg; ++i) o[i] = v[i] / w[i];
  } else {
    for (int i = 0; i < nonneg; ++i) o[i] = v[i] * w[i];
  }
  for (size_t ci = 0; ci < socs.size(); ++ci) {
    const Soc& c = socs[ci];
    ApplyWSoc(wbar.data() + c.offset, eta[ci], inv_1pw0[ci], c.size, in.data() + c.offset, out.data() + c.offset,
              inverse);
  }
}

void Solver::Impl::JordanProduct(const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                                 Eigen::VectorXd& out) const {
  for (int i = 0; i < nonneg; ++i) out[i] = a[i] * b[i];
  for (const Soc& c : socs) {
    const double* u = a.data() + c.offset;
    const double* v = b.data() + c.offset;
    double* o = out.data() + c.offset;
    double dot = 0.0;
    for (int i = 0; i < c.size; ++i) dot += u[i] * v[i];
    const double u0 = u[0], v0 = v[0];
    for (int i = 1; i < c.size; ++i) o[i] = u0 * v[i] + v0 * u[i];
    o[0] = dot;
  }
}

// out = lam \ r, the inverse of the Jordan product with lam (lam inside K).
void Solver::Impl::JordanDivide(const Eigen::VectorXd& lam, const Eigen::VectorXd& r,
                                Eigen::VectorXd& out) const {
  for (int i = 0; i < nonneg; ++i) out[i] = r[i] / lam[i];
  for (const Soc& c : socs) {
    const double* l = lam.data() + c.offset;
    const double* v = r.data() + c.offset;
    double* o = out.data() + c.offset;
    double l1sq = 0.0, l1v1 = 0.0;
    for (int i = 1; i < c.size; ++i) {
      l1sq += l[i] * l[i];
      l1v1 += l[i] * v[i];
    }
    const double det = (l[0] - std::sqrt(l1sq)) * (l[0] + std::sqrt(l1sq));
    const double o0 = (l[0] * v[0] - l1v1) / det;
    for (int i = 1; i < c.size; ++i) o[i] = (v[i] - o0 * l[i]) / l[0];
    o[0] = o0;
  }
}

void Solver::Impl::BoxCorrection(const Eigen::VectorXd& v, double lo, double hi, Eigen::VectorXd& out) const {
  for (int i = 0; i < nonneg; ++i) out[i] = BoxMove(v[i], lo, hi);
  for (const Soc& c : socs) {
    const double* pv = v.data() + c.offset;
    double* t = out.data() + c.offset;
    double nr = 0.0;
    for (int i = 1; i < c.size; ++i) nr += pv[i] * pv[i];
    nr = std::sqrt(nr);
    const double t1 = BoxMove(pv[0] + nr, lo, hi), t2 = BoxMove(pv[0] - nr, lo, hi);
    t[0] = 0.5 * (t1 + t2);
    // Equal eigenvalues (nr = 0) get equal corrections: no vector part.
    const double f = nr > 0.0 ? 0.5 * (t1 - t2) / nr : 0.0;
    for (int i = 1; i < c.size; ++i) t[i] = f * pv[i];
  }
}

double Solver::Impl::MinEigen(const Eigen::VectorXd& v) const {
  double mn = kInf;
  for (int i = 0; i < nonneg; ++i) mn = std::min(mn, v[i]);
  for (const Soc& c : socs) {
    double nrm = 0.0;
    for (int i = 1; i < c.size; ++i) nrm += v[c.offset + i] * v[c.offset + i];
    mn = std::min(mn, v[c.offset] - std::sqrt(nrm));
  }
  return mn;
}

void Solver::Impl::AddIdentity(Eigen::VectorXd& v, double alpha) const {
  for (int i = 0; i < nonneg; ++i) v[i] += alpha;
  for (const Soc& c : socs) v[c.offset] += alpha;
}

double Solver::Impl::MaxStep(const Eigen::VectorXd& v, const Eigen::VectorXd& dv) const {
  double a = kInf;
  for (int i = 0; i < nonneg; ++i)
    if (dv[i] < 0.0) a = std::min(a, -v[i] / dv[i]);
  for (const Soc& c : socs)
    a = std::min(a, internal::MaxStepSoc(v.data() + c.offset, dv.data() + c.offset, c.size));
  return a;
}

// NT scaling point of (s, z); false when either left the interior.
bool Solver::Impl::ComputeScaling() {
  for (int i = 0; i < nonneg; ++i) {
    if (!(s[i] > 0.0) || !(z[i] > 0.0)) return false;
    lambda[i] = std::sqrt(s[i] * z[i]);
    wbar[i] = s[i] / lambda[i];  // sqrt(s / z)
  }
  for (size_t ci = 0; ci < socs.size(); ++ci) {
    const Soc& c = socs[ci];
    const double* sv = s.data() + c.offset;
    const double* zv = z.data() + c.offset;
    double s1 = 0.0, z1n = 0.0;
    for (int i = 1; i < c.size; ++i) {
      s1 += sv[i] * sv[i];
      z1n += zv[i] * zv[i];
    }
    s1 = std::sqrt(s1);
    z1n = std::sqrt(z1n);
    const double sres = (sv[0] - s1) * (sv[0] + s1);
    const double zres = (zv[0] - z1n) * (zv[0] + z1n);
    if (!(sres > 0.0) || !(zres > 0.0) || !(sv[0] > 0.0) || !(zv[0] > 0.0)) return false;
    const double sn = std::sqrt(sres), zn = std::sqrt(zres);
    const double inv_sn = 1.0 / sn, inv_zn = 1.0 / zn;
    double dot = 0.0;  // sbar' zbar
    for (int i = 0; i < c.size; ++i) dot += sv[i] * zv[i];
    dot *= inv_sn * inv_zn;
    const double inv_2gamma = 0.5 / std::sqrt(0.5 * (1.0 + dot));
    double* w = wbar.data() + c.offset;
    double w1sq = 0.0;
    for (int i = 1; i < c.size; ++i) {
      w[i] = (sv[i] * inv_sn - zv[i] * inv_zn) * inv_2gamma;
      w1sq += w[i] * w[i];
    }
    w[0] = std::sqrt(1.0 + w1sq);  // keeps w'Jw = 1 exactly
    inv_1pw0[ci] = 1.0 / (1.0 + w[0]);
    eta[ci] = std::sqrt(sn * inv_zn);
  }
  // lambda = W z for the cones.
  if (!socs.empty()) {
    ApplyW(z, ws1, false);
    for (const Soc& c : socs)
      for (int i = 0; i < c.size; ++i) lambda[c.offset + i] = ws1[c.offset + i];
  }
  return true;
}

void Solver::Impl::Residuals() {
  // rx = A'y + G'z + c tau
  rx = cs * tau;
  // ry = -A x + b tau, rz = -G x + h tau - s; one pass over each matrix.
  ry = bs * tau;
  rz = hs * tau - s;
  ResidualPass(As, x.data(), y.data(), ry.data(), rx.data());
  ResidualPass(Gs, x.data(), z.data(), rz.data(), rx.data());
}

void Solver::Impl::FinalResiduals(Result& r) {
  // On the original data, with the unscaled vectors held in r (work vectors reused).
  rhs_y = -orig.b;
  AddMatVec(orig.A, r.x.data(), 1.0, rhs_y.data());
  rhs_z = r.s - orig.h;
  AddMatVec(orig.G, r.x.data(), 1.0, rhs_z.data());
  rhs_x = orig.c;
  AddMatTVec(orig.A, r.y.data(), 1.0, rhs_x.data());
  AddMatTVec(orig.G, r.z.data(), 1.0, rhs_x.data());
  r.primal_residual = std::max(InfNorm(rhs_y) / (1.0 + norm_b), InfNorm(rhs_z) / (1.0 + norm_h));
  r.dual_residual = InfNorm(rhs_x) / (1.0 + norm_c);
  r.primal_objective = orig.c.dot(r.x) + orig.objective_constant;
  r.dual_objective = -orig.b.dot(r.y) - orig.h.dot(r.z) + orig.objective_constant;
  r.gap = r.s.dot(r.z);
}

Result Solver::Impl::Run() {
  const auto t0 = Clock::now();
  Result result;
  const Settings& st = settings;
  const bool verbose = st.verbose;

  if (verbose)
    std::fprintf(stderr, "socp: n %d, p %d, m %d, KKT %d rows, nnz(K) %zu, nnz(L) %d\n", n, p, m, kkt_n,
                 kx.size(), ldl.FactorNonzeros());
  // Initial point (ECOS-style): two solves with W = I.
  ResetStaticRegularization();
  WriteStaticValues();
  WriteScalingValues(true);
  if (!Factor()) {
    result.status = Status::kNumericalError;
    result.solve_time_s = Seconds(t0, Clock::now());
    return result;
  }
  // x: min ||s|| s.t. Ax = b, s = h - Gx; (y, z): min ||z|| s.t. A'y + G'z + c = 0.
  // Both systems in one pass over the factor.
  rhs_x.setZero();
  rhs_y.setZero();
  rhs_z.setZero();
  neg_cs = -cs;
  SolveKktPair(rhs_x, bs, hs, x, dy, ws1, false, neg_cs, rhs_y, rhs_z, dx, y, z, false);
  s = -ws1;
  // Shift into the cone's interior; a point barely inside would start with an
  // extremely ill-conditioned scaling, so it is shifted as well.
  auto shift_inside = [&](Eigen::VectorXd& v) {
    const double mn = MinEigen(v);
    if (m > 0 && !(mn >= kInitialMargin * std::max(1.0, InfNorm(v)))) AddIdentity(v, 1.0 - mn);
  };
  shift_inside(s);
  shift_inside(z);
  tau = 1.0;
  kappa = 1.0;
  // The fixed system's right-hand side [-c; b; h] does not change during a solve.
  neg_cs = -cs;
  LoadRhs(neg_cs, bs, hs, kkt_rhs_f.data());

  enum class Outcome { kRunning, kSolved, kPinf, kDinf, kMaxIt, kMaxTime, kNumerical, kStall };
  Outcome outcome = Outcome::kRunning;
  int iter = 0;
  double best_merit = kInf;
  int stall = 0;

  // Residual measures on the original scaling (elementwise unscaling).
  double pres = kInf, dres = kInf, pobj = 0, dobj = 0, gap = kInf, pinf = kInf, dinf = kInf;
  // Inner products of the measured iterate, reused by the step.
  double cx = 0.0, by = 0.0, hz = 0.0, sz = 0.0;
  // lin_res: the linear residuals max(pres, dres) * tau, which an exact Newton
  // step scales by (1 - alpha (1 - sigma)); predicted_res: that prediction.
  double lin_res = kInf, predicted_res = -1.0;
  bool refine_on = false;
  auto measure = [&]() {
    Residuals();
    double ry_n = 0.0, rz_n = 0.0, rx_n = 0.0;
    for (int i = 0; i < p; ++i) ry_n = std::max(ry_n, std::abs(ry[i] * inv_ea[i]));
    for (int i = 0; i < m; ++i) rz_n = std::max(rz_n, std::abs(rz[i] * inv_eg[i]));
    for (int j = 0; j < n; ++j) rx_n = std::max(rx_n, std::abs(rx[j] * inv_dcol[j]));
    lin_res = std::max({ry_n / (1.0 + norm_b), rz_n / (1.0 + norm_h), rx_n / (1.0 + norm_c)});
    pres = std::max(ry_n / (1.0 + norm_b), rz_n / (1.0 + norm_h)) / tau;
    dres = rx_n / (1.0 + norm_c) / tau;
    cx = cs.dot(x);
    by = bs.dot(y);
    hz = hs.dot(z);
    sz = s.dot(z);
    // With the constant, as the final test judges the relative gap.
    pobj = cx / tau + orig.objective_constant;
    dobj = (-by - hz) / tau + orig.objective_constant;
    gap = sz / (tau * tau);
    // Certificates: normalised so that b'y + h'z = -1 (resp. c'x = -1).
    pinf = kInf;
    dinf = kInf;
    if (by + hz < 0.0) {
      double r = 0.0;
      for (int j = 0; j < n; ++j) r = std::max(r, std::abs((rx[j] - cs[j] * tau) * inv_dcol[j]));
      pinf = r / -(by + hz);
    }
    if (cx < 0.0) {
      double r = 0.0;
      for (int i = 0; i < p; ++i) r = std::max(r, std::abs((bs[i] * tau - ry[i]) * inv_ea[i]));
      for (int i = 0; i < m; ++i) r = std::max(r, std::abs((hs[i] * tau - rz[i]) * inv_eg[i]));
      dinf = r / -cx;
    }
  };
  auto converged = [&](double factor) {
    const double tf = st.tol_feas * factor, ta = st.tol_gap_abs * factor, tr = st.tol_gap_rel * factor;
    if (!(pres <= tf && dres <= tf)) return false;
    const double mn = std::min(std::abs(pobj), std::abs(dobj));
    const bool gap_ok = gap <= ta || (mn > 0.0 && gap / mn <= tr);
    const bool obj_ok = std::abs(pobj - dobj) <= ta + tr * std::max(std::abs(pobj), std::abs(dobj));
    return gap_ok && obj_ok;
  };
  auto optimality_score = [&]() {
    const double mn = std::max(1.0, std::min(std::abs(pobj), std::abs(dobj)));
    const double g = std::max(gap, std::abs(pobj - dobj)) / mn;
    const double sc = std::max({pres, dres, g});
    return std::isfinite(sc) ? sc : kInf;
  };
  double best_score = kInf;
  auto primal_infeasible = [&](double factor) { return pinf <= st.tol_infeas * factor && tau < kappa; };
  auto dual_infeasible = [&](double factor) { return dinf <= st.tol_infeas * factor && tau < kappa; };

  const bool time_limited = std::isfinite(st.max_time_s);
  for (;; ++iter) {
    measure();
    // A step whose linear residuals fell short of the exact Newton prediction
    // was spoilt by the regularised solve: refine from now on.
    if (!refine_on && predicted_res >= 0.0 &&
        lin_res > kRefineMissFactor * predicted_res + kRefineMissTol * st.tol_feas) {
      refine_on = true;
      if (verbose) std::fprintf(stderr, "    residual %.2e missed the prediction %.2e: refining\n", lin_res,
                                predicted_res);
    }
    if (verbose)
      std::fprintf(stderr, "%3d pobj %+.8e dobj %+.8e pres %.2e dres %.2e gap %.2e tau %.2e kap %.2e\n", iter,
                   pobj, dobj, pres, dres, gap, tau, kappa);
    if (converged(1.0)) { outcome = Outcome::kSolved; break; }
    if (primal_infeasible(1.0)) { outcome = Outcome::kPinf; break; }
    if (dual_infeasible(1.0)) { outcome = Outcome::kDinf; break; }
    if (iter >= st.max_iterations) { outcome = Outcome::kMaxIt; break; }
    if (time_limited && Seconds(t0, Clock::now()) > st.max_time_s) { outcome = Outcome::kMaxTime; break; }
    const double score = optimality_score();
    if (score < best_score) {
      best_score = score;
      best_x = x; best_y = y; best_z = z; best_s = s; best_tau = tau; best_kappa = kappa;
    }
    const double merit = std::max({pres, dres, std::min(gap, std::abs(pobj - dobj))});
    if (merit < 0.5 * best_merit) {
      best_merit = merit;
      stall = 0;
    } else if (++stall >= 10) {
      outcome = Outcome::kStall;
      break;
    }

    // Far from both an optimum and a certificate, the regularised solve (error
    // ~ static_regularization relative) is accurate enough; closer, refinement
    // runs once a step has shown that it is needed.
    const bool refine = refine_on && (merit < kRefineBelow || std::min(pinf, dinf) < kRefineBelow);

    if (!ComputeScaling()) { outcome = Outcome::kNumerical; break; }
    WriteScalingValues(false);
    if (!Factor()) { outcome = Outcome::kNumerical; break; }

    // Fixed solve K [x1; y1; z1] = [-c; b; h] and the affine (predictor)
    // direction, with one pass over the factor.
    rhs_x = -rx;
    rhs_y = ry;
    rhs_z = rz + s;
    // Neither is refined: the combined step is refined as a whole below.
    SolveFixedAndSecond(x1, y1, z1, rhs_x, rhs_y, rhs_z, dx, dy, dz);
    const double mu = (sz + tau * kappa) / (degree + 1);
    const double rt = -cx - by - hz - kappa;
    const double denom = kappa / tau - cs.dot(x1) - bs.dot(y1) - hs.dot(z1);
    double dtau_rhs = -rt + (-kappa * tau) / tau;
    double dtau = (dtau_rhs + cs.dot(dx) + bs.dot(dy) + hs.dot(dz)) / denom;
    dx += dtau * x1;
    dy += dtau * y1;
    dz += dtau * z1;
    // ds = W(-lambda - W dz) = -s - W^2 dz
    ApplyW(dz, ws1, false);  // ws1 = W dz
    ws2 = -lambda - ws1;     // W^{-1} ds
    double dkappa = (-kappa * tau - kappa * dtau) / tau;
    // W maps K onto itself and s, z onto lambda: the step to the boundary is
    // taken in the scaled space, where ds itself is not needed.
    double alpha = std::min({MaxStep(lambda, ws2), MaxStep(lambda, ws1), 1.0});
    if (dtau < 0.0) alpha = std::min(alpha, -tau / dtau);
    if (dkappa < 0.0) alpha = std::min(alpha, -kappa / dkappa);
    const double sigma = (1.0 - alpha) * (1.0 - alpha) * (1.0 - alpha);
    dza = ws1;  // W dz_a
    dsa = ws2;  // W^{-1} ds_a

    // Combined direction: ds_rhs = -lambda o lambda - (W^{-1}ds_a) o (W dz_a) + sigma mu e.
    // The second-order term v = (W^{-1}ds_a) o (W dz_a) is the complementarity
    // of the full affine step; where its eigenvalues fall outside the box
    // [kCorrectorBox[0], kCorrectorBox[1]] sigma mu, ds_rhs also carries the
    // correction that would move them into it (a centrality correction at the
    // full affine step, which needs no extra solve). Thin feasible sets, such as
    // the torsion bounds of soft fingers, otherwise lose centrality over the
    // iterations and take short steps. Not in the terminal phase: there the box
    // is tiny, and the correction would drive the complementarity down faster
    // than the residuals, which then stall just above the tolerance.
    const bool boxed = sigma >= kTerminalSigma;
    const double box_lo = kCorrectorBox[0] * sigma * mu, box_hi = kCorrectorBox[1] * sigma * mu;
    JordanProduct(lambda, lambda, ws1);
    JordanProduct(dsa, dza, ws2);
    if (boxed) {
      BoxCorrection(ws2, box_lo, box_hi, cw3);
      ws3 = -ws1 - ws2 + cw3;
    } else {
      ws3 = -ws1 - ws2;
    }
    AddIdentity(ws3, sigma * mu);
    JordanDivide(lambda, ws3, ws2);  // xi = lambda \ ds_rhs
    ApplyW(ws2, ws1, false);          // W xi
    const double tk2 = dkappa * dtau;  // the tau-kappa second-order term
    const double dkappa_rhs = -kappa * tau - tk2 + sigma * mu +
                              (boxed ? BoxMove(tk2, box_lo, box_hi) : 0.0);
    rhs_x = -(1.0 - sigma) * rx;
    rhs_y = (1.0 - sigma) * ry;
    rhs_z = (1.0 - sigma) * rz - ws1;
    SolveKkt(rhs_x, rhs_y, rhs_z, dx, dy, dz, false);
    dtau_rhs = -(1.0 - sigma) * rt + dkappa_rhs / tau;
    dtau = (dtau_rhs + cs.dot(dx) + bs.dot(dy) + hs.dot(dz)) / denom;
    if (refine) {
      // Refine the whole step d = d0 + dtau d1 against its right-hand side
      // (one refinement instead of one per system).
      const double* r0 = kkt_rhs.data();
      const double* r1 = kkt_rhs_f.data();
      const double* d0 = kkt_sol.data();
      const double* d1 = kkt_sol_f.data();
      double* rt_all = kkt_rhs2.data();
      double* dt_all = kkt_sol2.data();
      for (int k = 0; k < kkt_n; ++k) {
        rt_all[k] = r0[k] + dtau * r1[k];
        dt_all[k] = d0[k] + dtau * d1[k];
      }
      Refine(rt_all, dt_all);
      UnloadSolution(dt_all, dx, dy, dz);
    } else {
      dx += dtau * x1;
      dy += dtau * y1;
      dz += dtau * z1;
    }
    ApplyW(dz, ws1, false);
    ws3 = ws2 - ws1;  // W^{-1} ds = xi - W dz
    ApplyW(ws3, ds, false);
    if (any_expanded) {
      // Near its boundary a large cone's W'W is too ill-conditioned for
      // W (xi - W dz) to match the linearised feasibility row: there ds is taken
      // from that row, ds = (1 - sigma) rz + h dtau - G dx, so the primal
      // residual falls as predicted; the complementarity row absorbs the error.
      ws3 = (1.0 - sigma) * rz + dtau * hs;
      AddMatVec(Gs, dx.data(), -1.0, ws3.data());
      for (const Soc& c : socs)
        if (c.expanded)
          for (int i = 0; i < c.size; ++i) ds[c.offset + i] = ws3[c.offset + i];
    }
    dkappa = (dkappa_rhs - kappa * dtau) / tau;
    alpha = std::min(MaxStep(s, ds), MaxStep(z, dz));
    if (dtau < 0.0) alpha = std::min(alpha, -tau / dtau);
    if (dkappa < 0.0) alpha = std::min(alpha, -kappa / dkappa);
    // A short combined step means that some complementarity products fell
    // far out of proportion to sigma mu: one centrality corrector
    // (Gondzio's) aims the products at a longer trial step back into
    // [kCorrectorBox[0], kCorrectorBox[1]] sigma mu, and is kept only if the step
    // does not shrink. Its right-hand side has no linear residual, so the
    // residuals still fall as predicted.
    if (!any_expanded && alpha < kCorrectorBelow) {
      const double alpha_t = std::min(1.0, alpha + kCorrectorReach);
      const double smu = sigma * mu, lo = kCorrectorBox[0] * smu, hi = kCorrectorBox[1] * smu;
      // Trial scaled iterates lambda + alpha_t W^{-1} ds and lambda + alpha_t W dz.
      ApplyW(dz, cw1, false);
      cw3 = ws2 - cw1;  // W^{-1} ds
      cw1 = lambda + alpha_t * cw1;
      cw3 = lambda + alpha_t * cw3;
      JordanProduct(cw3, cw1, cw2);  // trial complementarity products
      BoxCorrection(cw2, lo, hi, cw3);  // target: their eigenvalues moved into [lo, hi]
      const double ptk = (tau + alpha_t * dtau) * (kappa + alpha_t * dkappa);
      const double ttk = BoxMove(ptk, lo, hi);
      JordanDivide(lambda, cw3, cw2);  // xi_c
      ApplyW(cw2, cw1, false);
      rhs_z = -cw1;
      SolveKkt(zero_n, zero_p, rhs_z, cx_, cy_, cz_, false);
      const double dtau_c = (ttk / tau + cs.dot(cx_) + bs.dot(cy_) + hs.dot(cz_)) / denom;
      cx_ += dtau_c * x1;
      cy_ += dtau_c * y1;
      cz_ += dtau_c * z1;
      ApplyW(cz_, cw1, false);
      cw3 = cw2 - cw1;
      ApplyW(cw3, cs_, false);
      const double dkappa_c = (ttk - kappa * dtau_c) / tau;
      // Trial combined + corrector.
      cx_ += dx; cy_ += dy; cz_ += dz; cs_ += ds;
      const double ntau = dtau + dtau_c, nkap = dkappa + dkappa_c;
      double a2 = std::min(MaxStep(s, cs_), MaxStep(z, cz_));
      if (ntau < 0.0) a2 = std::min(a2, -tau / ntau);
      if (nkap < 0.0) a2 = std::min(a2, -kappa / nkap);
      if (verbose) std::fprintf(stderr, "    corrector: step %.3e -> %.3e\n", alpha, a2);
      if (a2 >= kCorrectorGain * alpha) {
        dx.swap(cx_); dy.swap(cy_); dz.swap(cz_); ds.swap(cs_);
        dtau = ntau;
        dkappa = nkap;
        alpha = a2;
      }
    }
    const double fraction = sigma < kDeepTerminalSigma ? kDeepTerminalStepFraction
                            : sigma < kTerminalSigma   ? kTerminalStepFraction
                                                       : kStepFraction;
    alpha = std::min(1.0, fraction * alpha);
    if (verbose) std::fprintf(stderr, "    step %.3e sigma %.3e\n", alpha, sigma);
    if (!std::isfinite(alpha) || !(dtau == dtau)) { outcome = Outcome::kNumerical; break; }
    if (alpha < 1e-10) { outcome = Outcome::kStall; break; }
    x += alpha * dx;
    y += alpha * dy;
    z += alpha * dz;
    s += alpha * ds;
    tau += alpha * dtau;
    kappa += alpha * dkappa;
    predicted_res = (1.0 - alpha * (1.0 - sigma)) * lin_res;
    // Keep the embedding well scaled: the iterates are homogeneous in (x..kappa).
    if (tau > 1e6 || tau < 1e-6) {
      const double f = 1.0 / std::max(tau, kappa);
      if (std::isfinite(f) && f > 0.0) {
        x *= f; y *= f; z *= f; s *= f; tau *= f; kappa *= f;
        predicted_res *= f;
      }
    }
  }
  result.iterations = iter;

  // Unscaled vectors.
  auto unscale = [&](double f) {
    result.x = dcol.cwiseProduct(x) * f;
    result.y = ea.cwiseProduct(y) * f;
    result.z = eg.cwiseProduct(z) * f;
    result.s = s.cwiseQuotient(eg) * f;
  };
  if ((outcome == Outcome::kNumerical || outcome == Outcome::kStall || outcome == Outcome::kMaxIt ||
       outcome == Outcome::kMaxTime) &&
      best_score < kInf) {
    measure();
    if (!(optimality_score() <= best_score)) {
      x = best_x; y = best_y; z = best_z; s = best_s; tau = best_tau; kappa = best_kappa;
      measure();
    }
  }
  if ((outcome == Outcome::kNumerical || outcome == Outcome::kStall || outcome == Outcome::kMaxIt ||
       outcome == Outcome::kMaxTime) &&
      converged(st.tol_almost_factor)) {
    outcome = Outcome::kSolved;  // judged below against the almost tolerances
  }
  const bool almost = !converged(1.0);
  if (outcome == Outcome::kSolved) {
    unscale(1.0 / tau);
    FinalResiduals(result);
    const double ta = st.tol_gap_abs, tr = st.tol_gap_rel, tf = st.tol_feas;
    auto ok = [&](double f) {
      const double mn = std::min(std::abs(result.primal_objective), std::abs(result.dual_objective));
      const bool feas = result.primal_residual <= tf * f && result.dual_residual <= tf * f;
      const double g = std::abs(result.gap);
      const bool gap_ok = g <= ta * f || (mn > 0.0 && g / mn <= tr * f);
      return feas && gap_ok;
    };
    if (!almost && ok(1.0)) result.status = Status::kSolved;
    else if (ok(st.tol_almost_factor)) result.status = Status::kAlmostSolved;
    else result.status = Status::kInsufficientProgress;
  } else if (outcome == Outcome::kPinf || (outcome != Outcome::kDinf && primal_infeasible(st.tol_almost_factor))) {
    const double f = -1.0 / (bs.dot(y) + hs.dot(z));
    unscale(f);
    result.x.setConstant(n, std::numeric_limits<double>::quiet_NaN());
    result.s.setConstant(m, std::numeric_limits<double>::quiet_NaN());
    Eigen::VectorXd r = Eigen::VectorXd::Zero(n);
    AddMatTVec(orig.A, result.y.data(), 1.0, r.data());
    AddMatTVec(orig.G, result.z.data(), 1.0, r.data());
    result.primal_residual = result.dual_residual = InfNorm(r);
    result.status = result.dual_residual <= st.tol_infeas && outcome == Outcome::kPinf
                        ? Status::kPrimalInfeasible
                        : Status::kAlmostPrimalInfeasible;
    result.primal_objective = kInf;
    result.dual_objective = kInf;
  } else if (outcome == Outcome::kDinf || dual_infeasible(st.tol_almost_factor)) {
    const double f = -1.0 / cs.dot(x);
    unscale(f);
    result.y.setConstant(p, std::numeric_limits<double>::quiet_NaN());
    result.z.setConstant(m, std::numeric_limits<double>::quiet_NaN());
    Eigen::VectorXd ax = Eigen::VectorXd::Zero(p);
    AddMatVec(orig.A, result.x.data(), 1.0, ax.data());
    Eigen::VectorXd gs = result.s;
    AddMatVec(orig.G, result.x.data(), 1.0, gs.data());
    result.primal_residual = result.dual_residual = std::max(InfNorm(ax), InfNorm(gs));
    result.status = result.primal_residual <= st.tol_infeas && outcome == Outcome::kDinf
                        ? Status::kDualInfeasible
                        : Status::kAlmostDualInfeasible;
    result.primal_objective = -kInf;
    result.dual_objective = -kInf;
  } else {
    unscale(tau > 0.0 ? 1.0 / tau : 0.0);
    FinalResiduals(result);
    switch (outcome) {
      case Outcome::kMaxIt: result.status = Status::kMaxIterations; break;
      case Outcome::kMaxTime: result.status = Status::kMaxTime; break;
      case Outcome::kNumerical: result.status = Status::kNumericalError; break;
      default: result.status = Status::kInsufficientProgress; break;
    }
  }
  result.solve_time_s = Seconds(t0, Clock::now());
  return result;
}

Solver::Solver(Settings settings) : impl_(std::make_unique<Impl>()) {
  settings.Validate();
  impl_->settings = settings;
}
Solver::~Solver() = default;
Solver::Solver(Solver&&) noexcept = default;
Solver& Solver::operator=(Solver&&) noexcept = default;

const Settings& Solver::settings() const { return impl_->settings; }

void Solver::Setup(const Problem& problem) {
  const auto t0 = Clock::now();
  Impl& d = *impl_;
  d.ValidateProblem(problem);
  d.orig = problem;
  d.n = static_cast<int>(problem.c.size());
  d.p = static_cast<int>(problem.b.size());
  d.m = static_cast<int>(problem.h.size());
  if (d.orig.A.rows() == 0 && d.orig.A.cols() == 0) d.orig.A.resize(0, d.n);
  if (d.orig.G.rows() == 0 && d.orig.G.cols() == 0) d.orig.G.resize(0, d.n);
  d.orig.A = Compressed(d.orig.A);
  d.orig.G = Compressed(d.orig.G);
  d.norm_b = InfNorm(d.orig.b);
  d.norm_h = InfNorm(d.orig.h);
  d.norm_c = InfNorm(d.orig.c);
  // Cone layout first (equilibration needs it), then the KKT.
  d.socs.clear();
  {
    int offset = problem.cones.nonneg;
    for (int q : problem.cones.soc) {
      Impl::Soc c;
      c.offset = offset;
      c.size = q;
      d.socs.push_back(c);
      offset += q;
    }
  }
  // The scaled copies take the new pattern; Equilibrate() overwrites values.
  d.As = d.orig.A;
  d.Gs = d.orig.G;
  d.Equilibrate();
  d.BuildKkt();
  d.is_setup = true;
  d.setup_time_s = Seconds(t0, Clock::now());
}

bool Solver::SamePattern(const Problem& problem) const {
  const Impl& d = *impl_;
  if (!d.is_setup) return false;
  if (problem.c.size() != d.n || problem.b.size() != d.p || problem.h.size() != d.m) return false;
  if (problem.cones.nonneg != d.orig.cones.nonneg || problem.cones.soc != d.orig.cones.soc) return false;
  // Both compressed: same sizes and index arrays.
  auto same_compressed = [](const SparseMatrix& a, const SparseMatrix& stored) {
    return a.rows() == stored.rows() && a.cols() == stored.cols() && a.nonZeros() == stored.nonZeros() &&
           std::equal(a.outerIndexPtr(), a.outerIndexPtr() + a.cols() + 1, stored.outerIndexPtr()) &&
           std::equal(a.innerIndexPtr(), a.innerIndexPtr() + a.nonZeros(), stored.innerIndexPtr());
  };
  // `stored` is compressed; `a` is compared in place when it is compressed too.
  auto same = [&d, &same_compressed](const SparseMatrix& a, const SparseMatrix& stored) {
    if (a.rows() == 0 && a.cols() == 0) return stored.rows() == 0 && stored.cols() == d.n;
    return a.isCompressed() ? same_compressed(a, stored) : same_compressed(Compressed(a), stored);
  };
  return same(problem.A, d.orig.A) && same(problem.G, d.orig.G);
}

void Solver::Update(const Problem& problem) {
  Impl& d = *impl_;
  if (!d.is_setup) throw std::invalid_argument("socp::Solver::Update: Setup() was not called");
  d.ValidateProblem(problem);
  if (!SamePattern(problem))
    throw std::invalid_argument(
        "socp::Solver::Update: the problem's sizes, cones or sparsity pattern differ from Setup()'s");
  // Copy the values into the stored pattern.
  auto copy_values = [](const SparseMatrix& src, SparseMatrix& dst) {
    if (src.isCompressed()) {
      std::copy(src.valuePtr(), src.valuePtr() + src.nonZeros(), dst.valuePtr());
      return;
    }
    const SparseMatrix c = Compressed(src);
    std::copy(c.valuePtr(), c.valuePtr() + c.nonZeros(), dst.valuePtr());
  };
  copy_values(problem.A, d.orig.A);
  copy_values(problem.G, d.orig.G);
  d.orig.c = problem.c;
  d.orig.b = problem.b;
  d.orig.h = problem.h;
  d.orig.objective_constant = problem.objective_constant;
  d.norm_b = InfNorm(d.orig.b);
  d.norm_h = InfNorm(d.orig.h);
  d.norm_c = InfNorm(d.orig.c);
  d.Equilibrate();
  d.setup_time_s = 0.0;
}

Result Solver::Solve() {
  if (!impl_->is_setup) throw std::invalid_argument("socp::Solver::Solve: Setup() was not called");
  Result r = impl_->Run();
  r.setup_time_s = impl_->setup_time_s;
  return r;
}

Result Solve(const Problem& problem, const Settings& settings) {
  Solver solver(settings);
  solver.Setup(problem);
  return solver.Solve();
}

}  // namespace graspeval::socp
