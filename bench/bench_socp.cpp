// Benchmarks of graspeval::socp: grasp-sized required-force SOCPs (timed Solve()
// after Setup, and Update + Solve), and the DIMACS instances. Counters: the
// interior-point iterations, the status, the objective and us_per_iteration.
//
// Required force: min s s.t. G beta = -w, f_n,i <= s, friction cones.
//   soft finger: beta_i = (f_t, f_o, f_n, tau_n), (mu f_n, f_t, f_o) in Q3 and
//                gamma f_n -+ tau_n >= 0 (2 nonneg rows);
//   point contact: beta_i = (f_t, f_o, f_n), (mu f_n, f_t, f_o) in Q3.
// Setting GRASPEVAL_BENCH_CBF_DIR writes each grasp problem there as CBF so
// that bench/bench_socp_cvxopt.py can time another solver on identical data.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "graspeval/socp/cbf.hpp"
#include "graspeval/socp/solver.hpp"

namespace {

using graspeval::socp::Problem;
using graspeval::socp::Settings;
using graspeval::socp::Solver;

Eigen::Matrix3d Hat(const Eigen::Vector3d& p) {
  Eigen::Matrix3d h;
  h << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
  return h;
}

// Contact frame [t o n] with n the inward normal.
Eigen::Matrix3d ContactFrame(const Eigen::Vector3d& n) {
  int axis = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(n[i]) < std::abs(n[axis])) axis = i;
  const Eigen::Vector3d t = Eigen::Vector3d::Unit(axis).cross(n).normalized();
  Eigen::Matrix3d r;
  r.col(0) = t;
  r.col(1) = n.cross(t);
  r.col(2) = n;
  return r;
}

// Contacts on a sphere of radius 3 cm around the centre, inward normals.
std::vector<Eigen::Vector3d> ContactPoints(int count) {
  std::vector<Eigen::Vector3d> pts;
  const double radius = 0.03;
  if (count == 2) {
    pts = {Eigen::Vector3d(radius, 0, 0), Eigen::Vector3d(-radius, 0, 0)};
    return pts;
  }
  const double golden = std::acos(-1.0) * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < count; ++i) {
    const double z = 1.0 - (i + 0.5) * 2.0 / count;
    const double r = std::sqrt(1.0 - z * z);
    pts.emplace_back(radius * r * std::cos(golden * i), radius * r * std::sin(golden * i), radius * z);
  }
  return pts;
}

// The default wrench: gravity on 0.5 kg, slightly tilted, plus a small torque.
Eigen::Matrix<double, 6, 1> DefaultWrench() {
  Eigen::Matrix<double, 6, 1> w;
  w << 0.3, -0.2, -4.905, 0.01, 0.02, -0.005;  // [f (N); tau (N m)]
  return w;
}

// rotation turns the contact layout about the centre; wrench is [f; tau].
Problem RequiredForceProblem(int contacts, bool soft, const Eigen::Matrix3d& rotation = Eigen::Matrix3d::Identity(),
                             const Eigen::Matrix<double, 6, 1>& wrench = DefaultWrench()) {
  const double mu = 0.5, gamma = 0.01;
  const int k = soft ? 4 : 3;
  const int n = k * contacts + 1;
  std::vector<Eigen::Vector3d> pts = ContactPoints(contacts);
  for (Eigen::Vector3d& q : pts) q = rotation * q;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(6, n);
  const int nonneg = contacts * (soft ? 3 : 1);
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(nonneg + 3 * contacts, n);
  for (int i = 0; i < contacts; ++i) {
    const Eigen::Matrix3d r = ContactFrame(-pts[i].normalized());
    a.block(0, k * i, 3, 3) = r;
    a.block(3, k * i, 3, 3) = Hat(pts[i]) * r;
    if (soft) a.block(3, k * i + 3, 3, 1) = r.col(2);
    const int fn = k * i + 2;
    g(i, fn) = 1.0;  // s - f_n >= 0
    g(i, n - 1) = -1.0;
    if (soft) {
      g(contacts + 2 * i, fn) = -gamma;  // gamma f_n - tau_n >= 0
      g(contacts + 2 * i, k * i + 3) = 1.0;
      g(contacts + 2 * i + 1, fn) = -gamma;  // gamma f_n + tau_n >= 0
      g(contacts + 2 * i + 1, k * i + 3) = -1.0;
    }
    const int row = nonneg + 3 * i;
    g(row, fn) = -mu;
    g(row + 1, k * i) = -1.0;
    g(row + 2, k * i + 1) = -1.0;
  }
  Problem p;
  p.c = Eigen::VectorXd::Zero(n);
  p.c[n - 1] = 1.0;
  p.A = a.sparseView();
  p.G = g.sparseView();
  p.b = -wrench;
  p.h = Eigen::VectorXd::Zero(g.rows());
  p.cones.nonneg = nonneg;
  p.cones.soc.assign(contacts, 3);
  return p;
}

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

