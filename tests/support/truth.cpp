#include "truth.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>

#include "graspeval/mechanics/metrics.hpp"
#include "graspeval/perception/io.hpp"
#include "graspeval/pipeline/prepare.hpp"

namespace graspeval::test {
namespace {

constexpr double kDeg = M_PI / 180.0;

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection 5.1.5).
Eigen::Vector3d ClosestOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                  const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

}  // namespace

TruthObject BoxObject(const std::string& name, const Eigen::Vector3d& size_m, double yaw_rad) {
  TruthObject o;
  o.name = name;
  o.kind = TruthObject::Kind::kBox;
  o.box_size_m = size_m;
  o.yaw_rad = yaw_rad;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(0, 0, 0.5 * size_m.z());
  o.mesh_W = Transformed(BoxMesh(size_m), X);
  o.height_m = size_m.z();
  o.center_height_m = 0.5 * size_m.z();
  return o;
}

TruthObject CylinderObject(const std::string& name, double radius_m, double height_m) {
  TruthObject o;
  o.name = name;
  o.kind = TruthObject::Kind::kCylinder;
  o.mesh_W = CylinderMesh(radius_m, height_m);
  o.radius_m = radius_m;
  o.height_m = height_m;
  o.center_height_m = 0.5 * height_m;
  return o;
}

TruthObject MeshObject(const std::string& name, const Mesh& mesh, TruthObject::Kind kind) {
  if (mesh.num_vertices() == 0 || mesh.num_triangles() == 0)
    throw std::invalid_argument("MeshObject: empty mesh '" + name + "'");
  TruthObject o;
  o.name = name;
  o.kind = kind;
  const Eigen::Vector3d lo = mesh.vertices.rowwise().minCoeff(),
                        hi = mesh.vertices.rowwise().maxCoeff();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(-0.5 * (lo.x() + hi.x()), -0.5 * (lo.y() + hi.y()), -lo.z());
  o.mesh_W = Transformed(mesh, X);
  const Eigen::Vector3d size = hi - lo;
  o.height_m = size.z();
  o.center_height_m = 0.5 * size.z();
  if (kind == TruthObject::Kind::kCylinder) o.radius_m = 0.25 * (size.x() + size.y());
  if (kind == TruthObject::Kind::kBox) o.box_size_m = size;
  return o;
}

std::vector<TruthObject> TruthBenchmarkObjects(const std::string& realdata_dir,
                                               const std::vector<std::string>& wanted, bool skip_unreadable) {
  const auto keep = [&](const std::string& name) {
    return wanted.empty() || std::find(wanted.begin(), wanted.end(), name) != wanted.end();
  };
  std::vector<TruthObject> all;
  const struct {
    const char* name;
    TruthObject::Kind kind;
  } ycb[] = {{"ycb_003_cracker_box", TruthObject::Kind::kMesh},
             {"ycb_005_tomato_soup_can", TruthObject::Kind::kCylinder},
             {"ycb_006_mustard_bottle", TruthObject::Kind::kMesh}};
  for (const auto& y : ycb) {
    if (!keep(y.name)) continue;
    const std::string path = realdata_dir + "/meshes/" + y.name + "/textured_simple_reoriented.obj";
    Mesh mesh;
    try {
      mesh = perception::ReadMesh(path);
    } catch (const std::exception& e) {
      if (!skip_unreadable) throw;
      std::fprintf(stderr, "skipping %s: %s\n", y.name, e.what());
      continue;
    }
    const Eigen::Vector3d size = mesh.vertices.rowwise().maxCoeff() - mesh.vertices.rowwise().minCoeff();
    if (size.maxCoeff() > 1.0 || size.minCoeff() < 0.01) throw std::runtime_error(path + ": extent not in metres");
    all.push_back(MeshObject(y.name, mesh, y.kind));
  }
  if (keep("box_6x15x10")) all.push_back(BoxObject("box_6x15x10", {0.06, 0.15, 0.10}, 0.3));
  if (keep("box_5x8x12")) all.push_back(BoxObject("box_5x8x12", {0.05, 0.08, 0.12}, -0.5));
  if (keep("cylinder_r35_h120")) all.push_back(CylinderObject("cylinder_r35_h120", 0.035, 0.12));
  return all;
}

