// DenseSolver (dense_solver.hpp): equality elimination by a pivoted QR of A',
// then the homogeneous self-dual embedding of the reduced problem
//   min c'u  s.t.  G u + s = h,  s in K
// (c, G, h the reduced data) with iterates (u, s, z, tau, kappa):
//   rx = G'z + c tau,   rz = G u + s - h tau,   rt = kappa + c'u + h'z,
// Nesterov-Todd scaling W (symmetric), lambda = W z = W^-1 s. A Newton step
// with complementarity targets d_s (cones) and d_k (tau kappa) and residual
// weight eta solves
//   [0  G'  ] [du]   [-eta rx - c dtau               ]
//   [G  -W^2] [dz] = [-eta rz - W (lambda \ d_s) + h dtau]
// twice (for the fixed right-hand side [-c; h] and for the rest), then
//   dtau = (-eta rt - c'u2 - h'z2 - d_k / tau) / (c'u1 + h'z1 - kappa / tau),
// whose denominator is -z1'W^2 z1 - kappa / tau < 0.
#include "graspeval/socp/dense_solver.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>

#include "socp/cones.hpp"
#include "socp/problem_data.hpp"

namespace graspeval::socp {

namespace {

using Clock = std::chrono::steady_clock;
using Eigen::MatrixXd;
using Eigen::VectorXd;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kStepFraction = 0.99;
constexpr double kInitialMargin = 1e-8;
constexpr double kRefineBelow = 1e-3;  // refine KKT solves once a residual is below this
// Relative threshold on |R_ii| below which A's rank stops.
constexpr double kRankThreshold = 1e-11;
// b is consistent with A x = b when the least-squares residual is below this
// (relative to 1 + ||b||_inf).
constexpr double kConsistencyTol = 1e-10;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

void ToDense(const SparseMatrix& s, MatrixXd& d) {
  d.setZero();
  for (int j = 0; j < s.outerSize(); ++j)
    for (SparseMatrix::InnerIterator it(s, j); it; ++it) d(it.row(), j) = it.value();
}

// The reduced problem's iterate, scaled by tau as the embedding holds it.
struct Iterate {
  VectorXd u, s, z;
  double tau = 1.0;
};

// A' P = Q R by Householder QR with column pivoting, fixed-size for the
// common grasp shapes: Q (n x n), R (n x p), P and the numerical rank.
template <int N, int P>
void FactorTransposed(const MatrixXd& A, MatrixXd& Q, MatrixXd& R,
                      Eigen::PermutationMatrix<Eigen::Dynamic>& perm, int& rank) {
  using MatT = Eigen::Matrix<double, N, P>;
  Eigen::ColPivHouseholderQR<MatT> qr(static_cast<int>(A.cols()), static_cast<int>(A.rows()));
  qr.setThreshold(kRankThreshold);
  qr.compute(MatT(A.transpose()));
  rank = static_cast<int>(qr.rank());
  const Eigen::Matrix<double, N, N> q = qr.householderQ();
  Q = q;
  R = qr.matrixQR();
  perm.indices() = qr.colsPermutation().indices().template cast<int>();
}

}  // namespace

struct DenseSolver::Impl {
  Settings settings;
  Problem orig;  // c, b, h and the cones (A and G are held dense below)
  internal::ConeSet cones;
  int n = 0, p = 0, m = 0, rank = 0, nr = 0;
  double norm_b = 0.0, norm_c = 0.0, norm_h = 0.0;

  // Original data, dense.
  MatrixXd A, G;
  // Elimination: A' P = Q R, x = x0 + N u.
  MatrixXd Q;   // n x n
  MatrixXd Rf;  // n x p, upper trapezoidal (the QR's R)
  Eigen::PermutationMatrix<Eigen::Dynamic> perm;  // P
  VectorXd x0;
  bool consistent = true;
  VectorXd y_inconsistent;  // certificate when b is outside the range of A

  // Reduced problem.
  MatrixXd Gr;  // m x nr
  VectorXd cr, hr;
  double c0 = 0.0;  // c'x0

  // The kernel's final iterate.
  Iterate it;

