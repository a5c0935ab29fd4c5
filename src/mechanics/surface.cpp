#include "graspeval/mechanics/surface.hpp"

#include <cmath>
#include <stdexcept>

namespace graspeval::mechanics {
namespace {

void CheckPositive(double v, const char* what) {
  if (!std::isfinite(v) || v <= 0.0) {
    throw std::invalid_argument(std::string(what) + " must be > 0 and finite");
  }
}

}  // namespace

ImplicitSurface::ImplicitSurface(const Eigen::Isometry3d& X_BS) : X_BS_(X_BS) {}

double ImplicitSurface::Value(const Eigen::Vector3d& p_B) const {
  return ValueInS(X_BS_.inverse() * p_B);
}

Eigen::Vector3d ImplicitSurface::Gradient(const Eigen::Vector3d& p_B) const {
  // h_B(p) = h_S(X_SB p): grad_B = R_BS grad_S.
  return X_BS_.linear() * GradientInS(X_BS_.inverse() * p_B);
}

Sphere::Sphere(double radius_m, const Eigen::Isometry3d& X_BS)
    : ImplicitSurface(X_BS), radius_m_(radius_m) {
  CheckPositive(radius_m, "Sphere: radius_m");
}
double Sphere::ValueInS(const Eigen::Vector3d& p) const { return p.squaredNorm(); }
Eigen::Vector3d Sphere::GradientInS(const Eigen::Vector3d& p) const { return 2.0 * p; }

Ellipsoid::Ellipsoid(const Eigen::Vector3d& semi_axes_m, const Eigen::Isometry3d& X_BS)
    : ImplicitSurface(X_BS), semi_axes_m_(semi_axes_m) {
  for (int i = 0; i < 3; ++i) CheckPositive(semi_axes_m[i], "Ellipsoid: semi_axes_m");
}
double Ellipsoid::ValueInS(const Eigen::Vector3d& p) const {
  return p.cwiseQuotient(semi_axes_m_).squaredNorm();
}
Eigen::Vector3d Ellipsoid::GradientInS(const Eigen::Vector3d& p) const {
  return 2.0 * p.cwiseQuotient(semi_axes_m_.cwiseProduct(semi_axes_m_));
}

Cylinder::Cylinder(double radius_m, const Eigen::Isometry3d& X_BS)
    : ImplicitSurface(X_BS), radius_m_(radius_m) {
  CheckPositive(radius_m, "Cylinder: radius_m");
}
double Cylinder::ValueInS(const Eigen::Vector3d& p) const {
  return (p.x() * p.x() + p.y() * p.y()) / (radius_m_ * radius_m_);
}
Eigen::Vector3d Cylinder::GradientInS(const Eigen::Vector3d& p) const {
  return Eigen::Vector3d(2.0 * p.x(), 2.0 * p.y(), 0.0) / (radius_m_ * radius_m_);
}

Superquadric::Superquadric(const Eigen::Vector3d& half_sizes_m, double exponent,
                           const Eigen::Isometry3d& X_BS)
    : ImplicitSurface(X_BS), half_sizes_m_(half_sizes_m), exponent_(exponent) {
  for (int i = 0; i < 3; ++i) CheckPositive(half_sizes_m[i], "Superquadric: half_sizes_m");
  if (!(exponent > 0.0 && exponent <= 1.0)) {
    throw std::invalid_argument("Superquadric: exponent must be in (0, 1]");
  }
}
double Superquadric::ValueInS(const Eigen::Vector3d& p) const {
  const double q = 2.0 / exponent_;
  double h = 0.0;
  for (int i = 0; i < 3; ++i) h += std::pow(std::abs(p[i] / half_sizes_m_[i]), q);
  return h;
}
Eigen::Vector3d Superquadric::GradientInS(const Eigen::Vector3d& p) const {
  const double q = 2.0 / exponent_;
  Eigen::Vector3d g;
  for (int i = 0; i < 3; ++i) {
    const double u = p[i] / half_sizes_m_[i];
    g[i] = q * std::pow(std::abs(u), q - 1.0) * (u < 0.0 ? -1.0 : 1.0) / half_sizes_m_[i];
  }
  return g;
}

Eigen::Vector3d InwardNormal(const ImplicitSurface& surface, const Eigen::Vector3d& p_B) {
  const Eigen::Vector3d g = surface.Gradient(p_B);
  const double norm = g.norm();
  if (!std::isfinite(norm) || norm == 0.0) {
    throw std::invalid_argument("InwardNormal: the gradient vanishes at this point");
  }
  return -g / norm;
}

Contact ContactOnSurface(const ImplicitSurface& surface, const Eigen::Vector3d& p_B) {
  Contact c;
  c.position = p_B;
  c.inward_normal = InwardNormal(surface, p_B);
  return c;
}

Eigen::Vector3d SurfacePointAlong(const ImplicitSurface& surface, const Eigen::Vector3d& direction_B) {
  const double norm = direction_B.norm();
  if (!std::isfinite(norm) || norm == 0.0) {
    throw std::invalid_argument("SurfacePointAlong: direction must be finite and non-zero");
  }
  const Eigen::Vector3d d = direction_B / norm;
  const Eigen::Vector3d o = surface.pose().translation();
  const double level = surface.Level();
  double lo = 0.0, hi = 1e-3;
  while (surface.Value(o + hi * d) < level) {
    lo = hi;
    hi *= 2.0;
    if (hi > 1e6) throw std::invalid_argument("SurfacePointAlong: the ray does not meet the surface");
  }
  for (int i = 0; i < 200 && hi - lo > 1e-15 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (surface.Value(o + mid * d) < level ? lo : hi) = mid;
  }
  return o + 0.5 * (lo + hi) * d;
}

Eigen::Vector3d ProjectOntoSurface(const ImplicitSurface& surface, const Eigen::Vector3d& p_B) {
  Eigen::Vector3d p = p_B;
  const double level = surface.Level();
  for (int i = 0; i < 50; ++i) {
    const double r = surface.Value(p) - level;
    if (std::abs(r) <= 1e-12 * level) break;
    const Eigen::Vector3d g = surface.Gradient(p);
    const double g2 = g.squaredNorm();
    if (!(g2 > 0.0)) throw std::invalid_argument("ProjectOntoSurface: the gradient vanishes");
    p -= (r / g2) * g;
  }
  return p;
}

}  // namespace graspeval::mechanics
