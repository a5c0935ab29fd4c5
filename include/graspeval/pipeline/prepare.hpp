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
//        (below it counts only under its inliers' footprint)
//     -> shape completion on single views: each object cluster (points off the
//        plane band, Euclidean clusters) gets its hidden side from a fitted
//        primitive or a visibility-checked mirror (perception::CompleteCluster);
//        the generated points follow the sensor's points in the cloud, flagged
//        observed = 0, so they are contact surface for the sampler and
//        obstacles for the collision checks
//     -> the collision scene (point grid, or the mesh's BVH)
//
// A single view is a cloud whose viewpoint lies outside the bounding box of its
// points and, when unorganized, whose points do not hide one another as seen
// from it (perception::OccludedFraction at most max_occluded_fraction). Other
// clouds are fused (object-centred, or whole objects seen from outside, such
// as a scan merged from all sides): outward normals, no silhouette step, no
// completion, and approaches from all round. File normals of a fused cloud
// that all face the viewpoint (oriented towards it, PCL's default) would point
// into the object on its far side: they are oriented outward again. A fused
// cloud whose outward normals share one direction is a one-sided scan saved
// without its sensor position: the viewpoint is inferred along their mean
// (infer_viewpoint_min_normal_resultant). On a single view whose file normals
// mostly face away from the sensor, each is turned towards it.
// Frames: {B}, SI units; normals point out of the object.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "graspeval/cloud.hpp"
#include "graspeval/collision/scene.hpp"
#include "graspeval/mesh.hpp"
#include "graspeval/perception/completion.hpp"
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
  /// An unorganized cloud whose viewpoint lies outside its bounding box is a
  /// single view unless more than this share of its points lies behind others
  /// as seen from the viewpoint (perception::OccludedFraction; single views
  /// hide under 1%, whole objects about half), in [0, 1].
  double max_occluded_fraction = 0.25;
  /// A fused cloud with normals (from the file or estimated outward) whose
  /// unit normals' mean has at least this length is an open surface, a scan
  /// of one side: over a closed surface outward normals cancel (the integral
  /// of n dA over it is zero), while one view's normals share the direction
  /// towards the sensor (the shared bunny scan: 0.71). With no viewpoint given
  /// here, the sensor is then placed inferred_viewpoint_distance_m beyond
  /// the points along that mean, and the cloud is a single view when its
  /// points do not hide one another from there (max_occluded_fraction;
  /// viewpoint_inferred). A scan saved with PCL's default VIEWPOINT (the
  /// origin, often inside or under the object) is then read as what it is.
  /// In (0, 1]; 1 turns the inference off in practice.
  double infer_viewpoint_min_normal_resultant = 0.5;
  /// Distance of an inferred viewpoint beyond the points' bounding box along
  /// the mean normal, metres (> 0).
  double inferred_viewpoint_distance_m = 1.0;
  /// Look for a support plane (never on meshes).
  bool detect_plane = true;
  double plane_ransac_distance_m = 0.01;  ///< RANSAC inlier distance, metres (> 0)
  /// A detected plane is the support only when at least this fraction of the
  /// finite points are its inliers and the points off it stand on the sensor's
  /// side, so that a segmented object's own face is not taken for a table. In [0, 1].
  double plane_min_inlier_fraction = 0.2;
  /// ... and when at least this share of its inliers that have normals have
  /// one within 25 degrees of the plane's: a table's points are flat, while
  /// the 1 cm band of a plane through a curved object (a scan of a bunny, a
  /// slab tangent to a can) holds normals of every direction. Measured: the
  /// Kinect floor 0.97; the bunny scan's best plane 0.22, the Krylon can's
  /// 0.32. Clouds without normals skip the test. In [0, 1].
  double plane_min_normal_agreement = 0.5;
  /// Points within this height of the support plane are table, not object, for
  /// the collision scene, the sampler and the object clusters; metres (>= 0).
  double plane_band_m = 0.005;
  /// Shape completion of each object cluster on single views (never on meshes
  /// or fused clouds). completion.method kNone turns it off; the default kAuto
  /// takes a fitted primitive when one is accepted, else a mirror, else
  /// nothing. completion.seed is replaced by `seed`.
  perception::CompletionOptions completion;
  /// Object clusters for the completion: points off the plane band within
  /// this distance are one object, metres (> 0; the Evaluator's default).
  double cluster_tolerance_m = 0.01;
  /// Clusters whose bounding-box diagonal exceeds this are not completed
  /// (walls, tote sides, background), metres (> 0).
  double max_completed_extent_m = 0.4;
  /// Normals estimated here at observed points on an accepted primitive
  /// (within completion.inlier_distance_m of its surface) become the
  /// primitive's: at a box's edges estimated normals blend two faces, and a
  /// pinch across an edge would look antipodal.
  bool snap_normals_to_primitives = true;
  int num_threads = 1;             ///< clusters completed in parallel (>= 1, <= 256)
  int mesh_sample_points = 20000;  ///< surface samples of a mesh (the sampler's points, >= 10)
  std::uint64_t seed = 1;          ///< RANSAC, completion and mesh sampling
  void Validate() const;
};