  void Load(const Problem& problem);       // sizes, cones and values
  void SetValues(const Problem& problem);  // values of a problem of the same shape
  void Reduce();
  VectorXd RecoverY(const VectorXd& g) const;  // least squares A'y = g
  Result Run();
  void FinishOptimal(Result& r) const;
  // The documented test of kSolved on the original data.
  bool StrictlyOptimal(const Result& r) const {
    const double obj = std::min(std::abs(r.primal_objective), std::abs(r.dual_objective));
    const bool gap_ok =
        r.gap <= settings.tol_gap_abs || (obj > 0.0 && r.gap / obj <= settings.tol_gap_rel);
    return r.primal_residual <= settings.tol_feas && r.dual_residual <= settings.tol_feas &&
           gap_ok && cones.MinEigen(r.s) >= 0.0 && cones.MinEigen(r.z) >= 0.0;
  }
};

namespace {

constexpr int SumDim(int a, int b) {
  return a == Eigen::Dynamic || b == Eigen::Dynamic ? Eigen::Dynamic : a + b;
}

// The interior-point iterations on the reduced problem, with NR variables and
// M cone rows fixed at compile time for the common grasp shapes (Eigen's
// fixed-size arithmetic, inlined cone operations) or Eigen::Dynamic.
template <int NR, int M>
class Kernel {
 public:
  using VecR = Eigen::Matrix<double, NR, 1>;
  using VecM = Eigen::Matrix<double, M, 1>;
  using MatMR = Eigen::Matrix<double, M, NR>;
  using MatR = Eigen::Matrix<double, NR, NR>;
  using MatS = Eigen::Matrix<double, SumDim(M, NR), NR>;

  Kernel(internal::ConeSet& cones, const MatrixXd& g, const VectorXd& c, const VectorXd& h,
         double norm_c, double norm_h, const Settings& st, Iterate& out)
      : cones_(cones),
        st_(st),
        out_(out),
        nr_(static_cast<int>(c.size())),
        m_(static_cast<int>(h.size())),
        G_(g),
        c_(c),
        h_(h),
        norm_c_(norm_c),
        norm_h_(norm_h) {
    Resize(u_, nr_);
    Resize(rx_, nr_);
    Resize(u1_, nr_);
    Resize(u2_, nr_);
    Resize(du_, nr_);
    Resize(t_nr_, nr_);
    Resize(ex_, nr_);
    Resize(cx_, nr_);
    for (VecM* v : {&s_, &z_, &lam_, &w_, &rz_, &z1_, &z2_, &dz_, &ds_, &t1_, &t2_, &t3_, &ez_,
                    &cz_, &d_s_, &sec_, &bz_, &winv_})
      Resize(*v, m_);
    wg_.setZero(m_, nr_);
    r_.setZero(nr_, nr_);
    gs_.setZero(m_ + nr_, nr_);
    reg_ = std::sqrt(std::max(st.static_regularization, 1e-16));
    gs_.bottomRows(nr_).diagonal().setConstant(reg_);
  }

