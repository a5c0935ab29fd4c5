// graspeval_bench_ecos: times ECOS (2.0.x, built from a source tree given with
// -DGRASPEVAL_ECOS_SOURCE_DIR; not a dependency of graspeval) beside
// graspeval::socp on the same required-force problems, in the same run: the
// fixed layouts of graspeval_bench and the 32-problem families. Both solve to
// their default 1e-8 tolerances, each solve after a one-time setup (ECOS_solve
// again on the set-up workspace; Solver::Solve after Setup), median of
// `runs` solves per problem.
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

struct Timing {
  double median_s = 0.0;
  int iterations = 0;
  double objective = 0.0;
  bool solved = false;
};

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

Timing TimeEcos(const Problem& p, int runs) {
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
  ECOS_cleanup(w, 0);
  return t;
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
  return t;
}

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
  }
  for (const Size& s : sizes) {
    const std::vector<Problem> family =
        graspeval::socp::test::RequiredForceFamily(s.contacts, s.soft, 32);
    double te = 0.0, tg = 0.0, ie = 0.0, ig = 0.0;
    int unsolved_e = 0, unsolved_g = 0;
    for (const Problem& p : family) {
      const Timing e = TimeEcos(p, runs / 10), g = TimeGraspeval(p, runs / 10);
      te += e.median_s;
      tg += g.median_s;
      ie += e.iterations;
      ig += g.iterations;
      unsolved_e += !e.solved;
      unsolved_g += !g.solved;
    }
    const double k = static_cast<double>(family.size());
    std::printf("%-34s %14.1f us %5.2f %13.1f us %5.2f %6.2fx   unsolved %d / %d\n",
                (std::string(s.name) + ", family of 32 (mean)").c_str(), 1e6 * te / k, ie / k,
                1e6 * tg / k, ig / k, te / tg, unsolved_e, unsolved_g);
  }
  return 0;
}
