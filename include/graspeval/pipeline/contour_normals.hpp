// Normals on occluding contours of an organized single view (the organized
// case of perception::CorrectSilhouetteNormals, which also handles unorganized
// clouds).
//
// Where a smooth surface turns away from the sensor (the left and right edges of
// a bottle seen from the front) its normal is perpendicular to the viewing ray:
// the occluding-contour property of smooth surfaces. Normals estimated from a
// one-sided neighbourhood there lean towards the sensor (tens of degrees on a
// 4 cm radius seen by a Kinect), which hides the nearly antipodal pairs across
// an object's silhouette. CorrectContourNormals() finds the contour pixels of
// an organized cloud (a valid pixel whose image neighbour is invalid or lies
// much further away) and removes the view-ray component of their normals.
//
// Frames: {B}, the viewpoint in {B}; normals point out of the object.
#pragma once

#include <Eigen/Core>

#include "graspeval/cloud.hpp"

namespace graspeval::pipeline {

struct ContourNormalOptions {
  /// A neighbour (within neighbour_px pixels, 8 directions) that is invalid or
  /// farther from the sensor by more than this fraction of the pixel's own
  /// range marks the pixel as a contour pixel (> 0).
  double depth_jump_ratio = 0.03;
  int neighbour_px = 1;            ///< image distance of the neighbours tested, pixels (>= 1, <= 8)
  /// Only normals whose component across the viewing ray is at least this
  /// (sin of the angle to the ray) are corrected: a normal that faces the
  /// sensor gives no direction to turn to. In (0, 1).
  double min_tangential = 0.5;
  void Validate() const;           ///< throws std::invalid_argument naming the bad field
};

/// Corrects the normals of `cloud`'s contour pixels in place (see the file
/// comment) and returns how many were changed. Clouds that are not organized or
/// have no normals are left as they are (returns 0). Throws
/// std::invalid_argument on invalid options or a non-finite viewpoint.
/// Cost: O(width * height * neighbour_px).
int CorrectContourNormals(Cloud* cloud, const Eigen::Vector3d& viewpoint_B, const ContourNormalOptions& options = {});

}  // namespace graspeval::pipeline
