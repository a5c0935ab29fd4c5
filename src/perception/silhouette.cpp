#include "graspeval/perception/silhouette.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "perception/range_image.hpp"
#include "perception/threads.hpp"
#include "util/point_grid.hpp"
#include "util/usable_point.hpp"

namespace graspeval::perception {
namespace {

using internal::Threads;

// Pixels of an organized cloud with a neighbour that is invalid or much
// farther from the sensor (the image border is no silhouette).
std::vector<Eigen::Index> OrganizedRim(const Cloud& cloud, const Eigen::Vector3d& viewpoint,
                                       const SilhouetteOptions& o) {
  const int w = cloud.width, h = cloud.height;
  const Eigen::Matrix3Xd& P = cloud.points;
  std::vector<double> range(static_cast<size_t>(P.cols()), std::nan(""));
  for (Eigen::Index i = 0; i < P.cols(); ++i)
    if (::graspeval::internal::UsablePoint(P.col(i)))
      range[static_cast<size_t>(i)] = (P.col(i) - viewpoint).norm();
  static const int kDu[8] = {1, -1, 0, 0, 1, 1, -1, -1}, kDv[8] = {0, 0, 1, -1, 1, -1, 1, -1};
  std::vector<Eigen::Index> rim;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const Eigen::Index i = static_cast<Eigen::Index>(v) * w + u;
      const double r = range[static_cast<size_t>(i)];
      if (!std::isfinite(r) || !cloud.normals.col(i).allFinite()) continue;
      bool edge = false;
      for (int d = 0; d < 8 && !edge; ++d)
        for (int s = 1; s <= o.neighbour_px && !edge; ++s) {
          const int uu = u + s * kDu[d], vv = v + s * kDv[d];
          if (uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
          const double rn = range[static_cast<size_t>(vv) * w + uu];
          edge = !std::isfinite(rn) || rn - r > o.depth_jump_ratio * r;
        }
      if (edge) rim.push_back(i);
    }
  return rim;
}

// The normal's component across the viewing ray, when it is large enough to
// turn to (zero vector otherwise).
Eigen::Vector3d Tangential(const Eigen::Vector3d& n, const Eigen::Vector3d& ray,
                           double min_tangential) {
  const Eigen::Vector3d t = n - n.dot(ray) * ray;
  return t.norm() >= min_tangential * n.norm() ? t : Eigen::Vector3d::Zero();
}

// Unorganized clouds: rim points by the angular-gap test, each with the unit
// direction (across its ray) of its widest gap.
void UnorganizedRim(const Cloud& cloud, const Eigen::Vector3d& viewpoint,
                    const SilhouetteOptions& o, std::vector<Eigen::Index>* rim,
                    std::vector<Eigen::Vector3d>* gap_dir) {
  const Eigen::Matrix3Xd& P = cloud.points;
  const Eigen::Index n = P.cols();
  const int kq = o.k + 1;  // the point itself comes back first
  // The grid indexes usable points only (::graspeval::internal::UsablePoint), so every
  // neighbour it returns is one.
  const ::graspeval::internal::PointGrid grid(P, ::graspeval::internal::PointGrid::SuggestKnnCell(P, kq));
  std::vector<char> is_rim(static_cast<size_t>(n), 0);
  std::vector<Eigen::Vector3d> dirs(static_cast<size_t>(n), Eigen::Vector3d::Zero());
  const int threads = Threads(o.num_threads);
#pragma omp parallel num_threads(threads)
  {
    std::vector<int> ids;
    std::vector<float> d2;
    std::vector<double> angles;
#pragma omp for schedule(dynamic, 256)
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Vector3d p = P.col(i), nrm = cloud.normals.col(i);
      if (!::graspeval::internal::UsablePoint(p) || !nrm.allFinite()) continue;
      const Eigen::Vector3d to_p = p - viewpoint;
      if (!(to_p.norm() > 0)) continue;
      const Eigen::Vector3d ray = to_p.normalized();
      if (Tangential(nrm, ray, o.min_tangential).isZero()) continue;
      // Basis (a, b) of the plane across the ray.
      const Eigen::Index e = std::abs(ray.x()) < std::abs(ray.y())
                                 ? (std::abs(ray.x()) < std::abs(ray.z()) ? 0 : 2)
                                 : (std::abs(ray.y()) < std::abs(ray.z()) ? 1 : 2);
      const Eigen::Vector3d a = ray.cross(Eigen::Vector3d::Unit(e)).normalized(), b = ray.cross(a);
      grid.Knn(p.cast<float>(), kq, &ids, &d2);
      angles.clear();
      for (const int j : ids) {
        if (j == static_cast<int>(i)) continue;
        const Eigen::Vector3d d = P.col(j) - p;
        const double x = d.dot(a), y = d.dot(b);
        if (x * x + y * y <= 1e-18) continue;
        angles.push_back(std::atan2(y, x));
      }
      if (angles.size() < 3) continue;
      std::sort(angles.begin(), angles.end());
      double best_gap = angles.front() + 2.0 * M_PI - angles.back(),
             best_mid = angles.back() + 0.5 * best_gap;
      for (size_t s = 1; s < angles.size(); ++s) {
        const double gap = angles[s] - angles[s - 1];
        if (gap > best_gap) {
          best_gap = gap;
          best_mid = angles[s - 1] + 0.5 * gap;
        }
      }
      if (best_gap < o.min_gap_rad) continue;
      const Eigen::Vector3d g = std::cos(best_mid) * a + std::sin(best_mid) * b;
      // An occluding contour, not a cut (a segmented object's foot): towards
      // the gap the surface turns away from the sensor, steeper than
      // min_turn_rad. Least-squares slope of the range offset along the ray
      // over the offset along g, through p.
      double sxy = 0.0, sxx = 0.0;
      for (const int j : ids) {
        const Eigen::Vector3d d = P.col(j) - p;
        const double along = d.dot(g), range = d.dot(ray);
        sxy += along * range;
        sxx += along * along;
      }
      if (!(sxx > 0.0) || sxy < std::tan(o.min_turn_rad) * sxx) continue;
      is_rim[static_cast<size_t>(i)] = 1;
      dirs[static_cast<size_t>(i)] = g;
    }
  }
  for (Eigen::Index i = 0; i < n; ++i)
    if (is_rim[static_cast<size_t>(i)]) {
      rim->push_back(i);
      gap_dir->push_back(dirs[static_cast<size_t>(i)]);
    }
}

}  // namespace

