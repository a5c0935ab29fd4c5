// Benchmarks of graspeval::pipeline on the 640x480 Kinect scene, loaded once
// with a fixed preparation, the one `graspeval rank --cloud` used before
// pipeline::PrepareScene (kNN normals, k = 30, towards the viewpoint;
// occluding-contour normals; RANSAC support plane, 1 cm band, seed 1), so the
// ranking figures stay comparable across releases. Loading, normals, the scene
// and the Evaluator are built outside the timing.
//
//   BM_WholeFrame/F/M              a whole frame from file to ranking: read,
//                                  PrepareScene, Evaluator, Rank(2000) with 2
//                                  threads. F: 0 the shared 640x480 Kinect depth
//                                  PNG, 1 a rendered 1280x720 tabletop frame
//                                  (binary PCD, 1 mm noise). M: 0 the default
//                                  preparation, 1 with kNN normals (k = 30, the
//                                  preparation before PrepareScene) as the peer.
//
//   BM_PipelineRankKinect/N/T      Rank() of N samples with T threads:
//                                  sampling + evaluation + ranking.
//   BM_PipelineRankKinectMarginal/T the marginal cost: each iteration times
//                                  Rank(2000) and Rank(10000) and reports the
//                                  slope (T(10000) - T(2000)) / 8000 as the
//                                  iteration time; candidates/s = 1 / slope.
//   BM_PipelineEvaluateKinect/T    evaluation alone of 2000 fixed poses.
//   BM_PipelineRankKinectHand/H/N/T Rank() of N fingertip candidates with T
//                                  threads for a three-finger hand: H 0 the
//                                  robotiq_3f_wide preset, 1 robotiq_3f_basic
//                                  (sampling + geometry + mechanics, epsilon of
//                                  the holding grasps, ranking).
//
// Counters: candidates/s; per Rank() call (means over iterations) the stage
// times of RankSummary in ms (sampling_ms and evaluate_ms are wall times,
// collision_ms and solve_ms thread times summed over threads), holding and
// scored; peak RSS (MB) of the process so far.
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "graspeval/collision/gripper.hpp"
#include "graspeval/collision/scene.hpp"
#include "graspeval/perception/io.hpp"
#include "graspeval/perception/normals.hpp"
#include "graspeval/perception/preprocess.hpp"
#include "graspeval/pipeline/contour_normals.hpp"
#include "graspeval/perception/depth.hpp"
#include "graspeval/pipeline/evaluator.hpp"
#include "graspeval/pipeline/prepare.hpp"
#include "graspeval/pipeline/scenes.hpp"

namespace {

using namespace graspeval;

struct KinectScene {
  Cloud cloud;
  Eigen::Vector3d viewpoint = Eigen::Vector3d::Zero();
  std::optional<collision::SupportPlane> plane;
  std::unique_ptr<collision::Scene> scene;
};

const KinectScene& Kinect() {
  static const KinectScene* s = [] {
    auto* k = new KinectScene;
    k->cloud = perception::ReadCloud(std::string(GRASPEVAL_REALDATA_DIR) +
                                     "/clouds/scenes/pcl_milk_cartoon_all_small_clorox.pcd");
    if (k->cloud.viewpoint) k->viewpoint = *k->cloud.viewpoint;
    perception::NormalOptions no;
    no.method = perception::NormalMethod::kKnn;
    no.k = 30;
    if (k->cloud.organized()) no.viewpoint = k->viewpoint;
    k->cloud = perception::WithNormals(k->cloud, no);
    if (k->cloud.organized()) pipeline::CorrectContourNormals(&k->cloud, k->viewpoint);
    perception::PlaneOptions po;
    po.distance_threshold_m = 0.01;
    po.seed = 1;
    const perception::PlaneResult p = perception::DetectDominantPlane(k->cloud, po, k->viewpoint);
    if (p.found) k->plane = collision::SupportPlane{p.normal.normalized(), -p.offset_m / p.normal.norm()};
    collision::SceneOptions so;
    so.build_octree = false;
    so.support_plane = k->plane;
    k->scene = std::make_unique<collision::Scene>(collision::Scene::FromCloud(k->cloud, so));
    return k;
  }();
  return *s;
}

double PeakRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}

