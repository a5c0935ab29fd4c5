// Shape completion of one object cluster seen from a single viewpoint.
//
// A single view shows only the side of an object facing the sensor. This stage
// proposes the unseen (hidden) surface of ONE cluster, either from a fitted
// primitive (cylinder, box, sphere) or by mirroring the observed points about a
// symmetry plane checked against what the sensor saw (after Bohg et al. 2011,
// "Mind the gap - robotic grasping under incomplete observation").
//
// Frames and units: everything in the cloud frame {B}, metres, radians. Input
// normals point OUT of the object (towards the sensor, as EstimateNormals gives
// them for a single view); generated normals are outward unit vectors too.
// The result holds the generated hidden surface only, never the observed
// points, so a caller can keep the two apart (observed vs inferred contacts).
//
// Errors: bad arguments (options, sizes, a non-finite viewpoint or support
// plane) throw std::invalid_argument; a cluster that cannot be completed is a
// result with shape kNone and a reason, never an exception.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "graspeval/cloud.hpp"
#include "graspeval/perception/preprocess.hpp"
#include "graspeval/support_plane.hpp"

namespace graspeval::perception {

enum class CompletionMethod {
  kNone,       ///< no completion (the result is kNone, reason "completion disabled")
  kPrimitive,  ///< the best of cylinder, box and sphere that passes the acceptance tests
  kSymmetry,   ///< mirror about the best visibility-consistent plane
  kAuto,       ///< kPrimitive when one fits, else kSymmetry (with a support plane) or kHull (without)
  kHull,       ///< the hidden side of the observed points' convex hull
};

enum class CompletionShape {
  kNone,      ///< nothing generated; CompletionResult::reason says why
  kCylinder,  ///< center_m, axis, radius_m, length_m
  kBox,       ///< center_m, rotation, extent_m
  kSphere,    ///< center_m, radius_m
  kMirror,    ///< mirror_normal, mirror_offset_m
  kHull,      ///< the convex hull of the observed points, its hidden facets sampled
};

/// "none", "cylinder", "box", "sphere", "mirror", "hull".
const char* ToString(CompletionShape shape);
/// "none", "primitive", "symmetry", "auto", "hull".
const char* ToString(CompletionMethod method);

/// The surface the object stands on, in {B}: {p : normal . p = offset_m}, with
/// `normal` pointing to the free side (graspeval/support_plane.hpp). For
/// CompleteCluster `normal` need not be unit length (it is normalised, offset_m
/// scaled with it) but must be finite and non-zero.
using SupportPlane = graspeval::SupportPlane;

/// The support plane of DetectDominantPlane's result (normal . p + offset_m = 0
/// there), which must have found a plane; throws std::invalid_argument otherwise.
SupportPlane SupportFromPlaneResult(const PlaneResult& plane);

struct CompletionOptions {
  CompletionMethod method = CompletionMethod::kAuto;

  // --- shared --------------------------------------------------------------
  /// A point belongs to a fitted surface when it is within this distance of it,
  /// metres (> 0). Also the RANSAC threshold. About 3 sensor noise sigmas.
  double inlier_distance_m = 0.003;
  /// A primitive is accepted when it explains at least this share of the usable
  /// points, in (0, 1].
  double min_inlier_fraction = 0.8;
  /// ... except a box without a support plane (a segmented object), which
  /// needs this share, in (0, 1]. Two square planar faces holding most of the
  /// points seldom arise by chance, and real boxes carry what a box does not
  /// explain: gable tops, flaps, bulging faces (the shared milk carton's box
  /// explains 0.71 of its points, its gable top holds 16%). Without a support
  /// plane `kAuto` has no mirror to fall back on, so the choice is this box or
  /// nothing; with one, the visibility-checked mirror is the fallback and the
  /// box needs min_inlier_fraction (on the truth benchmark's cracker box a
  /// loose box on one more view cost 0.005 of precision).
  double min_box_inlier_fraction_no_support = 0.65;
  /// ... and the RMS distance of the explained points to it is at most this,
  /// metres (> 0).
  double max_rms_m = 0.002;
  /// Fewer usable points (finite point and normal) than this: refused (>= 10).
  int min_points = 100;
  /// Spacing of the generated primitive surface points, metres (> 0).
  double point_spacing_m = 0.003;
  /// Seed of every random choice (subsets, RANSAC samples). The same input,
  /// options and seed give the same result, bit for bit.
  std::uint64_t seed = 1;
  /// A cluster with at least this share of its points within inlier_distance_m
  /// of its least-squares plane is a thin sheet and refused, in (0, 1]: a flat
  /// patch says nothing about what is behind it.
  double sheet_fraction = 0.95;
  /// A generated point whose outward normal faces the sensor is still emitted
  /// when no observed point lies within this distance (the part was occluded
  /// or out of view), metres (> 0). Back-facing points are always emitted.
  double occlusion_gap_m = 0.01;

