// graspeval_bench_truth: do single-view verdicts hold on the true shape?
//
// Each object (the YCB meshes of the shared real data, plus generated boxes
// and a cylinder) stands on a table and is rendered by a Kinect-like depth
// camera (640 x 480, f = 525 px) from views around it, with and without 1 mm
// depth noise along the rays. On each view the scene is prepared with each
// shape-completion method and ranked (Franka hand, 2,000 samples, seed 1);
// every grasp the view calls ok is then evaluated at the same pose on the true
// mesh in the same camera frame, with the table as support plane and the same
// gravity. Printed as markdown tables:
//   precision  share of the view's ok grasps that are ok on the mesh (pooled);
//   held/view  view-ok grasps that are ok on the mesh, mean per view (recall);
//   distance   of each completed point (PreparedScene::observed == 0) to the mesh;
//   top-5      boxes: top-5 grasps with both contacts within 5 mm of the two
//              narrow side faces; cylinders: on the wall, across the axis.
//
//   graspeval_bench_truth [--views N] [--noise off|on|both] [--methods none,primitive,...]
//                         [--objects NAME,...] [--samples N] [--threads T] [--realdata DIR]
//                         [--verbose] [--no-approach-screen] [--inferred-friction-factor F]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "graspeval/collision/gripper.hpp"
#include "graspeval/perception/io.hpp"
#include "truth.hpp"

namespace {

using graspeval::perception::CompletionMethod;
using graspeval::pipeline::GraspStatus;
using graspeval::test::TruthObject;

std::vector<std::string> Split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

CompletionMethod ParseMethod(const std::string& s) {
  for (CompletionMethod m : {CompletionMethod::kNone, CompletionMethod::kPrimitive,
                             CompletionMethod::kSymmetry, CompletionMethod::kAuto})
    if (s == graspeval::perception::ToString(m)) return m;
  throw std::invalid_argument("--methods: unknown method '" + s +
                              "' (none, primitive, symmetry, auto)");
}

struct Args {
  int views = 8;
  std::vector<double> noise_m = {0.0, 0.001};
  std::vector<CompletionMethod> methods = {CompletionMethod::kNone, CompletionMethod::kPrimitive,
                                           CompletionMethod::kSymmetry, CompletionMethod::kAuto};
  std::vector<std::string> objects;  // empty: all
  int samples = 2000;
  int threads = 2;
  std::string realdata = GRASPEVAL_REALDATA_DIR;
  bool verbose = false;
  bool screen = true;  // RankOptions::screen_approaches
  double inferred_friction_factor = graspeval::pipeline::EvaluatorOptions{}.inferred_friction_factor;
};

Args Parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string key = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(key + " needs a value");
      return argv[++i];
    };
    if (key == "--views") {
      a.views = std::stoi(value());
      if (a.views < 1) throw std::invalid_argument("--views must be >= 1");
    } else if (key == "--noise") {
      const std::string v = value();
      if (v == "off")
        a.noise_m = {0.0};
      else if (v == "on")
        a.noise_m = {0.001};
      else if (v == "both")
        a.noise_m = {0.0, 0.001};
      else
        throw std::invalid_argument("--noise: off, on or both");
    } else if (key == "--methods") {
      a.methods.clear();
      for (const std::string& m : Split(value())) a.methods.push_back(ParseMethod(m));
    } else if (key == "--objects") {
      a.objects = Split(value());
    } else if (key == "--samples") {
      a.samples = std::stoi(value());
    } else if (key == "--threads") {
      a.threads = std::stoi(value());
    } else if (key == "--realdata") {
      a.realdata = value();
    } else if (key == "--verbose") {
      a.verbose = true;
    } else if (key == "--no-approach-screen") {
      a.screen = false;
    } else if (key == "--inferred-friction-factor") {
      a.inferred_friction_factor = std::stod(value());
      if (!(a.inferred_friction_factor > 0.0 && a.inferred_friction_factor <= 1.0))
        throw std::invalid_argument("--inferred-friction-factor must be in (0, 1]");
    } else if (key == "--help" || key == "-h") {
      std::printf(
          "graspeval_bench_truth [--views N (8)] [--noise off|on|both (both)]\n"
          "  [--methods none,primitive,symmetry,auto] [--objects NAME,...] [--samples N (2000)]\n"
          "  [--threads T (2)] [--realdata DIR] [--verbose] [--no-approach-screen]\n"
          "  [--inferred-friction-factor F (0.8)]\n");
      std::exit(0);
    } else {
      throw std::invalid_argument("unknown option " + key);
    }
  }
  return a;
}