  // Returns the status and the iteration count; the iterate stays in the kernel.
  Status Run(const std::function<bool()>& confirm, int* iterations) {
    const auto t0 = Clock::now();
    if (!InitialPoint()) return Status::kNumericalError;
    const int degree = cones_.degree();
    const double almost = st_.tol_almost_factor;
    int stalled = 0;
    for (int iter = 0;; ++iter) {
      *iterations = iter;
      rx_.noalias() = G_.transpose() * z_;
      rx_ += tau_ * c_;
      rz_.noalias() = G_ * u_;
      rz_ += s_ - tau_ * h_;
      const double cu = c_.dot(u_), hz = h_.dot(z_);
      const double rt = kappa_ + cu + hz;
      // On the original data's scale: G x + s - h = rz / tau exactly, and the
      // dual residual c + A'y + G'z = N rx / tau, whose largest entry is at
      // most ||rx||_2.
      const double pres = rz_.template lpNorm<Eigen::Infinity>() / tau_ / (1.0 + norm_h_);
      const double dres = rx_.norm() / tau_ / (1.0 + norm_c_);
      const double gap = s_.dot(z_) / (tau_ * tau_);
      const double pcost = cu / tau_, dcost = -hz / tau_;
      const double denom = std::min(std::abs(pcost), std::abs(dcost));
      const double relgap = pcost * dcost > 0.0 && denom > 0.0 ? gap / denom : kInf;
      const auto optimal = [&](double f) {
        return pres <= st_.tol_feas * f && dres <= st_.tol_feas * f &&
               (gap <= st_.tol_gap_abs * f || relgap <= st_.tol_gap_rel * f);
      };
      if (optimal(1.0)) {
        Export();
        if (confirm() || iter >= st_.max_iterations) return Status::kSolved;
      }
      // Certificates: z in K with G'z = 0, h'z < 0 (primal infeasible); u with
      // G u + s = 0, s in K, c'u < 0 (dual infeasible).
      if (hz < 0.0 && (rx_ - tau_ * c_).template lpNorm<Eigen::Infinity>() <= st_.tol_infeas * -hz)
        return Status::kPrimalInfeasible;
      if (cu < 0.0 && (rz_ + tau_ * h_).template lpNorm<Eigen::Infinity>() <= st_.tol_infeas * -cu)
        return Status::kDualInfeasible;
      const auto stop = [&](Status otherwise) {
        return optimal(almost) ? Status::kAlmostSolved : otherwise;
      };
      if (iter >= st_.max_iterations) return stop(Status::kMaxIterations);
      if (std::chrono::duration<double>(Clock::now() - t0).count() > st_.max_time_s)
        return stop(Status::kMaxTime);
      if (!ComputeScaling() || !Factor()) return stop(Status::kNumericalError);
      // Far from the optimum the first solve is accurate enough; closer, the
      // scaling's spread makes one refinement step worth its cost.
      refine_ = std::max(pres, dres) < kRefineBelow || gap < kRefineBelow;
      // The fixed system [-c; h].
      t_nr_ = -c_;
      KktSolve(t_nr_, h_, u1_, z1_);
      const double mu = (s_.dot(z_) + tau_ * kappa_) / (degree + 1);
      // Predictor: d_s = -lambda o lambda.
      cones_.JordanProduct(lam_, lam_, d_s_);
      d_s_ = -d_s_;
      double dtau = 0.0, dkappa = 0.0;
      if (!Direction(1.0, d_s_, -tau_ * kappa_, rt, dtau, dkappa))
        return stop(Status::kNumericalError);
      const double a_aff = std::min(1.0, MaxStep(dtau, dkappa));
      const double sigma = std::clamp(std::pow(1.0 - a_aff, 3), 0.0, 1.0);
      // Corrector: d_s = -lambda o lambda - (W^-1 ds_a) o (W dz_a) + sigma mu e.
      ApplyW(ds_, t1_, true);
      ApplyW(dz_, t2_, false);
      cones_.JordanProduct(t1_, t2_, sec_);
      cones_.JordanProduct(lam_, lam_, d_s_);
      d_s_ = -d_s_ - sec_;
      cones_.AddIdentity(d_s_, sigma * mu);
      const double d_k = -tau_ * kappa_ - dtau * dkappa + sigma * mu;
      if (!Direction(1.0 - sigma, d_s_, d_k, rt, dtau, dkappa))
        return stop(Status::kNumericalError);
      const double alpha = std::min(1.0, kStepFraction * MaxStep(dtau, dkappa));
      if (!(alpha > 1e-10)) {
        if (++stalled >= 3) return stop(Status::kInsufficientProgress);
      } else {
        stalled = 0;
      }
      u_ += alpha * du_;
      s_ += alpha * ds_;
      z_ += alpha * dz_;
      tau_ += alpha * dtau;
      kappa_ += alpha * dkappa;
    }
  }

  // Copies the iterate to the vectors given to the constructor.
  void Export() const {
    out_.u = u_;
    out_.s = s_;
    out_.z = z_;
    out_.tau = tau_;
  }

 private:
  template <typename V>
  static void Resize(V& v, int size) {
    if constexpr (V::SizeAtCompileTime == Eigen::Dynamic) v.resize(size);
  }

  // W (or W^-1): the nonnegative rows by their scaling (or its reciprocal,
  // kept by ComputeScaling), the second-order cones by their own rule.
  void ApplyW(const VecM& in, VecM& out, bool inverse) const {
    const int l = cones_.nonnegative().size();
    const double* scale = inverse ? winv_.data() : w_.data();
    for (int i = 0; i < l; ++i) out[i] = in[i] * scale[i];
    const double* w = w_.data();
    for (const internal::SecondOrderCone& k : cones_.second_order())
      k.ApplyW(w, in.data(), out.data(), inverse);
  }
  bool ComputeScaling() {
    bool ok = true;
    cones_.ForEachCone([&](auto& k) {
      ok = ok && k.ComputeScaling(s_.data(), z_.data(), w_.data(), lam_.data());
    });
    for (int i = 0; i < cones_.nonnegative().size(); ++i) winv_[i] = 1.0 / w_[i];
    return ok;
  }

