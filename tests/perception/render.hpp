// Rendered single views of convex solids on a table, with analytic normals and
// signed distances, for the shape-completion tests and benchmarks.
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <vector>
#include <utility>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "graspeval/perception/completion.hpp"

namespace graspeval::test {

using Vec3 = Eigen::Vector3d;
using perception::SupportPlane;

// A ray hit on a solid in the world frame {W} (z up, table z = 0).
struct Hit {
  double t = -1;               // ray parameter, < 0 for a miss
  Vec3 normal = Vec3::Zero();  // outward
};

// A convex solid in {W}: ray intersection and signed distance (negative inside).
struct Solid {
  std::function<Hit(const Vec3& o, const Vec3& d)> intersect;
  std::function<double(const Vec3& p)> sdf;
  Vec3 centre;
};

// An ellipsoid with semi-axes `a` along x, y, z of {W}, centred at `c`. Its
// sdf is the first-order estimate (exact on the surface, within a few percent
// of the distance nearby).
inline Solid Ellipsoid(const Vec3& a, const Vec3& c) {
  Solid s;
  s.centre = c;
  s.intersect = [a, c](const Vec3& o, const Vec3& d) {
    // In the unit-sphere space x / a.
    const Vec3 oo = (o - c).cwiseQuotient(a), dd = d.cwiseQuotient(a);
    const double A = dd.squaredNorm(), B = 2 * oo.dot(dd), C = oo.squaredNorm() - 1, disc = B * B - 4 * A * C;
    Hit h;
    if (disc < 0) return h;
    for (double t : {(-B - std::sqrt(disc)) / (2 * A), (-B + std::sqrt(disc)) / (2 * A)}) {
      if (t <= 1e-9) continue;
      const Vec3 p = o + t * d - c;
      h = Hit{t, p.cwiseQuotient(a.cwiseProduct(a)).normalized()};
      break;
    }
    return h;
  };
  s.sdf = [a, c](const Vec3& p) {
    const Vec3 q = p - c;
    const double k0 = q.cwiseQuotient(a).norm(), k1 = q.cwiseQuotient(a.cwiseProduct(a)).norm();
    return k1 > 0 ? k0 * (k0 - 1) / k1 : -a.minCoeff();
  };
  return s;
}

inline Solid Cylinder(double r, double h) {
  Solid s;
  s.centre = Vec3(0, 0, h / 2);
  s.intersect = [r, h](const Vec3& o, const Vec3& d) {
    Hit best;
    auto take = [&](double t, const Vec3& n) {
      if (t > 1e-9 && (best.t < 0 || t < best.t)) best = Hit{t, n};
    };
    const double a = d.x() * d.x() + d.y() * d.y(), b = 2 * (o.x() * d.x() + o.y() * d.y()),
                 c = o.x() * o.x() + o.y() * o.y() - r * r;
    const double disc = b * b - 4 * a * c;
    if (a > 0 && disc >= 0)
      for (double t : {(-b - std::sqrt(disc)) / (2 * a), (-b + std::sqrt(disc)) / (2 * a)}) {
        const Vec3 p = o + t * d;
        if (p.z() >= 0 && p.z() <= h) take(t, Vec3(p.x(), p.y(), 0).normalized());
      }
    for (double zc : {0.0, h}) {
      if (std::abs(d.z()) < 1e-12) continue;
      const double t = (zc - o.z()) / d.z();
      const Vec3 p = o + t * d;
      if (p.head<2>().norm() <= r) take(t, Vec3(0, 0, zc > 0 ? 1 : -1));
    }
    return best;
  };
  s.sdf = [r, h](const Vec3& p) {
    const double dr = p.head<2>().norm() - r, dz = std::abs(p.z() - h / 2) - h / 2;
    return std::min(std::max(dr, dz), 0.0) + std::hypot(std::max(dr, 0.0), std::max(dz, 0.0));
  };
  return s;
}

// Box with edge lengths `size`, bottom face on the table, turned by `yaw` about z.
inline Solid Box(const Vec3& size, double yaw) {
  Solid s;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
  const Vec3 c(0, 0, size.z() / 2), half = size / 2;
  s.centre = c;
  s.intersect = [R, c, half](const Vec3& o_w, const Vec3& d_w) {
    const Vec3 o = R.transpose() * (o_w - c), d = R.transpose() * d_w;
    double t0 = -1e9, t1 = 1e9;
    int axis = -1;
    double sign = 0;
    for (int k = 0; k < 3; ++k) {
      if (std::abs(d[k]) < 1e-12) {
        if (std::abs(o[k]) > half[k]) return Hit{};
        continue;
      }
      double a = (-half[k] - o[k]) / d[k], b = (half[k] - o[k]) / d[k];
      const double enter_sign = d[k] > 0 ? -1 : 1;
      if (a > b) std::swap(a, b);
      if (a > t0) {
        t0 = a;
        axis = k;
        sign = enter_sign;
      }
      t1 = std::min(t1, b);
    }
    if (t0 > t1 || t0 <= 0 || axis < 0) return Hit{};
    Vec3 n = Vec3::Zero();
    n[axis] = sign;
    return Hit{t0, R * n};
  };
  s.sdf = [R, c, half](const Vec3& p_w) {
    const Vec3 q = (R.transpose() * (p_w - c)).cwiseAbs() - half;
    return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
  };
  return s;
}

// The convex solid n_i . p <= d_i over all planes (n_i unit, outward), with
// `centre` inside. Its sdf is max_i (n_i . p - d_i): exact inside and on the
// faces, a lower bound beyond edges and corners.
inline Solid Polyhedron(const std::vector<std::pair<Vec3, double>>& planes, const Vec3& centre) {
  Solid s;
  s.centre = centre;
  s.intersect = [planes](const Vec3& o, const Vec3& d) {
    double t0 = -1e9, t1 = 1e9;
    Vec3 normal = Vec3::Zero();
    for (const auto& [n, off] : planes) {
      const double dn = n.dot(d), gap = off - n.dot(o);  // n.(o + t d) <= off
      if (std::abs(dn) < 1e-12) {
        if (gap < 0) return Hit{};
        continue;
      }
      const double t = gap / dn;
      if (dn < 0) {  // entering
        if (t > t0) {
          t0 = t;
          normal = n;
        }
      } else {
        t1 = std::min(t1, t);
      }
    }
    if (t0 > t1 || t0 <= 0) return Hit{};
    return Hit{t0, normal};
  };
  s.sdf = [planes](const Vec3& p) {
    double m = -1e9;
    for (const auto& [n, off] : planes) m = std::max(m, n.dot(p) - off);
    return m;
  };
  return s;
}

inline Solid Sphere(double r, const Vec3& c) {
  Solid s;
  s.centre = c;
  s.intersect = [r, c](const Vec3& o, const Vec3& d) {
    const Vec3 oc = o - c;
    const double b = oc.dot(d), cc = oc.squaredNorm() - r * r, disc = b * b - cc;  // |d| = 1
    if (disc < 0) return Hit{};
    const double t = -b - std::sqrt(disc);
    if (t <= 0) return Hit{};
    return Hit{t, (o + t * d - c).normalized()};
  };
  s.sdf = [r, c](const Vec3& p) { return (p - c).norm() - r; };
  return s;
}

// One rendered view: points and analytic outward normals in the camera's
// optical frame {B} (the camera at the origin), plus the frames to go back.
struct View {
  Eigen::Matrix3Xd points, normals;
  Eigen::Matrix3d R_WB;  // columns: camera x right, y down, z forward in {W}
  Vec3 p_WB;             // camera position in {W}
  SupportPlane support;  // the table in {B}

