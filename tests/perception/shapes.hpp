// Synthetic shapes with analytic normals for the perception tests.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "graspeval/cloud.hpp"

namespace graspeval::test {

struct Shape {
  Cloud cloud;
  Eigen::Matrix3Xd true_normals;  // outward
};

/// Fibonacci sphere of `n` points, radius r, centre c, Gaussian noise sigma along the radius.
inline Shape Sphere(int n, double r, const Eigen::Vector3d& c, double sigma, unsigned seed = 7) {
  Shape s;
  s.cloud.points.resize(3, n);
  s.true_normals.resize(3, n);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n, rho = std::sqrt(1 - z * z), t = golden * i;
    const Eigen::Vector3d d(rho * std::cos(t), rho * std::sin(t), z);
    s.true_normals.col(i) = d;
    s.cloud.points.col(i) = c + (r + sigma * noise(rng)) * d;
  }
  return s;
}

/// Open cylinder (side only) along z, radius r, height h, centred at c, Gaussian
/// noise sigma along the radius.
inline Shape Cylinder(int rings, int per_ring, double r, double h, const Eigen::Vector3d& c,
                      double sigma = 0.0, unsigned seed = 7) {
  Shape s;
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const int n = rings * per_ring;
  s.cloud.points.resize(3, n);
  s.true_normals.resize(3, n);
  for (int a = 0; a < rings; ++a)
    for (int b = 0; b < per_ring; ++b) {
      const int i = a * per_ring + b;
      const double t = 2 * M_PI * (b + 0.5 * (a % 2)) / per_ring;
      const Eigen::Vector3d d(std::cos(t), std::sin(t), 0);
      s.true_normals.col(i) = d;
      s.cloud.points.col(i) = c + (r + sigma * noise(rng)) * d + Eigen::Vector3d(0, 0, h * (double(a) / (rings - 1) - 0.5));
    }
  return s;
}

/// Angles (degrees) between estimated and true normals over the columns in `use` (all when empty).
inline std::vector<double> AngleErrorsDeg(const Eigen::Matrix3Xd& est, const Eigen::Matrix3Xd& truth,
                                          bool unsigned_angle = false, const std::vector<int>& use = {}) {
  std::vector<double> out;
  auto add = [&](Eigen::Index i) {
    double d = est.col(i).dot(truth.col(i));
    if (unsigned_angle) d = std::abs(d);
    out.push_back(std::acos(std::clamp(d, -1.0, 1.0)) * 180.0 / M_PI);
  };
  if (use.empty()) for (Eigen::Index i = 0; i < est.cols(); ++i) add(i);
  else for (int i : use) add(i);
  return out;
}

inline double Median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Renders a depth image of a sphere in front of a tilted plane, with analytic normals.
inline Cloud RenderScene(int w, int h, Eigen::Matrix3Xd* truth) {
  const double f = 525, cx = w / 2.0 - 0.5, cy = h / 2.0 - 0.5;
  const Eigen::Vector3d centre(0.0, 0.0, 0.8);
  const double radius = 0.12;
  const Eigen::Vector3d pn = Eigen::Vector3d(0.0, -0.5, -1.0).normalized();  // plane normal (towards camera)
  const double pd = -pn.dot(Eigen::Vector3d(0, 0, 1.2));
  Cloud c;
  c.width = w;
  c.height = h;
  c.points.resize(3, w * h);
  c.viewpoint = Eigen::Vector3d::Zero();
  truth->resize(3, w * h);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const Eigen::Vector3d ray = Eigen::Vector3d((u - cx) / f, (v - cy) / f, 1.0);
      const int i = v * w + u;
      // Sphere: |t ray - c|^2 = r^2.
      const double a = ray.squaredNorm(), b = -2 * ray.dot(centre), cc = centre.squaredNorm() - radius * radius;
      const double disc = b * b - 4 * a * cc;
      double t = disc >= 0 ? (-b - std::sqrt(disc)) / (2 * a) : -1;
      if (t > 0) {
        c.points.col(i) = t * ray;
        truth->col(i) = (t * ray - centre).normalized();
      } else {
        t = -pd / pn.dot(ray);
        c.points.col(i) = t * ray;
        truth->col(i) = pn;
      }
      // Quantize depth like a sensor (0.1 mm) to be realistic but exact enough.
      c.points.col(i) *= std::round(c.points(2, i) * 1e4) / 1e4 / c.points(2, i);
    }
  return c;
}

}  // namespace graspeval::test