  void NormalSolve(VecR& v) const {
    r_.template triangularView<Eigen::Upper>().transpose().solveInPlace(v);
    r_.template triangularView<Eigen::Upper>().solveInPlace(v);
  }
  // R from a QR factorisation of [wg; sqrt(delta) I] (modified Gram-Schmidt,
  // twice per column): R'R = wg'wg + delta I, without squaring wg's condition
  // number as a Cholesky factor of the normal matrix would (which loses the
  // last digits near the optimum).
  bool FactorRows() {
    gs_.topRows(m_) = wg_;
    r_.setZero();
    for (int j = 0; j < nr_; ++j) {
      for (int pass = 0; pass < 2; ++pass) {
        for (int i = 0; i < j; ++i) {
          const double rij = gs_.col(i).dot(gs_.col(j));
          r_(i, j) += rij;
          gs_.col(j) -= rij * gs_.col(i);
        }
      }
      const double rjj = gs_.col(j).norm();
      if (!(rjj > 0.0) || !std::isfinite(rjj)) return false;
      r_(j, j) = rjj;
      gs_.col(j) /= rjj;
    }
    // The regularisation rows were overwritten by the orthogonalisation.
    gs_.bottomRows(nr_).setZero();
    gs_.bottomRows(nr_).diagonal().setConstant(reg_);
    return true;
  }
  bool InitialPoint() {
    // W = I: u minimising ||h - G u|| for s; z = G u' with G'G u' = -c; both
    // shifted into the cones.
    wg_ = G_;
    if (!FactorRows()) return false;
    u_.noalias() = G_.transpose() * h_;
    NormalSolve(u_);
    s_ = h_;
    s_.noalias() -= G_ * u_;
    cones_.ShiftIntoInterior(s_, kInitialMargin);
    t_nr_ = -c_;
    NormalSolve(t_nr_);
    z_.noalias() = G_ * t_nr_;
    cones_.ShiftIntoInterior(z_, kInitialMargin);
    tau_ = 1.0;
    kappa_ = 1.0;
    return s_.allFinite() && z_.allFinite();
  }
  // QR of [W^-1 G; sqrt(delta) I]: R'R = G' W^-2 G + delta I.
  bool Factor() {
    for (int j = 0; j < nr_; ++j) {
      t1_ = G_.col(j);
      ApplyW(t1_, t2_, true);
      wg_.col(j) = t2_;
    }
    return FactorRows();
  }
  // [0 G'; G -W^2] [ox; oz] = [bx; bz]:
  //   (Gs'Gs) ox = bx + Gs' W^-1 bz,  oz = W^-1 (Gs ox - W^-1 bz),
  // then one step of iterative refinement against the unregularised system:
  // near the optimum W^-1 G grows ill-conditioned and the first solve alone
  // would stall the primal residual.
  void KktSolveOnce(const VecR& bx, const VecM& bz, VecR& ox, VecM& oz) {
    ApplyW(bz, t3_, true);
    ox = bx;
    ox.noalias() += wg_.transpose() * t3_;
    NormalSolve(ox);
    t1_.noalias() = wg_ * ox;
    t1_ -= t3_;
    ApplyW(t1_, oz, true);
  }
  void KktSolve(const VecR& bx, const VecM& bz, VecR& ox, VecM& oz) {
    KktSolveOnce(bx, bz, ox, oz);
    if (!refine_) return;
    ex_ = bx;
    ex_.noalias() -= G_.transpose() * oz;
    ApplyW(oz, t1_, false);
    ApplyW(t1_, t2_, false);
    ez_ = bz + t2_;
    ez_.noalias() -= G_ * ox;
    KktSolveOnce(ex_, ez_, cx_, cz_);
    ox += cx_;
    oz += cz_;
  }
  bool Direction(double eta, const VecM& d_s, double d_k, double rt, double& dtau, double& dkappa) {
    // bz = -eta rz - W (lambda \ d_s), kept in sec_ for ds below.
    cones_.JordanDivide(lam_, d_s, t1_);
    ApplyW(t1_, sec_, false);
    bz_ = -eta * rz_ - sec_;
    t_nr_ = -eta * rx_;
    KktSolve(t_nr_, bz_, u2_, z2_);
    const double den = c_.dot(u1_) + h_.dot(z1_) - kappa_ / tau_;
    dtau = (-eta * rt - c_.dot(u2_) - h_.dot(z2_) - d_k / tau_) / den;
    du_ = u2_ + dtau * u1_;
    dz_ = z2_ + dtau * z1_;
    // ds = W (lambda \ d_s) - W^2 dz
    ApplyW(dz_, t1_, false);
    ApplyW(t1_, t2_, false);
    ds_ = sec_ - t2_;
    dkappa = (d_k - kappa_ * dtau) / tau_;
    return std::isfinite(dtau) && std::isfinite(dkappa) && du_.allFinite() && dz_.allFinite() &&
           ds_.allFinite();
  }
  double MaxStep(double dtau, double dkappa) const {
    double a = std::min(cones_.MaxStep(s_, ds_), cones_.MaxStep(z_, dz_));
    if (dtau < 0.0) a = std::min(a, -tau_ / dtau);
    if (dkappa < 0.0) a = std::min(a, -kappa_ / dkappa);
    return a;
  }

