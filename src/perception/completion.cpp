// Shape completion of one single-view cluster: primitives fitted with PCL's
// sample consensus models, a mirror plane scored against a virtual range
// image of the observed points, or the hidden side of their convex hull
// (Qhull).
#include "graspeval/perception/completion.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <memory>
#include <numeric>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_cylinder.h>
#include <pcl/sample_consensus/sac_model_plane.h>
#include <pcl/sample_consensus/sac_model_sphere.h>

#include "range_image.hpp"
#include "util/usable_point.hpp"

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace graspeval::perception {

const char* ToString(CompletionShape shape) {
  switch (shape) {
    case CompletionShape::kNone:
      return "none";
    case CompletionShape::kCylinder:
      return "cylinder";
    case CompletionShape::kBox:
      return "box";
    case CompletionShape::kSphere:
      return "sphere";
    case CompletionShape::kMirror:
      return "mirror";
    case CompletionShape::kHull:
      return "hull";
  }
  return "unknown";
}

const char* ToString(CompletionMethod method) {
  switch (method) {
    case CompletionMethod::kNone:
      return "none";
    case CompletionMethod::kPrimitive:
      return "primitive";
    case CompletionMethod::kSymmetry:
      return "symmetry";
    case CompletionMethod::kAuto:
      return "auto";
    case CompletionMethod::kHull:
      return "hull";
  }
  return "unknown";
}

SupportPlane SupportFromPlaneResult(const PlaneResult& plane) {
  if (!plane.found)
    throw std::invalid_argument("SupportFromPlaneResult: the plane was not found");
  const double len = plane.normal.norm();
  if (!plane.normal.allFinite() || !(len > 1e-12) || !std::isfinite(plane.offset_m))
    throw std::invalid_argument("SupportFromPlaneResult: the plane's normal or offset is not usable");
  return SupportPlane{plane.normal / len, -plane.offset_m / len};
}

void CompletionOptions::Validate() const {
  auto bad = [](const char* field, const std::string& what) {
    throw std::invalid_argument(std::string("CompletionOptions: field '") + field + "': " + what);
  };
  auto positive = [&](double v, const char* field) {
    if (!(v > 0) || !std::isfinite(v)) bad(field, "must be finite and > 0");
  };
  auto fraction = [&](double v, const char* field) {  // (0, 1]
    if (!(v > 0 && v <= 1)) bad(field, "must be in (0, 1]");
  };
  switch (method) {
    case CompletionMethod::kNone:
    case CompletionMethod::kPrimitive:
    case CompletionMethod::kSymmetry:
    case CompletionMethod::kAuto:
    case CompletionMethod::kHull:
      break;
    default:
      bad("method", "unknown value");
  }
  positive(inlier_distance_m, "inlier_distance_m");
  fraction(min_inlier_fraction, "min_inlier_fraction");
  fraction(min_box_inlier_fraction_no_support, "min_box_inlier_fraction_no_support");
  fraction(min_hull_inlier_fraction, "min_hull_inlier_fraction");
  positive(max_rms_m, "max_rms_m");
  if (min_points < 10) bad("min_points", "must be >= 10");
  positive(point_spacing_m, "point_spacing_m");
  fraction(sheet_fraction, "sheet_fraction");
  positive(occlusion_gap_m, "occlusion_gap_m");
  if (max_fit_points < 50) bad("max_fit_points", "must be >= 50");
  if (max_iterations < 1) bad("max_iterations", "must be >= 1");
  if (!(normal_distance_weight >= 0 && normal_distance_weight < 1))
    bad("normal_distance_weight", "must be in [0, 1)");
  if (!(max_normal_angle_rad > 0 && max_normal_angle_rad <= M_PI / 2))
    bad("max_normal_angle_rad", "must be in (0, pi/2]");
  fraction(max_silhouette_gap, "max_silhouette_gap");
  positive(min_radius_m, "min_radius_m");
  positive(max_radius_m, "max_radius_m");
  if (!(max_radius_m > min_radius_m)) bad("max_radius_m", "must be > min_radius_m");
  if (!(max_axis_angle_rad > 0 && max_axis_angle_rad <= M_PI / 4))
    bad("max_axis_angle_rad", "must be in (0, pi/4]");
  if (!(min_cylinder_arc_rad >= 0 && min_cylinder_arc_rad <= 2 * M_PI))
    bad("min_cylinder_arc_rad", "must be in [0, 2 pi]");
  if (!(min_face_fraction > 0 && min_face_fraction < 1))
    bad("min_face_fraction", "must be in (0, 1)");
  if (symmetry_orientations < 1) bad("symmetry_orientations", "must be >= 1");
  positive(symmetry_offset_step_m, "symmetry_offset_step_m");
  if (!(visibility_bin_rad >= 0) || !std::isfinite(visibility_bin_rad))
    bad("visibility_bin_rad", "must be finite and >= 0");
  positive(visibility_tolerance_m, "visibility_tolerance_m");
  if (!(max_violation_fraction >= 0 && max_violation_fraction < 1))
    bad("max_violation_fraction", "must be in [0, 1)");
  fraction(min_behind_fraction, "min_behind_fraction");
  if (max_score_points < 50) bad("max_score_points", "must be >= 50");
}

namespace {

using Vec3 = Eigen::Vector3d;

// Independent 32-bit seeds per stage from the one user seed (splitmix64), so a
// stage's draws do not depend on how many numbers another stage took.
std::uint32_t StageSeed(std::uint64_t seed, std::uint64_t stage) {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (stage + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return std::uint32_t((z ^ (z >> 31)) & 0xffffffffULL);
}

// `count` distinct indices of [0, n) drawn with `seed`, ascending; all when n <= count.
// Plain modulo of mt19937 rather than a std distribution: the same draws with
// every standard library.
std::vector<int> Subset(int n, int count, std::uint32_t seed) {
  std::vector<int> idx(static_cast<std::size_t>(n));
  std::iota(idx.begin(), idx.end(), 0);
  if (n <= count) return idx;
  std::mt19937 rng(seed);
  for (int i = 0; i < count; ++i)
    std::swap(idx[std::size_t(i)], idx[std::size_t(i + int(rng() % std::uint32_t(n - i)))]);
  idx.resize(std::size_t(count));
  std::sort(idx.begin(), idx.end());
  return idx;
}

std::string Fmt(double v, int precision = 3) {
  std::ostringstream s;
  s.precision(precision);
  s << v;
  return s.str();
}

// Any unit vector perpendicular to unit d.
Vec3 Perpendicular(const Vec3& d) {
  const Vec3 e = std::abs(d.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  return d.cross(e).normalized();
}


// The usable part of the input.
struct Cluster {
  Eigen::Matrix3Xd p, n;  // points and unit outward normals
  Vec3 centroid = Vec3::Zero();
  Vec3 viewpoint = Vec3::Zero();
  std::optional<SupportPlane> support;  // unit normal
  int size() const { return int(p.cols()); }
};

Cluster MakeCluster(PointsView points, NormalsView normals, const Vec3& viewpoint,
                    const std::optional<SupportPlane>& support, const char* caller) {
  if (normals.cols() != points.cols())
    throw std::invalid_argument(std::string(caller) + ": normals have " +
                                std::to_string(normals.cols()) + " columns, points " +
                                std::to_string(points.cols()));
  if (!viewpoint.allFinite())
    throw std::invalid_argument(std::string(caller) + ": viewpoint_B is not finite");
  Cluster c;
  c.viewpoint = viewpoint;
  if (support) {
    const double len = support->normal.norm();
    if (!support->normal.allFinite() || !std::isfinite(support->offset_m) || !(len > 1e-12))
      throw std::invalid_argument(
          std::string(caller) +
          ": support plane must have a finite non-zero normal and a finite offset");
    c.support = SupportPlane{support->normal / len, support->offset_m / len};
  }
  std::vector<int> use;
  use.reserve(std::size_t(points.cols()));
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    const double len = normals.col(i).norm();
    if (::graspeval::internal::UsablePoint(points.col(i)) && std::isfinite(len) && len > 1e-9)
      use.push_back(int(i));
  }
  c.p.resize(3, Eigen::Index(use.size()));
  c.n.resize(3, Eigen::Index(use.size()));
  for (std::size_t j = 0; j < use.size(); ++j) {
    c.p.col(Eigen::Index(j)) = points.col(use[j]);
    c.n.col(Eigen::Index(j)) = normals.col(use[j]).normalized();
  }
  if (!use.empty()) c.centroid = c.p.rowwise().mean();
  return c;
}

// Exact "is an observed point within radius_m of q" on a grid of cells of that
// size, sorted by cell key. Keys wrap modulo 2^21 cells per axis: distant cells
// may share a key, which only adds candidates (distances are checked), so
// clusters of any extent stay exact.
class NearObserved {
 public:
  NearObserved(const Eigen::Matrix3Xd& p, double radius_m) : r_(radius_m) {
    origin_ = p.cols() > 0 ? Vec3(p.rowwise().minCoeff()) : Vec3::Zero();
    std::vector<std::pair<std::uint64_t, int>> order(static_cast<std::size_t>(p.cols()));
    for (Eigen::Index i = 0; i < p.cols(); ++i)
      order[std::size_t(i)] = {Key(Cell(p.col(i))), int(i)};
    std::sort(order.begin(), order.end());
    keys_.reserve(order.size());
    for (std::size_t j = 0; j < order.size(); ++j) {
      if (j == 0 || order[j].first != order[j - 1].first) {
        keys_.push_back(order[j].first);
        start_.push_back(int(j));
      }
      pts_.push_back(p.col(order[j].second));
    }
    start_.push_back(int(order.size()));
  }

  bool Any(const Vec3& q) const {
    const Eigen::Array3d c = Cell(q);
    const double r2 = r_ * r_;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const std::uint64_t key = Key(c + Eigen::Array3d(dx, dy, dz));
          const auto it = std::lower_bound(keys_.begin(), keys_.end(), key);
          if (it == keys_.end() || *it != key) continue;
          const std::size_t k = std::size_t(it - keys_.begin());
          for (int j = start_[k]; j < start_[k + 1]; ++j)
            if ((pts_[std::size_t(j)] - q).squaredNorm() <= r2) return true;
        }
    return false;
  }

 private:
  Eigen::Array3d Cell(const Vec3& x) const { return ((x - origin_) / r_).array().floor(); }
  static std::uint64_t Key(const Eigen::Array3d& c) {
    constexpr std::uint64_t kMask = (1u << 21) - 1;
    auto wrap = [](double v) {
      return std::uint64_t(std::int64_t(std::clamp(v, -4e18, 4e18))) & kMask;
    };
    return (wrap(c.x()) << 42) | (wrap(c.y()) << 21) | wrap(c.z());
  }

  double r_;
  Vec3 origin_;
  std::vector<std::uint64_t> keys_;
  std::vector<int> start_;
  std::vector<Vec3> pts_;
};

// Collects generated surface points, keeping the hidden ones (see
// CompletionResult::points).
class HiddenSurface {
 public:
  HiddenSurface(const Cluster& c, const NearObserved& near, const CompletionOptions& o)
      : c_(c), near_(near), o_(o), cos_rest_(std::cos(o.max_normal_angle_rad)) {}

  void Offer(const Vec3& p, const Vec3& n) {
    if (c_.support) {
      const double h = c_.support->Height(p);
      if (h < -1e-9) return;
      // Resting on the support: touching the table, never reachable.
      if (h < o_.inlier_distance_m && n.dot(c_.support->normal) < -cos_rest_) return;
    }
    // Facing the sensor: seen unless occluded or out of view, which shows as
    // no observed point nearby.
    if (n.dot(c_.viewpoint - p) >= 0 && near_.Any(p)) return;
    pts_.push_back(p);
    nrm_.push_back(n);
  }

  void MoveTo(CompletionResult* r) {
    r->points.resize(3, Eigen::Index(pts_.size()));
    r->normals.resize(3, Eigen::Index(pts_.size()));
    for (std::size_t i = 0; i < pts_.size(); ++i) {
      r->points.col(Eigen::Index(i)) = pts_[i];
      r->normals.col(Eigen::Index(i)) = nrm_[i];
    }
  }

 private:
  const Cluster& c_;
  const NearObserved& near_;
  const CompletionOptions& o_;
  double cos_rest_;
  std::vector<Vec3> pts_, nrm_;
};

// ---------------------------------------------------------------------------
// PCL plumbing.

using PclCloud = pcl::PointCloud<pcl::PointXYZ>;
using PclNormals = pcl::PointCloud<pcl::Normal>;

// PCL's models seed their sample generator with a constant (or the clock); this
// exposes the generator so each fit draws from the caller's seed.
template <class Model>
class Seeded : public Model {
 public:
  using Model::Model;
  void Seed(std::uint32_t seed) { this->rng_alg_.seed(seed); }

 private:
  // PCL's own checks report every degenerate sample on its console; this
  // rejects the same samples (and coincident points, flat sphere samples)
  // quietly, so PCL's checks downstream never fire.
  bool isSampleGood(const pcl::Indices& samples) const override {
    if (samples.size() != this->sample_size_) return false;
    const auto& cloud = *this->input_;
    auto p = [&](std::size_t k) {
      return Eigen::Vector3f(cloud[std::size_t(samples[k])].getVector3fMap());
    };
    for (std::size_t a = 0; a < samples.size(); ++a)
      for (std::size_t b = a + 1; b < samples.size(); ++b)
        if ((p(a) - p(b)).cwiseAbs().maxCoeff() <= 1e-6f) return false;
    if (samples.size() >= 3 && (p(1) - p(0)).cross(p(2) - p(0)).stableNorm() < 1e-5f) return false;
    if (samples.size() >= 4 &&
        std::abs((p(3) - p(0)).dot((p(1) - p(0)).cross(p(2) - p(0)))) < 1e-9f)
      return false;
    return true;
  }
};

// Points (relative to the centroid, for single-precision headroom) and normals
// of the cluster columns `idx`.
struct PclSet {
  PclCloud::Ptr cloud{new PclCloud};
  PclNormals::Ptr normals{new PclNormals};
};

PclSet MakePclSet(const Cluster& c, const std::vector<int>& idx) {
  PclSet s;
  s.cloud->resize(idx.size());
  s.normals->resize(idx.size());
  for (std::size_t j = 0; j < idx.size(); ++j) {
    (*s.cloud)[j].getVector3fMap() = (c.p.col(idx[j]) - c.centroid).cast<float>();
    const Eigen::Vector3f n = c.n.col(idx[j]).cast<float>();
    (*s.normals)[j].normal_x = n.x();
    (*s.normals)[j].normal_y = n.y();
    (*s.normals)[j].normal_z = n.z();
    (*s.normals)[j].curvature = 0.f;
  }
  return s;
}

// RANSAC then PCL's least-squares refinement on the RANSAC inliers. False when
// no model was found.
bool RunRansac(const pcl::SampleConsensusModel<pcl::PointXYZ>::Ptr& model,
               const CompletionOptions& o, Eigen::VectorXf* coefficients) {
  pcl::RandomSampleConsensus<pcl::PointXYZ> sac(model, o.inlier_distance_m);
  sac.setMaxIterations(o.max_iterations);
  sac.setProbability(0.999);
  if (!sac.computeModel()) return false;
  pcl::Indices inliers;
  sac.getInliers(inliers);
  sac.getModelCoefficients(*coefficients);
  if (inliers.size() <= model->getSampleSize()) return false;
  Eigen::VectorXf refined;
  model->optimizeModelCoefficients(inliers, *coefficients, refined);
  if (refined.size() == coefficients->size() && refined.allFinite()) *coefficients = refined;
  return coefficients->allFinite();
}

struct Fit {
  bool ok = false;
  std::string why;  // when !ok
  CompletionResult result;
};

Fit Fail(std::string why) {
  Fit f;
  f.why = std::move(why);
  return f;
}

// Common acceptance by explained share and residual.
bool Acceptable(const char* shape, double fraction, double rms, const CompletionOptions& o,
                std::string* why, double min_fraction = -1.0,
                const char* min_fraction_name = "min_inlier_fraction") {
  if (min_fraction < 0.0) min_fraction = o.min_inlier_fraction;
  if (!(fraction >= min_fraction)) {
    *why = std::string(shape) + ": explains " + Fmt(fraction) + " of the points < " +
           min_fraction_name + " " + Fmt(min_fraction);
    return false;
  }
  if (!(rms <= o.max_rms_m)) {
    *why = std::string(shape) + ": rms " + Fmt(rms * 1e3) + " mm > max_rms_m " +
           Fmt(o.max_rms_m * 1e3) + " mm";
    return false;
  }
  return true;
}

// ---------------------------------------------------------------------------
// Cylinder.

// Gauss-Newton on all points near the side (distance and normal as in the
// acceptance), reselected three times: RANSAC's model comes from a subset with
// noisy normals, and PCL's refinement from that subset's inliers only, which
// left millimetre radius errors at 1 mm depth noise. With fix_axis the
// direction d is held and only the axis position and the radius move.
void RefineCylinder(const Cluster& c, const CompletionOptions& o, Vec3* a, Vec3* d, double* r,
                    bool fix_axis = false) {
  const double cos_max = std::cos(o.max_normal_angle_rad);
  std::vector<int> idx;
  for (int outer = 0; outer < 3; ++outer) {
    idx.clear();
    for (int i = 0; i < c.size(); ++i) {
      const Vec3 q = c.p.col(i) - *a, radial = q - d->dot(q) * *d;
      const double rho = radial.norm();
      if (rho > 1e-12 && std::abs(rho - *r) <= o.inlier_distance_m &&
          c.n.col(i).dot(radial) >= cos_max * rho)
        idx.push_back(i);
    }
    if (idx.size() < 20) return;
    for (int it = 0; it < 4; ++it) {
      // Axis point at the inliers' mean height keeps the tilt terms small.
      Vec3 mean = Vec3::Zero();
      for (int i : idx) mean += c.p.col(i);
      mean /= double(idx.size());
      *a += d->dot(mean - *a) * *d;
      const Vec3 u = Perpendicular(*d), w = d->cross(u);
      Eigen::Matrix<double, 5, 5> jtj = Eigen::Matrix<double, 5, 5>::Zero();
      Eigen::Matrix<double, 5, 1> jtf = Eigen::Matrix<double, 5, 1>::Zero();
      for (int i : idx) {
        const Vec3 q = c.p.col(i) - *a;
        const double t = d->dot(q);
        const Vec3 radial = q - t * *d;
        const double rho = radial.norm();
        if (!(rho > 1e-12)) continue;
        const Vec3 e = radial / rho;
        // d rho / d(shift of a along u, w), d(tilt of d towards u, w), d r.
        Eigen::Matrix<double, 5, 1> j;
        const double tilt = fix_axis ? 0.0 : -t;
        j << -e.dot(u), -e.dot(w), tilt * e.dot(u), tilt * e.dot(w), -1.0;
        jtj += j * j.transpose();
        jtf += j * (rho - *r);
      }
      if (fix_axis) jtj(2, 2) = jtj(3, 3) = 1.0;  // zero tilt steps
      jtj.diagonal() *= 1.0 + 1e-9;  // keeps a degenerate (all-coplanar) set solvable
      const Eigen::Matrix<double, 5, 1> step = jtj.ldlt().solve(-jtf);
      if (!step.allFinite()) return;
      *a += step[0] * u + step[1] * w;
      *d = (*d + step[2] * u + step[3] * w).normalized();
      *r += step[4];
      if (step.norm() < 1e-9) break;
    }
  }
}

// A standing cylinder (axis d, from the support) seen from the viewpoint:
// replaces the free fit's radius *r and axis position *a by the circle, in the
// plane across the axis, tangent to the two extreme rays from the viewpoint
// past the points above the support, with only its distance along their
// bisector fitted (Gauss-Newton, side points reselected as in RefineCylinder).
// Every point of the solid projects inside that circle, so the extremes are
// where the rays graze the side, and a ray keeps its angle whatever the depth
// noise along it. False (nothing changed) when the view says too little or an
// extreme ray is more than max_silhouette_gap of the radius from the free
// circle's tangent: something else made that edge of the silhouette.
bool FitCylinderToSilhouette(const Cluster& c, const CompletionOptions& o, const Vec3& d, Vec3* a,
                             double* r) {
  if (!c.support) return false;
  const Vec3 u = Perpendicular(d), w = d.cross(u);
  auto across = [&](const Vec3& p) { return Eigen::Vector2d(p.dot(u), p.dot(w)); };
  const Eigen::Vector2d eye = across(c.viewpoint), centre = across(*a);
  const double dist = (centre - eye).norm();
  if (!(dist > 2 * *r)) return false;  // viewpoint at or inside the side
  const Eigen::Vector2d ahead = (centre - eye) / dist, left(-ahead.y(), ahead.x());
  // Ray angles about the viewpoint from its direction to the free axis; the
  // support's band is left out (the table's edge around the foot).
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  int above = 0;
  for (int i = 0; i < c.size(); ++i) {
    if (c.support->Height(c.p.col(i)) <= o.inlier_distance_m) continue;
    const Eigen::Vector2d v = across(c.p.col(i)) - eye;
    const double angle = std::atan2(v.dot(left), v.dot(ahead));
    lo = std::min(lo, angle);
    hi = std::max(hi, angle);
    ++above;
  }
  if (above < 20 || !(lo < 0 && hi > 0 && hi - lo < M_PI)) return false;
  // The free circle is tangent to the rays at +-asin(r / dist).
  const double gap = o.max_silhouette_gap * *r;
  if (std::abs(dist * std::sin(hi) - *r) > gap || std::abs(dist * std::sin(-lo) - *r) > gap)
    return false;
  const double half = 0.5 * (hi - lo), mid = 0.5 * (hi + lo), s = std::sin(half);
  const Eigen::Vector2d b = std::cos(mid) * ahead + std::sin(mid) * left;
  // Centre eye + t b, radius t s; t starts where the free circle's front is.
  double t = (dist - *r) / (1 - s);
  const double cos_max = std::cos(o.max_normal_angle_rad);
  for (int outer = 0; outer < 3; ++outer) {
    std::vector<int> idx;
    for (int i = 0; i < c.size(); ++i) {
      const Eigen::Vector2d q = across(c.p.col(i)) - eye - t * b;
      const double rho = q.norm();
      const Vec3 radial = q.x() * u + q.y() * w;
      if (rho > 1e-12 && std::abs(rho - t * s) <= o.inlier_distance_m &&
          c.n.col(i).dot(radial) >= cos_max * rho)
        idx.push_back(i);
    }
    if (idx.size() < 20) return false;
    for (int it = 0; it < 4; ++it) {
      double jtj = 0, jtf = 0;
      for (int i : idx) {
        const Eigen::Vector2d q = across(c.p.col(i)) - eye - t * b;
        const double rho = q.norm();
        if (!(rho > 1e-12)) continue;
        const double j = -q.dot(b) / rho - s;  // d (rho - t s) / d t
        jtj += j * j;
        jtf += j * (rho - t * s);
      }
      if (!(jtj > 0)) return false;
      const double step = -jtf / jtj;
      if (!std::isfinite(step)) return false;
      t += step;
      if (std::abs(step) < 1e-9) break;
    }
  }
  if (!(t * s >= o.min_radius_m && t * s <= o.max_radius_m)) return false;
  const Eigen::Vector2d shift = eye + t * b - centre;
  *a += shift.x() * u + shift.y() * w;
  *r = t * s;
  return true;
}

Fit FitCylinder(const Cluster& c, const PclSet& s, const NearObserved& near,
                const CompletionOptions& o) {
  using Model = Seeded<pcl::SampleConsensusModelCylinder<pcl::PointXYZ, pcl::Normal>>;
  auto model = std::make_shared<Model>(s.cloud);
  model->setInputNormals(s.normals);
  model->setNormalDistanceWeight(o.normal_distance_weight);
  model->setRadiusLimits(o.min_radius_m, o.max_radius_m);
  model->Seed(StageSeed(o.seed, 1));
  Eigen::VectorXf coef;
  if (!RunRansac(model, o, &coef)) return Fail("cylinder: RANSAC found no model");
  Vec3 a = coef.head<3>().cast<double>() + c.centroid;
  Vec3 d = coef.segment<3>(3).cast<double>().normalized();
  double r = double(coef[6]);
  RefineCylinder(c, o, &a, &d, &r);
  if (!(r >= o.min_radius_m && r <= o.max_radius_m))
    return Fail("cylinder: radius " + Fmt(r) + " m outside the limits");

  bool standing = false;
  if (c.support) {
    const double along = d.dot(c.support->normal);
    if (std::abs(along) >= std::cos(o.max_axis_angle_rad)) {
      standing = true;
      // Standing on the support, its axis is the support normal: refit the
      // axis position and the radius with that direction held.
      d = c.support->normal;
      RefineCylinder(c, o, &a, &d, &r, /*fix_axis=*/true);
      if (!(r >= o.min_radius_m && r <= o.max_radius_m))
        return Fail("cylinder: radius " + Fmt(r) + " m outside the limits");
      // The free circle is the least-squares answer for the visible half
      // only; the silhouette fixes the width (false: the free fit stays).
      if (o.cylinder_from_silhouette) FitCylinderToSilhouette(c, o, d, &a, &r);
    } else if (std::abs(along) > std::sin(o.max_axis_angle_rad)) {
      return Fail("cylinder: axis " + Fmt(std::acos(std::min(1.0, std::abs(along))) * 180 / M_PI) +
                  " deg from the support normal: neither standing nor lying");
    }
  }

  // Assign every point to the side, a cap candidate, or nothing.
  const double tol = o.inlier_distance_m, cos_max = std::cos(o.max_normal_angle_rad);
  const int n = c.size();
  std::vector<double> t(static_cast<std::size_t>(n));
  std::vector<signed char> part(std::size_t(n), 0);  // 1 side, 2 top candidate, 3 bottom candidate
  std::vector<double> side_t;
  double sum_sq = 0;
  for (int i = 0; i < n; ++i) {
    const Vec3 q = c.p.col(i) - a;
    t[std::size_t(i)] = d.dot(q);
    const Vec3 radial = q - t[std::size_t(i)] * d;
    const double rho = radial.norm();
    const Vec3 ni = c.n.col(i);
    if (rho > 1e-12 && std::abs(rho - r) <= tol && ni.dot(radial) >= cos_max * rho) {
      part[std::size_t(i)] = 1;
    } else if (rho <= r + tol && std::abs(ni.dot(d)) >= cos_max) {
      part[std::size_t(i)] = ni.dot(d) > 0 ? 2 : 3;
    }
  }
  for (int i = 0; i < n; ++i)
    if (part[std::size_t(i)] == 1) side_t.push_back(t[std::size_t(i)]);
  if (side_t.size() < 10) return Fail("cylinder: fewer than 10 points on the side");
  {
    // The side points must cover an arc about the axis: a single view sees
    // about half the circumference, and a large radius fitted to a gently
    // curved patch covers only a few degrees of it.
    const Vec3 e1 = Perpendicular(d), e2 = d.cross(e1);
    std::vector<double> angle;
    for (int i = 0; i < n; ++i)
      if (part[std::size_t(i)] == 1) {
        const Vec3 q = c.p.col(i) - a;
        angle.push_back(std::atan2(q.dot(e2), q.dot(e1)));
      }
    std::sort(angle.begin(), angle.end());
    double gap = angle.front() + 2 * M_PI - angle.back();
    for (std::size_t k = 1; k < angle.size(); ++k) gap = std::max(gap, angle[k] - angle[k - 1]);
    const double arc = 2 * M_PI - gap;
    if (arc < o.min_cylinder_arc_rad)
      return Fail("cylinder: the side points cover " + Fmt(arc * 180 / M_PI) + " deg of the circumference < min_cylinder_arc_rad");
  }
  const auto [lo_it, hi_it] = std::minmax_element(side_t.begin(), side_t.end());
  double t_lo = *lo_it, t_hi = *hi_it;

  // A cap is observed when enough candidates agree on one position along the axis.
  const int min_cap = std::max(10, int(o.min_face_fraction * n));
  auto cap_position = [&](signed char which) -> std::optional<double> {
    std::vector<double> ts;
    for (int i = 0; i < n; ++i)
      if (part[std::size_t(i)] == which) ts.push_back(t[std::size_t(i)]);
    if (int(ts.size()) < min_cap) return std::nullopt;
    std::nth_element(ts.begin(), ts.begin() + std::ptrdiff_t(ts.size() / 2), ts.end());
    return ts[ts.size() / 2];
  };
  const std::optional<double> top = cap_position(2), bottom = cap_position(3);
  if (top) t_hi = *top;
  if (bottom) t_lo = *bottom;
  if (standing) {
    // The object rests on the plane: its bottom is where the axis meets it.
    t_lo = -(c.support->normal.dot(a) - c.support->offset_m) / c.support->normal.dot(d);
  }
  if (!(t_hi - t_lo > 2 * o.point_spacing_m))
    return Fail("cylinder: observed length along the axis too short");

  int explained = 0;
  for (int i = 0; i < n; ++i) {
    const double ti = t[std::size_t(i)];
    double res = -1;
    if (part[std::size_t(i)] == 1 && ti >= t_lo - tol && ti <= t_hi + tol) {
      const Vec3 q = c.p.col(i) - a;
      res = (q - ti * d).norm() - r;
    } else if (part[std::size_t(i)] == 2 && top && std::abs(ti - t_hi) <= tol) {
      res = ti - t_hi;
    } else if (part[std::size_t(i)] == 3 && bottom && std::abs(ti - t_lo) <= tol) {
      res = ti - t_lo;
    }
    if (res != -1) {
      ++explained;
      sum_sq += res * res;
    }
  }
  Fit f;
  f.result.inlier_fraction = double(explained) / n;
  f.result.rms_m =
      explained > 0 ? std::sqrt(sum_sq / explained) : std::numeric_limits<double>::infinity();
  if (!Acceptable("cylinder", f.result.inlier_fraction, f.result.rms_m, o, &f.why)) return f;

  CompletionResult& res = f.result;
  res.shape = CompletionShape::kCylinder;
  res.axis = d;
  res.radius_m = r;
  res.length_m = t_hi - t_lo;
  res.center_m = a + 0.5 * (t_lo + t_hi) * d;

  HiddenSurface hidden(c, near, o);
  const Vec3 u = Perpendicular(d), w = d.cross(u);
  const double h = o.point_spacing_m;
  const int rows = std::max(1, int(std::lround(res.length_m / h)));
  const int around = std::max(8, int(std::ceil(2 * M_PI * r / h)));
  for (int k = 0; k < rows; ++k) {
    const double tk = t_lo + (k + 0.5) * res.length_m / rows;
    for (int j = 0; j < around; ++j) {
      const double phi = 2 * M_PI * (j + 0.5 * (k % 2)) / around;
      const Vec3 radial = std::cos(phi) * u + std::sin(phi) * w;
      hidden.Offer(a + tk * d + r * radial, radial);
    }
  }
  for (int end = 0; end < 2; ++end) {
    const double te = end == 0 ? t_lo : t_hi;
    const Vec3 normal = end == 0 ? Vec3(-d) : d;
    const Vec3 centre = a + te * d;
    hidden.Offer(centre, normal);
    for (double rho = r - 0.5 * h; rho > 0.25 * h; rho -= h) {
      const int m = std::max(3, int(std::ceil(2 * M_PI * rho / h)));
      for (int j = 0; j < m; ++j) {
        const double phi = 2 * M_PI * j / m;
        hidden.Offer(centre + rho * (std::cos(phi) * u + std::sin(phi) * w), normal);
      }
    }
  }
  hidden.MoveTo(&res);
  f.ok = true;
  return f;
}

// ---------------------------------------------------------------------------
// Sphere.

Fit FitSphere(const Cluster& c, const PclSet& s, const NearObserved& near,
              const CompletionOptions& o) {
  // Without normals: counting is then several times cheaper (no arc cosine a
  // point), and the normals are checked in the acceptance below.
  using Model = Seeded<pcl::SampleConsensusModelSphere<pcl::PointXYZ>>;
  auto model = std::make_shared<Model>(s.cloud);
  model->setRadiusLimits(o.min_radius_m, o.max_radius_m);
  model->Seed(StageSeed(o.seed, 2));
  Eigen::VectorXf coef;
  if (!RunRansac(model, o, &coef)) return Fail("sphere: RANSAC found no model");
  const Vec3 centre = coef.head<3>().cast<double>() + c.centroid;
  const double r = double(coef[3]);
  if (!(r >= o.min_radius_m && r <= o.max_radius_m))
    return Fail("sphere: radius " + Fmt(r) + " m outside the limits");
  const double cos_max = std::cos(o.max_normal_angle_rad);
  int explained = 0;
  double sum_sq = 0;
  for (int i = 0; i < c.size(); ++i) {
    const Vec3 q = c.p.col(i) - centre;
    const double rho = q.norm();
    if (rho > 1e-12 && std::abs(rho - r) <= o.inlier_distance_m &&
        c.n.col(i).dot(q) >= cos_max * rho) {
      ++explained;
      sum_sq += (rho - r) * (rho - r);
    }
  }
  Fit f;
  f.result.inlier_fraction = double(explained) / c.size();
  f.result.rms_m =
      explained > 0 ? std::sqrt(sum_sq / explained) : std::numeric_limits<double>::infinity();
  if (!Acceptable("sphere", f.result.inlier_fraction, f.result.rms_m, o, &f.why)) return f;
  CompletionResult& res = f.result;
  res.shape = CompletionShape::kSphere;
  res.center_m = centre;
  res.radius_m = r;
  HiddenSurface hidden(c, near, o);
  // Fibonacci lattice: near-uniform spacing.
  const int m =
      std::max(20, int(std::ceil(4 * M_PI * r * r / (o.point_spacing_m * o.point_spacing_m))));
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < m; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / m, rho = std::sqrt(std::max(0.0, 1 - z * z)),
                 phi = golden * i;
    const Vec3 dir(rho * std::cos(phi), rho * std::sin(phi), z);
    hidden.Offer(centre + r * dir, dir);
  }
  hidden.MoveTo(&res);
  f.ok = true;
  return f;
}

// ---------------------------------------------------------------------------
// Box.

struct Face {
  Vec3 normal = Vec3::Zero();  // outward unit
  double position = 0;         // normal . p = position on the face
};

// Plane coefficients (centred coordinates) to an outward face: oriented like the
// input normals of the cluster points near it.
Face ToFace(const Eigen::VectorXf& coef, const Cluster& c, const std::vector<int>& idx,
            const CompletionOptions& o) {
  Vec3 nrm = coef.head<3>().cast<double>();
  const double len = nrm.norm();
  nrm /= len;
  const double d = double(coef[3]) / len;  // nrm . (p - centroid) + d = 0
  double vote = 0;
  for (int i : idx)
    if (std::abs(nrm.dot(c.p.col(i) - c.centroid) + d) <= o.inlier_distance_m)
      vote += c.n.col(i).dot(nrm);
  Face f{nrm, nrm.dot(c.centroid) - d};
  if (vote < 0) f = Face{-nrm, -f.position};
  return f;
}

// Point i within tol of face f, with its normal within acos(cos_max) of f's.
bool NearFace(const Cluster& c, int i, const Face& f, double tol, double cos_max) {
  return std::abs(f.normal.dot(c.p.col(i)) - f.position) <= tol && c.n.col(i).dot(f.normal) >= cos_max;
}

// The centroid of the points of `idx` near face f (NearFace), and their
// count: the point a face is turned about (turning it about the origin of {B}
// would move it by the points' range times the angle: 13 mm for 1.25 degrees
// at 0.6 m).
Vec3 FaceCentroid(const Cluster& c, const std::vector<int>& idx, double tol, double cos_max,
                  const Face& f, int* count_out = nullptr) {
  Vec3 sum = Vec3::Zero();
  int count = 0;
  for (int i : idx)
    if (NearFace(c, i, f, tol, cos_max)) {
      sum += c.p.col(i);
      ++count;
    }
  if (count_out != nullptr) *count_out = count;
  return count > 0 ? Vec3(sum / count) : Vec3(f.normal * f.position);
}

// Normals within 25 degrees: the points a face is refitted to (points at an
// edge, whose estimated normals blend two faces, would tilt it).
constexpr double kCosRefit = 0.9063;

// The least-squares plane of the points of `idx` near face f (NearFace with
// cos_max), oriented like f: RANSAC's plane goes through three points, and a
// 1 degree error over a 10 cm face is 1.7 mm.
Face RefitFace(const Cluster& c, const std::vector<int>& idx, const Face& f, double tol,
               double cos_max) {
  int count = 0;
  const Vec3 mean = FaceCentroid(c, idx, tol, cos_max, f, &count);
  if (count < 3) return f;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int i : idx)
    if (NearFace(c, i, f, tol, cos_max)) {
      const Vec3 d = c.p.col(i) - mean;
      cov += d * d.transpose();
    }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Vec3 n = eig.eigenvectors().col(0);
  if (n.dot(f.normal) < 0) n = -n;
  return Face{n, n.dot(mean)};
}

