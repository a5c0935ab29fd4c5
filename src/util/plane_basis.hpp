// Internal: an orthonormal basis of the plane normal to a unit vector.
#pragma once

#include <cmath>
#include <utility>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace graspeval::internal {

/// (e1, e2) spanning the plane normal to unit n, with (e1, e2, n) right-handed:
/// e1 = a x n normalized (a the x axis, or the y axis when n is near x), e2 = n x e1.
/// The same basis for the same n.
inline std::pair<Eigen::Vector3d, Eigen::Vector3d> PlaneBasis(const Eigen::Vector3d& n) {
  const Eigen::Vector3d a =
      std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d e1 = a.cross(n).normalized();
  return {e1, n.cross(e1)};
}

}  // namespace graspeval::internal