  internal::ConeSet& cones_;
  const Settings& st_;
  Iterate& out_;
  int nr_, m_;
  MatMR G_;
  VecR c_;
  VecM h_;
  double norm_c_, norm_h_;
  VecR u_, rx_, u1_, u2_, du_, t_nr_, ex_, cx_;
  VecM s_, z_, lam_, w_, winv_, rz_, z1_, z2_, dz_, ds_, t1_, t2_, t3_, ez_, cz_, d_s_, sec_, bz_;
  double tau_ = 1.0, kappa_ = 1.0;
  MatMR wg_;  // W^-1 G
  MatS gs_;   // [wg; sqrt(delta) I], then its orthonormal factor
  MatR r_;
  double reg_ = 1e-4;  // sqrt(delta)
  bool refine_ = true;
};

}  // namespace

void DenseSolver::Impl::Load(const Problem& problem) {
  n = static_cast<int>(problem.c.size());
  p = static_cast<int>(problem.b.size());
  m = static_cast<int>(problem.h.size());
  orig.cones = problem.cones;
  A.resize(p, n);
  G.resize(m, n);
  Q.resize(n, n);
  SetValues(problem);
}

void DenseSolver::Impl::SetValues(const Problem& problem) {
  orig.c = problem.c;
  orig.b = problem.b;
  orig.h = problem.h;
  orig.objective_constant = problem.objective_constant;
  ToDense(problem.A, A);
  ToDense(problem.G, G);
  norm_b = internal::InfNorm(problem.b);
  norm_c = internal::InfNorm(problem.c);
  norm_h = internal::InfNorm(problem.h);
}

void DenseSolver::Impl::Reduce() {
  consistent = true;
  if (p == 0) {
    rank = 0;
    Q.setIdentity(n, n);
    x0.setZero(n);
  } else {
    if (n == 9 && p == 6) {
      FactorTransposed<9, 6>(A, Q, Rf, perm, rank);  // two soft-finger contacts
    } else if (n == 9 && p == 7) {
      FactorTransposed<9, 7>(A, Q, Rf, perm, rank);  // force closure, two soft fingers
    } else if (n == 7 && p == 6) {
      FactorTransposed<7, 6>(A, Q, Rf, perm, rank);  // two point contacts
    } else {
      FactorTransposed<Eigen::Dynamic, Eigen::Dynamic>(A, Q, Rf, perm, rank);
    }
    // A = P R' Q': with v = Q'x0 = [v1; 0], R11' v1 = (P'b)[0:r].
    const VectorXd bp = perm.transpose() * orig.b;
    VectorXd v1 = bp.head(rank);
    Rf.topLeftCorner(rank, rank).triangularView<Eigen::Upper>().transpose().solveInPlace(v1);
    x0.noalias() = Q.leftCols(rank) * v1;
    const VectorXd res = orig.b - A * x0;
    if (internal::InfNorm(res) > kConsistencyTol * (1.0 + norm_b)) {
      // Not in the range of A: the part of b orthogonal to it is a certificate
      // (A'y = 0, b'y < 0). The range is spanned by A's columns; project.
      consistent = false;
      const MatrixXd range = A * Q.leftCols(rank);
      Eigen::HouseholderQR<MatrixXd> rq(range);
      const MatrixXd U = rq.householderQ() * MatrixXd::Identity(p, rank);
      VectorXd y = res - U * (U.transpose() * res);
      const double by = orig.b.dot(y);
      y_inconsistent = by > 0.0 ? VectorXd(-y / by) : VectorXd(VectorXd::Constant(p, kNaN));
    }
  }
  nr = n - rank;
  const auto N = Q.rightCols(nr);
  Gr.resize(m, nr);
  Gr.noalias() = G * N;
  cr.resize(nr);
  cr.noalias() = N.transpose() * orig.c;
  hr = orig.h;
  hr.noalias() -= G * x0;
  c0 = orig.c.dot(x0);
}

// y = argmin ||A'y - g||: A' = Q R P', so R11 v1 = (Q'g)[0:r], y = P [v1; 0].
VectorXd DenseSolver::Impl::RecoverY(const VectorXd& g) const {
  VectorXd y = VectorXd::Zero(p);
  if (p == 0 || rank == 0) return y;
  VectorXd v = (Q.transpose() * g).head(rank);
  Rf.topLeftCorner(rank, rank).triangularView<Eigen::Upper>().solveInPlace(v);
  VectorXd full = VectorXd::Zero(p);
  full.head(rank) = v;
  y = perm * full;
  return y;
}

void DenseSolver::Impl::FinishOptimal(Result& r) const {
  r.x = x0 + Q.rightCols(nr) * (it.u / it.tau);
  r.s = it.s / it.tau;
  r.z = it.z / it.tau;
  r.y = RecoverY(-(orig.c + G.transpose() * r.z));
  r.primal_objective = orig.c.dot(r.x) + orig.objective_constant;
  r.dual_objective = -orig.b.dot(r.y) - orig.h.dot(r.z) + orig.objective_constant;
  const double pa = p > 0 ? internal::InfNorm(A * r.x - orig.b) / (1.0 + norm_b) : 0.0;
  const double pg = m > 0 ? internal::InfNorm(G * r.x + r.s - orig.h) / (1.0 + norm_h) : 0.0;
  r.primal_residual = std::max(pa, pg);
  VectorXd dres = orig.c + G.transpose() * r.z;
  if (p > 0) dres.noalias() += A.transpose() * r.y;
  r.dual_residual = internal::InfNorm(dres) / (1.0 + norm_c);
  r.gap = r.s.dot(r.z);
}

Result DenseSolver::Impl::Run() {
  const auto t0 = Clock::now();
  Result r;
  const Settings& st = settings;
  if (!consistent) {
    r.status = y_inconsistent.allFinite() ? Status::kPrimalInfeasible : Status::kNumericalError;
    r.y = y_inconsistent;
    r.z = VectorXd::Zero(m);
    r.x = VectorXd::Constant(n, kNaN);
    r.s = VectorXd::Constant(m, kNaN);
    r.primal_objective = r.dual_objective = kInf;
    r.primal_residual = r.dual_residual = p > 0 ? internal::InfNorm(A.transpose() * r.y) : 0.0;
    return r;
  }
  if (nr == 0 || m == 0) {
    r.status = Status::kNumericalError;  // nothing for an interior-point method to do
    return r;
  }
  // kSolved only once the residuals on the original data confirm it.
  const auto confirm = [&]() {
    FinishOptimal(r);
    return StrictlyOptimal(r);
  };
  int iterations = 0;
  Status status;
  const auto run = [&](auto&& kernel) {
    status = kernel.Run(confirm, &iterations);
    kernel.Export();
  };
  const double nc = norm_c, nh = norm_h;
  if (nr == 3 && m == 14 && cones.second_order().size() == 2) {
    run(Kernel<3, 14>(cones, Gr, cr, hr, nc, nh, st, it));  // two soft-finger contacts
  } else if (nr == 2 && m == 12) {
    run(Kernel<2, 12>(cones, Gr, cr, hr, nc, nh, st, it));  // force closure, two soft fingers
  } else if (nr == 3 && m == 12) {
    run(Kernel<3, 12>(cones, Gr, cr, hr, nc, nh, st, it));
  } else if (nr == 1 && m == 8) {
    run(Kernel<1, 8>(cones, Gr, cr, hr, nc, nh, st, it));  // two point contacts
  } else if (nr == 7 && m == 21) {
    run(Kernel<7, 21>(cones, Gr, cr, hr, nc, nh, st, it));  // three soft-finger contacts
  } else {
    run(Kernel<Eigen::Dynamic, Eigen::Dynamic>(cones, Gr, cr, hr, nc, nh, st, it));
  }
  r.iterations = iterations;
  if (status == Status::kPrimalInfeasible) {
    const double hz = hr.dot(it.z);
    r = Result{};
    r.iterations = iterations;
    r.z = it.z / -hz;
    r.y = RecoverY(-(G.transpose() * r.z));
    r.x = VectorXd::Constant(n, kNaN);
    r.s = VectorXd::Constant(m, kNaN);
    r.primal_objective = r.dual_objective = kInf;
    VectorXd cert = G.transpose() * r.z;
    if (p > 0) cert.noalias() += A.transpose() * r.y;
    r.primal_residual = r.dual_residual = internal::InfNorm(cert);
    r.status = r.primal_residual <= st.tol_infeas ? Status::kPrimalInfeasible
                                                  : Status::kAlmostPrimalInfeasible;
  } else if (status == Status::kDualInfeasible) {
    const double cu = cr.dot(it.u);
    r = Result{};
    r.iterations = iterations;
    r.x = Q.rightCols(nr) * (it.u / -cu);
    r.s = -(G * r.x);
    r.y = VectorXd::Constant(p, kNaN);
    r.z = VectorXd::Constant(m, kNaN);
    r.primal_objective = r.dual_objective = -kInf;
    const double ax = p > 0 ? internal::InfNorm(A * r.x) : 0.0;
    r.primal_residual = r.dual_residual = ax;  // G x + s = 0 by construction
    const bool in_cone = cones.MinEigen(r.s) >= -st.tol_infeas;
    r.status =
        ax <= st.tol_infeas && in_cone ? Status::kDualInfeasible : Status::kAlmostDualInfeasible;
  } else if (status == Status::kSolved || status == Status::kAlmostSolved) {
    if (status != Status::kSolved) FinishOptimal(r);  // kSolved: confirm() did
    const bool almost = r.primal_residual <= st.tol_feas * st.tol_almost_factor &&
                        r.dual_residual <= st.tol_feas * st.tol_almost_factor;
    r.status = StrictlyOptimal(r) ? Status::kSolved
               : almost           ? Status::kAlmostSolved
                                  : Status::kNumericalError;
  } else {
    FinishOptimal(r);  // the last iterate, for inspection
    r.status = status;
  }
  r.solve_time_s = Seconds(t0, Clock::now());
  return r;
}

bool DenseSolver::Suits(const Problem& problem) {
  return problem.c.size() <= kMaxVariables && problem.h.size() <= kMaxConeRows;
}

DenseSolver::DenseSolver(Settings settings) : impl_(std::make_unique<Impl>()) {
  settings.Validate();
  impl_->settings = settings;
}
DenseSolver::~DenseSolver() = default;
DenseSolver::DenseSolver(DenseSolver&&) noexcept = default;
DenseSolver& DenseSolver::operator=(DenseSolver&&) noexcept = default;

const Settings& DenseSolver::settings() const { return impl_->settings; }

void DenseSolver::Setup(const Problem& problem) {
  internal::ValidateProblem(problem);
  if (!Suits(problem))
    throw std::invalid_argument("DenseSolver: the problem has " + std::to_string(problem.c.size()) +
                                " variables and " + std::to_string(problem.h.size()) +
                                " cone rows; at most " + std::to_string(kMaxVariables) + " and " +
                                std::to_string(kMaxConeRows) + " are taken");
  Impl& d = *impl_;
  d.cones.Build(problem.cones);
  d.Load(problem);
  d.Reduce();
}

bool DenseSolver::SameShape(const Problem& problem) const {
  const Impl& d = *impl_;
  return problem.c.size() == d.n && problem.b.size() == d.p && problem.h.size() == d.m &&
         problem.A.rows() == d.p && problem.A.cols() == d.n && problem.G.rows() == d.m &&
         problem.G.cols() == d.n && problem.cones.nonneg == d.orig.cones.nonneg &&
         problem.cones.soc == d.orig.cones.soc;
}

void DenseSolver::Update(const Problem& problem) {
  internal::ValidateProblem(problem);
  if (!SameShape(problem))
    throw std::invalid_argument(
        "DenseSolver::Update: the problem's sizes or cones differ from Setup's");
  Impl& d = *impl_;
  d.SetValues(problem);
  d.Reduce();
}

Result DenseSolver::Solve() { return impl_->Run(); }

}  // namespace graspeval::socp