void BM_RequiredForceSolve(benchmark::State& state) {
  const int contacts = static_cast<int>(state.range(0));
  const bool soft = state.range(1) != 0;
  const Problem p = RequiredForceProblem(contacts, soft);
  MaybeWriteCbf(p, std::string(soft ? "soft" : "point") + std::to_string(contacts));
  Solver solver{Settings{}};
  solver.Setup(p);
  graspeval::socp::Result r;
  double per_iteration = 0.0;
  for (auto _ : state) {
    r = solver.Solve();
    benchmark::DoNotOptimize(r.primal_objective);
    per_iteration += 1e6 * r.solve_time_s / std::max(r.iterations, 1);
  }
  Report(state, r, per_iteration);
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
// the peers' per-problem medians are taken), so the time is the mean solve
// time over the family: a single layout can be easier or harder than most.
constexpr int kFamilySize = 32;
constexpr int kFamilyRuns = 64;

void BM_RequiredForceFamily(benchmark::State& state) {
  const int contacts = static_cast<int>(state.range(0));
  const bool soft = state.range(1) != 0;
  std::mt19937 rng(7);
  std::normal_distribution<double> nd;
  std::vector<Solver> solvers;
  for (int i = 0; i < kFamilySize; ++i) {
    Eigen::Quaterniond q(nd(rng), nd(rng), nd(rng), nd(rng));
    q.normalize();
    Eigen::Vector3d g(nd(rng), nd(rng), nd(rng));
    g.normalize();
    Eigen::Matrix<double, 6, 1> w;
    w.head<3>() = 4.905 * g;
    w.tail<3>() = 0.01 * Eigen::Vector3d(nd(rng), nd(rng), nd(rng));
    const Problem p = RequiredForceProblem(contacts, soft, q.toRotationMatrix(), w);
    char name[64];
    std::snprintf(name, sizeof name, "%s%d_family%02d", soft ? "soft" : "point", contacts, i);
    MaybeWriteCbf(p, name);
    solvers.emplace_back(Settings{});
    solvers.back().Setup(p);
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
    ->Unit(benchmark::kMicrosecond);

void BM_RequiredForceUpdateSolve(benchmark::State& state) {
  const int contacts = static_cast<int>(state.range(0));
  const bool soft = state.range(1) != 0;
  const Problem p = RequiredForceProblem(contacts, soft);
  Solver solver{Settings{}};
  solver.Setup(p);
  graspeval::socp::Result r;
  double per_iteration = 0.0;
  for (auto _ : state) {
    solver.Update(p);
    r = solver.Solve();
    benchmark::DoNotOptimize(r.primal_objective);
    per_iteration += 1e6 * r.solve_time_s / std::max(r.iterations, 1);
  }
  Report(state, r, per_iteration);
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
  Solver solver{Settings{}};
  solver.Setup(model.problem);
  graspeval::socp::Result r;
  double per_iteration = 0.0;
  for (auto _ : state) {
    r = solver.Solve();
    benchmark::DoNotOptimize(r.primal_objective);
    per_iteration += 1e6 * r.solve_time_s / std::max(r.iterations, 1);
  }
  Report(state, r, per_iteration);
  state.counters["objective"] = model.FileObjective(r.primal_objective);
}
BENCHMARK_CAPTURE(BM_Dimacs, nb, std::string("nb.cbf"))->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(BM_Dimacs, nql30, std::string("nql30.cbf"))->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(BM_Dimacs, qssp30, std::string("qssp30.cbf"))->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(BM_Dimacs, sched_50_50_scaled, std::string("sched_50_50_scaled.cbf"))
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

}  // namespace