std::vector<ViewPose> ViewPoses(int num_views, const std::vector<double>& elevations_deg) {
  if (num_views < 1 || elevations_deg.empty())
    throw std::invalid_argument("ViewPoses: at least one view and one elevation");
  const int num_el = static_cast<int>(elevations_deg.size());
  std::vector<ViewPose> poses;
  for (int i = 0; i < num_views; ++i) {
    const int el = i % num_el, k = i / num_el;
    const int per_el = (num_views - el + num_el - 1) / num_el;  // views at this elevation
    ViewPose p;
    p.elevation_deg = elevations_deg[size_t(el)];
    const double step = 360.0 / per_el + (per_el > 1 ? 13.0 : 0.0);
    p.azimuth_deg = std::fmod(-90.0 + step * k + 360.0 * el / (num_el * per_el) + 720.0, 360.0);
    p.distance_m = (k % 2 == 0) ? 0.65 : 0.75;
    poses.push_back(p);
  }
  return poses;
}

TruthView RenderTruthView(const TruthObject& object, const ViewPose& pose, double noise_sigma_m,
                          std::uint64_t seed, const Intrinsics& intrinsics,
                          double table_half_size_m) {
  const double el = pose.elevation_deg * kDeg, az = pose.azimuth_deg * kDeg;
  const Eigen::Vector3d target(0, 0, object.center_height_m);
  const Eigen::Vector3d eye =
      target + pose.distance_m * Eigen::Vector3d(std::cos(el) * std::cos(az),
                                                 std::cos(el) * std::sin(az), std::sin(el));
  TruthView view;
  view.pose = pose;
  view.X_WC = LookAt(eye, target);
  const DepthImage image =
      RenderDepth({object.mesh_W, PlaneMesh(table_half_size_m)}, view.X_WC, intrinsics);
  view.cloud = ToCloud(image, intrinsics, noise_sigma_m, seed);
  view.object_pixels = std::count(image.mesh.begin(), image.mesh.end(), 0);
  const Eigen::Isometry3d X_CW = view.X_WC.inverse();
  view.object_C = Transformed(object.mesh_W, X_CW);
  view.table_C.normal = X_CW.linear() * Eigen::Vector3d::UnitZ();
  view.table_C.offset_m = view.table_C.normal.dot(X_CW.translation());
  view.gravity_C = -pipeline::kStandardGravity * view.table_C.normal;
  return view;
}

MeshDistance::MeshDistance(const Mesh& mesh, double cell_m) : mesh_(mesh), cell_(cell_m) {
  if (mesh.num_triangles() == 0 || !(cell_m > 0))
    throw std::invalid_argument("MeshDistance: empty mesh or cell");
  const Eigen::Vector3d lo = mesh.vertices.rowwise().minCoeff(),
                        hi = mesh.vertices.rowwise().maxCoeff();
  origin_ = lo;
  for (int k = 0; k < 3; ++k) dims_[k] = std::max(1, int(std::ceil((hi[k] - lo[k]) / cell_)) + 1);
  cells_.resize(size_t(dims_.prod()));
  for (Eigen::Index t = 0; t < mesh.num_triangles(); ++t) {
    Eigen::Vector3d tlo = Eigen::Vector3d::Constant(1e300), thi = -tlo;
    for (int k = 0; k < 3; ++k) {
      tlo = tlo.cwiseMin(mesh.vertices.col(mesh.triangles(k, t)));
      thi = thi.cwiseMax(mesh.vertices.col(mesh.triangles(k, t)));
    }
    Eigen::Vector3i a, b;
    for (int k = 0; k < 3; ++k) {
      a[k] = std::clamp(int(std::floor((tlo[k] - origin_[k]) / cell_)), 0, dims_[k] - 1);
      b[k] = std::clamp(int(std::floor((thi[k] - origin_[k]) / cell_)), 0, dims_[k] - 1);
    }
    for (int z = a.z(); z <= b.z(); ++z)
      for (int y = a.y(); y <= b.y(); ++y)
        for (int x = a.x(); x <= b.x(); ++x)
          cells_[size_t((z * dims_.y() + y) * dims_.x() + x)].push_back(int(t));
  }
}

