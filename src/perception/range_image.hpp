// A virtual range image of points seen from a viewpoint: the minimum range
// per angular bin of a gnomonic projection about the view ray to the points'
// centroid. Used by the mirror completion's visibility score and by the
// single-view test (OccludedFraction).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace graspeval::perception::internal {

class RangeImage {
 public:
  enum Class { kFront, kOutside, kCoincident, kBehind };

  /// `points` 3 x n (finite), `centroid` their mean. bin_rad <= 0 picks about
  /// two point spacings: 1.5 sqrt(silhouette box area / n), which gives
  /// roughly 3-4 points a bin.
  RangeImage(const Eigen::Matrix3Xd& points, const Eigen::Vector3d& centroid, const Eigen::Vector3d& viewpoint,
             double bin_rad)
      : v_(viewpoint) {
    z_ = (centroid - v_).normalized();
    const Eigen::Vector3d e = std::abs(z_.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
    x_ = z_.cross(e).normalized();
    y_ = z_.cross(x_);
    const Eigen::Index n = points.cols();
    std::vector<double> u(static_cast<std::size_t>(n)), w(static_cast<std::size_t>(n));
    double u0 = std::numeric_limits<double>::infinity(), u1 = -u0, w0 = u0, w1 = -u0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Vector3d d = points.col(i) - v_;
      const double dz = std::max(d.dot(z_), 1e-12);
      u[std::size_t(i)] = d.dot(x_) / dz;
      w[std::size_t(i)] = d.dot(y_) / dz;
      u0 = std::min(u0, u[std::size_t(i)]);
      u1 = std::max(u1, u[std::size_t(i)]);
      w0 = std::min(w0, w[std::size_t(i)]);
      w1 = std::max(w1, w[std::size_t(i)]);
    }
    bin_ = bin_rad > 0 ? bin_rad
                       : 1.5 * std::sqrt(std::max((u1 - u0) * (w1 - w0), 1e-12) / double(std::max<Eigen::Index>(n, 1)));
    bin_ = std::max(bin_, std::max(u1 - u0, w1 - w0) / 1024);  // bounded image size
    const int margin = 2;
    u0_ = u0 - margin * bin_;
    w0_ = w0 - margin * bin_;
    cols_ = int(std::ceil((u1 - u0) / bin_)) + 2 * margin + 1;
    rows_ = int(std::ceil((w1 - w0) / bin_)) + 2 * margin + 1;
    const float inf = std::numeric_limits<float>::infinity();
    min_.assign(std::size_t(cols_) * std::size_t(rows_), inf);
    for (Eigen::Index i = 0; i < n; ++i) {
      const int b = Bin(u[std::size_t(i)], w[std::size_t(i)]);
      if (b >= 0) min_[std::size_t(b)] = std::min(min_[std::size_t(b)], float((points.col(i) - v_).norm()));
    }
    // Bins left empty inside the silhouette by sparse sampling take their
    // neighbours' minimum; only bins with no observed neighbour are outside.
    near_ = min_;
    for (int r = 0; r < rows_; ++r)
      for (int q = 0; q < cols_; ++q) {
        float m = inf;
        for (int dr = -1; dr <= 1; ++dr)
          for (int dq = -1; dq <= 1; ++dq) {
            const int rr = r + dr, qq = q + dq;
            if (rr >= 0 && rr < rows_ && qq >= 0 && qq < cols_) m = std::min(m, min_[std::size_t(rr * cols_ + qq)]);
          }
        near_[std::size_t(r * cols_ + q)] = m;
      }
  }

  /// Where q lies against the imaged surface along its ray: in front of it,
  /// behind it (by *behind_m), within tol of it, or outside the image.
  Class Classify(const Eigen::Vector3d& q, double tol, double* behind_m) const {
    *behind_m = 0;
    const Eigen::Vector3d d = q - v_;
    const double dz = d.dot(z_);
    if (!(dz > 1e-9)) return kOutside;
    const int b = Bin(d.dot(x_) / dz, d.dot(y_) / dz);
    if (b < 0) return kOutside;
    const float own = min_[std::size_t(b)];
    const double ref = std::isfinite(own) ? double(own) : double(near_[std::size_t(b)]);
    if (!std::isfinite(ref)) return kOutside;
    const double range = d.norm();
    if (range < ref - tol) return kFront;
    if (range > ref + tol) {
      *behind_m = range - ref;
      return kBehind;
    }
    return kCoincident;
  }

 private:
  int Bin(double u, double w) const {
    const double fu = (u - u0_) / bin_, fw = (w - w0_) / bin_;
    if (!(fu >= 0 && fw >= 0 && fu < cols_ && fw < rows_)) return -1;
    return int(fw) * cols_ + int(fu);
  }

  Eigen::Vector3d v_, x_, y_, z_;
  double bin_ = 0, u0_ = 0, w0_ = 0;
  int cols_ = 0, rows_ = 0;
  std::vector<float> min_, near_;
};

}  // namespace graspeval::perception::internal
