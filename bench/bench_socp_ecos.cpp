// graspeval_bench_ecos: times ECOS (2.0.x, built from a source tree given with
// -DGRASPEVAL_ECOS_SOURCE_DIR; not a dependency of graspeval) beside
// graspeval::socp on the same required-force problems, in the same run: the
// fixed layouts of graspeval_bench and the 32-problem families. Both solve to
// their default 1e-8 tolerances, each solve after a one-time setup (ECOS_solve
// again on the set-up workspace; Solver::Solve after Setup), median of
// `runs` solves per problem. Both returned points are also judged on the
// original data by graspeval's residual and gap measures, so that the times
// compare solutions of the same accuracy.
//
// Usage: graspeval_bench_ecos [runs]   (default 2000; families use runs / 10)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

extern "C" {
#include "ecos.h"
}

#include "graspeval/socp/solver.hpp"
#include "socp/socp_grasp_problems.hpp"

namespace {

using graspeval::socp::Problem;
using Clock = std::chrono::steady_clock;

// Accuracy of a returned point on the original data, by graspeval's measures
// (Result's documentation) whichever solver returned it:
// primal = max(||Ax - b|| / (1 + ||b||), ||Gx + s - h|| / (1 + ||h||)),
// dual = ||c + A'y + G'z|| / (1 + ||c||) (infinity norms), gap = s'z, and
// objective = |c'x - (-b'y - h'z)| / max(1, |c'x|); cone: the largest violation
// of s and z in K (negative lowest eigenvalue).
struct Accuracy {
  double primal = 0.0, dual = 0.0, gap = 0.0, objective = 0.0, cone = 0.0;
  /// graspeval's stopping rule at 1e-8 (Settings' defaults), judged here:
  /// residuals, then the gap absolutely or relatively, and the objectives.
  bool MeetsDefaultTolerances(double pobj, double dobj) const {
    constexpr double kTol = 1e-8;
    if (!(primal <= kTol && dual <= kTol && cone <= kTol)) return false;
    const double mn = std::min(std::abs(pobj), std::abs(dobj));
    const bool gap_ok = gap <= kTol || (mn > 0.0 && gap / mn <= kTol);
    const bool obj_ok =
        std::abs(pobj - dobj) <= kTol + kTol * std::max(std::abs(pobj), std::abs(dobj));
    return gap_ok && obj_ok;
  }
};

struct Timing {
  double median_s = 0.0;
  int iterations = 0;
  double objective = 0.0;
  bool solved = false;
  Accuracy accuracy;
  bool accurate = false;  // meets graspeval's 1e-8 rule on the original data
};

double InfNorm(const Eigen::VectorXd& v) {
  return v.size() == 0 ? 0.0 : v.lpNorm<Eigen::Infinity>();
}

double ConeViolation(const Problem& p, const Eigen::VectorXd& v) {
  double worst = 0.0;
  for (int i = 0; i < p.cones.nonneg; ++i) worst = std::max(worst, -v[i]);
  int off = p.cones.nonneg;
  for (const int q : p.cones.soc) {
    const double t = v[off], r = v.segment(off + 1, q - 1).norm();
    worst = std::max(worst, r - t);
    off += q;
  }
  return worst;
}

Timing Judge(const Problem& p, const Eigen::VectorXd& x, const Eigen::VectorXd& y,
             const Eigen::VectorXd& z, const Eigen::VectorXd& s, Timing t) {
  Accuracy& a = t.accuracy;
  a.primal = std::max(InfNorm(p.A * x - p.b) / (1.0 + InfNorm(p.b)),
                      InfNorm(p.G * x + s - p.h) / (1.0 + InfNorm(p.h)));
  a.dual = InfNorm(p.c + p.A.transpose() * y + p.G.transpose() * z) / (1.0 + InfNorm(p.c));
  a.gap = s.dot(z);
  const double pobj = p.c.dot(x), dobj = -p.b.dot(y) - p.h.dot(z);
  a.objective = std::abs(pobj - dobj) / std::max(1.0, std::abs(pobj));
  a.cone = std::max(ConeViolation(p, s), ConeViolation(p, z));
  t.accurate = a.MeetsDefaultTolerances(pobj, dobj);
  return t;
}

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

template <class Matrix>
void ToCsc(const Matrix& m0, std::vector<idxint>& jc, std::vector<idxint>& ir,
           std::vector<pfloat>& pr) {
  Eigen::SparseMatrix<double> m = m0;
  m.makeCompressed();
  jc.assign(m.outerIndexPtr(), m.outerIndexPtr() + m.cols() + 1);
  ir.assign(m.innerIndexPtr(), m.innerIndexPtr() + m.nonZeros());
  pr.assign(m.valuePtr(), m.valuePtr() + m.nonZeros());
}

/// tol: ECOS's feastol, abstol and reltol (its defaults are 1e-8).
Timing TimeEcos(const Problem& p, int runs, double tol = 1e-8) {
  std::vector<idxint> gjc, gir, ajc, air, q(p.cones.soc.begin(), p.cones.soc.end());
  std::vector<pfloat> gpr, apr;
  ToCsc(p.G, gjc, gir, gpr);
  ToCsc(p.A, ajc, air, apr);
  std::vector<pfloat> c(p.c.data(), p.c.data() + p.c.size()),
      h(p.h.data(), p.h.data() + p.h.size()), b(p.b.data(), p.b.data() + p.b.size());
  pwork* w = ECOS_setup(p.c.size(), p.h.size(), p.b.size(), p.cones.nonneg, q.size(), q.data(), 0,
                        gpr.data(), gjc.data(), gir.data(), apr.data(), ajc.data(), air.data(),
                        c.data(), h.data(), b.data());
  Timing t;
  if (!w) return t;
  w->stgs->verbose = 0;
  w->stgs->feastol = w->stgs->abstol = w->stgs->reltol = tol;
  std::vector<double> times;
  idxint flag = -1;
  for (int k = 0; k < runs; ++k) {
    const auto t0 = Clock::now();
    flag = ECOS_solve(w);
    times.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
  }
  t.median_s = Median(times);
  t.iterations = static_cast<int>(w->info->iter);
  t.objective = w->info->pcost;
  t.solved = flag == ECOS_OPTIMAL;
  using Map = Eigen::Map<const Eigen::VectorXd>;
  t = Judge(p, Map(w->x, p.c.size()), Map(w->y, p.b.size()), Map(w->z, p.h.size()),
            Map(w->s, p.h.size()), t);
  ECOS_cleanup(w, 0);
  return t;
}

/// ECOS at the loosest of its tolerances 1e-8, 5e-9, 2e-9, ..., 1e-11 whose
/// solution meets graspeval's 1e-8 rule on the original data (ECOS measures
/// its residuals differently); *tol_used gets it (or the last one tried).
Timing TimeEcosMatched(const Problem& p, int runs, double* tol_used) {
  const double tols[] = {1e-8, 5e-9, 2e-9, 1e-9, 5e-10, 2e-10, 1e-10, 1e-11};
  for (const double tol : tols) {
    *tol_used = tol;
    if (TimeEcos(p, 1, tol).accurate) break;
  }
  return TimeEcos(p, runs, *tol_used);
}

Timing TimeGraspeval(const Problem& p, int runs) {
  graspeval::socp::Solver solver{graspeval::socp::Settings{}};
  solver.Setup(p);
  graspeval::socp::Result r;
  std::vector<double> times;
  for (int k = 0; k < runs; ++k) {
    const auto t0 = Clock::now();
    r = solver.Solve();
    times.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
  }
  Timing t;
  t.median_s = Median(times);
  t.iterations = r.iterations;
  t.objective = r.primal_objective;
  t.solved = r.status == graspeval::socp::Status::kSolved;
  return Judge(p, r.x, r.y, r.z, r.s, t);
}

// Sums over a family of problems for one solver.
struct FamilySums {
  double time_s = 0.0, iterations = 0.0;
  int unsolved = 0, inaccurate = 0;
  void Add(const Timing& t) {
    time_s += t.median_s;
    iterations += t.iterations;
    unsolved += !t.solved;
    inaccurate += !t.accurate;
  }
};

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::max(10, std::atoi(argv[1])) : 2000;
  struct Size {
    const char* name;
    int contacts;
    bool soft;
  };
  const Size sizes[] = {{"2 soft fingers", 2, true},
                        {"4 soft fingers", 4, true},
                        {"8 soft fingers", 8, true},
                        {"16 point contacts", 16, false}};
  std::printf("%-34s %22s %22s %8s\n", "problem", "ECOS (us, iterations)", "graspeval", "ratio");
  for (const Size& s : sizes) {
    const Problem p = graspeval::socp::test::RequiredForceProblem(s.contacts, s.soft);
    const Timing e = TimeEcos(p, runs), g = TimeGraspeval(p, runs);
    std::printf("%-34s %14.1f us %4d%s %14.1f us %4d%s %7.2fx   objectives %.9f / %.9f\n", s.name,
                1e6 * e.median_s, e.iterations, e.solved ? " " : "!", 1e6 * g.median_s,
                g.iterations, g.solved ? " " : "!", e.median_s / g.median_s, e.objective,
                g.objective);
    for (const Timing* t : {&e, &g})
      std::printf("    %-9s primal %.1e dual %.1e gap %.1e objective %.1e cone %.1e: %s\n",
                  t == &e ? "ECOS" : "graspeval", t->accuracy.primal, t->accuracy.dual,
                  t->accuracy.gap, t->accuracy.objective, t->accuracy.cone,
                  t->accurate ? "meets 1e-8" : "OUTSIDE 1e-8");
  }
  for (const Size& s : sizes) {
    const std::vector<Problem> family =
        graspeval::socp::test::RequiredForceFamily(s.contacts, s.soft, 32);
    FamilySums e, m, g;
    double worst_tol = 1e-8;
    for (const Problem& p : family) {
      double tol = 1e-8;
      e.Add(TimeEcos(p, runs / 10));
      m.Add(TimeEcosMatched(p, runs / 10, &tol));
      g.Add(TimeGraspeval(p, runs / 10));
      worst_tol = std::min(worst_tol, tol);
    }
    const double k = static_cast<double>(family.size());
    std::printf(
        "%-34s %14.1f us %5.2f %13.1f us %5.2f %6.2fx   unsolved %d / %d, outside 1e-8 %d / %d\n",
        (std::string(s.name) + ", family of 32 (mean)").c_str(), 1e6 * e.time_s / k,
        e.iterations / k, 1e6 * g.time_s / k, g.iterations / k, e.time_s / g.time_s, e.unsolved,
        g.unsolved, e.inaccurate, g.inaccurate);
    std::printf(
        "%-34s %14.1f us %5.2f %22s %6.2fx   ECOS tolerance down to %.0e, outside 1e-8 %d\n",
        "  ECOS at graspeval's accuracy", 1e6 * m.time_s / k, m.iterations / k, "",
        m.time_s / g.time_s, worst_tol, m.inaccurate);
  }
  return 0;
}