double MeshDistance::operator()(const Eigen::Vector3d& p) const {
  Eigen::Vector3i c;
  for (int k = 0; k < 3; ++k)
    c[k] = std::clamp(int(std::floor((p[k] - origin_[k]) / cell_)), 0, dims_[k] - 1);
  double best = std::numeric_limits<double>::infinity();
  auto visit = [&](int x, int y, int z) {
    // Skip cells whose box is no nearer than the best triangle so far.
    const Eigen::Vector3d lo = origin_ + cell_ * Eigen::Vector3d(x, y, z);
    const Eigen::Vector3d gap =
        (lo - p).cwiseMax(p - lo - Eigen::Vector3d::Constant(cell_)).cwiseMax(0.0);
    if (gap.norm() >= best) return;
    for (int t : cells_[size_t((z * dims_.y() + y) * dims_.x() + x)]) {
      const Eigen::Vector3d q = ClosestOnTriangle(p, mesh_.vertices.col(mesh_.triangles(0, t)),
                                                  mesh_.vertices.col(mesh_.triangles(1, t)),
                                                  mesh_.vertices.col(mesh_.triangles(2, t)));
      best = std::min(best, (q - p).norm());
    }
  };
  const int max_ring = dims_.maxCoeff();
  for (int r = 0; r <= max_ring; ++r) {
    // The shell of cells at Chebyshev distance r from p's (clamped) cell.
    for (int z = std::max(0, c.z() - r); z <= std::min(dims_.z() - 1, c.z() + r); ++z) {
      for (int y = std::max(0, c.y() - r); y <= std::min(dims_.y() - 1, c.y() + r); ++y) {
        const bool face = std::abs(z - c.z()) == r || std::abs(y - c.y()) == r;
        if (face) {
          for (int x = std::max(0, c.x() - r); x <= std::min(dims_.x() - 1, c.x() + r); ++x)
            visit(x, y, z);
        } else {
          if (c.x() - r >= 0) visit(c.x() - r, y, z);
          if (r > 0 && c.x() + r < dims_.x()) visit(c.x() + r, y, z);
        }
      }
    }
    // Cells outside ring r are more than r cells from p's (clamped) cell.
    if (best <= r * cell_) break;
  }
  return best;
}

TruthScene::TruthScene(const TruthView& view, const collision::ParallelJawGripper& gripper,
                       const TruthOptions& options)
    : mesh_C_(std::make_unique<Mesh>(view.object_C)) {
  // The mesh's surface samples are the object points (for the centre c).
  const pipeline::PreparedScene samples = pipeline::PrepareScene(*mesh_C_);
  pipeline::EvaluatorOptions eo;
  eo.gravity_mps2 = view.gravity_C;
  eo.mass_kg = options.mass_kg;
  eo.num_threads = options.num_threads;
  collision::SceneOptions with_plane;
  with_plane.support_plane = view.table_C;
  with_table_ = std::make_unique<pipeline::Evaluator>(
      collision::Scene::FromMesh(*mesh_C_, with_plane), gripper, samples.cloud.points,
      samples.cloud.normals, eo);
  without_table_ =
      std::make_unique<pipeline::Evaluator>(collision::Scene::FromMesh(*mesh_C_), gripper,
                                            samples.cloud.points, samples.cloud.normals, eo);
  distance_ = std::make_unique<MeshDistance>(*mesh_C_);

  // The dense truth: area-uniform samples, seeded, with the face normals.
  const Mesh& m = *mesh_C_;
  std::vector<double> cumulative(size_t(m.num_triangles()));
  double area = 0;
  for (Eigen::Index t = 0; t < m.num_triangles(); ++t) {
    const Eigen::Vector3d a = m.vertices.col(m.triangles(0, t)),
                          b = m.vertices.col(m.triangles(1, t)),
                          c = m.vertices.col(m.triangles(2, t));
    area += 0.5 * (b - a).cross(c - a).norm();
    cumulative[size_t(t)] = area;
  }
  const Eigen::Index n =
      Eigen::Index(std::ceil(area / (options.dense_spacing_m * options.dense_spacing_m)));
  Cloud dense;
  dense.points.resize(3, n);
  dense.normals.resize(3, n);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (Eigen::Index i = 0; i < n; ++i) {
    const size_t t =
        size_t(std::lower_bound(cumulative.begin(), cumulative.end(), unit(rng) * area) -
               cumulative.begin());
    const Eigen::Index tt = Eigen::Index(std::min(t, cumulative.size() - 1));
    const Eigen::Vector3d a = m.vertices.col(m.triangles(0, tt)),
                          b = m.vertices.col(m.triangles(1, tt)),
                          c = m.vertices.col(m.triangles(2, tt));
    double u = unit(rng), v = unit(rng);
    if (u + v > 1) {
      u = 1 - u;
      v = 1 - v;
    }
    dense.points.col(i) = a + u * (b - a) + v * (c - a);
    dense.normals.col(i) = (b - a).cross(c - a).normalized();
  }
  dense.viewpoint = Eigen::Vector3d::Zero();
  collision::SceneOptions cloud_options;
  cloud_options.support_plane = view.table_C;
  cloud_options.build_octree = false;
  dense_ = std::make_unique<pipeline::Evaluator>(collision::Scene::FromCloud(dense, cloud_options),
                                                 gripper, dense.points, dense.normals, eo);
}