std::vector<TruthObject> Objects(const Args& args) {
  std::vector<TruthObject> all =
      graspeval::test::TruthBenchmarkObjects(args.realdata, args.objects, /*skip_unreadable=*/true);
  if (all.empty())
    throw std::invalid_argument("--objects: none of the objects is known or readable");
  return all;
}

// Accumulated outcomes of one (noise, method) or (noise, object, method) cell.
struct Cell {
  int views = 0;
  long candidates = 0, view_ok = 0, both_ok = 0, dense_both_ok = 0;
  long truth_status[graspeval::pipeline::kNumGraspStatuses] = {};
  long dense_status[graspeval::pipeline::kNumGraspStatuses] = {};
  long wrong_inferred = 0, wrong_off_surface = 0, wrong_table_only = 0;
  long view_ok_inferred = 0, inferred_ok_on_mesh = 0;
  long held_with_view_centre = 0, held_with_view_normals = 0;
  std::vector<double> normal_error_wrong_deg, normal_error_right_deg, centre_error_m;
  std::vector<double> distances;
  long box_checked = 0, box_across = 0, cyl_checked = 0, cyl_across = 0;
  std::map<std::string, int> completions;
  double prepare_s = 0, rank_s = 0;

  void Add(const TruthObject& object, const graspeval::test::MethodOutcome& o) {
    ++views;
    candidates += o.candidates;
    view_ok += o.verdicts.view_ok;
    both_ok += o.verdicts.both_ok;
    dense_both_ok += o.dense_verdicts.both_ok;
    for (int s = 0; s < graspeval::pipeline::kNumGraspStatuses; ++s)
      truth_status[s] += o.verdicts.truth_status[size_t(s)];
    for (int s = 0; s < graspeval::pipeline::kNumGraspStatuses; ++s)
      dense_status[s] += o.dense_verdicts.truth_status[size_t(s)];
    wrong_inferred += o.wrong_inferred;
    wrong_off_surface += o.wrong_off_surface;
    wrong_table_only += o.wrong_table_only;
    view_ok_inferred += o.view_ok_inferred;
    inferred_ok_on_mesh += o.inferred_ok_on_mesh;
    distances.insert(distances.end(), o.completed_distance_m.begin(), o.completed_distance_m.end());
    held_with_view_centre += o.wrong_held_with_view_centre;
    held_with_view_normals += o.wrong_held_with_view_normals;
    normal_error_wrong_deg.insert(normal_error_wrong_deg.end(), o.normal_error_wrong_deg.begin(),
                                  o.normal_error_wrong_deg.end());
    normal_error_right_deg.insert(normal_error_right_deg.end(), o.normal_error_right_deg.begin(),
                                  o.normal_error_right_deg.end());
    centre_error_m.insert(centre_error_m.end(), o.centre_error_m.begin(), o.centre_error_m.end());
    if (object.kind == TruthObject::Kind::kBox) {
      box_checked += o.top_checked;
      box_across += o.top_across;
    } else if (object.kind == TruthObject::Kind::kCylinder) {
      cyl_checked += o.top_checked;
      cyl_across += o.top_across;
    }
    ++completions[o.completion];
    prepare_s += o.prepare_s;
    rank_s += o.rank_s;
  }
};

std::string Quantiles(std::vector<double> d) {
  if (d.empty()) return "-";
  std::sort(d.begin(), d.end());
  auto q = [&](double p) {
    return d[std::min(d.size() - 1, size_t(p * double(d.size() - 1) + 0.5))];
  };
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.1f / %.1f", 1e3 * q(0.5), 1e3 * q(0.95));
  return buf;
}

std::string Median(std::vector<double> d, double scale) {
  if (d.empty()) return "-";
  std::nth_element(d.begin(), d.begin() + long(d.size() / 2), d.end());
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", scale * d[d.size() / 2]);
  return buf;
}

std::string Share(long num, long den) {
  if (den == 0) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.2f (%ld/%ld)", double(num) / double(den), num, den);
  return buf;
}

std::string Ratio(long num, long den) {
  if (den == 0) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", double(num) / double(den));
  return buf;
}

std::string PerView(long n, int views) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", views > 0 ? double(n) / views : 0.0);
  return buf;
}

