// Benchmarks of graspeval::perception, each against PCL's own estimator in
// the same run. Counters: peak_rss_delta_MB (peak resident memory added by one
// call, via /proc/self/clear_refs + VmHWM after returning freed heap to the
// kernel; -1 where the kernel refuses) and median angle errors in degrees to
// the analytic normals of synthetic shapes (sign ignored, so PCL's
// viewpoint-only orientation is not penalised): err_deg_* for the rendered
// 640 x 480 scene (organized) and for clean and 1 mm-noise spheres and
// cylinders (kNN).
//
// Reproduce: graspeval_bench --benchmark_filter='BM_(Organized|Knn30|ReadPcd)_'
#include <benchmark/benchmark.h>

#include <malloc.h>

#include <fstream>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "graspeval/perception/perception.hpp"
#include "support/reference.hpp"
#include "perception/shapes.hpp"

namespace {

using namespace graspeval;
using namespace graspeval::perception;

std::string RealDataPath(const std::string& rel) { return std::string(GRASPEVAL_REALDATA_DIR) + "/" + rel; }

long StatusKb(const char* key) {
  std::ifstream f("/proc/self/status");
  std::string k;
  long v = -1;
  while (f >> k) {
    if (k == key) { f >> v; return v; }
    std::getline(f, k);
  }
  return -1;
}

// Peak RSS added by one call of fn, MB: the kernel's high-water mark is
// reset (/proc/self/clear_refs, "5") and read back (VmHWM) after the call.
// The mark is updated lazily by the kernel, so this is a lower bound; -1 when
// the reset is refused.
double PeakDeltaMb(const std::function<void()>& fn) {
  // Freed heap pages kept by the allocator would otherwise be reused without
  // raising the resident size, hiding the call's own allocations.
  malloc_trim(0);
  std::ofstream clear("/proc/self/clear_refs");
  clear << "5";
  clear.close();
  const long before = StatusKb("VmRSS:");
  const long hwm_reset = StatusKb("VmHWM:");
  fn();
  const long after = StatusKb("VmHWM:");
  if (before < 0 || after < 0 || hwm_reset > before + 1024) return -1;
  return double(after - before) / 1024.0;
}

struct Scene {
  Cloud organized;  // the 640 x 480 Kinect scene
  Cloud finite;     // its finite points, unorganized
};

const Scene& GetScene() {
  static const Scene scene = [] {
    Scene s;
    s.organized = ReadPcd(RealDataPath("clouds/scenes/pcl_milk_cartoon_all_small_clorox.pcd"));
    std::vector<Eigen::Index> idx;
    for (Eigen::Index i = 0; i < s.organized.size(); ++i)
      if (s.organized.points.col(i).allFinite()) idx.push_back(i);
    s.finite = ExtractIndices(s.organized, idx);
    return s;
  }();
  return scene;
}

struct Synthetic {
  Cloud rendered;  // 640 x 480 sphere in front of a tilted plane
  Eigen::Matrix3Xd rendered_truth;
  test::Shape sphere_clean, sphere_noisy, cylinder_clean, cylinder_noisy;
  std::vector<int> cylinder_interior;  // away from the open rims
};

const Synthetic& GetSynthetic() {
  static const Synthetic syn = [] {
    Synthetic s;
    s.rendered = test::RenderScene(640, 480, &s.rendered_truth);
    s.sphere_clean = test::Sphere(20000, 0.05, Eigen::Vector3d(0, 0, 0.6), 0.0);
    s.sphere_noisy = test::Sphere(20000, 0.05, Eigen::Vector3d(0, 0, 0.6), 0.001);
    s.cylinder_clean = test::Cylinder(120, 180, 0.03, 0.12, Eigen::Vector3d(0.1, 0, 0.5));
    s.cylinder_noisy = test::Cylinder(120, 180, 0.03, 0.12, Eigen::Vector3d(0.1, 0, 0.5), 0.001);
    for (Eigen::Index i = 0; i < s.cylinder_clean.cloud.size(); ++i)
      if (std::abs(s.cylinder_clean.cloud.points(2, i) - 0.5) < 0.04) s.cylinder_interior.push_back(int(i));
    return s;
  }();
  return syn;
}

// Median unsigned angle error over the columns of `subset` (all when empty) that have a normal.
double MedianErr(const Eigen::Matrix3Xd& est, const Eigen::Matrix3Xd& truth, const std::vector<int>& subset = {}) {
  std::vector<int> use;
  if (subset.empty()) {
    for (Eigen::Index i = 0; i < est.cols(); ++i)
      if (est.col(i).allFinite()) use.push_back(int(i));
  } else {
    for (int i : subset)
      if (est.col(i).allFinite()) use.push_back(i);
  }
  return test::Median(test::AngleErrorsDeg(est, truth, true, use));
}

// The kNN accuracy counters, for any estimator mapping a cloud to normals.
void KnnAccuracy(benchmark::State& state, const std::function<Eigen::Matrix3Xd(const Cloud&)>& estimate) {
  const Synthetic& s = GetSynthetic();
  state.counters["err_deg_sphere_clean"] = MedianErr(estimate(s.sphere_clean.cloud), s.sphere_clean.true_normals);
  state.counters["err_deg_sphere_1mm"] = MedianErr(estimate(s.sphere_noisy.cloud), s.sphere_noisy.true_normals);
  state.counters["err_deg_cyl_clean"] =
      MedianErr(estimate(s.cylinder_clean.cloud), s.cylinder_clean.true_normals, s.cylinder_interior);
  state.counters["err_deg_cyl_1mm"] =
      MedianErr(estimate(s.cylinder_noisy.cloud), s.cylinder_noisy.true_normals, s.cylinder_interior);
}

NormalOptions Ours(NormalMethod m, int threads) {
  NormalOptions o;
  o.method = m;
  o.k = 30;
  o.num_threads = threads;
  o.orientation = NormalOrientation::kViewpoint;
  return o;
}

void BM_Organized_Ours(benchmark::State& state) {
  const Cloud& c = GetScene().organized;
  const NormalOptions o = Ours(NormalMethod::kOrganized, int(state.range(0)));
  const double mem = PeakDeltaMb([&] { benchmark::DoNotOptimize(EstimateNormals(c, o)); });
  for (auto _ : state) benchmark::DoNotOptimize(EstimateNormals(c, o));
  const Synthetic& s = GetSynthetic();
  state.counters["peak_rss_delta_MB"] = mem;
  state.counters["err_deg_rendered"] = MedianErr(EstimateNormals(s.rendered, o).normals, s.rendered_truth);
  state.counters["valid"] = double(EstimateNormals(c, o).num_valid);
}

void PclIntegral(benchmark::State& state, internal::PclReference::IntegralMethod method) {
  internal::PclReference ref(GetScene().organized);
  const double mem = PeakDeltaMb([&] { ref.RunIntegral(method); });
  for (auto _ : state) ref.RunIntegral(method);
  Eigen::Index valid = 0;
  const Eigen::Matrix3Xd n = ref.Normals();
  for (Eigen::Index i = 0; i < n.cols(); ++i) valid += n.col(i).allFinite();
  const Synthetic& s = GetSynthetic();
  internal::PclReference syn(s.rendered);
  syn.RunIntegral(method);
  state.counters["peak_rss_delta_MB"] = mem;
  state.counters["err_deg_rendered"] = MedianErr(syn.Normals(), s.rendered_truth);
  state.counters["valid"] = double(valid);
}

void BM_Organized_PclAverage3dGradient(benchmark::State& state) {
  PclIntegral(state, internal::PclReference::IntegralMethod::kAverage3dGradient);
}
void BM_Organized_PclCovarianceMatrix(benchmark::State& state) {
  PclIntegral(state, internal::PclReference::IntegralMethod::kCovarianceMatrix);
}

void BM_Knn30_Ours(benchmark::State& state) {
  const Cloud& c = GetScene().finite;
  const NormalOptions o = Ours(NormalMethod::kKnn, int(state.range(0)));
  const double mem = PeakDeltaMb([&] { benchmark::DoNotOptimize(EstimateNormals(c, o)); });
  for (auto _ : state) benchmark::DoNotOptimize(EstimateNormals(c, o));
  state.counters["peak_rss_delta_MB"] = mem;
  state.counters["points"] = double(c.size());
  KnnAccuracy(state, [&](const Cloud& cloud) { return EstimateNormals(cloud, o).normals; });
}

void BM_Knn30_PclNormalEstimationOMP(benchmark::State& state) {
  internal::PclReference ref(GetScene().finite);
  const double mem = PeakDeltaMb([&] { ref.RunKnn(30, 2); });
  for (auto _ : state) ref.RunKnn(30, 2);
  state.counters["peak_rss_delta_MB"] = mem;
  state.counters["points"] = double(GetScene().finite.size());
  KnnAccuracy(state, [](const Cloud& cloud) {
    internal::PclReference pcl(cloud);
    pcl.RunKnn(30, 2);
    return pcl.Normals();
  });
}

void BM_ReadPcd_BinaryCompressed640x480(benchmark::State& state) {
  const std::string path = RealDataPath("clouds/scenes/pcl_milk_cartoon_all_small_clorox.pcd");
  for (auto _ : state) benchmark::DoNotOptimize(ReadPcd(path));
}

void BM_ReadPcd_PclLoadPcdFile640x480(benchmark::State& state) {
  const std::string path = RealDataPath("clouds/scenes/pcl_milk_cartoon_all_small_clorox.pcd");
  Cloud c;
  for (auto _ : state) benchmark::DoNotOptimize(internal::PclLoadPcd(path, &c));
}

BENCHMARK(BM_Organized_Ours)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Organized_PclAverage3dGradient)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Organized_PclCovarianceMatrix)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Knn30_Ours)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Knn30_PclNormalEstimationOMP)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ReadPcd_BinaryCompressed640x480)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ReadPcd_PclLoadPcdFile640x480)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
