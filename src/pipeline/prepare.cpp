#include "graspeval/pipeline/prepare.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "graspeval/perception/preprocess.hpp"
#include "graspeval/perception/sampling.hpp"

namespace graspeval::pipeline {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

std::string Format(const Eigen::Vector3d& v) {
  char buf[96];
  std::snprintf(buf, sizeof(buf), "(%.4g, %.4g, %.4g)", v.x(), v.y(), v.z());
  return buf;
}

struct Box {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
  long count = 0;
  bool Contains(const Eigen::Vector3d& p) const {
    return count > 0 && (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
  }
};

Box FiniteBox(const Eigen::Matrix3Xd& points) {
  Box b;
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    const Eigen::Vector3d p = points.col(i);
    if (!p.allFinite()) continue;
    b.lo = b.lo.cwiseMin(p);
    b.hi = b.hi.cwiseMax(p);
    ++b.count;
  }
  return b;
}

// The dominant plane, when it is a support: enough inliers, and the points off
// it on its sensor side (objects standing on it, not a segmented object's face).
std::optional<collision::SupportPlane> DetectSupport(const Cloud& cloud,
                                                     const Eigen::Vector3d& viewpoint, long finite,
                                                     const PrepareOptions& o) {
  perception::PlaneOptions po;
  po.distance_threshold_m = o.plane_ransac_distance_m;
  po.seed = o.seed;
  const perception::PlaneResult plane = perception::DetectDominantPlane(cloud, po, viewpoint);
  if (!plane.found ||
      static_cast<double>(plane.inliers.size()) < o.plane_min_inlier_fraction * finite)
    return std::nullopt;
  collision::SupportPlane sp;
  sp.normal = plane.normal.normalized();
  sp.offset_m = -plane.offset_m / plane.normal.norm();
  long above = 0, below = 0;
  for (Eigen::Index i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d p = cloud.points.col(i);
    if (!p.allFinite()) continue;
    const double h = sp.Height(p);
    if (h > 2.0 * o.plane_ransac_distance_m)
      ++above;
    else if (h < -2.0 * o.plane_ransac_distance_m)
      ++below;
  }
  if (above < 30 || above < 4 * below) return std::nullopt;
  return sp;
}

collision::SceneOptions SceneOptionsFor(const std::optional<collision::SupportPlane>& plane,
                                        const PrepareOptions& o) {
  collision::SceneOptions so;
  so.support_plane = plane;
  so.plane_inlier_distance_m = o.plane_band_m;
  so.build_octree = false;  // the point grid serves the default checks
  return so;
}

}  // namespace

perception::NormalOptions PrepareOptions::DefaultNormals() {
  perception::NormalOptions o;
  o.scale_selection = true;
  return o;
}

void PrepareOptions::Validate() const {
  auto bad = [](const char* field, const std::string& what) {
    throw std::invalid_argument(std::string("PrepareOptions.") + field + " " + what);
  };
  if (viewpoint_B && !viewpoint_B->allFinite()) bad("viewpoint_B", "must be finite");
  normals.Validate();
  silhouette.Validate();
  if (!(plane_ransac_distance_m > 0.0) || !std::isfinite(plane_ransac_distance_m))
    bad("plane_ransac_distance_m", "must be finite and > 0");
  if (!(plane_min_inlier_fraction >= 0.0 && plane_min_inlier_fraction <= 1.0))
    bad("plane_min_inlier_fraction", "must be in [0, 1]");
  if (!(plane_band_m >= 0.0) || !std::isfinite(plane_band_m))
    bad("plane_band_m", "must be finite and >= 0");
  if (mesh_sample_points < 10 || mesh_sample_points > 10'000'000)
    bad("mesh_sample_points", "must be in [10, 1e7]");
}

PreparedScene PrepareScene(Cloud cloud, const PrepareOptions& options) {
  options.Validate();
  const auto t0 = Clock::now();
  PreparedScene out;
  out.plane_band_m = options.plane_band_m;
  if (cloud.has_normals() == false && cloud.normals.cols() != 0)
    throw std::invalid_argument("the cloud has " + std::to_string(cloud.normals.cols()) +
                                " normals for " + std::to_string(cloud.size()) + " points");
  const Box box = FiniteBox(cloud.points);
  out.num_points = box.count;
  if (box.count < 10) throw std::invalid_argument("the cloud has fewer than 10 valid points");
  if (options.viewpoint_B && box.Contains(*options.viewpoint_B))
    throw std::invalid_argument("PrepareOptions.viewpoint_B " + Format(*options.viewpoint_B) +
                                " lies inside the points' bounding box " + Format(box.lo) + " - " +
                                Format(box.hi) + ": the sensor must be outside the scene it sees");
  out.viewpoint_B = options.viewpoint_B ? *options.viewpoint_B
                                        : cloud.viewpoint.value_or(Eigen::Vector3d::Zero());
  out.single_view = !box.Contains(out.viewpoint_B);
  cloud.viewpoint = out.viewpoint_B;

  auto t = Clock::now();
  if (!cloud.has_normals()) {
    perception::NormalOptions no = options.normals;
    no.viewpoint = out.viewpoint_B;
    cloud = perception::WithNormals(cloud, no);
    out.normals_estimated = true;
    if (options.correct_silhouettes && out.single_view)
      out.silhouette_corrected =
          perception::CorrectSilhouetteNormals(&cloud, out.viewpoint_B, options.silhouette)
              .corrected;
  }
  out.timings.normals_s = Since(t);

  t = Clock::now();
  if (options.detect_plane)
    out.support_plane = DetectSupport(cloud, out.viewpoint_B, box.count, options);
  out.timings.plane_s = Since(t);

  t = Clock::now();
  out.scene = collision::Scene::FromCloud(cloud, SceneOptionsFor(out.support_plane, options));
  out.timings.scene_s = Since(t);
  out.cloud = std::move(cloud);
  out.timings.total_s = Since(t0);
  return out;
}

PreparedScene PrepareScene(const Mesh& mesh, const PrepareOptions& options) {
  options.Validate();
  const auto t0 = Clock::now();
  PreparedScene out;
  out.plane_band_m = options.plane_band_m;
  out.from_mesh = true;
  perception::MeshSamplingOptions ms;
  ms.num_points = options.mesh_sample_points;
  ms.seed = options.seed;
  auto t = Clock::now();
  out.cloud = perception::SampleMeshSurface(mesh, ms);
  out.timings.normals_s = Since(t);
  out.viewpoint_B = options.viewpoint_B.value_or(Eigen::Vector3d::Zero());
  out.cloud.viewpoint = out.viewpoint_B;
  out.num_points = FiniteBox(out.cloud.points).count;
  out.single_view = false;
  t = Clock::now();
  out.scene = collision::Scene::FromMesh(mesh, SceneOptionsFor(std::nullopt, options));
  out.timings.scene_s = Since(t);
  out.timings.total_s = Since(t0);
  return out;
}

}  // namespace graspeval::pipeline
