#include "graspeval/pipeline/prepare.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "graspeval/perception/preprocess.hpp"
#include "graspeval/perception/sampling.hpp"
#include "pipeline/clusters.hpp"
#include "util/plane_basis.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>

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
  const collision::SupportPlane sp = perception::SupportFromPlaneResult(plane);
  // Points below the plane count against it only under its inliers' footprint
  // (cells of at least kFootprintCellM on the plane, grown by one): a
  // segmented object's face has the rest of the object behind it, while a
  // table seen with the room beyond its edge has the room below its
  // extension, outside the footprint. A dense bitmap over the inliers' bounds.
  constexpr double kFootprintCellM = 0.02;
  constexpr double kMaxFootprintCells = 1 << 22;
  const auto basis = ::graspeval::internal::PlaneBasis(sp.normal);
  const Eigen::Vector3d &e1 = basis.first, &e2 = basis.second;
  double u0 = std::numeric_limits<double>::infinity(), v0 = u0, u1 = -u0, v1 = -u0;
  for (const Eigen::Index i : plane.inliers) {
    const Eigen::Vector3d p = cloud.points.col(i);
    u0 = std::min(u0, p.dot(e1)), u1 = std::max(u1, p.dot(e1));
    v0 = std::min(v0, p.dot(e2)), v1 = std::max(v1, p.dot(e2));
  }
  double cell = kFootprintCellM;
  while (((u1 - u0) / cell + 3.0) * ((v1 - v0) / cell + 3.0) > kMaxFootprintCells) cell *= 2.0;
  // One cell of margin on each side for the growing.
  const long nu = static_cast<long>((u1 - u0) / cell) + 3, nv = static_cast<long>((v1 - v0) / cell) + 3;
  const auto cell_of = [&](const Eigen::Vector3d& p, long* iu, long* iv) {
    const double fu = std::floor((p.dot(e1) - u0) / cell) + 1.0, fv = std::floor((p.dot(e2) - v0) / cell) + 1.0;
    if (!(fu >= 0.0 && fu < static_cast<double>(nu) && fv >= 0.0 && fv < static_cast<double>(nv))) return false;
    *iu = static_cast<long>(fu), *iv = static_cast<long>(fv);
    return true;
  };
  std::vector<std::uint8_t> footprint(static_cast<size_t>(nu * nv), 0);
  for (const Eigen::Index i : plane.inliers) {
    long iu = 0, iv = 0;
    if (!cell_of(cloud.points.col(i), &iu, &iv)) continue;
    for (long du = -1; du <= 1; ++du)
      for (long dv = -1; dv <= 1; ++dv) {
        const long a = iu + du, b = iv + dv;
        if (a >= 0 && a < nu && b >= 0 && b < nv) footprint[static_cast<size_t>(a * nv + b)] = 1;
      }
  }
  const auto under_footprint = [&](const Eigen::Vector3d& p) {
    long iu = 0, iv = 0;
    return cell_of(p, &iu, &iv) && footprint[static_cast<size_t>(iu * nv + iv)] != 0;
  };
  long above = 0, below = 0;
  for (Eigen::Index i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d p = cloud.points.col(i);
    if (!p.allFinite()) continue;
    const double h = sp.Height(p);
    if (h > 2.0 * o.plane_ransac_distance_m)
      ++above;
    else if (h < -2.0 * o.plane_ransac_distance_m && under_footprint(p))
      ++below;
  }
  if (above < 30 || above < 4 * below) return std::nullopt;
  if (cloud.has_normals()) {
    const double cos_agree = std::cos(25.0 * M_PI / 180.0);
    long with_normal = 0, agree = 0;
    for (const Eigen::Index i : plane.inliers) {
      const Eigen::Vector3d n = cloud.normals.col(i);
      if (!n.allFinite() || !(n.norm() > 0.0)) continue;
      ++with_normal;
      if (std::abs(n.dot(sp.normal)) >= cos_agree * n.norm()) ++agree;
    }
    if (with_normal > 0 &&
        static_cast<double>(agree) < o.plane_min_normal_agreement * static_cast<double>(with_normal))
      return std::nullopt;
  }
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