namespace {

std::vector<pipeline::GraspResult> InPoseOrder(const pipeline::RankResult& r, size_t n) {
  std::vector<pipeline::GraspResult> out(n);
  for (const pipeline::GraspResult& g : r.grasps) out.at(size_t(g.candidate_index)) = g;
  return out;
}

// Whether the contacts hold the object (mass and gravity of the options and
// the truth's Evaluator) about `centre`: the required force is finite and
// within the gripper's limit, the rule of the Evaluator's cannot_hold.
bool HoldsWith(const std::vector<mechanics::Contact>& contacts, const Eigen::Vector3d& centre,
               const pipeline::Evaluator& evaluator, const TruthOptions& options) {
  mechanics::GraspInput input;
  input.contacts = contacts;
  input.model = evaluator.options().contact_model;
  input.center = centre;
  mechanics::ExternalWrench gravity;
  gravity.name = "gravity";
  gravity.force_n = options.mass_kg * evaluator.gravity_mps2();
  try {
    input.Validate();
    const mechanics::RequiredForceResult r = mechanics::EvaluateRequiredForce(input, gravity);
    return r.status == mechanics::RequiredForceStatus::kSolved &&
           r.max_normal_force_n <= evaluator.max_grip_force_n();
  } catch (const std::invalid_argument&) {
    return false;
  }
}

}  // namespace

std::vector<pipeline::GraspResult> TruthScene::Evaluate(
    const std::vector<Eigen::Matrix4d>& poses) const {
  if (poses.empty()) return {};
  return InPoseOrder(with_table_->Evaluate(poses, 0, true), poses.size());
}

std::vector<pipeline::GraspResult> TruthScene::EvaluateDense(
    const std::vector<Eigen::Matrix4d>& poses) const {
  if (poses.empty()) return {};
  std::vector<pipeline::GraspResult> out =
      InPoseOrder(dense_->Evaluate(poses, 0, true), poses.size());
  const std::vector<pipeline::GraspResult> mesh = Evaluate(poses);
  for (size_t i = 0; i < out.size(); ++i)
    if (mesh[i].status == pipeline::GraspStatus::kInCollision) out[i] = mesh[i];
  return out;
}

std::vector<pipeline::GraspResult> TruthScene::EvaluateWithoutTable(
    const std::vector<Eigen::Matrix4d>& poses) const {
  if (poses.empty()) return {};
  return InPoseOrder(without_table_->Evaluate(poses, 0, true), poses.size());
}

double VerdictCounts::Precision() const {
  return view_ok > 0 ? double(both_ok) / view_ok : std::numeric_limits<double>::quiet_NaN();
}

VerdictCounts CountVerdicts(const std::vector<pipeline::GraspResult>& view,
                            const std::vector<pipeline::GraspResult>& truth) {
  if (view.size() != truth.size())
    throw std::invalid_argument("CountVerdicts: view and truth sizes differ");
  VerdictCounts c;
  for (size_t i = 0; i < view.size(); ++i) {
    if (view[i].status != pipeline::GraspStatus::kOk) continue;
    ++c.view_ok;
    ++c.truth_status[size_t(truth[i].status)];
    if (truth[i].status == pipeline::GraspStatus::kOk) ++c.both_ok;
  }
  return c;
}