pipeline::Evaluator MakeEvaluator(const KinectScene& k, int threads) {
  pipeline::EvaluatorOptions eo;
  eo.num_threads = threads;
  return pipeline::Evaluator(*k.scene, collision::GripperPreset("franka_panda"), k.cloud.points, k.cloud.normals, eo,
                             k.viewpoint);
}

// As the command-line tool sets them.
pipeline::RankOptions Options(int n, const KinectScene& k) {
  pipeline::RankOptions ro;
  ro.sampling.num_samples = n;
  ro.top_k = 10;
  if (k.plane) {
    ro.sampling.plane_offset_m = k.plane->offset_m;
    ro.sampling.exclude_below_m = 0.005;
  }
  return ro;
}

struct StageSums {
  double sampling_s = 0, evaluate_s = 0, collision_s = 0, solve_s = 0;
  long candidates = 0, holding = 0, scored = 0;
  void Add(const pipeline::RankSummary& s) {
    sampling_s += s.sampling_s;
    evaluate_s += s.evaluate_wall_s;
    collision_s += s.collision_s;
    solve_s += s.solve_s;
    candidates += s.candidates;
    holding += s.holding;
    scored += s.scored;
  }
  void Report(benchmark::State& state, double calls) const {
    state.counters["sampling_ms"] = 1e3 * sampling_s / calls;
    state.counters["evaluate_ms"] = 1e3 * evaluate_s / calls;
    state.counters["collision_ms"] = 1e3 * collision_s / calls;
    state.counters["solve_ms"] = 1e3 * solve_s / calls;
    state.counters["holding"] = static_cast<double>(holding) / calls;
    state.counters["scored"] = static_cast<double>(scored) / calls;
    state.counters["peak_rss_MB"] = PeakRssMb();
  }
};

// Ranks with `ro` once per iteration; reports candidates/s and the stage sums.
void RankLoop(benchmark::State& state, const pipeline::Evaluator& ev, const pipeline::RankOptions& ro) {
  StageSums sums;
  for (auto _ : state) {
    const pipeline::RankResult r = ev.Rank(ro);
    sums.Add(r.summary);
    benchmark::DoNotOptimize(r.grasps.data());
  }
  state.counters["candidates/s"] = benchmark::Counter(static_cast<double>(sums.candidates), benchmark::Counter::kIsRate);
  sums.Report(state, static_cast<double>(state.iterations()));
}

