// The surface a scene stands on (table, floor, tote bottom), shared by the
// perception, collision and pipeline stages.
#pragma once

#include <Eigen/Core>

namespace graspeval {

/// The support plane {p : n . p = d} in {B}. n is a unit normal pointing to the
/// free side (up, towards the sensor); the solid (table, floor) is n . p < d.
struct SupportPlane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< unit, towards free space
  double offset_m = 0.0;                              ///< d, metres
  /// Signed height of p_B above the plane, metres (negative below).
  double Height(const Eigen::Vector3d& p_B) const { return normal.dot(p_B) - offset_m; }
  /// The one table test of every stage: p_B lies on the support (within the
  /// plane band above it, band_m >= 0) or below it. Such points belong to the
  /// support, not to an object; collisions treat the half-space below the
  /// plane as solid instead.
  bool OnOrBelow(const Eigen::Vector3d& p_B, double band_m) const { return Height(p_B) <= band_m; }
};

}  // namespace graspeval