bool ClosesAcrossNarrowSide(const TruthObject& object, const TruthView& view,
                            const pipeline::GraspResult& grasp, const TruthOptions& options) {
  if (grasp.contacts.size() != 2) return false;
  const double tol = options.face_tolerance_m;
  Eigen::Vector3d p[2];
  for (int i = 0; i < 2; ++i) p[i] = view.X_WC * grasp.contacts[size_t(i)].position;
  if (object.kind == TruthObject::Kind::kBox) {
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(object.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Vector3d half = 0.5 * object.box_size_m;
    const int k = object.box_size_m.x() <= object.box_size_m.y() ? 0 : 1;  // narrow horizontal axis
    double side[2];
    for (int i = 0; i < 2; ++i) {
      const Eigen::Vector3d q = R.transpose() * (p[i] - Eigen::Vector3d(0, 0, half.z()));
      if (std::abs(std::abs(q[k]) - half[k]) > tol) return false;
      for (int j = 0; j < 3; ++j)
        if (j != k && std::abs(q[j]) > half[j] + tol) return false;
      side[i] = q[k];
    }
    return side[0] * side[1] < 0;
  }
  if (object.kind == TruthObject::Kind::kCylinder) {
    for (int i = 0; i < 2; ++i) {
      if (std::abs(p[i].head<2>().norm() - object.radius_m) > tol) return false;
      if (p[i].z() < -tol || p[i].z() > object.height_m + tol) return false;
    }
    const Eigen::Vector2d a = p[0].head<2>(), d = p[1].head<2>() - a;
    if (d.norm() < 1e-9) return false;
    const double axis_distance = std::abs(a.x() * d.y() - a.y() * d.x()) / d.norm();
    return axis_distance <= options.axis_tolerance_m;
  }
  return false;
}

MethodOutcome EvaluateMethod(const TruthObject& object, const TruthView& view,
                             const TruthScene& truth, const collision::ParallelJawGripper& gripper,
                             perception::CompletionMethod method, const TruthOptions& options) {
  MethodOutcome out;
  out.method = method;
  auto t0 = std::chrono::steady_clock::now();
  pipeline::PrepareOptions po;
  po.completion.method = method;
  const pipeline::PreparedScene prepared = pipeline::PrepareScene(view.cloud, po);
  out.prepare_s = Seconds(t0);

  // The completed surface against the true one.
  for (Eigen::Index i = 0; i < prepared.cloud.size(); ++i) {
    if (prepared.observed[size_t(i)] != 0 || !prepared.cloud.points.col(i).allFinite()) continue;
    out.completed_distance_m.push_back(truth.distance()(prepared.cloud.points.col(i)));
  }
  out.num_clusters = static_cast<int>(prepared.completions.size());
  out.completion = method == perception::CompletionMethod::kNone ? "off" : "no cluster";
  long most = -1;
  for (const auto& c : prepared.completions) {
    if (c.num_points <= most) continue;
    most = c.num_points;
    const perception::CompletionResult& r = c.result;
    out.completion = perception::ToString(r.shape);
    if (r.shape == perception::CompletionShape::kNone) out.completion += " (" + r.reason + ")";
    char buf[160] = "";
    if (r.shape == perception::CompletionShape::kCylinder)
      std::snprintf(buf, sizeof buf, "r %.1f, length %.1f", 1e3 * r.radius_m, 1e3 * r.length_m);
    else if (r.shape == perception::CompletionShape::kBox)
      std::snprintf(buf, sizeof buf, "edges %.1f x %.1f x %.1f", 1e3 * r.extent_m.x(),
                    1e3 * r.extent_m.y(), 1e3 * r.extent_m.z());
    else if (r.shape == perception::CompletionShape::kMirror)
      std::snprintf(
          buf, sizeof buf, "plane %.1f mm from the true centre axis, violations %.3f",
          1e3 * std::abs(r.mirror_normal.dot(view.X_WC.inverse() *
                                             Eigen::Vector3d(0, 0, object.center_height_m)) +
                         r.mirror_offset_m),
          r.violation_fraction);
    out.completion_detail = buf;
  }

  t0 = std::chrono::steady_clock::now();
  pipeline::EvaluatorOptions eo;
  eo.gravity_mps2 = view.gravity_C;
  eo.mass_kg = options.mass_kg;
  eo.num_threads = options.num_threads;
  eo.inferred = options.inferred;
  eo.inferred_friction_factor = options.inferred_friction_factor;
  const pipeline::Evaluator evaluator(prepared, gripper, eo);
  pipeline::RankOptions ro;
  ro.sampling.num_samples = options.num_samples;
  ro.seed = options.rank_seed;
  ro.screen_approaches = options.screen_approaches;
  const pipeline::RankResult ranked = evaluator.Rank(ro);
  out.rank_s = Seconds(t0);
  out.candidates = ranked.summary.candidates;

  std::vector<pipeline::GraspResult> view_ok;
  std::vector<Eigen::Matrix4d> poses;
  for (const pipeline::GraspResult& g : ranked.grasps) {
    if (g.status != pipeline::GraspStatus::kOk) continue;
    view_ok.push_back(g);
    poses.push_back(g.X_BG);
    if (g.rank >= 1 && g.rank <= options.top_k_checked) {
      ++out.top_checked;
      if (ClosesAcrossNarrowSide(object, view, g, options)) ++out.top_across;
    }
  }
  const std::vector<pipeline::GraspResult> exact = truth.Evaluate(poses);
  const std::vector<pipeline::GraspResult> on_mesh_free = truth.EvaluateWithoutTable(poses);
  out.verdicts = CountVerdicts(view_ok, exact);
  // The diagnosis uses the dense truth, whose contacts follow the view's rule.
  const std::vector<pipeline::GraspResult> on_mesh = truth.EvaluateDense(poses);
  out.dense_verdicts = CountVerdicts(view_ok, on_mesh);
  for (size_t i = 0; i < view_ok.size(); ++i) {
    const bool inferred = view_ok[i].inferred_contacts > 0;
    const bool held = on_mesh[i].status == pipeline::GraspStatus::kOk;
    if (inferred) {
      ++out.view_ok_inferred;
      if (held) ++out.inferred_ok_on_mesh;
    }
    if (held) continue;
    if (inferred) ++out.wrong_inferred;
    for (const mechanics::Contact& c : view_ok[i].contacts) {
      if (truth.distance()(c.position) > options.face_tolerance_m) {
        ++out.wrong_off_surface;
        break;
      }
    }
    if (on_mesh[i].status == pipeline::GraspStatus::kInCollision &&
        on_mesh_free[i].status != pipeline::GraspStatus::kInCollision)
      ++out.wrong_table_only;
    if (on_mesh[i].status == pipeline::GraspStatus::kCannotHold &&
        on_mesh[i].contacts.size() == 2 && view_ok[i].contacts.size() == 2) {
      const Eigen::Vector3d view_centre = evaluator.ObjectCenter(view_ok[i].contacts[0].position);
      if (HoldsWith(on_mesh[i].contacts, view_centre, truth.dense_evaluator(), options))
        ++out.wrong_held_with_view_centre;
      std::vector<mechanics::Contact> swapped = on_mesh[i].contacts;
      for (size_t k = 0; k < 2; ++k)
        swapped[k].inward_normal = view_ok[i].contacts[k].inward_normal;
      const Eigen::Vector3d mesh_centre =
          truth.dense_evaluator().ObjectCenter(on_mesh[i].contacts[0].position);
      if (HoldsWith(swapped, mesh_centre, truth.dense_evaluator(), options))
        ++out.wrong_held_with_view_normals;
    }
  }
  for (size_t i = 0; i < view_ok.size(); ++i) {
    if (view_ok[i].contacts.empty()) continue;
    const Eigen::Vector3d view_centre = evaluator.ObjectCenter(view_ok[i].contacts[0].position);
    if (!on_mesh[i].contacts.empty())
      out.centre_error_m.push_back(
          (view_centre - truth.dense_evaluator().ObjectCenter(on_mesh[i].contacts[0].position))
              .norm());
    if (on_mesh[i].contacts.size() != 2 || view_ok[i].contacts.size() != 2) continue;
    double worst = 0;
    for (size_t k = 0; k < 2; ++k) {
      const double c =
          std::clamp(view_ok[i].contacts[k].inward_normal.dot(on_mesh[i].contacts[k].inward_normal),
                     -1.0, 1.0);
      worst = std::max(worst, std::acos(c) / kDeg);
    }
    (on_mesh[i].status == pipeline::GraspStatus::kOk ? out.normal_error_right_deg
                                                     : out.normal_error_wrong_deg)
        .push_back(worst);
  }
  return out;
}

}  // namespace graspeval::test