/// Wall times of the steps, seconds.
struct PrepareTimings {
  double normals_s = 0.0;  ///< normal estimation and silhouette correction
  double plane_s = 0.0;
  double completion_s = 0.0;  ///< clustering and shape completion (wall time)
  double scene_s = 0.0;       ///< collision scene
  double total_s = 0.0;
};

/// The completion of one object cluster.
struct CompletedObject {
  int cluster = -1;           ///< label among the preparation's clusters (by grid order)
  long num_points = 0;        ///< its observed points
  Eigen::Vector3d centroid_m = Eigen::Vector3d::Zero();  ///< of its observed points, {B}
  /// The fit (shape, parameters, reason); points and normals moved into the
  /// cloud: columns [first_inferred, first_inferred + num_inferred).
  perception::CompletionResult result;
  long first_inferred = 0;
  long num_inferred = 0;
};

/// The colour of completed (generated) points in PreparedScene::cloud.colors
/// when the input has colours: a light blue no recording is likely to show
/// much of, the colour the pictures draw inferred points in.
inline const Eigen::Matrix<std::uint8_t, 3, 1> kInferredColor(90, 150, 255);

/// A scene ready for the Evaluator (Evaluator(const PreparedScene&, ...)).
struct PreparedScene {
  /// Points and outward normals in {B}: the input's points first, then the
  /// completed ones (an organized input stays organized only when nothing
  /// was added). Colours, when the input has them, are kInferredColor on the
  /// completed points.
  Cloud cloud;
  /// Per point of `cloud`: 1 seen by the sensor (or sampled from the mesh),
  /// 0 generated by the shape completion.
  std::vector<std::uint8_t> observed;
  long num_inferred = 0;  ///< points with observed 0
  long normals_snapped = 0;  ///< observed points given their primitive's normal (snap_normals_to_primitives)
  /// The clusters the completion was tried on (at least completion.min_points
  /// points, at most max_completed_extent_m across), accepted or refused.
  std::vector<CompletedObject> completions;
  std::optional<collision::SupportPlane> support_plane;  ///< the support, when accepted
  std::optional<collision::Scene> scene;                 ///< the collision scene (always set)
  Eigen::Vector3d viewpoint_B = Eigen::Vector3d::Zero();
  bool single_view = false;  ///< viewpoint outside the points' bounding box, and not `fused` below
  /// Viewpoint outside the bounding box, but the points hide more than
  /// max_occluded_fraction of themselves from it: a fused or whole-object
  /// cloud (the Evaluator then spreads approaches all round).
  bool fused = false;
  /// perception::OccludedFraction of an unorganized cloud whose viewpoint lies
  /// outside its bounding box; NaN when not measured.
  double occluded_fraction = std::numeric_limits<double>::quiet_NaN();
  /// The input's normals all faced the viewpoint on a fused cloud and were
  /// oriented outward (perception::OrientNormals, kOutward), or, on a single
  /// view with a given or recorded viewpoint, most faced away from it and
  /// each was turned towards it (what the sensor saw faces the sensor).
  bool normals_reoriented = false;
  /// viewpoint_B was inferred from the normals of a fused-looking open
  /// surface (PrepareOptions::infer_viewpoint_min_normal_resultant).
  bool viewpoint_inferred = false;
  bool from_mesh = false;
  bool normals_estimated = false;  ///< the input had no normals
  long num_points = 0;             ///< finite points
  long silhouette_corrected = 0;   ///< normals turned across their viewing ray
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