// Completes every object cluster of a single view (see PrepareOptions) and
// appends the generated surface to the cloud.
void CompleteObjects(PreparedScene* out, const PrepareOptions& o) {
  const Cloud& cloud = out->cloud;
  const internal::ObjectClusters clusters =
      internal::ClusterObjects(cloud.points, out->support_plane, o.plane_band_m, o.cluster_tolerance_m);
  const int num_clusters = clusters.num_clusters();
  std::vector<std::vector<int>> members(static_cast<size_t>(num_clusters));
  for (size_t j = 0; j < clusters.input_index.size(); ++j) {
    const int l = clusters.cluster_of_point[j];
    if (l >= 0) members[static_cast<size_t>(l)].push_back(clusters.input_index[j]);
  }
  std::vector<int> todo;
  for (int l = 0; l < num_clusters; ++l) {
    const std::vector<int>& m = members[static_cast<size_t>(l)];
    if (static_cast<int>(m.size()) < o.completion.min_points) continue;
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (int i : m) {
      lo = lo.cwiseMin(cloud.points.col(i));
      hi = hi.cwiseMax(cloud.points.col(i));
    }
    if ((hi - lo).norm() > o.max_completed_extent_m) continue;
    todo.push_back(l);
  }
  perception::CompletionOptions co = o.completion;
  co.seed = o.seed;
  const std::optional<perception::SupportPlane> support =
      out->support_plane ? std::optional<perception::SupportPlane>(*out->support_plane) : std::nullopt;
  std::vector<CompletedObject> done(todo.size());
  std::atomic<size_t> next{0};
  std::mutex error_mutex;
  std::exception_ptr error;
  auto work = [&]() {
    try {
      for (size_t k = next++; k < todo.size(); k = next++) {
        const std::vector<int>& m = members[static_cast<size_t>(todo[k])];
        Eigen::Matrix3Xd p(3, static_cast<Eigen::Index>(m.size())), n(3, static_cast<Eigen::Index>(m.size()));
        for (size_t j = 0; j < m.size(); ++j) {
          p.col(static_cast<Eigen::Index>(j)) = cloud.points.col(m[j]);
          n.col(static_cast<Eigen::Index>(j)) = cloud.normals.col(m[j]);
        }
        CompletedObject& c = done[k];
        c.cluster = todo[k];
        c.num_points = static_cast<long>(m.size());
        c.centroid_m = clusters.centroids[static_cast<size_t>(todo[k])];
        c.result = perception::CompleteCluster(p, n, out->viewpoint_B, support, co);
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
    }
  };
  const int threads = std::max(1, std::min<int>(o.num_threads, static_cast<int>(todo.size())));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);

  if (o.snap_normals_to_primitives && out->normals_estimated) {
    for (const CompletedObject& c : done) {
      if (c.result.shape == perception::CompletionShape::kNone ||
          c.result.shape == perception::CompletionShape::kMirror ||
          c.result.shape == perception::CompletionShape::kHull)
        continue;
      for (const int i : members[static_cast<size_t>(c.cluster)]) {
        Eigen::Vector3d n;
        const Eigen::Vector3d p = out->cloud.points.col(i);
        if (perception::PrimitiveSurface(c.result, p, &n) > o.completion.inlier_distance_m) continue;
        out->cloud.normals.col(i) = n;
        ++out->normals_snapped;
      }
    }
  }
  long added = 0;
  for (const CompletedObject& c : done) added += static_cast<long>(c.result.points.cols());
  const Eigen::Index n0 = cloud.size();
  out->observed.assign(static_cast<size_t>(n0), 1);
  if (added > 0) {
    Cloud& grown = out->cloud;
    grown.points.conservativeResize(3, n0 + added);
    grown.normals.conservativeResize(3, n0 + added);
    if (grown.curvature.size() == n0) {
      grown.curvature.conservativeResize(n0 + added);
      grown.curvature.tail(added).setZero();
    }
    if (grown.colors.cols() == n0) {  // generated points get one fixed colour (kInferredColor)
      grown.colors.conservativeResize(3, n0 + added);
      grown.colors.rightCols(added).colwise() = kInferredColor;
    }
    Eigen::Index at = n0;
    for (CompletedObject& c : done) {
      const Eigen::Index m = c.result.points.cols();
      c.first_inferred = static_cast<long>(at);
      c.num_inferred = static_cast<long>(m);
      grown.points.middleCols(at, m) = c.result.points;
      grown.normals.middleCols(at, m) = c.result.normals;
      c.result.points.resize(3, 0);
      c.result.normals.resize(3, 0);
      at += m;
    }
    grown.width = grown.height = 0;  // no longer an image
    out->observed.resize(static_cast<size_t>(n0 + added), 0);
  }
  out->num_inferred = added;
  out->completions = std::move(done);
}