  Vec3 ToWorld(const Vec3& p_B) const { return R_WB * p_B + p_WB; }
  Vec3 DirToWorld(const Vec3& n_B) const { return R_WB * n_B; }
};

// A 640 x 480 camera (f = 525 px) `distance_m` from `target`, `elevation_deg`
// above the table, at azimuth `azimuth_deg`; depth noise sigma along the ray.
inline View Render(const Solid& solid, const Vec3& target, double distance_m, double elevation_deg,
                   double azimuth_deg, double sigma_m = 0.0, unsigned seed = 11) {
  const double el = elevation_deg * M_PI / 180, az = azimuth_deg * M_PI / 180;
  View v;
  v.p_WB = target + distance_m * Vec3(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                                      std::sin(el));
  const Vec3 z = (target - v.p_WB).normalized();
  const Vec3 y = (z.dot(Vec3::UnitZ()) * z - Vec3::UnitZ()).normalized();  // down in the image
  const Vec3 x = y.cross(z);
  v.R_WB.col(0) = x;
  v.R_WB.col(1) = y;
  v.R_WB.col(2) = z;
  v.support.normal = v.R_WB.transpose() * Vec3::UnitZ();
  v.support.offset_m = -v.p_WB.z();  // z_W . (R p_B + p_WB) = 0
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<Vec3> pts, nrm;
  const double f = 525, cx = 319.5, cy = 239.5;
  for (int row = 0; row < 480; ++row)
    for (int col = 0; col < 640; ++col) {
      const Vec3 ray_B = Vec3((col - cx) / f, (row - cy) / f, 1).normalized();
      const Hit hit = solid.intersect(v.p_WB, v.R_WB * ray_B);
      if (hit.t < 0) continue;
      pts.push_back((hit.t + sigma_m * noise(rng)) * ray_B);
      nrm.push_back(v.R_WB.transpose() * hit.normal);
    }
  v.points.resize(3, Eigen::Index(pts.size()));
  v.normals.resize(3, Eigen::Index(nrm.size()));
  for (std::size_t i = 0; i < pts.size(); ++i) {
    v.points.col(Eigen::Index(i)) = pts[i];
    v.normals.col(Eigen::Index(i)) = nrm[i];
  }
  return v;
}

}  // namespace graspeval::test
