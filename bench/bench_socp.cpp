// Benchmarks of graspeval::socp: grasp-sized required-force SOCPs (timed Solve()
// after Setup, and Update + Solve), and the DIMACS instances. Counters: the
// interior-point iterations, the status, the objective and us_per_iteration.
// The problems are built in tests/socp/socp_grasp_problems.hpp (the solver
// tests use the same family).
// Setting GRASPEVAL_BENCH_CBF_DIR writes each grasp problem there as CBF so
// that bench/bench_socp_cvxopt.py can time another solver on identical data.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "graspeval/socp/cbf.hpp"
#include "graspeval/socp/dense_solver.hpp"
#include "graspeval/socp/solver.hpp"
#include "socp/socp_grasp_problems.hpp"

namespace {

using graspeval::socp::test::RequiredForceProblem;
using graspeval::socp::Problem;
using graspeval::socp::Settings;
using graspeval::socp::Solver;

void MaybeWriteCbf(const Problem& p, const std::string& name) {
  const char* dir = std::getenv("GRASPEVAL_BENCH_CBF_DIR");
  if (!dir) return;
  std::ofstream(std::string(dir) + "/" + name + ".cbf") << graspeval::socp::WriteCbf(p);
}

// us_per_iteration: the solver's own wall time per interior-point iteration,
// averaged over the timed solves (sum of solve_time_s / iterations).
void Report(benchmark::State& state, const graspeval::socp::Result& r, double us_per_iteration_sum) {
  state.counters["iterations"] = r.iterations;
  state.counters["us_per_iteration"] = benchmark::Counter(us_per_iteration_sum, benchmark::Counter::kAvgIterations);
  state.counters["solved"] = r.status == graspeval::socp::Status::kSolved;
  state.counters["objective"] = r.primal_objective;
}

// Solves `p` once per iteration (after an Update with the same data when
// `update`); reports and returns the last result, and reports the time per
// interior-point iteration.
graspeval::socp::Result SolveLoop(benchmark::State& state, const Problem& p, bool update) {
  Solver solver{Settings{}};
  solver.Setup(p);
  graspeval::socp::Result r;
  double per_iteration = 0.0;
  for (auto _ : state) {
    if (update) solver.Update(p);
    r = solver.Solve();
    benchmark::DoNotOptimize(r.primal_objective);
    per_iteration += 1e6 * r.solve_time_s / std::max(r.iterations, 1);
  }
  Report(state, r, per_iteration);
  return r;
}

void BM_RequiredForceSolve(benchmark::State& state) {
  const int contacts = static_cast<int>(state.range(0));
  const bool soft = state.range(1) != 0;
  const Problem p = RequiredForceProblem(contacts, soft);
  MaybeWriteCbf(p, std::string(soft ? "soft" : "point") + std::to_string(contacts));
  SolveLoop(state, p, /*update=*/false);
}
BENCHMARK(BM_RequiredForceSolve)
    ->ArgNames({"contacts", "soft"})
    ->Args({2, 1})
    ->Args({4, 1})
    ->Args({8, 1})
    ->Args({16, 0})
    ->Unit(benchmark::kMicrosecond);

// A family of kFamilySize required-force problems: the contact layout turned
// by random rotations and a random wrench (gravity on 0.5 kg in a random
// direction, torque of about 0.01 N m), fixed seed. Each problem has its own
// Solver, set up beforehand, and is solved kFamilyRuns times in a row before
// the next one (warm caches, as when one problem is solved repeatedly and as
// the peers' per-problem medians are taken); the benchmark runs a whole
// number of such rounds, so the time is the mean solve time over the family:
// a single layout can be easier or harder than most.
constexpr int kFamilySize = 32;
constexpr int kFamilyRuns = 64;
constexpr int kFamilyRounds = 4;

void BM_RequiredForceFamily(benchmark::State& state) {
  const int contacts = static_cast<int>(state.range(0));
  const bool soft = state.range(1) != 0;
  const std::vector<Problem> family = graspeval::socp::test::RequiredForceFamily(contacts, soft, kFamilySize);
  std::vector<Solver> solvers;
  for (int i = 0; i < kFamilySize; ++i) {
    char name[64];
    std::snprintf(name, sizeof name, "%s%d_family%02d", soft ? "soft" : "point", contacts, i);
    MaybeWriteCbf(family[i], name);
    solvers.emplace_back(Settings{});
    solvers.back().Setup(family[i]);
  }
  std::vector<int> iterations(kFamilySize, 0);
  std::vector<char> unsolved(kFamilySize, 0);
  int next = 0, runs = 0;
  double per_iteration = 0.0;
  for (auto _ : state) {
    const graspeval::socp::Result r = solvers[next].Solve();
    benchmark::DoNotOptimize(r.primal_objective);
    per_iteration += 1e6 * r.solve_time_s / std::max(r.iterations, 1);
    iterations[next] = r.iterations;
    unsolved[next] = r.status != graspeval::socp::Status::kSolved;
    if (++runs == kFamilyRuns) {
      runs = 0;
      next = (next + 1) % kFamilySize;
    }
  }
  std::sort(iterations.begin(), iterations.end());
  double mean = 0.0;
  for (int it : iterations) mean += it;
  state.counters["mean_iterations"] = mean / kFamilySize;
  state.counters["median_iterations"] = iterations[kFamilySize / 2];
  state.counters["max_iterations"] = iterations.back();
  state.counters["unsolved"] = std::count(unsolved.begin(), unsolved.end(), 1);
  state.counters["us_per_iteration"] = benchmark::Counter(per_iteration, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_RequiredForceFamily)
    ->ArgNames({"contacts", "soft"})
    ->Args({2, 1})
    ->Args({4, 1})
    ->Args({8, 1})
    ->Args({16, 0})
    ->Iterations(kFamilySize * kFamilyRuns * kFamilyRounds)
    ->Unit(benchmark::kMicrosecond);

// The same families through socp::DenseSolver (set up once per member, then
// Solve; and Update + Solve, one solver for the family, as the metrics use it).
void BM_DenseRequiredForceFamily(benchmark::State& state) {
  const int contacts = static_cast<int>(state.range(0));
  const bool update = state.range(1) != 0;
  const std::vector<Problem> family = graspeval::socp::test::RequiredForceFamily(contacts, true, kFamilySize);
  std::vector<graspeval::socp::DenseSolver> solvers(update ? 1 : kFamilySize);
  for (size_t i = 0; i < solvers.size(); ++i) solvers[i].Setup(family[i]);
  std::vector<int> iterations(kFamilySize, 0);
  std::vector<char> unsolved(kFamilySize, 0);
  int next = 0, runs = 0;
  for (auto _ : state) {
    graspeval::socp::DenseSolver& solver = solvers[update ? 0 : static_cast<size_t>(next)];
    if (update) solver.Update(family[static_cast<size_t>(next)]);
    const graspeval::socp::Result r = solver.Solve();
    benchmark::DoNotOptimize(r.primal_objective);
    iterations[static_cast<size_t>(next)] = r.iterations;
    unsolved[static_cast<size_t>(next)] = r.status != graspeval::socp::Status::kSolved;
    if (++runs == kFamilyRuns) {
      runs = 0;
      next = (next + 1) % kFamilySize;
    }
  }
  double mean = 0.0;
  for (int it : iterations) mean += it;
  state.counters["mean_iterations"] = mean / kFamilySize;
  state.counters["unsolved"] = std::count(unsolved.begin(), unsolved.end(), 1);
}
BENCHMARK(BM_DenseRequiredForceFamily)
    ->ArgNames({"contacts", "update"})
    ->Args({2, 0})
    ->Args({2, 1})
    ->Args({4, 0})
    ->Iterations(kFamilySize * kFamilyRuns * kFamilyRounds)
    ->Unit(benchmark::kMicrosecond);

void BM_RequiredForceUpdateSolve(benchmark::State& state) {
  const int contacts = static_cast<int>(state.range(0));
  const bool soft = state.range(1) != 0;
  const Problem p = RequiredForceProblem(contacts, soft);
  SolveLoop(state, p, /*update=*/true);
}
BENCHMARK(BM_RequiredForceUpdateSolve)
    ->ArgNames({"contacts", "soft"})
    ->Args({2, 1})
    ->Args({8, 1})
    ->Args({16, 0})
    ->Unit(benchmark::kMicrosecond);

void BM_Dimacs(benchmark::State& state, const std::string& file) {
  const std::string path = std::string(GRASPEVAL_SOCP_DATA_DIR) + "/" + file;
  graspeval::socp::CbfModel model;
  try {
    model = graspeval::socp::ReadCbfFile(path);
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  const graspeval::socp::Result r = SolveLoop(state, model.problem, /*update=*/false);
  state.counters["objective"] = model.FileObjective(r.primal_objective);
}
BENCHMARK_CAPTURE(BM_Dimacs, nb, std::string("nb.cbf"))->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(BM_Dimacs, nql30, std::string("nql30.cbf"))->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(BM_Dimacs, qssp30, std::string("qssp30.cbf"))->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(BM_Dimacs, sched_50_50_scaled, std::string("sched_50_50_scaled.cbf"))
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

}  // namespace
