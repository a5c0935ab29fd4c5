// graspeval::pipeline scene preparation: the stage between reading an input
// and ranking grasps on it. One function serves the command-line tool, the
// library examples and the bindings, so that the same input gives the same
// ranking whichever way it comes in.
//
//   cloud (points, optional normals, organized or not)  or  mesh
//     -> viewpoint: PrepareOptions::viewpoint_B, else the cloud's (PCD
//        VIEWPOINT), else the origin of {B} (a camera-frame cloud)
//     -> normals when the input has none: image-space windows on organized
//        clouds (depth-edge pixels kept), kNN PCA otherwise; oriented towards
//        the viewpoint on a single view, outward on a fused cloud
//     -> silhouette normals on single views (perception::CorrectSilhouetteNormals),
//        organized or not
//     -> the support plane (table, floor): the dominant RANSAC plane, accepted
//        when it holds enough of the points and the rest stand on its sensor side
//     -> the collision scene (point grid, or the mesh's BVH)
//
// A single view is a cloud whose viewpoint lies outside the bounding box of its
// points; a viewpoint inside (object-centred fused clouds) gets outward normals
// and no silhouette step. Frames: {B}, SI units; normals point out of the object.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <optional>

#include "graspeval/cloud.hpp"
#include "graspeval/collision/scene.hpp"
#include "graspeval/mesh.hpp"
#include "graspeval/perception/normals.hpp"
#include "graspeval/perception/silhouette.hpp"

namespace graspeval::pipeline {

/// Settings of PrepareScene(). Validate() throws std::invalid_argument naming
/// the first bad field.
struct PrepareOptions {
  /// Sensor position in {B}, metres. Default: the cloud's viewpoint, else the
  /// origin. A viewpoint given here must lie outside the bounding box of the
  /// points (a sensor does not sit inside what it sees).
  std::optional<Eigen::Vector3d> viewpoint_B;
  /// Normal estimation for clouds read without normals. method kAuto:
  /// kOrganized (with organized_edge_normals) on organized clouds, kKnn
  /// (k = 30, with scale selection against noise) otherwise. The viewpoint
  /// field is ignored (viewpoint_B above).
  perception::NormalOptions normals = DefaultNormals();
  static perception::NormalOptions DefaultNormals();
  /// Turn the normals of silhouette points perpendicular to their viewing ray
  /// on single views whose normals were estimated here.
  bool correct_silhouettes = true;
  perception::SilhouetteOptions silhouette;
  /// Look for a support plane (never on meshes).
  bool detect_plane = true;
  double plane_ransac_distance_m = 0.01;  ///< RANSAC inlier distance, metres (> 0)
  /// A detected plane is the support only when at least this fraction of the
  /// finite points are its inliers and the points off it stand on the sensor's
  /// side, so that a segmented object's own face is not taken for a table. In [0, 1].
  double plane_min_inlier_fraction = 0.2;
  /// Points within this height of the support plane are table, not object, for
  /// the collision scene, the sampler and the object clusters; metres (>= 0).
  double plane_band_m = 0.005;
  int mesh_sample_points = 20000;  ///< surface samples of a mesh (the sampler's points, >= 10)
  std::uint64_t seed = 1;          ///< RANSAC and mesh sampling
  void Validate() const;
};

/// Wall times of the steps, seconds.
struct PrepareTimings {
  double normals_s = 0.0;  ///< normal estimation and silhouette correction
  double plane_s = 0.0;
  double scene_s = 0.0;  ///< collision scene
  double total_s = 0.0;
};

/// A scene ready for the Evaluator (Evaluator(const PreparedScene&, ...)).
struct PreparedScene {
  Cloud cloud;                                           ///< points and outward normals in {B}
  std::optional<collision::SupportPlane> support_plane;  ///< the support, when accepted
  std::optional<collision::Scene> scene;                 ///< the collision scene (always set)
  Eigen::Vector3d viewpoint_B = Eigen::Vector3d::Zero();
  bool single_view = false;  ///< viewpoint outside the points' bounding box
  bool from_mesh = false;
  bool normals_estimated = false;  ///< the input had no normals
  long num_points = 0;             ///< finite points
  long silhouette_corrected = 0;   ///< normals turned across their viewing ray
  double plane_band_m = 0.005;     ///< PrepareOptions::plane_band_m
  PrepareTimings timings;
};

/// Prepares a cloud (see the file comment). Throws std::invalid_argument on
/// invalid options, a cloud with fewer than 10 finite points, mismatched
/// normals, or a viewpoint_B inside the points' bounding box.
PreparedScene PrepareScene(Cloud cloud, const PrepareOptions& options = {});

/// Prepares a mesh: options.mesh_sample_points surface samples with the face
/// normals (the sampler's points), no plane, the mesh's BVH for collisions.
/// Throws std::invalid_argument on an empty or invalid mesh or invalid options.
PreparedScene PrepareScene(const Mesh& mesh, const PrepareOptions& options = {});

}  // namespace graspeval::pipeline
