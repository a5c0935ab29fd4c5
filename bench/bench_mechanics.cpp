// Benchmarks of graspeval::mechanics: contacts -> all scores, per grasp, for
// two- and four-finger grasps, with the SOCP solvers reused across grasps of
// the same shape (MetricsWorkspace) and without (a fresh setup per solve).
// Inputs are generated once (fixed seed); only the scoring is timed.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "graspeval/mechanics/metrics.hpp"

namespace {

using namespace graspeval::mechanics;

constexpr int kNumGrasps = 64;

// Contacts on a 4 cm sphere, normals towards the centre with a small tilt.
std::vector<GraspInput> MakeGrasps(int num_fingers, ContactModelType type, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss;
  std::vector<GraspInput> grasps;
  for (int g = 0; g < kNumGrasps; ++g) {
    GraspInput in;
    in.model.type = type;
    in.model.friction_coefficient = 0.5;
    in.model.torsional_friction_coefficient_m = 0.01;
    for (int i = 0; i < num_fingers; ++i) {
      const double angle = 2.0 * M_PI * i / num_fingers + 0.1 * gauss(rng);
      const Eigen::Vector3d d(std::cos(angle), std::sin(angle), 0.2 * gauss(rng));
      const Eigen::Vector3d p = 0.04 * d.normalized();
      Eigen::Vector3d n = -d.normalized() + 0.1 * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
      in.contacts.push_back({p, n.normalized()});
    }
    grasps.push_back(in);
  }
  return grasps;
}

const std::vector<ExternalWrench>& Wrenches() {
  static const std::vector<ExternalWrench> w{
      {"gravity", Eigen::Vector3d(0, 0, -4.905), Eigen::Vector3d::Zero()}};
  return w;
}

void RunScores(benchmark::State& state, int fingers, ContactModelType type) {
  const std::vector<GraspInput> grasps = MakeGrasps(fingers, type, 12345);
  MetricsWorkspace::Options options;
  options.reuse_solvers = state.range(0) != 0;
  options.dense_max_variables = state.range(0) == 2 ? 12 : 0;
  MetricsWorkspace workspace(options);
  const MetricSelection metrics = MetricSelection::AllThatApply(fingers);
  size_t i = 0;
  for (auto _ : state) {
    GraspScores s = ScoreGrasp(grasps[i++ % grasps.size()], Wrenches(), metrics, &workspace);
    benchmark::DoNotOptimize(s);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["setups_per_grasp"] =
      benchmark::Counter(static_cast<double>(workspace.setups()) / state.iterations());
}

void RunSocpOnly(benchmark::State& state, int fingers, ContactModelType type) {
  const std::vector<GraspInput> grasps = MakeGrasps(fingers, type, 12345);
  MetricsWorkspace::Options options;
  options.reuse_solvers = state.range(0) != 0;
  options.dense_max_variables = state.range(0) == 2 ? 12 : 0;
  MetricsWorkspace workspace(options);
  size_t i = 0;
  for (auto _ : state) {
    RequiredForceResult r = EvaluateRequiredForce(grasps[i++ % grasps.size()], Wrenches()[0], &workspace);
    benchmark::DoNotOptimize(r);
  }
  state.SetItemsProcessed(state.iterations());
}

// The peer of RunSocpOnly with reuse: the same 64 required-force SOCPs, built
// once outside the loop, through one socp::Solver (Update + Solve). The
// difference between the two is the mechanics layer's own cost per grasp.
void RunRawUpdateSolve(benchmark::State& state, int fingers, ContactModelType type) {
  const std::vector<GraspInput> grasps = MakeGrasps(fingers, type, 12345);
  std::vector<graspeval::socp::Problem> problems;
  for (const GraspInput& g : grasps) problems.push_back(RequiredForceProblem(g, Wrenches()[0]));
  graspeval::socp::Solver solver;
  solver.Setup(problems[0]);
  size_t i = 0;
  double iterations = 0.0;
  for (auto _ : state) {
    solver.Update(problems[i++ % problems.size()]);
    graspeval::socp::Result r = solver.Solve();
    iterations += r.iterations;
    benchmark::DoNotOptimize(r);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["solver_iterations"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
}

void BM_Mechanics_AllScores_TwoFingerSoft(benchmark::State& s) { RunScores(s, 2, ContactModelType::kSoftFinger); }
void BM_Mechanics_AllScores_FourFingerPoint(benchmark::State& s) { RunScores(s, 4, ContactModelType::kPointFriction); }
void BM_Mechanics_AllScores_FourFingerSoft(benchmark::State& s) { RunScores(s, 4, ContactModelType::kSoftFinger); }
void BM_Mechanics_RequiredForce_TwoFingerSoft(benchmark::State& s) { RunSocpOnly(s, 2, ContactModelType::kSoftFinger); }
void BM_Mechanics_RequiredForce_FourFingerPoint(benchmark::State& s) { RunSocpOnly(s, 4, ContactModelType::kPointFriction); }

void BM_Mechanics_RawUpdateSolve_TwoFingerSoft(benchmark::State& s) { RunRawUpdateSolve(s, 2, ContactModelType::kSoftFinger); }
void BM_Mechanics_RawUpdateSolve_FourFingerPoint(benchmark::State& s) { RunRawUpdateSolve(s, 4, ContactModelType::kPointFriction); }

void BM_Mechanics_Epsilon_FourFingerPoint(benchmark::State& state) {
  const std::vector<GraspInput> grasps = MakeGrasps(4, ContactModelType::kPointFriction, 12345);
  size_t i = 0;
  for (auto _ : state) {
    EpsilonResult e = EvaluateEpsilon(grasps[i++ % grasps.size()]);
    benchmark::DoNotOptimize(e);
  }
  state.SetItemsProcessed(state.iterations());
}

}  // namespace

// Arg: 2 = the default (two-contact SOCPs to DenseSolver, the rest kept sparse
// solvers), 1 = sparse solver reuse (MetricsWorkspace updates), 0 = fresh setup
// every solve.
BENCHMARK(BM_Mechanics_AllScores_TwoFingerSoft)->ArgName("reuse")->Arg(2)->Arg(1)->Arg(0);
BENCHMARK(BM_Mechanics_AllScores_FourFingerPoint)->ArgName("reuse")->Arg(2)->Arg(1)->Arg(0);
BENCHMARK(BM_Mechanics_AllScores_FourFingerSoft)->ArgName("reuse")->Arg(2)->Arg(1)->Arg(0);
BENCHMARK(BM_Mechanics_RequiredForce_TwoFingerSoft)->ArgName("reuse")->Arg(2)->Arg(1)->Arg(0);
BENCHMARK(BM_Mechanics_RequiredForce_FourFingerPoint)->ArgName("reuse")->Arg(2)->Arg(1)->Arg(0);
BENCHMARK(BM_Mechanics_RawUpdateSolve_TwoFingerSoft);
BENCHMARK(BM_Mechanics_RawUpdateSolve_FourFingerPoint);
BENCHMARK(BM_Mechanics_Epsilon_FourFingerPoint);