// The orthonormal pair nearest two nearly perpendicular face normals, the
// error shared by both faces in proportion to the other's points: a real
// box's faces are a degree or two off square (a carton's 87.5 degrees), and
// putting the whole error on one face tilts it out of its own points. Each
// face turns about its points' centroid.
void SplitSquareError(const Cluster& c, const std::vector<int>& idx, double tol, double cos_max,
                      Face* a, Face* b) {
  int wa = 0, wb = 0;
  const Vec3 ca = FaceCentroid(c, idx, tol, cos_max, *a, &wa),
             cb = FaceCentroid(c, idx, tol, cos_max, *b, &wb);
  // In the plane of the two normals: a at angle 0, b at phi. The square pair
  // (t, t + 90 deg) nearest them, each face's share of the error inverse to
  // its points (a small face's fit is the less sure).
  const Vec3 e1 = a->normal, e2 = (b->normal - b->normal.dot(e1) * e1).normalized();
  const double phi = std::atan2(b->normal.dot(e2), b->normal.dot(e1));
  const double t = wa + wb > 0 ? double(wb) * (phi - M_PI / 2) / double(wa + wb) : 0.5 * (phi - M_PI / 2);
  a->normal = std::cos(t) * e1 + std::sin(t) * e2;
  b->normal = -std::sin(t) * e1 + std::cos(t) * e2;
  a->position = a->normal.dot(ca);
  b->position = b->normal.dot(cb);
}