void SilhouetteOptions::Validate() const {
  auto bad = [](const char* field, const char* what) {
    throw std::invalid_argument(std::string("SilhouetteOptions.") + field + " " + what);
  };
  if (!(depth_jump_ratio > 0.0) || !std::isfinite(depth_jump_ratio))
    bad("depth_jump_ratio", "must be finite and > 0");
  if (neighbour_px < 1 || neighbour_px > 8) bad("neighbour_px", "must be in [1, 8]");
  if (k < 4 || k > 64) bad("k", "must be in [4, 64]");
  if (!(min_gap_rad > 0.0 && min_gap_rad < 2.0 * M_PI)) bad("min_gap_rad", "must be in (0, 2 pi)");
  if (!(max_gap_misalignment_rad > 0.0 && max_gap_misalignment_rad < M_PI))
    bad("max_gap_misalignment_rad", "must be in (0, pi)");
  if (!(min_tangential > 0.0 && min_tangential < 1.0)) bad("min_tangential", "must be in (0, 1)");
  if (!(max_lean_rad >= 0.0 && max_lean_rad < 0.5 * M_PI))
    bad("max_lean_rad", "must be in [0, pi/2)");
  if (!(min_turn_rad >= 0.0 && min_turn_rad < 0.5 * M_PI))
    bad("min_turn_rad", "must be in [0, pi/2)");
  if (num_threads < 0) bad("num_threads", "must be >= 0");
}

