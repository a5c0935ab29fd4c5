// graspeval_bench_gpd: GPD's grasp candidate generation (github.com/atenpas/gpd,
// BSD-2; built and installed separately from its own source tree and found with
// -DGRASPEVAL_GPD_DIR; not a dependency of graspeval) beside graspeval's
// pipeline on the same clouds, in the same run.
//
// Every input is read once with graspeval's readers (depth images are
// back-projected by graspeval::perception::ReadDepthCloud), and the same points
// (NaN pixels included, organized layout kept) are handed to both sides; the
// camera is at the origin of the cloud frame for both. Reading is not timed.
//
//   GPD        util::Cloud -> CandidatesGenerator::preprocessPointCloud (NaN
//              removal, workspace filter, 3 mm voxel grid, surface normals,
//              random subsample to num_samples) -> generateGraspCandidates
//              (local frames, hand search, GPD's antipodal labels). Reported:
//              the candidates it returns (the hands with a feasible finger
//              placement and points in the closing region) and how many of
//              them GPD labels full antipodal (and half antipodal, which
//              includes the full ones). GPD's label (candidate/antipodal.cpp)
//              is a test on the cloud's normals in the closing region: points
//              within 3 mm of either extreme along the closing direction
//              whose normal lies within friction_coeff (20 deg) of that
//              finger's outward direction are viable; half = viable points on
//              at least one side, full = at least min_viable (6) on each side
//              inside the overlap of the two sides' extents. No forces. On
//              a single view it needs silhouette normals within 20 deg of the
//              closing direction, which depth sensors seldom return (grazing
//              angles) and a 0.03 m normals radius smooths away.
//   graspeval  GraspevalOnCloud below: normals, support plane and collision
//              scene as the command-line tool's `rank` prepares them, then
//              Evaluator::Rank. Reported: candidates sampled, collision free,
//              holding (status ok).
//
// Times are medians over the repeats, wall clock (and CPU seconds of all
// threads, less sensitive to a loaded machine), both sides with 2 threads.
// GPD's clock starts at preprocessPointCloud (its util::Cloud is built from
// the points before), graspeval's at normal estimation.
// GPD draws its samples with pcl::RandomSample seeded from the clock, so its
// counts can differ between repeats: the table shows the median, the JSON
// also the smallest and largest. graspeval's run is deterministic (seed 1).
//
// GPD prints progress on stdout; it is sent to /dev/null while GPD runs, so
// that stdout carries only the table (or the JSON).
//
// Usage: graspeval_bench_gpd [--repeats N] [--samples N] [--threads N]
//                            [--gpd-normals-radius M] [--json FILE] [INPUT...]
//   defaults: 3 repeats, 2000 samples, 2 threads, GPD normals radius 0.03 m.
//   INPUT: a cloud file (.pcd, .ply, .xyz ...), or a depth image (.png) with
//   its sidecar STEM.intrinsics.json. Default: six recordings of
//   GRASPEVAL_REALDATA_DIR (see MANIFEST.md there).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fcntl.h>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <unistd.h>
#include <vector>

#include <nlohmann/json.hpp>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <gpd/candidate/candidates_generator.h>
#include <gpd/candidate/hand.h>
#include <gpd/candidate/hand_geometry.h>
#include <gpd/candidate/hand_search.h>
#include <gpd/util/cloud.h>

#include "graspeval/cloud.hpp"
#include "graspeval/collision/gripper.hpp"
#include "graspeval/collision/scene.hpp"
#include "graspeval/perception/depth.hpp"
#include "graspeval/perception/io.hpp"
#include "graspeval/pipeline/evaluator.hpp"
#include "graspeval/pipeline/prepare.hpp"