Fit FitBox(const Cluster& c, const std::vector<int>& subset, const NearObserved& near,
           const CompletionOptions& o) {
  const double tol = o.inlier_distance_m, cos_max = std::cos(o.max_normal_angle_rad);
  auto on_face = [&](int i, const Face& f) { return NearFace(c, i, f, tol, cos_max); };
  auto members = [&](const std::vector<int>& idx, const std::vector<Face>& faces, auto keep) {
    std::vector<int> out;
    for (int i : idx) {
      bool taken = false;
      for (const Face& f : faces) taken = taken || on_face(i, f);
      if (!taken && keep(i)) out.push_back(i);
    }
    return out;
  };
  const int min_subset_face = std::max(10, int(o.min_face_fraction * double(subset.size())));
  std::vector<Face> faces;
  Eigen::Matrix3d axes;

  if (c.support) {
    // At rest on the support one axis is its normal: the box is known up to
    // its yaw, which the dominant side face gives (sample consensus on the
    // points whose normals are within 20 degrees of horizontal). The other
    // faces are found below from the normals along each axis.
    const Vec3 up = c.support->normal;
    const std::vector<int> side =
        members(subset, faces, [&](int i) { return std::abs(c.n.col(i).dot(up)) < 0.34; });
    if (int(side.size()) < min_subset_face) return Fail("box: no side face observed");
    const PclSet s = MakePclSet(c, side);
    using Model = Seeded<pcl::SampleConsensusModelPlane<pcl::PointXYZ>>;
    auto model = std::make_shared<Model>(s.cloud);
    model->Seed(StageSeed(o.seed, 3));
    Eigen::VectorXf coef;
    if (!RunRansac(model, o, &coef)) return Fail("box: no side face found");
    Face f = RefitFace(c, side, ToFace(coef, c, side, o), tol, kCosRefit);
    const Vec3 horizontal = f.normal - f.normal.dot(up) * up;
    if (std::abs(f.normal.dot(up)) > std::sin(o.max_axis_angle_rad) || horizontal.norm() < 1e-6)
      return Fail("box: the side face is " +
                  Fmt(std::asin(std::min(1.0, std::abs(f.normal.dot(up)))) * 180 / M_PI) +
                  " deg from vertical");
    {  // vertical, about its points
      const Vec3 centre = FaceCentroid(c, side, tol, cos_max, f);
      f.normal = horizontal.normalized();
      f.position = f.normal.dot(centre);
    }
    faces.push_back(f);
    axes.col(0) = f.normal;
    axes.col(1) = up.cross(f.normal);
    axes.col(2) = up;
  } else {
  {  // Dominant face.
    const PclSet s = MakePclSet(c, subset);
    using Model =
        Seeded<pcl::SampleConsensusModelPlane<pcl::PointXYZ>>;  // normals checked per face below
    auto model = std::make_shared<Model>(s.cloud);
    model->Seed(StageSeed(o.seed, 3));
    Eigen::VectorXf coef;
    if (!RunRansac(model, o, &coef)) return Fail("box: no plane found");
    faces.push_back(RefitFace(c, subset, ToFace(coef, c, subset, o), tol, kCosRefit));
  }
  {  // A second face perpendicular to the first (its normal at least 60 degrees from it).
    const Vec3 n0 = faces[0].normal;
    const std::vector<int> rest =
        members(subset, faces, [&](int i) { return std::abs(c.n.col(i).dot(n0)) < 0.5; });
    if (int(rest.size()) < min_subset_face) return Fail("box: only one face observed");
    const PclSet s = MakePclSet(c, rest);
    // A plain plane model on the prefiltered points, the angle checked after:
    // PCL's constrained models find no model at all (and say so on the
    // console) when every hypothesis breaks the constraint.
    using Model = Seeded<pcl::SampleConsensusModelPlane<pcl::PointXYZ>>;
    auto model = std::make_shared<Model>(s.cloud);
    model->Seed(StageSeed(o.seed, 4));
    Eigen::VectorXf coef;
    if (!RunRansac(model, o, &coef)) return Fail("box: no second face");
    Face f = RefitFace(c, rest, ToFace(coef, c, rest, o), tol, kCosRefit);
    if (std::abs(f.normal.dot(n0)) > std::sin(o.max_axis_angle_rad))
      return Fail("box: second face " +
                  Fmt(std::acos(std::min(1.0, std::abs(f.normal.dot(n0)))) * 180 / M_PI) +
                  " deg from the first, not perpendicular");
    // Exactly perpendicular, the error shared by both faces: the positions
    // are re-estimated below.
    SplitSquareError(c, subset, tol, cos_max, &faces[0], &f);
    faces.push_back(f);
  }
  axes.col(0) = faces[0].normal;
  axes.col(1) = faces[1].normal;
  axes.col(2) = axes.col(0).cross(axes.col(1));
  {  // Optional third face along the remaining axis.
    const Vec3 n2 = axes.col(2);
    const std::vector<int> rest =
        members(subset, faces, [&](int i) { return std::abs(c.n.col(i).dot(n2)) >= cos_max; });
    if (int(rest.size()) >= min_subset_face) {
      const PclSet s = MakePclSet(c, rest);
      using Model = Seeded<pcl::SampleConsensusModelPlane<pcl::PointXYZ>>;
      auto model = std::make_shared<Model>(s.cloud);
      model->Seed(StageSeed(o.seed, 5));
      Eigen::VectorXf coef;
      Face f;
      if (RunRansac(model, o, &coef) && std::abs((f = ToFace(coef, c, rest, o)).normal.dot(n2)) >=
                                            std::cos(o.max_axis_angle_rad)) {
        const double sign = f.normal.dot(n2) >= 0 ? 1.0 : -1.0;
        faces.push_back(Face{sign * n2, sign * n2.dot(f.normal) * f.position});
      }
    }
  }
  }  // without a support plane
  if (c.support) {
    // A box at rest sits on a face: one axis is the support normal.
    const Vec3 up = c.support->normal;
    int k = 0;
    for (int j = 1; j < 3; ++j)
      if (std::abs(axes.col(j).dot(up)) > std::abs(axes.col(k).dot(up))) k = j;
    if (std::abs(axes.col(k).dot(up)) < std::cos(o.max_axis_angle_rad))
      return Fail("box: no face parallel to the support plane");
    const int j = (k + 1) % 3, l = (k + 2) % 3;
    axes.col(k) = up;
    axes.col(j) = (axes.col(j) - axes.col(j).dot(up) * up).normalized();
    axes.col(l) = axes.col(k).cross(axes.col(j));
  }
  // Snap the faces to the final axes, then re-estimate their positions (mean of
  // their members) on all points.
  std::vector<int> all(std::size_t(c.size()));
  std::iota(all.begin(), all.end(), 0);
  {
    // The faces not fitted above (on a support plane: all but the first; the
    // faces opposite fitted ones, seen when the cloud fuses several views):
    // along each axis and sign without a face, the points whose normal is
    // within 30 degrees of it, placed at their median, then refined like the
    // others below.
    const double cos_opposite = std::cos(M_PI / 6);
    const std::size_t fitted = faces.size();
    for (int k = 0; k < 3; ++k)
      for (const double sign : {1.0, -1.0}) {
        const Vec3 normal = sign * axes.col(k);
        bool have = false;
        for (std::size_t f = 0; f < fitted; ++f) have = have || faces[f].normal.dot(normal) > 0.9;
        if (have) continue;
        std::vector<double> along;
        for (int i : all)
          if (c.n.col(i).dot(normal) >= cos_opposite) along.push_back(normal.dot(c.p.col(i)));
        if (int(along.size()) < std::max(10, int(o.min_face_fraction * c.size()))) continue;
        std::nth_element(along.begin(), along.begin() + long(along.size() / 2), along.end());
        faces.push_back(Face{normal, along[along.size() / 2]});
      }
  }
  std::vector<int> axis_of(faces.size());
  for (std::size_t f = 0; f < faces.size(); ++f) {
    int k = 0;
    for (int j = 1; j < 3; ++j)
      if (std::abs(axes.col(j).dot(faces[f].normal)) > std::abs(axes.col(k).dot(faces[f].normal)))
        k = j;
    const double sign = axes.col(k).dot(faces[f].normal) >= 0 ? 1.0 : -1.0;
    // The snapped plane goes through the points of the fitted one: turning the
    // normal about the origin of {B} would move it by the points' range times
    // the angle (6 mm for 0.5 degrees at 0.7 m).
    const Vec3 snapped = sign * axes.col(k);
    double sum = 0;
    int count = 0;
    for (int i : all)
      if (on_face(i, faces[f])) {
        sum += snapped.dot(c.p.col(i));
        ++count;
      }
    faces[f].normal = snapped;
    if (count > 0) faces[f].position = sum / count;
    axis_of[f] = k;
    for (int pass = 0; pass < 2; ++pass) {
      double sum = 0;
      int count = 0;
      for (int i : all)
        if (on_face(i, faces[f])) {
          sum += faces[f].normal.dot(c.p.col(i));
          ++count;
        }
      if (count > 0) faces[f].position = sum / count;
    }
  }
  // Which point is on which face (the nearest that takes it).
  std::vector<int> owner(static_cast<std::size_t>(c.size()), -1);
  std::vector<int> face_count(faces.size(), 0);
  for (int i : all) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t f = 0; f < faces.size(); ++f) {
      const double dist = std::abs(faces[f].normal.dot(c.p.col(i)) - faces[f].position);
      if (on_face(i, faces[f]) && dist < best) {
        best = dist;
        owner[std::size_t(i)] = int(f);
      }
    }
    if (owner[std::size_t(i)] >= 0) ++face_count[std::size_t(owner[std::size_t(i)])];
  }
  std::vector<Face> seen;
  std::vector<int> seen_axis;
  const int min_face = std::max(10, int(o.min_face_fraction * c.size()));
  for (std::size_t f = 0; f < faces.size(); ++f)
    if (face_count[f] >= min_face) {
      seen.push_back(faces[f]);
      seen_axis.push_back(axis_of[f]);
    }
  if (seen.size() < 2) return Fail("box: fewer than two faces observed");
  for (std::size_t a = 0; a < seen.size(); ++a)
    for (std::size_t b = a + 1; b < seen.size(); ++b)
      if (seen_axis[a] == seen_axis[b] && seen[a].normal.dot(seen[b].normal) > 0)
        return Fail("box: two observed faces on one side of an axis");

  // Extent: the observed faces bound their axes; the members' projections the rest.
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (int i : all)
    if (owner[std::size_t(i)] >= 0) {
      const Vec3 x = axes.transpose() * c.p.col(i);
      lo = lo.cwiseMin(x);
      hi = hi.cwiseMax(x);
    }
  for (std::size_t f = 0; f < seen.size(); ++f) {
    const int k = seen_axis[f];
    const double sign = seen[f].normal.dot(axes.col(k));
    if (sign > 0)
      hi[k] = seen[f].position;
    else
      lo[k] = -seen[f].position;
  }
  if (c.support) {
    for (int k = 0; k < 3; ++k)
      if (axes.col(k).dot(c.support->normal) > 0.999) lo[k] = c.support->offset_m;
  }
  if (!((hi - lo).minCoeff() > o.point_spacing_m))
    return Fail("box: an extent is shorter than point_spacing_m");

  int explained = 0;
  double sum_sq = 0;
  for (int i : all) {
    const int f = owner[std::size_t(i)];
    if (f < 0 || face_count[std::size_t(f)] < min_face) continue;
    const Vec3 x = axes.transpose() * c.p.col(i);
    if (((x - lo).array() < -tol).any() || ((x - hi).array() > tol).any()) continue;
    const double dist =
        faces[std::size_t(f)].normal.dot(c.p.col(i)) - faces[std::size_t(f)].position;
    ++explained;
    sum_sq += dist * dist;
  }
  Fit fit;
  fit.result.inlier_fraction = double(explained) / c.size();
  fit.result.rms_m =
      explained > 0 ? std::sqrt(sum_sq / explained) : std::numeric_limits<double>::infinity();
  if (c.support ? !Acceptable("box", fit.result.inlier_fraction, fit.result.rms_m, o, &fit.why)
                : !Acceptable("box", fit.result.inlier_fraction, fit.result.rms_m, o, &fit.why,
                              o.min_box_inlier_fraction_no_support,
                              "min_box_inlier_fraction_no_support"))
    return fit;

  CompletionResult& res = fit.result;
  res.shape = CompletionShape::kBox;
  res.rotation = axes;
  res.extent_m = hi - lo;
  res.center_m = axes * (0.5 * (lo + hi));
  HiddenSurface hidden(c, near, o);
  for (int k = 0; k < 3; ++k) {
    const int j = (k + 1) % 3, l = (k + 2) % 3;
    const int nj = std::max(1, int(std::lround(res.extent_m[j] / o.point_spacing_m)));
    const int nl = std::max(1, int(std::lround(res.extent_m[l] / o.point_spacing_m)));
    for (int side = 0; side < 2; ++side) {
      const Vec3 normal = side == 0 ? Vec3(-axes.col(k)) : Vec3(axes.col(k));
      const double xk = side == 0 ? lo[k] : hi[k];
      for (int a = 0; a < nj; ++a)
        for (int b = 0; b < nl; ++b) {
          Vec3 x;
          x[k] = xk;
          x[j] = lo[j] + (a + 0.5) * res.extent_m[j] / nj;
          x[l] = lo[l] + (b + 0.5) * res.extent_m[l] / nl;
          hidden.Offer(axes * x, normal);
        }
    }
  }
  hidden.MoveTo(&res);
  fit.ok = true;
  return fit;
}