  // --- primitives ----------------------------------------------------------
  /// RANSAC runs on a seeded random subset of at most this many points (>= 50);
  /// acceptance is judged on all points.
  int max_fit_points = 600;
  /// RANSAC hypotheses per model, at most (>= 1). RANSAC stops earlier once
  /// the best model is found with probability 0.999.
  int max_iterations = 100;
  /// Weight of the normal's angular distance (radians) against the point
  /// distance (metres) in the cylinder RANSAC, in [0, 1). (Sphere and box
  /// faces are sampled on points alone; normals enter their acceptance.)
  double normal_distance_weight = 0.02;
  /// A point counts for a surface only when its normal is within this angle of
  /// the surface's outward normal, radians in (0, pi/2].
  double max_normal_angle_rad = 1.0;
  /// A cylinder's side points must cover at least this arc of its
  /// circumference, radians in [0, 2 pi] (one view sees about pi; a large
  /// radius fitted to a gently curved patch covers a few degrees).
  double min_cylinder_arc_rad = 1.5;
  /// A standing cylinder's radius and the axis position across the view come
  /// from its silhouette: the two extreme rays from the viewpoint past the
  /// observed points, about the axis, are tangent to the side, which fixes the
  /// radius and the axis up to its distance from the viewpoint; only that
  /// distance is fitted to the side points. Real cans are not round to a
  /// millimetre, and a free circle fitted to the visible half turns a
  /// flattened front into a larger radius and an axis pushed back (the YCB
  /// soup can's front is 2 mm flatter than its sides on two of the truth
  /// benchmark's views: radius 35.6 mm for 33.9 mm, the completed back wall
  /// 5 mm out); its width across the view is still its diameter there. Depth
  /// noise moves a point along its ray, so the silhouette's angles are free
  /// of it. False: the free fit.
  bool cylinder_from_silhouette = true;
  /// ... unless an extreme ray misses the free fit's tangent by more than this
  /// share of its radius, in (0, 1]: an occluder or a neighbour cutting or
  /// widening the silhouette (the soup can's views: at most 0.08).
  double max_silhouette_gap = 0.15;
  /// Cylinder and sphere radius limits, metres (0 < min < max).
  double min_radius_m = 0.005;
  double max_radius_m = 0.15;
  /// With a support plane: a cylinder axis within this angle of the plane
  /// normal stands (its bottom is put on the plane), within this angle of the
  /// plane lies; otherwise the cylinder is rejected. Box faces must be within
  /// it of the plane too. Also the tolerance of the box's perpendicular faces.
  /// Radians in (0, pi/4].
  double max_axis_angle_rad = 0.1745;
  /// A box face counts as observed when it holds at least this share of the
  /// points, in (0, 1). A box needs two observed faces.
  double min_face_fraction = 0.05;