// End to end after loading: sampling + geometry + mechanics + ranking.
void BM_PipelineRankKinect(benchmark::State& state) {
  const KinectScene& k = Kinect();
  const pipeline::Evaluator ev = MakeEvaluator(k, static_cast<int>(state.range(1)));
  const pipeline::RankOptions ro = Options(static_cast<int>(state.range(0)), k);
  RankLoop(state, ev, ro);
}
BENCHMARK(BM_PipelineRankKinect)
    ->ArgNames({"samples", "threads"})
    ->Args({2000, 1})
    ->Args({2000, 2})
    ->Args({10000, 2})
    ->Args({40000, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Multi-finger hands on the same scene and preparation.
void BM_PipelineRankKinectHand(benchmark::State& state) {
  const KinectScene& k = Kinect();
  pipeline::EvaluatorOptions eo;
  eo.num_threads = static_cast<int>(state.range(2));
  const pipeline::Evaluator ev(*k.scene, collision::HandPreset(state.range(0) == 0 ? "robotiq_3f_wide" : "robotiq_3f_basic"),
                               k.cloud.points, k.cloud.normals, eo, k.viewpoint);
  pipeline::RankOptions ro = Options(static_cast<int>(state.range(1)), k);
  if (k.plane) {
    ro.fingertip_sampling.plane_offset_m = k.plane->offset_m;
    ro.fingertip_sampling.exclude_below_m = 0.005;
  }
  RankLoop(state, ev, ro);
}
BENCHMARK(BM_PipelineRankKinectHand)
    ->ArgNames({"hand", "samples", "threads"})
    ->Args({0, 2000, 1})
    ->Args({0, 2000, 2})
    ->Args({0, 10000, 2})
    ->Args({1, 2000, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The marginal cost per candidate: the slope between 2000 and 10000 samples,
// which cancels the per-call fixed costs.
void BM_PipelineRankKinectMarginal(benchmark::State& state) {
  constexpr int kSmall = 2000, kLarge = 10000;
  const KinectScene& k = Kinect();
  const pipeline::Evaluator ev = MakeEvaluator(k, static_cast<int>(state.range(0)));
  const pipeline::RankOptions small = Options(kSmall, k), large = Options(kLarge, k);
  using Clock = std::chrono::steady_clock;
  long extra = 0;
  double fixed_s = 0.0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    const pipeline::RankResult a = ev.Rank(small);
    const auto t1 = Clock::now();
    const pipeline::RankResult b = ev.Rank(large);
    const auto t2 = Clock::now();
    const double ta = std::chrono::duration<double>(t1 - t0).count(), tb = std::chrono::duration<double>(t2 - t1).count();
    const long dn = static_cast<long>(b.summary.candidates) - a.summary.candidates;
    // Intercept of the line through the two points: the fixed cost per call.
    fixed_s += ta - (tb - ta) * a.summary.candidates / static_cast<double>(dn > 0 ? dn : 1);
    extra += dn;
    state.SetIterationTime(std::max(tb - ta, 1e-9));
    benchmark::DoNotOptimize(a.grasps.data());
    benchmark::DoNotOptimize(b.grasps.data());
  }
  state.counters["candidates/s"] = benchmark::Counter(static_cast<double>(extra), benchmark::Counter::kIsRate);
  state.counters["fixed_ms"] = 1e3 * fixed_s / static_cast<double>(state.iterations());
  state.counters["peak_rss_MB"] = PeakRssMb();
}
BENCHMARK(BM_PipelineRankKinectMarginal)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime();

// The evaluation alone, on poses sampled once.
void BM_PipelineEvaluateKinect(benchmark::State& state) {
  const KinectScene& k = Kinect();
  const pipeline::Evaluator ev = MakeEvaluator(k, static_cast<int>(state.range(0)));
  pipeline::RankOptions ro = Options(2000, k);
  ro.keep_rejected = true;
  std::vector<Eigen::Matrix4d> poses;
  for (const auto& g : ev.Rank(ro).grasps) poses.push_back(g.X_BG);
  StageSums sums;
  for (auto _ : state) {
    const pipeline::RankResult r = ev.Evaluate(poses, 10, false);
    sums.Add(r.summary);
    benchmark::DoNotOptimize(r.grasps.data());
  }
  state.counters["candidates/s"] = benchmark::Counter(static_cast<double>(sums.candidates), benchmark::Counter::kIsRate);
  sums.Report(state, static_cast<double>(state.iterations()));
}
BENCHMARK(BM_PipelineEvaluateKinect)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The rendered 1280x720 frame, written once as a binary PCD.
const std::string& Frame720() {
  static const std::string path = [] {
    pipeline::CylinderOnTableOptions o;
    o.radius_m = 0.0365;
    pipeline::SceneCamera cam;
    cam.eye_W = Eigen::Vector3d(0.0, -0.45, 0.45);
    cam.width_px = 1280;
    cam.height_px = 720;
    cam.focal_px = 910.0;   // a RealSense D435's colour camera at 1280 x 720
    o.scene.views = {cam};
    o.scene.table_half_size_m = 0.4;
    o.scene.depth_noise_m = 0.001;
    o.scene.organized = true;
    Cloud frame = pipeline::MakeCylinderOnTable(o).cloud;
    frame.normals.resize(3, 0);
    const std::string p = std::string(GRASPEVAL_TEST_TMPDIR) + "/frame_1280x720.pcd";
    perception::WritePcd(frame, p);
    return p;
  }();
  return path;
}

// Args: frame (0: the Kinect depth PNG, 1: the rendered 1280 x 720 PCD), knn
// (1: the kNN normals peer), screen (RankOptions::screen_approaches).
void BM_WholeFrame(benchmark::State& state) {
  const bool hd = state.range(0) == 1;
  const std::string dir = std::string(GRASPEVAL_REALDATA_DIR) + "/depth/pcl_kinect_frame/frame_20121214T142255.814212_depth";
  const std::string path = hd ? Frame720() : dir + ".png";
  pipeline::PrepareOptions po;
  // Two threads in every stage, as `rank --threads 2` sets them.
  po.num_threads = 2;
  po.normals.num_threads = 2;
  po.silhouette.num_threads = 2;
  if (state.range(1) == 1) {
    po.normals.method = perception::NormalMethod::kKnn;
    po.normals.k = 30;
  }
  double read_s = 0, normals_s = 0, plane_s = 0, completion_s = 0, scene_s = 0, setup_s = 0, rank_s = 0;
  long candidates = 0, collision_free = 0, holding = 0, objects_holding = 0;
  using Clock = std::chrono::steady_clock;
  auto since = [](Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); };
  for (auto _ : state) {
    auto t = Clock::now();
    Cloud cloud = hd ? perception::ReadCloud(path) : perception::ReadDepthCloud(path, dir + ".intrinsics.json");
    read_s += since(t);
    const pipeline::PreparedScene scene = pipeline::PrepareScene(std::move(cloud), po);
    normals_s += scene.timings.normals_s;
    plane_s += scene.timings.plane_s;
    completion_s += scene.timings.completion_s;
    scene_s += scene.timings.scene_s;
    t = Clock::now();
    pipeline::EvaluatorOptions eo;
    eo.num_threads = 2;
    const pipeline::Evaluator ev(scene, collision::GripperPreset("franka_panda"), eo);
    setup_s += since(t);
    pipeline::RankOptions ro;
    ro.sampling.num_samples = 2000;
    ro.top_k = 10;
    ro.screen_approaches = state.range(2) == 1;
    t = Clock::now();
    const pipeline::RankResult r = ev.Rank(ro);
    rank_s += since(t);
    candidates += r.summary.candidates;
    collision_free += r.summary.collision_free;
    holding += r.summary.holding;
    objects_holding += r.summary.objects_holding;
    benchmark::DoNotOptimize(r.grasps.data());
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["read_ms"] = 1e3 * read_s / n;
  state.counters["normals_ms"] = 1e3 * normals_s / n;
  state.counters["plane_ms"] = 1e3 * plane_s / n;
  state.counters["completion_ms"] = 1e3 * completion_s / n;
  state.counters["scene_ms"] = 1e3 * scene_s / n;
  state.counters["setup_ms"] = 1e3 * setup_s / n;
  state.counters["rank_ms"] = 1e3 * rank_s / n;
  state.counters["holding"] = static_cast<double>(holding) / n;
  state.counters["collision_free_share"] = candidates > 0 ? static_cast<double>(collision_free) / candidates : 0.0;
  state.counters["objects_holding"] = static_cast<double>(objects_holding) / n;
  state.counters["peak_rss_MB"] = PeakRssMb();
}
BENCHMARK(BM_WholeFrame)
    ->ArgNames({"frame", "knn", "screen"})
    ->Args({0, 0, 1})
    ->Args({0, 0, 0})
    ->Args({0, 1, 1})
    ->Args({1, 0, 1})
    ->Args({1, 0, 0})
    ->Args({1, 1, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