// ---------------------------------------------------------------------------
// Symmetry.

using internal::RangeImage;

Vec3 Mirror(const Vec3& p, const Vec3& m, double offset) { return p - 2 * (m.dot(p) + offset) * m; }

// `stop_above`: the search stops counting once the violations exceed it (the
// plane can no longer win); the score is then marked as violating everywhere.
MirrorScore Score(const Cluster& c, const RangeImage& image, const std::vector<int>& idx,
                  const Vec3& m, double offset, const CompletionOptions& o,
                  Eigen::Index stop_above = std::numeric_limits<Eigen::Index>::max()) {
  MirrorScore s;
  double depth_sum = 0;
  for (int i : idx) {
    double behind = 0;
    const RangeImage::Class k =
        image.Classify(Mirror(c.p.col(i), m, offset), o.visibility_tolerance_m, &behind);
    ++s.num_points;
    if (k == RangeImage::kFront || k == RangeImage::kOutside) {
      if (++s.num_violations > stop_above) {
        s.num_points = Eigen::Index(idx.size());
        s.num_violations = s.num_points;
        s.num_behind = 0;
        s.violation_fraction = 1.0;
        s.behind_fraction = 0.0;
        s.mean_behind_depth_m = 0.0;
        return s;
      }
    }
    if (k == RangeImage::kBehind) {
      ++s.num_behind;
      depth_sum += behind;
    }
  }
  if (s.num_points > 0) {
    s.violation_fraction = double(s.num_violations) / double(s.num_points);
    s.behind_fraction = double(s.num_behind) / double(s.num_points);
    s.mean_behind_depth_m = depth_sum / double(s.num_points);
  }
  s.accepted = s.num_points > 0 && s.violation_fraction <= o.max_violation_fraction &&
               s.behind_fraction >= o.min_behind_fraction;
  return s;
}