SilhouetteResult CorrectSilhouetteNormals(Cloud* cloud, const Eigen::Vector3d& viewpoint_B,
                                          const SilhouetteOptions& options) {
  options.Validate();
  if (!cloud) throw std::invalid_argument("CorrectSilhouetteNormals: null cloud");
  if (!viewpoint_B.allFinite())
    throw std::invalid_argument("CorrectSilhouetteNormals: viewpoint_B must be finite");
  SilhouetteResult result;
  if (!cloud->has_normals()) return result;
  std::vector<Eigen::Index> rim;
  std::vector<Eigen::Vector3d> gap_dir;  // unorganized only
  if (cloud->organized())
    rim = OrganizedRim(*cloud, viewpoint_B, options);
  else
    UnorganizedRim(*cloud, viewpoint_B, options, &rim, &gap_dir);
  result.rim_points = static_cast<long>(rim.size());
  const double min_cos = std::cos(options.max_gap_misalignment_rad);
  const double sin_lean = std::sin(options.max_lean_rad), cos_lean = std::cos(options.max_lean_rad);
  for (size_t r = 0; r < rim.size(); ++r) {
    const Eigen::Index i = rim[r];
    const Eigen::Vector3d ray = (cloud->points.col(i) - viewpoint_B).normalized();
    const Eigen::Vector3d n = cloud->normals.col(i).normalized();
    const Eigen::Vector3d t = Tangential(n, ray, options.min_tangential);
    if (t.isZero()) continue;
    const Eigen::Vector3d across = t.normalized();
    if (!gap_dir.empty() && across.dot(gap_dir[r]) < min_cos) continue;
    // Lean towards the sensor: the component along -ray (normals face the sensor).
    if (-n.dot(ray) <= sin_lean) continue;
    cloud->normals.col(i) = (cos_lean * across - sin_lean * ray).normalized();
    ++result.corrected;
  }
  return result;
}

double OccludedFraction(PointsView points, const Eigen::Vector3d& viewpoint_B, double tolerance_m,
                        double tolerance_rel) {
  if (!viewpoint_B.allFinite()) throw std::invalid_argument("OccludedFraction: viewpoint_B is not finite");
  if (!(tolerance_m >= 0.0) || !(tolerance_rel >= 0.0) || !std::isfinite(tolerance_m) ||
      !std::isfinite(tolerance_rel))
    throw std::invalid_argument("OccludedFraction: tolerances must be finite and >= 0");
  std::vector<Eigen::Index> use;
  use.reserve(static_cast<size_t>(points.cols()));
  for (Eigen::Index i = 0; i < points.cols(); ++i)
    if (::graspeval::internal::UsablePoint(points.col(i)) && (points.col(i) - viewpoint_B).norm() > 0.0)
      use.push_back(i);
  if (use.size() < 2) return 0.0;
  Eigen::Matrix3Xd p(3, static_cast<Eigen::Index>(use.size()));
  for (size_t j = 0; j < use.size(); ++j) p.col(static_cast<Eigen::Index>(j)) = points.col(use[j]);
  const Eigen::Vector3d centroid = p.rowwise().mean();
  if (!((centroid - viewpoint_B).norm() > 0.0)) return 0.0;
  const internal::RangeImage image(p, centroid, viewpoint_B, 0.0);
  long behind = 0;
  for (Eigen::Index j = 0; j < p.cols(); ++j) {
    const double range = (p.col(j) - viewpoint_B).norm();
    double by = 0.0;
    if (image.Classify(p.col(j), std::max(tolerance_m, tolerance_rel * range), &by) ==
        internal::RangeImage::kBehind)
      ++behind;
  }
  return static_cast<double>(behind) / static_cast<double>(p.cols());
}

}  // namespace graspeval::perception