  // --- symmetry ------------------------------------------------------------
  /// Plane orientations tried over 180 degrees about the support normal (>= 1).
  /// Without a support plane only the plane perpendicular to the mean view ray
  /// is tried.
  int symmetry_orientations = 12;
  /// Step of the plane offsets tried, metres (> 0). The coarse search tries
  /// offsets 3 steps apart over the observed points' 2nd to 98th percentile
  /// along the plane normal, then refines (angle, offset in steps), and takes
  /// the middle of the fewest-violation offsets within 3 steps (a third of a
  /// step apart, scored on all points).
  double symmetry_offset_step_m = 0.003;
  /// Angular bin of the virtual range image, radians (>= 0; 0 = about two
  /// point spacings, from the observed density).
  double visibility_bin_rad = 0.0;
  /// A mirrored point more than this in front of the observed surface in its
  /// bin (closer to the sensor) is in seen free space, metres (> 0).
  double visibility_tolerance_m = 0.005;
  /// A plane is accepted when at most this share of the mirrored points is in
  /// seen free space (in front of the surface, or outside the observed
  /// silhouette), in [0, 1).
  double max_violation_fraction = 0.05;
  /// ... and at least this share lands behind the observed surface (the part
  /// that completes anything), in (0, 1].
  double min_behind_fraction = 0.1;
  /// Candidate planes are scored on a seeded random subset of at most this many
  /// points (>= 50); the chosen one is checked again on all points.
  int max_score_points = 1000;

  // --- hull ----------------------------------------------------------------
  /// The convex hull of the observed points closes a cluster that no primitive
  /// explains and that has no support plane to stand a mirror on (a segmented
  /// object, a one-sided scan): the smallest convex object the view allows.
  /// Accepted when at least this share of the usable points (of a seeded
  /// subset of at most max_fit_points of them) lies within inlier_distance_m
  /// of the hull's surface (a roughly convex object; the
  /// shared bunny scan: 0.52; points scattered through a ball: 0.17), in (0, 1].
  double min_hull_inlier_fraction = 0.4;

  /// Throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

struct CompletionResult {
  CompletionShape shape = CompletionShape::kNone;
  /// Generated hidden surface, {B}, metres (3 x M; M = 0 when kNone). Only
  /// parts whose outward normal faces away from the viewpoint, or that face
  /// it but have no observed point within occlusion_gap_m, and never below
  /// the support plane. Surface resting on the support plane (a standing
  /// object's bottom) is left out: it touches the table and cannot be grasped.
  Eigen::Matrix3Xd points;
  /// Outward unit normals of `points` (analytic for primitives, mirrored
  /// input normals for kMirror).
  Eigen::Matrix3Xd normals;

  /// Share of the usable points the shape explains (kMirror: share of the
  /// mirrored points not in seen free space). NaN when kNone.
  double inlier_fraction = std::numeric_limits<double>::quiet_NaN();
  /// RMS distance of the explained points to the primitive, metres (NaN for
  /// kMirror and kNone).
  double rms_m = std::numeric_limits<double>::quiet_NaN();
  /// Usable input points (finite point and normal, within 1e9 m).
  Eigen::Index num_used = 0;

  /// Cylinder: midpoint of the axis segment; box: centre; sphere: centre.
  Eigen::Vector3d center_m = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  /// Cylinder axis, unit (pointing up, away from the support plane, when standing).
  Eigen::Vector3d axis = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  double radius_m = std::numeric_limits<double>::quiet_NaN();  ///< cylinder, sphere
  double length_m = std::numeric_limits<double>::quiet_NaN();  ///< cylinder height along the axis
  /// Box: R_BO, columns are the box's axes in {B} (right-handed; with a support
  /// plane one column is its normal).
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Constant(std::numeric_limits<double>::quiet_NaN());
  /// Box: full edge lengths along rotation's columns, metres.
  Eigen::Vector3d extent_m = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  /// Mirror plane mirror_normal . p + mirror_offset_m = 0 (unit normal).
  Eigen::Vector3d mirror_normal =
      Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  double mirror_offset_m = std::numeric_limits<double>::quiet_NaN();
  /// kMirror: shares of the mirrored points in seen free space and behind the
  /// observed surface.
  double violation_fraction = std::numeric_limits<double>::quiet_NaN();
  double behind_fraction = std::numeric_limits<double>::quiet_NaN();

