// Surface normals and curvature, oriented out of the object.
//
// Frames: everything in the cloud frame {B}. Normals are unit vectors that
// point OUT of the object: towards the sensor for a single view, away from
// the interior for fused (object-centred) clouds. Curvature is the surface
// variation lambda0 / (lambda0 + lambda1 + lambda2) of the local covariance
// (0 on a plane, at most 1/3).
#pragma once

#include <optional>

#include <Eigen/Core>

#include "graspeval/cloud.hpp"

namespace graspeval::perception {

enum class NormalMethod {
  kAuto,       ///< kOrganized for organized clouds, else kKnn
  kKnn,        ///< PCA of the k nearest neighbours (the point itself included)
  kRadius,     ///< PCA of the neighbours within radius_m (at least 3 needed)
  kOrganized,  ///< image-space smoothed gradients (box means right/left and below/above each
               ///< pixel, from sliding window sums); organized clouds only
};

enum class NormalOrientation {
  kAuto,       ///< kViewpoint when the viewpoint lies outside the cloud's bounding box, else kOutward
  kViewpoint,  ///< flip each normal towards the viewpoint (single views)
  kOutward,    ///< consistent outward orientation without a viewpoint (fused clouds):
               ///< seeded away from the centroid, propagated over a minimum spanning tree of the
               ///< kNN graph on 1 - |n_i . n_j| (Hoppe et al. 1992), then each smooth region
               ///< (neighbours within 45 degrees) votes: most of it must point away from the
               ///< centroid. Deep concavities (a mug's inner wall) may come out inverted.
  kNone,       ///< leave the sign of the PCA eigenvector as computed
};

struct NormalOptions {
  NormalMethod method = NormalMethod::kAuto;
  /// Neighbours for kKnn (>= 3), the point itself included.
  int k = 30;
  /// kKnn: per point, the k nearest or the scale_selection_factor * k nearest,
  /// whichever neighbourhood has the smaller surface variation: the wider one
  /// where noise dominates (a wider patch averages it out), the k nearest
  /// where curvature or an edge does. On a 5 cm sphere with 1 mm noise the
  /// median error falls from 6.8 to about 3 degrees; on clean surfaces the k
  /// nearest are kept. Costs about scale_selection_factor times the plain kNN.
  bool scale_selection = false;
  int scale_selection_factor = 4;   ///< in [2, 16]
  /// Neighbourhood radius for kRadius, metres (> 0).
  double radius_m = 0.01;
  /// Sensor position in {B}, metres; overrides Cloud::viewpoint. When neither is
  /// set the origin is used (the camera centre of a sensor cloud).
  std::optional<Eigen::Vector3d> viewpoint;
  NormalOrientation orientation = NormalOrientation::kAuto;
  /// kOrganized: half size of the smoothing window, pixels (>= 1); the window is
  /// (2 r + 1) x (2 r + 1) pixels.
  int organized_window_px = 5;
  /// kOrganized: a pixel gets no normal when a neighbouring window's mean depth
  /// differs from its own by more than this fraction of its depth (depth edges).
  double max_depth_change_ratio = 0.02;
  /// kOrganized: pixels whose window holds a depth edge (adjacent pixels
  /// differing by more than max_depth_change_ratio) or an invalid pixel get the
  /// PCA normal of the window pixels within 2 organized_window_px pixel pitches
  /// of them in 3-D (the surface on their own side of the edge) instead of the
  /// window sums, which would mix surfaces there or leave them without a
  /// normal. Object silhouettes are such pixels.
  bool organized_edge_normals = true;
  /// kOutward: neighbours of the orientation graph (>= 2).
  int orientation_graph_k = 10;
  /// Threads (OpenMP); 0 = the OpenMP default.
  int num_threads = 0;

  /// Throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

struct NormalResult {
  Eigen::Matrix3Xd normals;    ///< 3 x size(), unit, outward; NaN columns where none could be estimated
  Eigen::VectorXd curvature;   ///< size(), surface variation; NaN where no normal
  NormalMethod method = NormalMethod::kAuto;              ///< the method used
  NormalOrientation orientation = NormalOrientation::kAuto;  ///< the orientation used
  Eigen::Index num_valid = 0;  ///< points with a finite normal
};

/// Estimates normals and curvature for every point, in input order (NaN points
/// get NaN normals, and so do points beyond 1e9 m of the origin: corrupt values,
/// left out of the neighbour search). Throws std::invalid_argument on bad options (e.g.
/// kOrganized on an unorganized cloud). Complexity: O(N k) expected for kKnn
/// on surface-like data (exact neighbours from a hashed grid), O(N) for
/// kOrganized with O(width) working memory per thread besides the result.
/// The result does not depend on num_threads (up to floating-point rounding
/// of the organized window sums, about 1e-12).
NormalResult EstimateNormals(const Cloud& cloud, const NormalOptions& options = {});

/// Returns a copy of `cloud` with normals and curvature filled in.
Cloud WithNormals(const Cloud& cloud, const NormalOptions& options = {});

/// Orients `normals` (3 x N, NaN columns ignored) in place as `mode` says.
/// `viewpoint` is used by kViewpoint and by kAuto's test.
/// Returns the orientation that was applied (never kAuto).
NormalOrientation OrientNormals(const PointsView& points, Eigen::Matrix3Xd* normals,
                                NormalOrientation mode, const Eigen::Vector3d& viewpoint,
                                int graph_k = 10);

}  // namespace graspeval::perception
