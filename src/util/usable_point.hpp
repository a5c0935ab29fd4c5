// Internal: the one rule for a point no stage can use. Header-only, shared by
// every library.
#pragma once

#include <cmath>

#include <Eigen/Core>

namespace graspeval::internal {

/// Coordinates beyond this many metres are treated like non-finite ones by
/// every spatial index and the stages built on them: no sensor or model
/// produces them (a corrupt file does), and squared distances between such
/// points would overflow single-precision arithmetic.
inline constexpr double kMaxCoordinateM = 1e9;

/// Finite and within kMaxCoordinateM on every axis (NaN fails the test).
inline bool UsablePoint(const Eigen::Vector3d& p) {
  return std::abs(p.x()) <= kMaxCoordinateM && std::abs(p.y()) <= kMaxCoordinateM &&
         std::abs(p.z()) <= kMaxCoordinateM;
}

}  // namespace graspeval::internal