double Quantile(std::vector<double> v, double q) {
  const std::size_t k = std::min(v.size() - 1, std::size_t(q * double(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
  return v[k];
}

Fit CompleteBySymmetry(const Cluster& c, const CompletionOptions& o) {
  const RangeImage image(c.p, c.centroid, c.viewpoint, o.visibility_bin_rad);
  const std::vector<int> subset = Subset(c.size(), o.max_score_points, StageSeed(o.seed, 6));

  // Candidate planes m . (p - centroid) = s. With a support plane, m is
  // perpendicular to its normal (the plane stands on the table) at angle theta
  // from the horizontal view direction; without one, m is the mean view ray
  // (the plane family facing the sensor; only its offset is searched).
  const Vec3 view = (c.centroid - c.viewpoint).normalized();
  Vec3 a = view, b = Perpendicular(view);
  if (c.support) {
    const Vec3 up = c.support->normal;
    a = view - view.dot(up) * up;
    a = a.norm() > 1e-6 ? a.normalized() : Perpendicular(up);
    b = up.cross(a);
  }
  auto direction = [&](double theta) -> Vec3 {
    return c.support ? Vec3(std::cos(theta) * a + std::sin(theta) * b) : a;
  };

  // Best = fewest mirrored points in seen free space; among equals the deeper
  // completion (mean depth behind the observed surface), so that of several
  // consistent planes through a round object the one mirroring the visible
  // half onto the hidden half wins over those mirroring it onto itself.
  // Planes completing too little (min_behind_fraction) do not compete; the
  // violation limit is applied to the final plane.
  struct Candidate {
    bool found = false;
    double theta = 0, s = 0;
    MirrorScore score;
  } best;
  MirrorScore least_bad;
  least_bad.violation_fraction = 2;
  auto consider = [&](double theta, double s_rel) {
    const Vec3 m = direction(theta);
    // Planes with more than five times the accepted violation share cannot
    // lead the refinement anywhere useful: their count stops there.
    const Eigen::Index hopeless =
        Eigen::Index(std::ceil(std::min(1.0, 5 * o.max_violation_fraction) * double(subset.size())));
    const MirrorScore sc =
        Score(c, image, subset, m, -(m.dot(c.centroid) + s_rel), o,
              best.found ? std::min(best.score.num_violations, hopeless) : hopeless);
    if (sc.violation_fraction < least_bad.violation_fraction) least_bad = sc;
    // Not sc.accepted: a coarse orientation a few degrees off the true plane
    // may exceed the violation limit and still lead the refinement to it.
    if (!(sc.behind_fraction >= o.min_behind_fraction)) return;
    if (!best.found || sc.num_violations < best.score.num_violations ||
        (sc.num_violations == best.score.num_violations &&
         sc.mean_behind_depth_m > best.score.mean_behind_depth_m))
      best = Candidate{true, theta, s_rel, sc};
  };
  // Coarse: every orientation, offsets at 3 steps over the observed extent.
  const int orientations = c.support ? o.symmetry_orientations : 1;
  const double dtheta = M_PI / orientations, step = o.symmetry_offset_step_m;
  for (int k = 0; k < orientations; ++k) {
    const double theta = dtheta * k;
    const Vec3 m = direction(theta);
    std::vector<double> proj(static_cast<std::size_t>(c.size()));
    for (int i = 0; i < c.size(); ++i) proj[std::size_t(i)] = m.dot(c.p.col(i) - c.centroid);
    const double lo = Quantile(proj, 0.02), hi = Quantile(proj, 0.98);
    for (double s_rel = lo; s_rel <= hi + 1e-12; s_rel += 3 * step) consider(theta, s_rel);
  }
  // Refinements around the best: angle in quarter then eighth steps, offset
  // in steps.
  for (int level = 0; level < 2 && best.found; ++level) {
    const Candidate centre = best;
    const double da = level == 0 ? dtheta / 4 : dtheta / 8;
    const int na = c.support ? (level == 0 ? 2 : 1) : 0;
    for (int j = -na; j <= na; ++j)
      for (int i = -3; i <= 3; ++i) consider(centre.theta + j * da, centre.s + i * step);
  }
  if (!best.found)
    return Fail(
        "symmetry: no mirror plane puts min_behind_fraction of the points behind the observed "
        "surface (least violation share " +
        Fmt(least_bad.violation_fraction) + ", behind share " + Fmt(least_bad.behind_fraction) +
        ")");
  // The violations grow on both sides of a true symmetry plane but are zero
  // over a few millimetres around it (the visibility tolerance and the bins),
  // so the offset is the middle of the fewest-violation offsets on all points,
  // not one end of them.
  const Vec3 best_m = direction(best.theta);
  std::vector<int> all(static_cast<std::size_t>(c.size()));
  std::iota(all.begin(), all.end(), 0);
  {
    std::vector<std::pair<double, Eigen::Index>> sweep;
    Eigen::Index fewest = std::numeric_limits<Eigen::Index>::max();
    for (int i = -9; i <= 9; ++i) {
      const double s_rel = best.s + i * step / 3;
      const MirrorScore sc = Score(c, image, all, best_m, -(best_m.dot(c.centroid) + s_rel), o);
      if (!sc.accepted) continue;
      sweep.emplace_back(s_rel, sc.num_violations);
      fewest = std::min(fewest, sc.num_violations);
    }
    double sum = 0;
    int count = 0;
    for (const auto& [s_rel, violations] : sweep)
      if (violations == fewest) {
        sum += s_rel;
        ++count;
      }
    if (count > 0) best.s = sum / count;
  }
  const double best_offset = -(best_m.dot(c.centroid) + best.s);

  // Final check and output on all points.
  const MirrorScore s = Score(c, image, all, best_m, best_offset, o);
  if (!s.accepted)
    return Fail("symmetry: the chosen plane fails on all points (violation share " +
                Fmt(s.violation_fraction) + ")");
  Fit f;
  CompletionResult& res = f.result;
  res.shape = CompletionShape::kMirror;
  res.mirror_normal = best_m;
  res.mirror_offset_m = best_offset;
  res.violation_fraction = s.violation_fraction;
  res.behind_fraction = s.behind_fraction;
  res.inlier_fraction = 1.0 - s.violation_fraction;
  std::vector<int> keep;
  for (int i = 0; i < c.size(); ++i) {
    double behind = 0;
    const Vec3 q = Mirror(c.p.col(i), best_m, best_offset);
    if (image.Classify(q, o.visibility_tolerance_m, &behind) != RangeImage::kBehind) continue;
    if (c.support && c.support->Height(q) < 0) continue;
    keep.push_back(i);
  }
  res.points.resize(3, Eigen::Index(keep.size()));
  res.normals.resize(3, Eigen::Index(keep.size()));
  for (std::size_t j = 0; j < keep.size(); ++j) {
    const Vec3 p = c.p.col(keep[j]), n = c.n.col(keep[j]);
    res.points.col(Eigen::Index(j)) = Mirror(p, best_m, best_offset);
    res.normals.col(Eigen::Index(j)) =
        n - 2 * best_m.dot(n) * best_m;  // a reflection keeps outward outward
  }
  f.ok = true;
  return f;
}

// ---------------------------------------------------------------------------
// Convex hull.

// The convex hull's facets, triangulated, with outward unit normals and their
// planes' distances from the origin of the points (Qhull's reentrant library;
// "Qt" triangulates). Empty when Qhull fails (flat or too few points).
struct Facet {
  Vec3 a, b, c, n;
  double height, area;
};

std::vector<Facet> HullFacets(const Eigen::Matrix3Xd& x) {
  std::vector<coordT> coords(x.data(), x.data() + x.size());  // point after point
  std::vector<Facet> facets;
  FILE* err = std::fopen("/dev/null", "w");  // the library never prints
  qhT qh_storage;
  qhT* qh = &qh_storage;
  qh_zero(qh, err);
  char flags[] = "qhull Qt";
  if (qh_new_qhull(qh, 3, int(x.cols()), coords.data(), False, flags, nullptr, err) == 0) {
    facetT* facet;
    FORALLfacets {
      if (facet->upperdelaunay || qh_setsize(qh, facet->vertices) != 3) continue;
      Vec3 v[3];
      int k = 0;
      vertexT *vertex, **vertexp;
      FOREACHvertex_(facet->vertices) v[k++] = Vec3(vertex->point[0], vertex->point[1], vertex->point[2]);
      Facet f{v[0], v[1], v[2], Vec3(facet->normal[0], facet->normal[1], facet->normal[2]), -facet->offset, 0};
      f.area = 0.5 * (f.b - f.a).cross(f.c - f.a).norm();
      if (f.area > 1e-12) facets.push_back(f);
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong = 0, totlong = 0;
  qh_memfreeshort(qh, &curlong, &totlong);
  if (err) std::fclose(err);
  return facets;
}

Fit CompleteByHull(const Cluster& c, const CompletionOptions& o) {
  // Relative to the centroid, which lies inside the hull.
  const std::vector<Facet> facets = HullFacets(c.p.colwise() - c.centroid);
  if (facets.size() < 4) return Fail("hull: no three-dimensional convex hull (" + std::to_string(facets.size()) + " facets)");
  // Each point's depth inside the hull, its distance to the nearest facet
  // plane, on a seeded subset of at most max_fit_points (the cost is points
  // times facets).
  const std::vector<int> subset = Subset(c.size(), o.max_fit_points, StageSeed(o.seed, 8));
  int inliers = 0;
  double square_sum = 0;
  for (const int i : subset) {
    const Vec3 x = c.p.col(i) - c.centroid;
    double depth = std::numeric_limits<double>::infinity();
    for (const Facet& f : facets) depth = std::min(depth, f.height - f.n.dot(x));
    depth = std::max(depth, 0.0);
    if (depth <= o.inlier_distance_m) {
      ++inliers;
      square_sum += depth * depth;
    }
  }
  Fit fit;
  CompletionResult& res = fit.result;
  res.shape = CompletionShape::kHull;
  res.inlier_fraction = double(inliers) / double(subset.size());
  res.rms_m = inliers > 0 ? std::sqrt(square_sum / inliers) : 0.0;
  res.center_m = c.centroid;
  if (!(res.inlier_fraction >= o.min_hull_inlier_fraction))
    return Fail("hull: explains " + Fmt(res.inlier_fraction) + " of the points < min_hull_inlier_fraction " +
                Fmt(o.min_hull_inlier_fraction) + " (not convex enough)");
  // Samples on the facets, one per point_spacing_m^2 (seeded), kept where the
  // sensor could not have seen them.
  const RangeImage image(c.p, c.centroid, c.viewpoint, o.visibility_bin_rad);
  const NearObserved near(c.p, o.occlusion_gap_m);
  HiddenSurface hidden(c, near, o);
  std::mt19937 rng(StageSeed(o.seed, 7));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double per_point = o.point_spacing_m * o.point_spacing_m;
  for (const Facet& f : facets) {
    // Whole samples by area, the remainder drawn, so small facets are not all lost.
    const double expected = f.area / per_point;
    const long count = long(expected) + (unit(rng) < expected - std::floor(expected) ? 1 : 0);
    for (long k = 0; k < count; ++k) {
      double u = unit(rng), v = unit(rng);
      if (u + v > 1) {
        u = 1 - u;
        v = 1 - v;
      }
      const Vec3 q = c.centroid + f.a + u * (f.b - f.a) + v * (f.c - f.a);
      double behind = 0;
      if (image.Classify(q, o.visibility_tolerance_m, &behind) != RangeImage::kBehind) continue;
      hidden.Offer(q, f.n);
    }
  }
  hidden.MoveTo(&res);
  if (res.points.cols() == 0) return Fail("hull: no facet lies hidden from the sensor");
  fit.ok = true;
  return fit;
}

// ---------------------------------------------------------------------------

// Share of the points within inlier_distance_m of their least-squares plane.
double PlanarShare(const Cluster& c, double tol) {
  const Eigen::Matrix3Xd q = c.p.colwise() - c.centroid;
  const Eigen::Matrix3d cov = q * q.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const Vec3 normal = eig.eigenvectors().col(0);
  return double(((normal.transpose() * q).array().abs() <= tol).count()) / c.size();
}

CompletionResult Refuse(std::string reason, Eigen::Index used) {
  CompletionResult r;
  r.reason = std::move(reason);
  r.num_used = used;
  return r;
}

Fit BestPrimitive(const Cluster& c, const CompletionOptions& o) {
  const std::vector<int> subset = Subset(c.size(), o.max_fit_points, StageSeed(o.seed, 0));
  const PclSet s = MakePclSet(c, subset);
  const NearObserved near(c.p, o.occlusion_gap_m);
  Fit fits[3] = {FitCylinder(c, s, near, o), FitBox(c, subset, near, o), FitSphere(c, s, near, o)};
  Fit* best = nullptr;
  std::string why;
  for (Fit& f : fits) {
    if (!f.ok) {
      why += (why.empty() ? "" : "; ") + f.why;
      continue;
    }
    // Clearly more explained wins; within 2 points of share the smaller residual.
    if (!best || f.result.inlier_fraction > best->result.inlier_fraction + 0.02 ||
        (f.result.inlier_fraction >= best->result.inlier_fraction - 0.02 &&
         f.result.rms_m < best->result.rms_m))
      best = &f;
  }
  if (!best) return Fail("no primitive accepted (" + why + ")");
  return *best;
}

}  // namespace

CompletionResult CompleteCluster(PointsView points, NormalsView normals,
                                 const Eigen::Vector3d& viewpoint_B,
                                 const std::optional<SupportPlane>& support,
                                 const CompletionOptions& options) {
  options.Validate();
  const Cluster c = MakeCluster(points, normals, viewpoint_B, support, "CompleteCluster");
  const Eigen::Index used = c.size();
  if (options.method == CompletionMethod::kNone)
    return Refuse("completion disabled (method none)", used);
  if (used < options.min_points)
    return Refuse("too few usable points: " + std::to_string(used) + " < min_points " +
                      std::to_string(options.min_points) + " (" +
                      std::to_string(points.cols() - used) + " with a non-finite point or normal)",
                  used);
  const double planar = PlanarShare(c, options.inlier_distance_m);
  if (planar >= options.sheet_fraction)
    return Refuse(
        "thin sheet: " + Fmt(planar) + " of the points lie within inlier_distance_m of one plane",
        used);

  std::string why;
  if (options.method == CompletionMethod::kPrimitive || options.method == CompletionMethod::kAuto) {
    Fit f = BestPrimitive(c, options);
    if (f.ok) {
      f.result.num_used = used;
      return f.result;
    }
    why = f.why;
  }
  // Without a support plane a mirror has only the view ray to stand on
  // (CompleteBySymmetry): auto closes the hull instead.
  const bool hull = options.method == CompletionMethod::kHull ||
                    (options.method == CompletionMethod::kAuto && !c.support);
  if (hull || options.method == CompletionMethod::kSymmetry ||
      options.method == CompletionMethod::kAuto) {
    Fit f = hull ? CompleteByHull(c, options) : CompleteBySymmetry(c, options);
    if (f.ok) {
      f.result.num_used = used;
      f.result.reason = why;
      return f.result;
    }
    why += (why.empty() ? "" : "; ") + f.why;
  }
  return Refuse(why, used);
}

double PrimitiveSurface(const CompletionResult& r, const Eigen::Vector3d& p, Eigen::Vector3d* normal) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (!p.allFinite()) return kInf;
  switch (r.shape) {
    case CompletionShape::kSphere: {
      const Vec3 v = p - r.center_m;
      const double len = v.norm();
      if (!(len > 0)) return kInf;
      *normal = v / len;
      return std::abs(len - r.radius_m);
    }
    case CompletionShape::kCylinder: {
      const Vec3 v = p - r.center_m;
      const double h = v.dot(r.axis);
      const Vec3 radial = v - h * r.axis;
      const double rho = radial.norm(), half = 0.5 * r.length_m;
      // The side (within its length) and the caps (within the radius); outside
      // both, the nearer of the rim's two surfaces.
      const double side = std::hypot(rho - r.radius_m, std::max(0.0, std::abs(h) - half));
      const double cap = std::hypot(std::abs(h) - half, std::max(0.0, rho - r.radius_m));
      if (side <= cap && rho > 0) {
        *normal = radial / rho;
        return side;
      }
      *normal = h >= 0 ? Vec3(r.axis) : Vec3(-r.axis);
      return cap;
    }
    case CompletionShape::kBox: {
      const Vec3 x = r.rotation.transpose() * (p - r.center_m);
      const Vec3 half = 0.5 * r.extent_m;
      double best = kInf;
      for (int k = 0; k < 3; ++k)
        for (const double sign : {1.0, -1.0}) {
          // Distance to the face rectangle sign * x_k = half_k.
          Vec3 q = x;
          q[k] = sign * half[k];
          for (int j = 0; j < 3; ++j)
            if (j != k) q[j] = std::clamp(q[j], -half[j], half[j]);
          const double d = (x - q).norm();
          if (d < best) {
            best = d;
            *normal = sign * r.rotation.col(k);
          }
        }
      return best;
    }
    case CompletionShape::kMirror:
    case CompletionShape::kHull:
    case CompletionShape::kNone:
      break;
  }
  return kInf;
}

MirrorScore ScoreMirrorPlane(PointsView points, NormalsView normals,
                             const Eigen::Vector3d& viewpoint_B,
                             const Eigen::Vector3d& plane_normal, double plane_offset_m,
                             const CompletionOptions& options) {
  options.Validate();
  const double len = plane_normal.norm();
  if (!plane_normal.allFinite() || !(len > 1e-12) || !std::isfinite(plane_offset_m))
    throw std::invalid_argument(
        "ScoreMirrorPlane: plane must have a finite non-zero normal and a finite offset");
  const Cluster c = MakeCluster(points, normals, viewpoint_B, std::nullopt, "ScoreMirrorPlane");
  if (c.size() == 0) return MirrorScore{};
  const RangeImage image(c.p, c.centroid, c.viewpoint, options.visibility_bin_rad);
  std::vector<int> all(std::size_t(c.size()));
  std::iota(all.begin(), all.end(), 0);
  return Score(c, image, all, plane_normal / len, plane_offset_m / len, options);
}

}  // namespace graspeval::perception