// Points with a finite point and a non-zero finite normal, and those of them
// whose normal faces the viewpoint (n . (v - p) >= 0).
struct FacingCount {
  long usable = 0, facing = 0;
};

FacingCount CountFacing(const Cloud& cloud, const Eigen::Vector3d& viewpoint) {
  FacingCount out;
  for (Eigen::Index i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d n = cloud.normals.col(i);
    if (!cloud.points.col(i).allFinite() || !n.allFinite() || !(n.norm() > 0.0)) continue;
    ++out.usable;
    if (n.dot(viewpoint - cloud.points.col(i)) >= 0.0) ++out.facing;
  }
  return out;
}

// A fused-looking cloud whose outward normals share a direction is one side of
// an object (PrepareOptions::infer_viewpoint_min_normal_resultant): the sensor
// is put beyond the points along the normals' mean, and the cloud becomes a
// single view when its points do not hide one another from there. The
// normals keep their outward orientation: the inferred viewpoint is only near
// the true one, and turning them towards it would flip silhouette normals.
void InferViewpoint(Cloud* cloud, const Box& box, const PrepareOptions& options, PreparedScene* out) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), centroid = Eigen::Vector3d::Zero();
  long usable = 0;
  for (Eigen::Index i = 0; i < cloud->size(); ++i) {
    const Eigen::Vector3d p = cloud->points.col(i), n = cloud->normals.col(i);
    const double len = n.norm();
    if (!p.allFinite() || !n.allFinite() || !(len > 0.0)) continue;
    sum += n / len;
    centroid += p;
    ++usable;
  }
  if (usable < 10) return;
  const Eigen::Vector3d mean = sum / static_cast<double>(usable);
  if (!(mean.norm() >= options.infer_viewpoint_min_normal_resultant)) return;
  centroid /= static_cast<double>(usable);
  const Eigen::Vector3d viewpoint =
      centroid + (0.5 * (box.hi - box.lo).norm() + options.inferred_viewpoint_distance_m) * mean.normalized();
  const double occluded = perception::OccludedFraction(cloud->points, viewpoint);
  if (!(occluded <= options.max_occluded_fraction)) return;
  out->viewpoint_B = viewpoint;
  out->occluded_fraction = occluded;
  out->single_view = true;
  out->fused = false;
  out->viewpoint_inferred = true;
  cloud->viewpoint = viewpoint;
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
  if (!(plane_min_normal_agreement >= 0.0 && plane_min_normal_agreement <= 1.0))
    bad("plane_min_normal_agreement", "must be in [0, 1]");
  if (!(plane_band_m >= 0.0) || !std::isfinite(plane_band_m))
    bad("plane_band_m", "must be finite and >= 0");
  completion.Validate();
  if (!(cluster_tolerance_m > 0.0) || !std::isfinite(cluster_tolerance_m))
    bad("cluster_tolerance_m", "must be finite and > 0");
  if (!(max_completed_extent_m > 0.0) || !std::isfinite(max_completed_extent_m))
    bad("max_completed_extent_m", "must be finite and > 0");
  if (!(max_occluded_fraction >= 0.0 && max_occluded_fraction <= 1.0))
    bad("max_occluded_fraction", "must be in [0, 1]");
  if (!(infer_viewpoint_min_normal_resultant > 0.0 && infer_viewpoint_min_normal_resultant <= 1.0))
    bad("infer_viewpoint_min_normal_resultant", "must be in (0, 1]");
  if (!(inferred_viewpoint_distance_m > 0.0) || !std::isfinite(inferred_viewpoint_distance_m))
    bad("inferred_viewpoint_distance_m", "must be finite and > 0");
  if (num_threads < 1 || num_threads > 256) bad("num_threads", "must be in [1, 256]");
  if (mesh_sample_points < 10 || mesh_sample_points > 10'000'000)
    bad("mesh_sample_points", "must be in [10, 1e7]");
}

