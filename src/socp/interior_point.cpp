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
// (kkt.hpp) twice: one right-hand side is fixed per iteration.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "socp/solver_impl.hpp"

namespace graspeval::socp {

namespace {

using internal::Direction;
using internal::Iterates;
using Clock = std::chrono::steady_clock;  // as Solver::Impl::Clock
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
constexpr double kInitialMargin = 1e-8;  // relative cone margin of the initial point
constexpr double kRefineBelow = 1e-3;    // refine KKT solves once a residual measure is below this
// Refinement is switched on for the rest of a solve once a step's linear
// residuals miss their exact Newton prediction by more than this factor plus
// kRefineMissTol times the feasibility tolerance.
constexpr double kRefineMissFactor = 2.0;
constexpr double kRefineMissTol = 1e-2;
constexpr int kStallIterations = 10;  // iterations without halving the merit

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

}  // namespace

Result Solver::Impl::Run() {
  const auto t0 = Clock::now();
  Result result;
  if (settings.verbose)
    std::fprintf(stderr, "socp: n %d, p %d, m %d, KKT %d rows, nnz(K) %zu, nnz(L) %d\n", data.n,
                 data.p, data.m, kkt.size(), static_cast<size_t>(kkt.nonzeros()),
                 kkt.factor_nonzeros());
  if (!InitialPoint()) {
    result.status = Status::kNumericalError;
    result.solve_time_s = Seconds(t0, Clock::now());
    return result;
  }
  const Outcome outcome = Iterate(t0);
  result.iterations = progress.iter;
  Finish(outcome, result);
  result.solve_time_s = Seconds(t0, Clock::now());
  return result;
}

// Initial point (ECOS-style): two solves with W = I.
bool Solver::Impl::InitialPoint() {
  kkt.ResetStaticRegularization();
  kkt.WriteStaticValues(data.As, data.Gs);
  kkt.WriteScalingValues(cones, true);
  if (!kkt.Factor()) return false;
  internal::Workspace& w = work;
  // x: min ||s|| s.t. Ax = b, s = h - Gx; (y, z): min ||z|| s.t. A'y + G'z + c = 0.
  // Both systems in one pass over the factor.
  w.rhs_x.setZero();
  w.rhs_y.setZero();
  w.rhs_z.setZero();
  w.neg_cs = -data.cs;
  kkt.SolvePair(w.rhs_x, data.bs, data.hs, it.x, step.y, w.ws1, false, w.neg_cs, w.rhs_y, w.rhs_z,
                step.x, it.y, it.z, false);
  it.s = -w.ws1;
  cones.ShiftIntoInterior(it.s, kInitialMargin);
  cones.ShiftIntoInterior(it.z, kInitialMargin);
  it.tau = 1.0;
  it.kappa = 1.0;
  // The fixed system's right-hand side [-c; b; h] does not change during a solve.
  w.neg_cs = -data.cs;
  kkt.LoadFixedRhs(w.neg_cs, data.bs, data.hs);
  res.Reset();
  progress = Progress{};
  return true;
}

Solver::Impl::Outcome Solver::Impl::Iterate(Clock::time_point t0) {
  for (progress.iter = 0;; ++progress.iter) {
    MeasureResiduals();
    if (const Outcome o = CheckTermination(t0); o != Outcome::kRunning) return o;
    // Far from both an optimum and a certificate, the regularised solve (error
    // ~ static_regularization relative) is accurate enough; closer, refinement
    // runs once a step has shown that it is needed.
    const bool refine = progress.refine_on && (progress.merit < kRefineBelow ||
                                               std::min(res.pinf, res.dinf) < kRefineBelow);
    if (!ScaleAndFactor()) return Outcome::kNumerical;

    StepTerms t;
    Predictor(t);
    Combined(t, refine);
    double alpha = StepLength(step);
    if (!kkt.any_expanded() && alpha < kCorrectorBelow) alpha = CentralityCorrector(t, alpha);
    const double fraction = t.sigma < kDeepTerminalSigma ? kDeepTerminalStepFraction
                            : t.sigma < kTerminalSigma   ? kTerminalStepFraction
                                                         : kStepFraction;
    alpha = std::min(1.0, fraction * alpha);
    if (settings.verbose) std::fprintf(stderr, "    step %.3e sigma %.3e\n", alpha, t.sigma);
    if (!std::isfinite(alpha) || !(step.tau == step.tau)) return Outcome::kNumerical;
    if (alpha < 1e-10) return Outcome::kStall;
    TakeStep(alpha, t.sigma);
  }
}

void Solver::Impl::MeasureResiduals() {
  res.Measure(data, it);
  // A step whose linear residuals fell short of the exact Newton prediction
  // was spoilt by the regularised solve: refine from now on.
  if (!progress.refine_on && progress.predicted_res >= 0.0 &&
      res.lin_res >
          kRefineMissFactor * progress.predicted_res + kRefineMissTol * settings.tol_feas) {
    progress.refine_on = true;
    if (settings.verbose)
      std::fprintf(stderr, "    residual %.2e missed the prediction %.2e: refining\n", res.lin_res,
                   progress.predicted_res);
  }
  if (settings.verbose)
    std::fprintf(stderr,
                 "%3d pobj %+.8e dobj %+.8e pres %.2e dres %.2e gap %.2e tau %.2e kap %.2e\n",
                 progress.iter, res.pobj, res.dobj, res.pres, res.dres, res.gap, it.tau, it.kappa);
}

Solver::Impl::Outcome Solver::Impl::CheckTermination(Clock::time_point t0) {
  const Settings& st = settings;
  if (res.Converged(st, 1.0)) return Outcome::kSolved;
  if (res.PrimalInfeasible(st, 1.0, it)) return Outcome::kPinf;
  if (res.DualInfeasible(st, 1.0, it)) return Outcome::kDinf;
  if (progress.iter >= st.max_iterations) return Outcome::kMaxIt;
  if (std::isfinite(st.max_time_s) && Seconds(t0, Clock::now()) > st.max_time_s)
    return Outcome::kMaxTime;
  const double score = res.OptimalityScore();
  if (score < progress.best_score) {
    progress.best_score = score;
    best = it;
  }
  const double gap = std::min(res.gap, std::abs(res.pobj - res.dobj));
  progress.merit = std::max({res.pres, res.dres, gap});
  // Progress is judged on the gap relative to the objective, as the stopping
  // test judges it: an optimum of 1e3 is approached with absolute gaps that
  // grow while the objective does.
  const double relative = std::max(
      {res.pres, res.dres, gap / std::max(1.0, std::min(std::abs(res.pobj), std::abs(res.dobj)))});
  if (relative < 0.5 * progress.best_merit) {
    progress.best_merit = relative;
    progress.stall = 0;
  } else if (++progress.stall >= kStallIterations) {
    return Outcome::kStall;
  }
  return Outcome::kRunning;
}

bool Solver::Impl::ScaleAndFactor() {
  if (!cones.ComputeScaling(it.s, it.z, lambda)) return false;
  kkt.WriteScalingValues(cones, false);
  return kkt.Factor();
}

double Solver::Impl::TauStep(double rhs, const Direction& d, double denom) const {
  return (rhs + data.cs.dot(d.x) + data.bs.dot(d.y) + data.hs.dot(d.z)) / denom;
}

void Solver::Impl::AddFixed(double dtau, Direction& d) const {
  d.x += dtau * fixed.x;
  d.y += dtau * fixed.y;
  d.z += dtau * fixed.z;
}

double Solver::Impl::LimitTauKappa(double alpha, double dtau, double dkappa) const {
  if (dtau < 0.0) alpha = std::min(alpha, -it.tau / dtau);
  if (dkappa < 0.0) alpha = std::min(alpha, -it.kappa / dkappa);
  return alpha;
}

double Solver::Impl::StepLength(const Direction& d) const {
  return LimitTauKappa(std::min(cones.MaxStep(it.s, d.s), cones.MaxStep(it.z, d.z)), d.tau,
                       d.kappa);
}

// The affine (predictor) direction, with the fixed system solved in the same
// pass over the factor; sets mu, rt, denom and sigma.
void Solver::Impl::Predictor(StepTerms& t) {
  internal::Workspace& w = work;
  Direction& d = step;
  const double tau = it.tau, kappa = it.kappa;
  w.rhs_x = -res.rx;
  w.rhs_y = res.ry;
  w.rhs_z = res.rz + it.s;
  // Neither is refined: the combined step is refined as a whole.
  kkt.SolveFixedAndSecond(fixed.x, fixed.y, fixed.z, w.rhs_x, w.rhs_y, w.rhs_z, d.x, d.y, d.z);
  t.mu = (res.sz + tau * kappa) / (cones.degree() + 1);
  t.rt = -res.cx - res.by - res.hz - kappa;
  t.denom = kappa / tau - data.cs.dot(fixed.x) - data.bs.dot(fixed.y) - data.hs.dot(fixed.z);
  const double dtau_rhs = -t.rt + (-kappa * tau) / tau;
  d.tau = TauStep(dtau_rhs, d, t.denom);
  AddFixed(d.tau, d);
  // ds = W(-lambda - W dz) = -s - W^2 dz
  cones.ApplyW(d.z, w.ws1, false);  // ws1 = W dz
  w.ws2 = -lambda - w.ws1;          // W^{-1} ds
  d.kappa = (-kappa * tau - kappa * d.tau) / tau;
  // W maps K onto itself and s, z onto lambda: the step to the boundary is
  // taken in the scaled space, where ds itself is not needed.
  double alpha = std::min({cones.MaxStep(lambda, w.ws2), cones.MaxStep(lambda, w.ws1), 1.0});
  alpha = LimitTauKappa(alpha, d.tau, d.kappa);
  t.sigma = (1.0 - alpha) * (1.0 - alpha) * (1.0 - alpha);
  w.dza = w.ws1;  // W dz_a
  w.dsa = w.ws2;  // W^{-1} ds_a
}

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
// On return work.ws2 holds xi = lambda \ ds_rhs, which the corrector reuses.
void Solver::Impl::Combined(StepTerms& t, bool refine) {
  internal::Workspace& w = work;
  Direction& d = step;
  const double tau = it.tau, kappa = it.kappa, sigma = t.sigma, mu = t.mu;
  const bool boxed = sigma >= kTerminalSigma;
  const double box_lo = kCorrectorBox[0] * sigma * mu, box_hi = kCorrectorBox[1] * sigma * mu;
  cones.JordanProduct(lambda, lambda, w.ws1);
  cones.JordanProduct(w.dsa, w.dza, w.ws2);
  if (boxed) {
    cones.BoxCorrection(w.ws2, box_lo, box_hi, w.cw3);
    w.ws3 = -w.ws1 - w.ws2 + w.cw3;
  } else {
    w.ws3 = -w.ws1 - w.ws2;
  }
  cones.AddIdentity(w.ws3, sigma * mu);
  cones.JordanDivide(lambda, w.ws3, w.ws2);  // xi = lambda \ ds_rhs
  cones.ApplyW(w.ws2, w.ws1, false);         // W xi
  const double tk2 = d.kappa * d.tau;        // the tau-kappa second-order term
  t.dkappa_rhs =
      -kappa * tau - tk2 + sigma * mu + (boxed ? internal::BoxMove(tk2, box_lo, box_hi) : 0.0);
  w.rhs_x = -(1.0 - sigma) * res.rx;
  w.rhs_y = (1.0 - sigma) * res.ry;
  w.rhs_z = (1.0 - sigma) * res.rz - w.ws1;
  kkt.Solve(w.rhs_x, w.rhs_y, w.rhs_z, d.x, d.y, d.z, false);
  const double dtau_rhs = -(1.0 - sigma) * t.rt + t.dkappa_rhs / tau;
  d.tau = TauStep(dtau_rhs, d, t.denom);
  if (refine) {
    kkt.RefineCombination(d.tau, d.x, d.y, d.z);
  } else {
    AddFixed(d.tau, d);
  }
  cones.ApplyW(d.z, w.ws1, false);
  w.ws3 = w.ws2 - w.ws1;  // W^{-1} ds = xi - W dz
  cones.ApplyW(w.ws3, d.s, false);
  if (kkt.any_expanded()) {
    // Near its boundary a large cone's W'W is too ill-conditioned for
    // W (xi - W dz) to match the linearised feasibility row: there ds is taken
    // from that row, ds = (1 - sigma) rz + h dtau - G dx, so the primal
    // residual falls as predicted; the complementarity row absorbs the error.
    w.ws3 = (1.0 - sigma) * res.rz + d.tau * data.hs;
    internal::AddMatVec(data.Gs, d.x.data(), -1.0, w.ws3.data());
    const std::vector<internal::SecondOrderCone>& socs = cones.second_order();
    for (size_t ci = 0; ci < socs.size(); ++ci)
      if (kkt.expanded(static_cast<int>(ci)))
        for (int i = 0; i < socs[ci].size(); ++i)
          d.s[socs[ci].offset() + i] = w.ws3[socs[ci].offset() + i];
  }
  d.kappa = (t.dkappa_rhs - kappa * d.tau) / tau;
}

// A short combined step means that some complementarity products fell
// far out of proportion to sigma mu: one centrality corrector
// (Gondzio's) aims the products at a longer trial step back into
// [kCorrectorBox[0], kCorrectorBox[1]] sigma mu, and is kept only if the step
// does not shrink. Its right-hand side has no linear residual, so the
// residuals still fall as predicted. Returns the step to the boundary of the
// direction kept in `step`.
double Solver::Impl::CentralityCorrector(const StepTerms& t, double alpha) {
  internal::Workspace& w = work;
  Direction& c = corr;
  const double tau = it.tau, kappa = it.kappa;
  const double alpha_t = std::min(1.0, alpha + kCorrectorReach);
  const double smu = t.sigma * t.mu, lo = kCorrectorBox[0] * smu, hi = kCorrectorBox[1] * smu;
  // Trial scaled iterates lambda + alpha_t W^{-1} ds and lambda + alpha_t W dz.
  cones.ApplyW(step.z, w.cw1, false);
  w.cw3 = w.ws2 - w.cw1;  // W^{-1} ds
  w.cw1 = lambda + alpha_t * w.cw1;
  w.cw3 = lambda + alpha_t * w.cw3;
  cones.JordanProduct(w.cw3, w.cw1, w.cw2);   // trial complementarity products
  cones.BoxCorrection(w.cw2, lo, hi, w.cw3);  // target: their eigenvalues moved into [lo, hi]
  const double ptk = (tau + alpha_t * step.tau) * (kappa + alpha_t * step.kappa);
  const double ttk = internal::BoxMove(ptk, lo, hi);
  cones.JordanDivide(lambda, w.cw3, w.cw2);  // xi_c
  cones.ApplyW(w.cw2, w.cw1, false);
  w.rhs_z = -w.cw1;
  kkt.Solve(w.zero_n, w.zero_p, w.rhs_z, c.x, c.y, c.z, false);
  const double dtau_c = TauStep(ttk / tau, c, t.denom);
  AddFixed(dtau_c, c);
  cones.ApplyW(c.z, w.cw1, false);
  w.cw3 = w.cw2 - w.cw1;
  cones.ApplyW(w.cw3, c.s, false);
  const double dkappa_c = (ttk - kappa * dtau_c) / tau;
  // Trial combined + corrector.
  c.x += step.x;
  c.y += step.y;
  c.z += step.z;
  c.s += step.s;
  c.tau = step.tau + dtau_c;
  c.kappa = step.kappa + dkappa_c;
  const double a2 = StepLength(c);
  if (settings.verbose) std::fprintf(stderr, "    corrector: step %.3e -> %.3e\n", alpha, a2);
  if (a2 >= kCorrectorGain * alpha) {
    step.Swap(c);
    return a2;
  }
  return alpha;
}

void Solver::Impl::TakeStep(double alpha, double sigma) {
  it.x += alpha * step.x;
  it.y += alpha * step.y;
  it.z += alpha * step.z;
  it.s += alpha * step.s;
  it.tau += alpha * step.tau;
  it.kappa += alpha * step.kappa;
  progress.predicted_res = (1.0 - alpha * (1.0 - sigma)) * res.lin_res;
  // Keep the embedding well scaled: the iterates are homogeneous in (x..kappa).
  if (it.tau > 1e6 || it.tau < 1e-6) {
    const double f = 1.0 / std::max(it.tau, it.kappa);
    if (std::isfinite(f) && f > 0.0) {
      it.x *= f;
      it.y *= f;
      it.z *= f;
      it.s *= f;
      it.tau *= f;
      it.kappa *= f;
      progress.predicted_res *= f;
    }
  }
}

void Solver::Impl::Unscale(double f, Result& r) const {
  r.x = data.dcol.cwiseProduct(it.x) * f;
  r.y = data.ea.cwiseProduct(it.y) * f;
  r.z = data.eg.cwiseProduct(it.z) * f;
  r.s = it.s.cwiseQuotient(data.eg) * f;
}

void Solver::Impl::FinalResiduals(Result& r) {
  // On the original data, with the unscaled vectors held in r (work vectors reused).
  const Problem& orig = data.orig;
  internal::Workspace& w = work;
  w.rhs_y = -orig.b;
  internal::AddMatVec(orig.A, r.x.data(), 1.0, w.rhs_y.data());
  w.rhs_z = r.s - orig.h;
  internal::AddMatVec(orig.G, r.x.data(), 1.0, w.rhs_z.data());
  w.rhs_x = orig.c;
  internal::AddMatTVec(orig.A, r.y.data(), 1.0, w.rhs_x.data());
  internal::AddMatTVec(orig.G, r.z.data(), 1.0, w.rhs_x.data());
  r.primal_residual = std::max(internal::InfNorm(w.rhs_y) / (1.0 + data.norm_b),
                               internal::InfNorm(w.rhs_z) / (1.0 + data.norm_h));
  r.dual_residual = internal::InfNorm(w.rhs_x) / (1.0 + data.norm_c);
  r.primal_objective = orig.c.dot(r.x) + orig.objective_constant;
  r.dual_objective = -orig.b.dot(r.y) - orig.h.dot(r.z) + orig.objective_constant;
  r.gap = r.s.dot(r.z);
}

void Solver::Impl::Finish(Outcome outcome, Result& result) {
  const Settings& st = settings;
  const Problem& orig = data.orig;
  const int n = data.n, p = data.p, m = data.m;
  const bool stopped = outcome == Outcome::kNumerical || outcome == Outcome::kStall ||
                       outcome == Outcome::kMaxIt || outcome == Outcome::kMaxTime;
  if (stopped && progress.best_score < kInf) {
    res.Measure(data, it);
    if (!(res.OptimalityScore() <= progress.best_score)) {
      it = best;
      res.Measure(data, it);
    }
  }
  if (stopped && res.Converged(st, st.tol_almost_factor)) {
    outcome = Outcome::kSolved;  // judged below against the almost tolerances
  }
  const bool almost = !res.Converged(st, 1.0);
  if (outcome == Outcome::kSolved) {
    Unscale(1.0 / it.tau, result);
    FinalResiduals(result);
    const double ta = st.tol_gap_abs, tr = st.tol_gap_rel, tf = st.tol_feas;
    auto ok = [&](double f) {
      const double mn =
          std::min(std::abs(result.primal_objective), std::abs(result.dual_objective));
      const bool feas = result.primal_residual <= tf * f && result.dual_residual <= tf * f;
      const double g = std::abs(result.gap);
      const bool gap_ok = g <= ta * f || (mn > 0.0 && g / mn <= tr * f);
      return feas && gap_ok;
    };
    if (!almost && ok(1.0))
      result.status = Status::kSolved;
    else if (ok(st.tol_almost_factor))
      result.status = Status::kAlmostSolved;
    else
      result.status = Status::kInsufficientProgress;
  } else if (outcome == Outcome::kPinf ||
             (outcome != Outcome::kDinf && res.PrimalInfeasible(st, st.tol_almost_factor, it))) {
    const double f = -1.0 / (data.bs.dot(it.y) + data.hs.dot(it.z));
    Unscale(f, result);
    result.x.setConstant(n, std::numeric_limits<double>::quiet_NaN());
    result.s.setConstant(m, std::numeric_limits<double>::quiet_NaN());
    Eigen::VectorXd r = Eigen::VectorXd::Zero(n);
    internal::AddMatTVec(orig.A, result.y.data(), 1.0, r.data());
    internal::AddMatTVec(orig.G, result.z.data(), 1.0, r.data());
    result.primal_residual = result.dual_residual = internal::InfNorm(r);
    result.status = result.dual_residual <= st.tol_infeas && outcome == Outcome::kPinf
                        ? Status::kPrimalInfeasible
                        : Status::kAlmostPrimalInfeasible;
    result.primal_objective = kInf;
    result.dual_objective = kInf;
  } else if (outcome == Outcome::kDinf || res.DualInfeasible(st, st.tol_almost_factor, it)) {
    const double f = -1.0 / data.cs.dot(it.x);
    Unscale(f, result);
    result.y.setConstant(p, std::numeric_limits<double>::quiet_NaN());
    result.z.setConstant(m, std::numeric_limits<double>::quiet_NaN());
    Eigen::VectorXd ax = Eigen::VectorXd::Zero(p);
    internal::AddMatVec(orig.A, result.x.data(), 1.0, ax.data());
    Eigen::VectorXd gs = result.s;
    internal::AddMatVec(orig.G, result.x.data(), 1.0, gs.data());
    result.primal_residual = result.dual_residual =
        std::max(internal::InfNorm(ax), internal::InfNorm(gs));
    result.status = result.primal_residual <= st.tol_infeas && outcome == Outcome::kDinf
                        ? Status::kDualInfeasible
                        : Status::kAlmostDualInfeasible;
    result.primal_objective = -kInf;
    result.dual_objective = -kInf;
  } else {
    Unscale(it.tau > 0.0 ? 1.0 / it.tau : 0.0, result);
    FinalResiduals(result);
    switch (outcome) {
      case Outcome::kMaxIt:
        result.status = Status::kMaxIterations;
        break;
      case Outcome::kMaxTime:
        result.status = Status::kMaxTime;
        break;
      case Outcome::kNumerical:
        result.status = Status::kNumericalError;
        break;
      default:
        result.status = Status::kInsufficientProgress;
        break;
    }
  }
}

void Solver::Impl::ResizeState() {
  const int n = data.n, p = data.p, m = data.m;
  it.Resize(n, p, m);
  best.Resize(n, p, m);
  step.Resize(n, p, m);
  fixed.Resize(n, p, m);
  corr.Resize(n, p, m);
  res.Resize(n, p, m);
  work.Resize(n, p, m);
  lambda.setZero(m);
}

}  // namespace graspeval::socp