  /// Why nothing was generated (kNone); for kAuto falling back to symmetry,
  /// why no primitive was accepted. Empty when a primitive was accepted.
  std::string reason;
};

/// Completes one object cluster. `points` and `normals` are 3 x N (same N);
/// columns with a non-finite point or normal, or a coordinate beyond 1e9 m,
/// are left out. `viewpoint_B` is the sensor origin. With `support` the object
/// is taken to rest on that plane: cylinders stand or lie on it, boxes sit on a
/// face, mirror planes are perpendicular to it, and nothing is generated below it.
///
/// Symmetry: candidate planes stand on the support plane (their normal is
/// perpendicular to it, symmetry_orientations angles from the horizontal view
/// direction). Each is scored by mirroring the points (and normals) and looking
/// them up in a virtual range image of the observed points around the mean view
/// ray: a mirrored point closer to the sensor than the observed surface in its
/// bin by more than visibility_tolerance_m, or outside the observed silhouette,
/// is in seen free space. Among planes putting at least min_behind_fraction
/// behind the observed surface, the one with the fewest such violations wins,
/// ties going to the deeper completion; it must then pass
/// max_violation_fraction. Only the mirrored points behind the observed
/// surface are returned. Without a support plane, only planes perpendicular to
/// the mean view ray are tried; their depth is bounded by visibility from the
/// front only (mirrored rim points leave the silhouette), so the plane is the
/// deepest consistent one within the observed depth range: a rough guess,
/// about the depth of the silhouette rim.
///
/// Hull: the convex hull of the usable points (Qhull, triangulated; PCL's ConvexHull wraps the same library but links VTK). Its
/// facets are sampled at one point per point_spacing_m squared, and a sample is
/// kept where the sensor could not have seen it: behind the observed surface in
/// its range-image bin (never in seen free space or beyond the silhouette),
/// and, when it faces the sensor, with no observed point within
/// occlusion_gap_m. Normals are the facets' outward normals. The true object
/// contains this hull when it is convex, so the completion is the least the
/// view implies; concavities on the hidden side are bridged.
///
/// Refusals (shape kNone with a reason): method kNone; fewer than min_points
/// usable points; a thin sheet (sheet_fraction); no primitive or mirror plane
/// passing its acceptance tests; a hull explaining too few points
/// (min_hull_inlier_fraction) or with no hidden facet.
///
/// Cost: O(max_fit_points) per RANSAC hypothesis and O(max_score_points) per
/// candidate mirror plane, plus a few O(N) passes; measured 6-8 ms CPU with
/// kAuto for 4-14k points and 12 ms with kSymmetry for 14k points on one
/// 2.4 GHz core (bench/bench_completion.cpp). Thread-safe (no shared state).
CompletionResult CompleteCluster(PointsView points, NormalsView normals,
                                 const Eigen::Vector3d& viewpoint_B,
                                 const std::optional<SupportPlane>& support,
                                 const CompletionOptions& options = {});

/// The surface of an accepted primitive (kCylinder with its caps, kBox,
/// kSphere) nearest p_B: returns the distance to it, metres, and its outward
/// unit normal there in *normal. For kMirror and kNone, or non-finite p_B,
/// returns +infinity and leaves *normal alone.
double PrimitiveSurface(const CompletionResult& result, const Eigen::Vector3d& p_B, Eigen::Vector3d* normal);

/// The visibility score of one mirror plane, as CompleteCluster's symmetry
/// method computes it on all usable points (exposed for tests and tuning).
struct MirrorScore {
  Eigen::Index num_points = 0;      ///< usable (mirrored) points
  Eigen::Index num_violations = 0;  ///< in front of the observed surface or outside its silhouette
  Eigen::Index num_behind = 0;  ///< more than visibility_tolerance_m behind the observed surface
  double violation_fraction = 0.0;
  double behind_fraction = 0.0;
  double mean_behind_depth_m = 0.0;  ///< mean over all mirrored points of max(0, depth behind)
  bool accepted = false;  ///< violation_fraction <= max_violation_fraction && behind_fraction >=
                          ///< min_behind_fraction
};

/// Scores mirroring the cluster about plane_normal . p + plane_offset_m = 0
/// (plane_normal non-zero; it is normalised) against the virtual range image
/// of the observed points seen from viewpoint_B.
MirrorScore ScoreMirrorPlane(PointsView points, NormalsView normals,
                             const Eigen::Vector3d& viewpoint_B,
                             const Eigen::Vector3d& plane_normal, double plane_offset_m,
                             const CompletionOptions& options = {});

}  // namespace graspeval::perception