PreparedScene PrepareScene(Cloud cloud, const PrepareOptions& options) {
  options.Validate();
  const auto t0 = Clock::now();
  PreparedScene out;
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
  if (out.single_view && !cloud.organized()) {
    out.occluded_fraction = perception::OccludedFraction(cloud.points, out.viewpoint_B);
    if (out.occluded_fraction > options.max_occluded_fraction) {
      out.single_view = false;
      out.fused = true;
    }
  }
  if (!cloud.has_normals()) {
    perception::NormalOptions no = options.normals;
    no.viewpoint = out.viewpoint_B;
    if (out.fused && no.orientation == perception::NormalOrientation::kAuto)
      no.orientation = perception::NormalOrientation::kOutward;
    cloud = perception::WithNormals(cloud, no);
    out.normals_estimated = true;
    if (options.correct_silhouettes && out.single_view)
      out.silhouette_corrected =
          perception::CorrectSilhouetteNormals(&cloud, out.viewpoint_B, options.silhouette)
              .corrected;
  } else if (out.single_view) {
    // What the sensor saw faces the sensor. When most file normals face away
    // from it they follow another convention (inward, or towards another
    // viewpoint) and are turned towards it; a few facing away are left alone
    // (a cloud merged from several views keeps its far sides' normals).
    const FacingCount count = CountFacing(cloud, out.viewpoint_B);
    if (2 * (count.usable - count.facing) > count.usable) {
      perception::OrientNormals(cloud.points, &cloud.normals, perception::NormalOrientation::kViewpoint,
                                out.viewpoint_B);
      out.normals_reoriented = true;
    }
  } else if (out.fused) {
    const FacingCount count = CountFacing(cloud, out.viewpoint_B);
    if (count.usable > 0 && count.facing >= 0.95 * static_cast<double>(count.usable)) {
      perception::OrientNormals(cloud.points, &cloud.normals, perception::NormalOrientation::kOutward,
                                out.viewpoint_B);
      out.normals_reoriented = true;
    }
  }
  if (out.fused && !options.viewpoint_B && cloud.has_normals() && !cloud.organized())
    InferViewpoint(&cloud, box, options, &out);
  out.timings.normals_s = Since(t);

  t = Clock::now();
  if (options.detect_plane)
    out.support_plane = DetectSupport(cloud, out.viewpoint_B, box.count, options);
  out.timings.plane_s = Since(t);

  out.cloud = std::move(cloud);
  t = Clock::now();
  if (out.single_view && options.completion.method != perception::CompletionMethod::kNone &&
      out.cloud.has_normals())
    CompleteObjects(&out, options);
  else
    out.observed.assign(static_cast<size_t>(out.cloud.size()), 1);
  out.timings.completion_s = Since(t);

  t = Clock::now();
  out.scene = collision::Scene::FromCloud(out.cloud, SceneOptionsFor(out.support_plane, options));
  out.timings.scene_s = Since(t);
  out.timings.total_s = Since(t0);
  return out;
}

PreparedScene PrepareScene(const Mesh& mesh, const PrepareOptions& options) {
  options.Validate();
  const auto t0 = Clock::now();
  PreparedScene out;
  out.from_mesh = true;
  perception::MeshSamplingOptions ms;
  ms.num_points = options.mesh_sample_points;
  ms.seed = options.seed;
  auto t = Clock::now();
  out.cloud = perception::SampleMeshSurface(mesh, ms);
  out.observed.assign(static_cast<size_t>(out.cloud.size()), 1);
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