std::string Shapes(const std::map<std::string, int>& c) {
  std::string s;
  for (const auto& [name, n] : c) s += (s.empty() ? "" : ", ") + name + " x" + std::to_string(n);
  return s;
}

const char* NoiseName(double n) { return n > 0 ? "1 mm" : "none"; }

}  // namespace

int main(int argc, char** argv) {
  try {
    const Args args = Parse(argc, argv);
    const std::vector<TruthObject> objects = Objects(args);
    const std::vector<graspeval::test::ViewPose> poses = graspeval::test::ViewPoses(args.views);
    const graspeval::collision::ParallelJawGripper& franka =
        graspeval::collision::GripperPreset("franka_panda");
    graspeval::test::TruthOptions options;
    options.num_samples = args.samples;
    options.num_threads = args.threads;
    options.screen_approaches = args.screen;
    options.inferred_friction_factor = args.inferred_friction_factor;
    const auto start = std::chrono::steady_clock::now();

    // (noise index, method index) and (noise index, object index, method index).
    std::map<std::pair<size_t, size_t>, Cell> by_method;
    std::map<std::tuple<size_t, size_t, size_t>, Cell> by_object;
    for (size_t ni = 0; ni < args.noise_m.size(); ++ni) {
      for (size_t oi = 0; oi < objects.size(); ++oi) {
        for (size_t vi = 0; vi < poses.size(); ++vi) {
          const graspeval::test::TruthView view =
              graspeval::test::RenderTruthView(objects[oi], poses[vi], args.noise_m[ni], 1 + vi);
          const graspeval::test::TruthScene truth(view, franka, options);
          for (size_t mi = 0; mi < args.methods.size(); ++mi) {
            const graspeval::test::MethodOutcome o = graspeval::test::EvaluateMethod(
                objects[oi], view, truth, franka, args.methods[mi], options);
            by_method[{ni, mi}].Add(objects[oi], o);
            by_object[{ni, oi, mi}].Add(objects[oi], o);
            if (args.verbose)
              std::fprintf(
                  stderr,
                  "%s noise %s az %5.1f el %4.1f d %.2f %-9s: %4d view ok, %4d held (dense %4d), "
                  "completion %s [%s], %zu completed points (dist %s mm), top-5 across %d/%d\n",
                  objects[oi].name.c_str(), NoiseName(args.noise_m[ni]), poses[vi].azimuth_deg,
                  poses[vi].elevation_deg, poses[vi].distance_m,
                  graspeval::perception::ToString(args.methods[mi]), o.verdicts.view_ok,
                  o.verdicts.both_ok, o.dense_verdicts.both_ok, o.completion.c_str(),
                  o.completion_detail.c_str(), o.completed_distance_m.size(),
                  Quantiles(o.completed_distance_m).c_str(), o.top_across, o.top_checked);
          }
        }
      }
    }
    const double total_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    std::printf("## Single-view verdicts on the true shape\n\n");
    std::printf(
        "%zu objects x %zu views (elevations 35 and 60 deg, 0.65-0.75 m), Franka hand, %d samples, "
        "seed 1, %d threads; %.0f s in all.\n\n",
        objects.size(), poses.size(), args.samples, args.threads, total_s);
    std::printf(
        "Precision: share of the view's ok grasps that are ok on the truth, with the mesh's "
        "contacts (triangles within the 1 mm band) / with the view's contact rule (1 mm band) on 1 mm surface samples "
        "of "
        "the mesh (collisions from the mesh). Held / view: view-ok grasps ok on that truth, mean "
        "per "
        "view.\n\n");
    std::printf(
        "| noise | completion | precision, mesh / dense | view ok / view | held / view, mesh / "
        "dense | completed points / view | completed to mesh, median / p95 mm | box top-5 across "
        "narrow sides | cylinder top-5 across axis |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|\n");
    for (const auto& [key, c] : by_method)
      std::printf("| %s | %s | %s / %s | %s | %s / %s | %s | %s | %s | %s |\n",
                  NoiseName(args.noise_m[key.first]),
                  graspeval::perception::ToString(args.methods[key.second]),
                  Ratio(c.both_ok, c.view_ok).c_str(), Ratio(c.dense_both_ok, c.view_ok).c_str(),
                  PerView(c.view_ok, c.views).c_str(), PerView(c.both_ok, c.views).c_str(),
                  PerView(c.dense_both_ok, c.views).c_str(),
                  PerView(long(c.distances.size()), c.views).c_str(),
                  Quantiles(c.distances).c_str(), Share(c.box_across, c.box_checked).c_str(),
                  Share(c.cyl_across, c.cyl_checked).c_str());

    std::printf("\n### Per object\n\n");
    std::printf(
        "| noise | object | completion | precision, mesh / dense | view ok / view | held / view, "
        "mesh / dense | completed to mesh, median / p95 mm | top-5 across | shapes chosen "
        "(object's "
        "cluster, per view) |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|\n");
    for (const auto& [key, c] : by_object) {
      const auto [ni, oi, mi] = key;
      std::printf("| %s | %s | %s | %s / %s | %s | %s / %s | %s | %s | %s |\n",
                  NoiseName(args.noise_m[ni]), objects[oi].name.c_str(),
                  graspeval::perception::ToString(args.methods[mi]),
                  Ratio(c.both_ok, c.view_ok).c_str(), Ratio(c.dense_both_ok, c.view_ok).c_str(),
                  PerView(c.view_ok, c.views).c_str(), PerView(c.both_ok, c.views).c_str(),
                  PerView(c.dense_both_ok, c.views).c_str(), Quantiles(c.distances).c_str(),
                  Share(c.box_across + c.cyl_across, c.box_checked + c.cyl_checked).c_str(),
                  Shapes(c.completions).c_str());
    }

    std::printf("\n### Where wrong verdicts come from (view ok, not ok on the dense truth)\n\n");
    std::printf(
        "| noise | completion | wrong | truth: in_collision (table only) | no_contact | "
        "cannot_hold "
        "| other | with an inferred contact | a contact > 5 mm off the mesh | view-ok with "
        "inferred "
        "contacts: held |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
    for (const auto& [key, c] : by_method) {
      const long wrong = c.view_ok - c.dense_both_ok;
      const long coll = c.dense_status[int(GraspStatus::kInCollision)],
                 none = c.dense_status[int(GraspStatus::kNoContact)],
                 hold = c.dense_status[int(GraspStatus::kCannotHold)];
      std::printf("| %s | %s | %ld | %ld (%ld) | %ld | %ld | %ld | %ld | %ld | %s |\n",
                  NoiseName(args.noise_m[key.first]),
                  graspeval::perception::ToString(args.methods[key.second]), wrong, coll,
                  c.wrong_table_only, none, hold, wrong - coll - none - hold, c.wrong_inferred,
                  c.wrong_off_surface, Share(c.inferred_ok_on_mesh, c.view_ok_inferred).c_str());
    }
    std::printf(
        "\nThe dense truth's cannot_hold verdicts on view-ok grasps, redone with one of the view's "
        "quantities: held with the view's centre c (true contacts and normals), held with the "
        "view's contact normals (true contacts and centre). Normal error: the largest angle "
        "between "
        "a view contact's normal and the true contact's, median over wrong and right verdicts. "
        "Centre error: view c to true c, median.\n\n");
    std::printf(
        "| noise | object | completion | wrong | cannot_hold | held with view centre | held with "
        "view normals | normal error wrong / right, deg | centre error, mm | with an inferred "
        "contact |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
    for (const auto& [key, c] : by_object) {
      const auto [ni, oi, mi] = key;
      std::printf("| %s | %s | %s | %ld | %ld | %ld | %ld | %s / %s | %s | %ld |\n",
                  NoiseName(args.noise_m[ni]), objects[oi].name.c_str(),
                  graspeval::perception::ToString(args.methods[mi]), c.view_ok - c.dense_both_ok,
                  c.dense_status[int(GraspStatus::kCannotHold)], c.held_with_view_centre,
                  c.held_with_view_normals, Median(c.normal_error_wrong_deg, 1.0).c_str(),
                  Median(c.normal_error_right_deg, 1.0).c_str(),
                  Median(c.centre_error_m, 1e3).c_str(), c.wrong_inferred);
    }
    std::printf(
        "\nTime: prepare %.1f s, rank %.1f s over all runs.\n",
        [&] {
          double s = 0;
          for (const auto& [k, c] : by_method) s += c.prepare_s;
          return s;
        }(),
        [&] {
          double s = 0;
          for (const auto& [k, c] : by_method) s += c.rank_s;
          return s;
        }());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "graspeval_bench_truth: %s\n", e.what());
    return 2;
  }
}