namespace {

using graspeval::Cloud;
using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
// CPU time of the process, all threads, seconds.
double CpuNow() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

struct Settings {
  int repeats = 3;
  int num_samples = 2000;
  int threads = 2;
  std::uint64_t seed = 1;
  double gpd_normals_radius = 0.03;   // GPD's default (GraspDetector, cfg/eigen_params.cfg)
};

// ---------------------------------------------------------------------------
// graspeval

struct GraspevalRun {
  int candidates = 0, collision_free = 0, holding = 0;
  bool plane = false;
  double prep_s = 0.0;   // normals + support plane + collision scene + Evaluator setup
  double rank_s = 0.0;   // Evaluator::Rank (sampling, collision, mechanics, ranking)
  double cpu_s = 0.0;    // CPU time of both, all threads
};

// The graspeval side in one place: what `graspeval rank --cloud/--depth ...
// --gripper franka_panda --threads 2` does, through the library's scene
// preparation (pipeline::PrepareScene: normals when the cloud has none,
// silhouette normals, support plane, collision scene) and Evaluator::Rank with
// default evaluator options (soft finger, mu 0.5, gamma 3 mm, 0.5 kg, gravity
// from the plane).
GraspevalRun GraspevalOnCloud(const Cloud& input, const Settings& s) {
  namespace ge = graspeval;
  GraspevalRun run;
  const double c0 = CpuNow();
  const auto t0 = Clock::now();
  ge::pipeline::PrepareOptions po;
  po.seed = s.seed;
  const ge::pipeline::PreparedScene scene = ge::pipeline::PrepareScene(input, po);
  ge::pipeline::EvaluatorOptions eo;
  eo.num_threads = s.threads;
  const ge::pipeline::Evaluator evaluator(scene, ge::collision::GripperPreset("franka_panda"), eo);
  run.prep_s = Since(t0);

  ge::pipeline::RankOptions ro;
  ro.sampling.num_samples = s.num_samples;
  ro.seed = s.seed;
  ro.top_k = 10;
  const auto t1 = Clock::now();
  const ge::pipeline::RankResult result = evaluator.Rank(ro);
  run.rank_s = Since(t1);
  run.cpu_s = CpuNow() - c0;
  run.candidates = result.summary.candidates;
  run.collision_free = result.summary.collision_free;
  run.holding = result.summary.holding;
  run.plane = scene.support_plane.has_value();
  return run;
}

// ---------------------------------------------------------------------------
// GPD

// GPD's hand geometry from graspeval's franka_panda preset (the same numbers as
// data/grippers/franka_panda.json), in GPD's terms (its cfg/hand_geometry.cfg):
//   finger_width   = finger thickness along the closing direction  (0.0152 m)
//   outer_diameter = max opening + 2 finger thickness              (0.08 + 2 x 0.0152 = 0.1104 m)
//   hand_depth     = fingertip to palm face along the approach: the pad's tip
//                    edge (pad_center_z + pad_height / 2) minus the highest
//                    face of the palm boxes                        (0.0095 + 0.0374 = 0.0469 m)
//   hand_height    = pad width, across the closing plane           (0.0175 m; GPD
//                    keeps the points with |z| < hand_height, a slab twice that)
//   init_bite      = GPD's default, 0.01 m (the least depth of object inside the hand)
gpd::candidate::HandGeometry FrankaHandForGpd() {
  const graspeval::collision::ParallelJawGripper& g = graspeval::collision::GripperPreset("franka_panda");
  double palm_top = -1e9;
  for (const graspeval::collision::OrientedBox& b : g.palm_boxes) {
    const double reach = b.R.row(2).cwiseAbs().dot(b.half_extents);
    palm_top = std::max(palm_top, b.center.z() + reach);
  }
  const double tip = g.pad_center_z_m + 0.5 * g.pad_height_m;
  return gpd::candidate::HandGeometry(g.finger_thickness_m, g.max_opening_m + 2.0 * g.finger_thickness_m,
                                      tip - palm_top, g.pad_width_m, 0.01);
}

// GPD's parameters: those of its cfg/eigen_params.cfg (and the defaults of
// GraspDetector) except num_samples and num_threads, which match graspeval's
// run, and the workspace, opened so that no point of the cloud is cut. As in
// that file, sample_above_plane is off: GPD samples the support plane's points
// too, where graspeval leaves them out.
struct GpdParams {
  gpd::candidate::CandidatesGenerator::Parameters generator;
  gpd::candidate::HandSearch::Parameters search;
};

GpdParams MakeGpdParams(const Settings& s) {
  GpdParams p;
  p.generator.remove_statistical_outliers_ = false;
  p.generator.sample_above_plane_ = false;
  p.generator.voxelize_ = true;
  p.generator.voxel_size_ = 0.003;
  p.generator.normals_radius_ = s.gpd_normals_radius;
  p.generator.refine_normals_k_ = 0;
  p.generator.num_samples_ = s.num_samples;
  p.generator.num_threads_ = s.threads;
  p.generator.workspace_ = {-10.0, 10.0, -10.0, 10.0, -10.0, 10.0};
  p.search.hand_geometry_ = FrankaHandForGpd();
  p.search.nn_radius_frames_ = 0.01;
  p.search.num_samples_ = s.num_samples;
  p.search.num_threads_ = s.threads;
  p.search.num_orientations_ = 8;
  p.search.num_finger_placements_ = 10;
  p.search.hand_axes_ = {2};
  p.search.deepen_hand_ = true;
  p.search.friction_coeff_ = 20.0;
  p.search.min_viable_ = 6;
  return p;
}

// Sends fd 1 to /dev/null for its lifetime (GPD's printf and std::cout).
class QuietStdout {
 public:
  QuietStdout() {
    std::cout.flush();
    std::fflush(stdout);
    saved_ = ::dup(1);
    const int null_fd = ::open("/dev/null", O_WRONLY);
    if (saved_ >= 0 && null_fd >= 0) ::dup2(null_fd, 1);
    if (null_fd >= 0) ::close(null_fd);
  }
  ~QuietStdout() {
    std::cout.flush();
    std::fflush(stdout);
    if (saved_ >= 0) {
      ::dup2(saved_, 1);
      ::close(saved_);
    }
  }
  QuietStdout(const QuietStdout&) = delete;
  QuietStdout& operator=(const QuietStdout&) = delete;

