// Normals on the occluding contours (silhouettes) of a single view.
//
// Where a smooth surface turns away from the sensor (the left and right edges
// of a bottle seen from the front) its normal is perpendicular to the viewing
// ray: the occluding-contour property of smooth surfaces. Normals estimated
// from a one-sided neighbourhood there lean towards the sensor (tens of degrees
// on a 4 cm radius seen by a Kinect), which hides the nearly antipodal pairs
// across an object's silhouette. CorrectSilhouetteNormals() finds the
// silhouette points and turns their normals across the viewing ray, leaving
// them at most max_lean_rad towards the sensor:
//
// - organized clouds (depth images, organized PCDs): a valid pixel whose image
//   neighbour is invalid or lies much further from the sensor;
// - unorganized clouds (segmented objects, filtered views): a point whose
//   nearest neighbours, seen from the viewpoint (projected on the plane
//   perpendicular to its viewing ray), leave an angular gap wider than
//   min_gap_rad around it, the point on the rim of the visible surface. Only
//   normals whose component across the ray points into that gap are corrected:
//   at a cut boundary (a segmented object's foot, the far rim of a lid seen
//   from the front) the estimated normal points elsewhere and is kept.
//
// Frames: {B}; the viewpoint in {B}; normals point out of the object.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "graspeval/cloud.hpp"

namespace graspeval::perception {

struct SilhouetteOptions {
  /// Organized clouds: a neighbour (within neighbour_px pixels, 8 directions)
  /// that is invalid or farther from the sensor by more than this fraction of
  /// the pixel's own range marks the pixel as a silhouette pixel (> 0).
  double depth_jump_ratio = 0.03;
  int neighbour_px = 1;  ///< organized: image distance of the neighbours tested, pixels (in [1, 8])
  /// Unorganized clouds: neighbours of the angular-gap test, the point itself
  /// excluded (in [4, 64]).
  int k = 12;
  /// Unorganized clouds: the smallest angular gap between neighbours (seen
  /// from the viewpoint, about the point) that makes the point a rim point,
  /// radians (in (0, 2 pi)). An interior point of a uniformly sampled surface
  /// has gaps of about 2 pi / 6; a point on a straight rim has pi.
  double min_gap_rad = 0.6 * M_PI;
  /// Unorganized clouds: the normal's component across the ray must lie within
  /// this angle of the gap's bisector, radians (in (0, pi)).
  double max_gap_misalignment_rad = M_PI / 3.0;
  /// Unorganized clouds: towards the gap the surface must turn away from the
  /// sensor steeper than this, radians (in [0, pi/2)): the least-squares slope
  /// of the neighbours' offsets along the ray over their offsets towards the
  /// gap. An occluding contour is steep (the surface becomes tangent to the
  /// ray); the cut edge of a segmented object's face seen from the front is
  /// not.
  double min_turn_rad = M_PI / 4.0;
  /// Only normals whose component across the viewing ray is at least this (sin
  /// of the angle to the ray) are corrected: a normal that faces the sensor
  /// gives no direction to turn to. In (0, 1).
  double min_tangential = 0.5;
  /// The largest lean towards the sensor left to a silhouette normal, radians
  /// (in [0, pi/2)): a normal leaning more is turned about the axis
  /// perpendicular to it and its ray until it leans this much. The outermost
  /// sample of a smooth surface is not quite on the contour (on a 3.65 cm
  /// radius seen at 1.1 mm pixel pitch its true normal leans up to 14
  /// degrees), but on real recordings the estimates there lean tens of
  /// degrees, and 0 (perpendicular to the ray) finds the most grasps that hold:
  /// on the shared Kinect floor scene 216 of 2,000 candidates against 7 with
  /// 20 degrees.
  double max_lean_rad = 0.0;
  int num_threads = 0;    ///< OpenMP threads (0 = the default); the result does not depend on it
  void Validate() const;  ///< throws std::invalid_argument naming the bad field
};

struct SilhouetteResult {
  long rim_points = 0;  ///< points found on the silhouette or rim
  long corrected = 0;   ///< normals turned towards perpendicular to their viewing ray
};

/// Corrects the normals of the silhouette points of `cloud` in place (see the
/// file comment). Clouds without normals are left as they are. Throws
/// std::invalid_argument on invalid options, a null cloud or a non-finite
/// viewpoint. Deterministic for any num_threads. Cost: O(N * neighbour_px) on
/// organized clouds; one k-nearest query per candidate point (a normal at
/// least min_tangential across its ray) on unorganized ones.
SilhouetteResult CorrectSilhouetteNormals(Cloud* cloud, const Eigen::Vector3d& viewpoint_B,
                                          const SilhouetteOptions& options = {});

/// Whether a cloud is a single view: the share of its usable points that lie
/// behind other points as seen from `viewpoint_B`, in a virtual range image
/// of about two point spacings a bin (a point is behind when its range exceeds
/// its bin's nearest by more than max(tolerance_m, tolerance_rel * range)).
/// A single view hides almost none of its points (under 0.3% on the shared
/// recordings); a whole object or a fused cloud seen from outside hides about
/// half (0.50 for the shared Stanford bunny scan). 0 for fewer than 2 usable
/// points. Throws std::invalid_argument on a non-finite viewpoint or negative
/// tolerances.
double OccludedFraction(PointsView points, const Eigen::Vector3d& viewpoint_B, double tolerance_m = 0.005,
                        double tolerance_rel = 0.02);

}  // namespace graspeval::perception
