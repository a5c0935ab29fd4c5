// Robust grasp quality (pipeline/robust.hpp) on a shared recording, the
// Kinect floor scene (pcl_milk_cartoon_all_small_clorox.pcd) prepared by
// pipeline::PrepareScene, two-finger soft contacts (the defaults), Franka hand.
// The grasps are the holding ones of Rank(2000) (seed 1), prepared outside the
// timing; each iteration estimates every one of them with S samples on T
// threads (grasps handed out one at a time, a workspace per thread).
//
//   BM_RobustKinect/S/T/reuse    reuse 1: the kept SOCPs (Update + Solve of
//                                one symbolic setup per thread); reuse 0, the
//                                peer: a fresh solver Setup for every SOCP of
//                                every sample (MetricsWorkspace reuse_solvers
//                                false), otherwise the same work.
//
// Counters: grasps/s, samples/s (wall time), grasps_per_cpu_s (per second of
// CPU time summed over the threads), the grasps estimated, their mean p_hold.
#include <benchmark/benchmark.h>

#include <time.h>

#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "graspeval/collision/gripper.hpp"
#include "graspeval/perception/io.hpp"
#include "graspeval/pipeline/evaluator.hpp"
#include "graspeval/pipeline/prepare.hpp"
#include "graspeval/pipeline/robust.hpp"

namespace {

using namespace graspeval;

struct RobustBench {
  std::unique_ptr<pipeline::Evaluator> evaluator;
  std::vector<pipeline::GraspResult> grasps;
};

const RobustBench& Bench() {
  static const RobustBench* b = [] {
    auto* r = new RobustBench;
    const pipeline::PreparedScene prepared = pipeline::PrepareScene(
        perception::ReadCloud(std::string(GRASPEVAL_REALDATA_DIR) +
                              "/clouds/scenes/pcl_milk_cartoon_all_small_clorox.pcd"));
    pipeline::EvaluatorOptions o;
    o.num_threads = 2;
    r->evaluator = std::make_unique<pipeline::Evaluator>(
        prepared, collision::GripperPreset("franka_panda"), o);
    pipeline::RankOptions rank;
    rank.sampling.num_samples = 2000;
    rank.seed = 1;
    r->grasps = r->evaluator->Rank(rank).grasps;
    return r;
  }();
  return *b;
}

double ProcessCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

void BM_RobustKinect(benchmark::State& state) {
  const RobustBench& b = Bench();
  pipeline::RobustOptions o;
  o.samples = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  // solver 0: a fresh sparse Setup per SOCP; 1: sparse Update + Solve;
  // 2: the dense solver for the two-contact SOCPs (the library's default).
  mechanics::MetricsWorkspace::Options mo;
  mo.reuse_solvers = state.range(2) != 0;
  mo.dense_max_variables = state.range(2) == 2 ? 12 : 0;
  const int n = static_cast<int>(b.grasps.size());
  if (n == 0) {
    state.SkipWithError("no holding grasp");
    return;
  }
  // One workspace per thread for the whole run, as a long-lived worker keeps it.
  std::vector<std::unique_ptr<pipeline::RobustWorkspace>> ws;
  for (int t = 0; t < threads; ++t) ws.push_back(std::make_unique<pipeline::RobustWorkspace>(mo));
  std::vector<pipeline::RobustResult> results(static_cast<size_t>(n));
  const double cpu0 = ProcessCpuSeconds();
  for (auto _ : state) {
    std::atomic<int> next{0};
    auto work = [&](int t) {
      for (int i = next.fetch_add(1); i < n; i = next.fetch_add(1))
        results[static_cast<size_t>(i)] = pipeline::EvaluateRobust(
            *b.evaluator, b.grasps[static_cast<size_t>(i)], o, *ws[static_cast<size_t>(t)]);
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(work, t);
    work(0);
    for (auto& th : pool) th.join();
    benchmark::DoNotOptimize(results.data());
  }
  const double cpu_s = ProcessCpuSeconds() - cpu0;
  double p = 0.0;
  for (const auto& r : results) p += r.p_hold;
  // Per CPU second of all threads: the rate of one busy core, which a shared
  // machine's wall time does not show.
  state.counters["grasps_per_cpu_s"] =
      static_cast<double>(n) * static_cast<double>(state.iterations()) / cpu_s;
  state.counters["grasps"] = n;
  state.counters["mean_p_hold"] = p / n;
  state.counters["grasps/s"] =
      benchmark::Counter(static_cast<double>(n) * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate);
  state.counters["samples/s"] = benchmark::Counter(
      static_cast<double>(n) * o.samples * static_cast<double>(state.iterations()),
      benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RobustKinect)
    ->ArgNames({"S", "threads", "solver"})
    ->Args({64, 2, 2})
    ->Args({64, 2, 1})
    ->Args({64, 2, 0})
    ->Args({64, 1, 2})
    ->Args({64, 1, 1})
    ->Args({64, 1, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
