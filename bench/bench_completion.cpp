// Benchmark of graspeval::perception::CompleteCluster on rendered single views
// (640 x 480, f = 525 px, 0.6 m away, 35-40 degrees above the table, 1 mm depth
// noise, kNN normals): a standing cylinder (r 3.6 cm, h 10 cm), a 6 x 15 x 10 cm
// box, a sphere (r 4 cm), each with the default kAuto, and the box with
// kSymmetry. Normals are estimated once, outside the timing. Counters: points
// (cluster size), max_dist_mm and mean_dist_mm (generated points to the true
// solid's surface), generated (hidden-surface points), inlier_fraction.
//
// Reproduce: graspeval_bench --benchmark_filter=BM_CompleteCluster
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "graspeval/perception/completion.hpp"
#include "graspeval/perception/normals.hpp"
#include "perception/render.hpp"

namespace {

using namespace graspeval;
using namespace graspeval::perception;
using test::Vec3;

struct Case {
  const char* name;
  test::Solid solid;
  test::View view;
  Eigen::Matrix3Xd normals;
  CompletionMethod method;
};

const std::vector<Case>& Cases() {
  static const std::vector<Case> cases = [] {
    std::vector<Case> out;
    auto add = [&](const char* name, const test::Solid& solid, const Vec3& target,
                   double elevation_deg, CompletionMethod method) {
      Case c{name, solid, test::Render(solid, target, 0.6, elevation_deg, 20, 0.001), {}, method};
      Cloud cloud;
      cloud.points = c.view.points;
      cloud.viewpoint = Vec3::Zero();
      NormalOptions o;
      o.method = NormalMethod::kKnn;
      o.orientation = NormalOrientation::kViewpoint;
      c.normals = EstimateNormals(cloud, o).normals;
      out.push_back(std::move(c));
    };
    add("cylinder", test::Cylinder(0.036, 0.10), Vec3(0, 0, 0.05), 35, CompletionMethod::kAuto);
    add("box", test::Box(Vec3(0.06, 0.15, 0.10), 0.5), Vec3(0, 0, 0.05), 40,
        CompletionMethod::kAuto);
    add("sphere", test::Sphere(0.04, Vec3(0, 0, 0.04)), Vec3(0, 0, 0.04), 35,
        CompletionMethod::kAuto);
    add("box_symmetry", test::Box(Vec3(0.06, 0.15, 0.10), 0.5), Vec3(0, 0, 0.05), 40,
        CompletionMethod::kSymmetry);
    return out;
  }();
  return cases;
}

void BM_CompleteCluster(benchmark::State& state) {
  const Case& c = Cases()[std::size_t(state.range(0))];
  state.SetLabel(c.name);
  CompletionOptions o;
  o.method = c.method;
  CompletionResult r;
  for (auto _ : state) {
    r = CompleteCluster(c.view.points, c.normals, Vec3::Zero(), c.view.support, o);
    benchmark::DoNotOptimize(r.points.data());
  }
  double max_d = 0, sum_d = 0;
  for (Eigen::Index i = 0; i < r.points.cols(); ++i) {
    const double d = std::abs(c.solid.sdf(c.view.ToWorld(r.points.col(i))));
    max_d = std::max(max_d, d);
    sum_d += d;
  }
  state.counters["points"] = double(c.view.points.cols());
  state.counters["generated"] = double(r.points.cols());
  state.counters["shape_ok"] = r.shape == CompletionShape::kNone ? 0 : 1;
  state.counters["inlier_fraction"] = r.inlier_fraction;
  state.counters["max_dist_mm"] = 1e3 * max_d;
  state.counters["mean_dist_mm"] =
      r.points.cols() > 0 ? 1e3 * sum_d / double(r.points.cols()) : 0.0;
}

}  // namespace

BENCHMARK(BM_CompleteCluster)->ArgName("case")->DenseRange(0, 3)->Unit(benchmark::kMillisecond);