 private:
  int saved_ = -1;
};

pcl::PointCloud<pcl::PointXYZRGBA>::Ptr ToPcl(const Cloud& c) {
  pcl::PointCloud<pcl::PointXYZRGBA>::Ptr out(new pcl::PointCloud<pcl::PointXYZRGBA>);
  out->resize(static_cast<size_t>(c.size()));
  bool dense = true;
  for (Eigen::Index i = 0; i < c.size(); ++i) {
    pcl::PointXYZRGBA& p = (*out)[static_cast<size_t>(i)];
    p.x = static_cast<float>(c.points(0, i));
    p.y = static_cast<float>(c.points(1, i));
    p.z = static_cast<float>(c.points(2, i));
    p.rgba = 0xff808080u;
    dense = dense && std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
  }
  if (c.organized()) {
    out->width = static_cast<std::uint32_t>(c.width);
    out->height = static_cast<std::uint32_t>(c.height);
  } else {
    out->width = static_cast<std::uint32_t>(c.size());
    out->height = 1;
  }
  out->is_dense = dense;
  return out;
}

struct GpdRun {
  int candidates = 0, full_antipodal = 0, half_antipodal = 0, processed_points = 0;
  double prep_s = 0.0;   // preprocessPointCloud (NaNs, workspace, voxels, normals, subsample)
  double gen_s = 0.0;    // generateGraspCandidates (frames, hand search, antipodal labels)
  double cpu_s = 0.0;    // CPU time of both, all threads
};

GpdRun GpdOnCloud(const pcl::PointCloud<pcl::PointXYZRGBA>::Ptr& points, const GpdParams& params) {
  GpdRun run;
  QuietStdout quiet;
  Eigen::Matrix3Xd view_points = Eigen::Matrix3Xd::Zero(3, 1);   // camera at the origin
  const Eigen::MatrixXi camera_source = Eigen::MatrixXi::Ones(1, static_cast<Eigen::Index>(points->size()));
  gpd::util::Cloud cloud(points, camera_source, view_points);
  gpd::candidate::CandidatesGenerator generator(params.generator, params.search);
  const double c0 = CpuNow();
  const auto t0 = Clock::now();
  generator.preprocessPointCloud(cloud);
  run.prep_s = Since(t0);
  run.processed_points = static_cast<int>(cloud.getCloudProcessed()->size());
  if (cloud.getSampleIndices().empty() && cloud.getSamples().cols() == 0) return run;
  const auto t1 = Clock::now();
  const std::vector<std::unique_ptr<gpd::candidate::Hand>> hands = generator.generateGraspCandidates(cloud);
  run.gen_s = Since(t1);
  run.cpu_s = CpuNow() - c0;
  run.candidates = static_cast<int>(hands.size());
  for (const auto& h : hands) {
    run.full_antipodal += h->isFullAntipodal() ? 1 : 0;
    run.half_antipodal += h->isHalfAntipodal() ? 1 : 0;
  }
  return run;
}

// ---------------------------------------------------------------------------

struct Input {
  std::string label, cloud, depth, intrinsics;
};

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

Input MakeInput(const std::string& path) {
  Input in;
  const size_t slash = path.find_last_of('/');
  in.label = slash == std::string::npos ? path : path.substr(slash + 1);
  if (EndsWith(path, ".png") || EndsWith(path, ".tif") || EndsWith(path, ".tiff") || EndsWith(path, ".exr")) {
    in.depth = path;
    in.intrinsics = path.substr(0, path.find_last_of('.')) + ".intrinsics.json";
  } else {
    in.cloud = path;
  }
  return in;
}

Cloud ReadInput(const Input& in) {
  return in.depth.empty() ? graspeval::perception::ReadCloud(in.cloud)
                          : graspeval::perception::ReadDepthCloud(in.depth, in.intrinsics);
}

template <typename T>
T Median(std::vector<T> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

struct Row {
  std::string label;
  long points = 0;                 // finite points of the input
  std::vector<GpdRun> gpd;
  std::vector<GraspevalRun> ge;
};

int Usage(const char* argv0) {
  std::fprintf(stderr,
               "usage: %s [--repeats N] [--samples N] [--threads N] [--gpd-normals-radius M] [--json FILE] "
               "[INPUT...]\n",
               argv0);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  Settings s;
  std::string json_path;
  std::vector<std::string> paths;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next_int = [&](int* v) {
      if (i + 1 >= argc) return false;
      *v = std::atoi(argv[++i]);
      return *v > 0;
    };
    if (a == "--repeats") {
      if (!next_int(&s.repeats)) return Usage(argv[0]);
    } else if (a == "--samples") {
      if (!next_int(&s.num_samples)) return Usage(argv[0]);
    } else if (a == "--threads") {
      if (!next_int(&s.threads)) return Usage(argv[0]);
    } else if (a == "--gpd-normals-radius") {
      if (i + 1 >= argc) return Usage(argv[0]);
      s.gpd_normals_radius = std::atof(argv[++i]);
      if (!(s.gpd_normals_radius > 0.0)) return Usage(argv[0]);
    } else if (a == "--json") {
      if (i + 1 >= argc) return Usage(argv[0]);
      json_path = argv[++i];
    } else if (!a.empty() && a[0] == '-') {
      return Usage(argv[0]);
    } else {
      paths.push_back(a);
    }
  }
  if (paths.empty()) {
    const std::string d = GRASPEVAL_REALDATA_DIR;
    paths = {d + "/clouds/scenes/pcl_milk_cartoon_all_small_clorox.pcd",
             d + "/clouds/scenes/pcl_table_scene_mug_stereo_textured.pcd",
             d + "/clouds/objects/pcl_milk_color.pcd",
             d + "/depth/arc_parallel_jaw/input-0.depth.png",
             d + "/depth/tum_fr1/freiburg1.png",
             d + "/depth/pcl_kinect_frame/frame_20121214T142255.814212_depth.png"};
  }

  const GpdParams gp = MakeGpdParams(s);
  const gpd::candidate::HandGeometry& hg = gp.search.hand_geometry_;
  std::fprintf(stderr,
               "GPD: finger_width %.4f, outer_diameter %.4f, hand_depth %.4f, hand_height %.4f, init_bite %.3f; "
               "num_samples %d, num_threads %d, voxel %.3f, normals_radius %.3f, nn_radius %.3f, orientations %d, "
               "finger_placements %d, hand_axes 2, deepen_hand 1, friction_coeff %.0f, min_viable %d\n",
               hg.finger_width_, hg.outer_diameter_, hg.depth_, hg.height_, hg.init_bite_, s.num_samples, s.threads,
               gp.generator.voxel_size_, gp.generator.normals_radius_, gp.search.nn_radius_frames_,
               gp.search.num_orientations_, gp.search.num_finger_placements_, gp.search.friction_coeff_,
               gp.search.min_viable_);

  std::vector<Row> rows;
  for (const std::string& path : paths) {
    const Input in = MakeInput(path);
    Row row;
    row.label = in.label;
    Cloud cloud;
    try {
      cloud = ReadInput(in);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: %s\n", path.c_str(), e.what());
      return 2;
    }
    for (Eigen::Index i = 0; i < cloud.size(); ++i) row.points += cloud.points.col(i).allFinite();
    const auto pcl_cloud = ToPcl(cloud);
    for (int r = 0; r < s.repeats; ++r) {
      std::fprintf(stderr, "%s: repeat %d/%d\n", in.label.c_str(), r + 1, s.repeats);
      row.gpd.push_back(GpdOnCloud(pcl_cloud, gp));
      row.ge.push_back(GraspevalOnCloud(cloud, s));
    }
    rows.push_back(std::move(row));
  }

  std::printf("%d samples, %d threads, median of %d repeats. time: wall seconds, total (preprocessing + "
              "generation or ranking); cpu: CPU seconds of all threads\n",
              s.num_samples, s.threads, s.repeats);
  std::printf("%-40s %6s | GPD %6s %5s %5s %5s %17s %5s | graspeval %5s %5s %5s %17s %5s\n", "cloud", "points",
              "voxels", "cand", "full", "half", "time", "cpu", "cand", "cfree", "hold", "time", "cpu");
  auto times = [](double a, double b) {
    char buf[64];
    std::snprintf(buf, sizeof(buf), "%.2f (%.2f+%.2f)", a + b, a, b);
    return std::string(buf);
  };
  nlohmann::json doc = nlohmann::json::array();
  for (const Row& row : rows) {
    std::vector<int> cand, full, half, proc;
    std::vector<double> gprep, ggen, gtot, gcpu;
    for (const GpdRun& g : row.gpd) {
      cand.push_back(g.candidates);
      full.push_back(g.full_antipodal);
      half.push_back(g.half_antipodal);
      proc.push_back(g.processed_points);
      gprep.push_back(g.prep_s);
      ggen.push_back(g.gen_s);
      gtot.push_back(g.prep_s + g.gen_s);
      gcpu.push_back(g.cpu_s);
    }
    std::vector<double> eprep, erank, etot, ecpu;
    for (const GraspevalRun& e : row.ge) {
      eprep.push_back(e.prep_s);
      erank.push_back(e.rank_s);
      etot.push_back(e.prep_s + e.rank_s);
      ecpu.push_back(e.cpu_s);
    }
    const GraspevalRun& e = row.ge.front();
    std::printf("%-40s %6ld | GPD %6d %5d %5d %5d %17s %5.2f | graspeval %5d %5d %5d %17s %5.2f\n", row.label.c_str(),
                row.points, Median(proc), Median(cand), Median(full), Median(half),
                times(Median(gprep), Median(ggen)).c_str(), Median(gcpu), e.candidates, e.collision_free, e.holding,
                times(Median(eprep), Median(erank)).c_str(), Median(ecpu));
    auto range = [](const std::vector<int>& v) {
      return nlohmann::json{{"median", Median(v)}, {"min", *std::min_element(v.begin(), v.end())},
                            {"max", *std::max_element(v.begin(), v.end())}};
    };
    doc.push_back({{"cloud", row.label},
                   {"finite_points", row.points},
                   {"gpd",
                    {{"points_after_preprocessing", range(proc)},
                     {"candidates", range(cand)},
                     {"full_antipodal", range(full)},
                     {"half_antipodal", range(half)},
                     {"preprocess_s", Median(gprep)},
                     {"generate_s", Median(ggen)},
                     {"total_s", Median(gtot)},
                     {"cpu_s", Median(gcpu)}}},
                   {"graspeval",
                    {{"candidates", e.candidates},
                     {"collision_free", e.collision_free},
                     {"holding", e.holding},
                     {"support_plane", e.plane},
                     {"prepare_s", Median(eprep)},
                     {"rank_s", Median(erank)},
                     {"total_s", Median(etot)},
                     {"cpu_s", Median(ecpu)}}}});
  }
  std::printf("GPD: voxels = points left after its 3 mm voxel grid, cand = candidates returned, full/half = its "
              "antipodal labels (half includes full).\ngraspeval: cand = sampled, cfree = collision free, "
              "hold = status ok.\n");
  if (!json_path.empty()) {
    nlohmann::json out = {{"num_samples", s.num_samples}, {"threads", s.threads}, {"repeats", s.repeats},
                          {"gpd_normals_radius", s.gpd_normals_radius},
                          {"gpd_hand_geometry",
                           {{"finger_width", hg.finger_width_}, {"outer_diameter", hg.outer_diameter_},
                            {"hand_depth", hg.depth_}, {"hand_height", hg.height_}, {"init_bite", hg.init_bite_}}},
                          {"clouds", doc}};
    std::ofstream f(json_path);
    f << out.dump(1) << "\n";
    if (!f) {
      std::fprintf(stderr, "%s: cannot write\n", json_path.c_str());
      return 2;
    }
  }
  return 0;
}
