// Per-candidate geometry: collision checks of the open gripper (at the grasp
// pose and along the approach) and the finger/object contact search.
//
// Thread safety: EvaluateGeometry reads the Scene and the gripper only; all
// scratch memory is in the GeometryWorkspace, so one workspace per thread and
// a shared Scene give lock-free batch evaluation.
//
// Frames: X_BG is the pose of the gripper frame {G} in the scene frame {B};
// contacts are returned in {B} with INWARD normals (into the object, the
// direction the finger pushes).
#pragma once

#include "graspeval/collision/gripper.hpp"
#include "graspeval/collision/scene.hpp"
#include "graspeval/mechanics/contact.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace graspeval::collision {

/// Outcome of the geometry stage for one candidate.
enum class GeometryStatus {
  kOk,                 ///< collision free, every finger has a contact
  kInCollision,        ///< some part of the open gripper hits the scene
  kNoContact,          ///< a finger meets nothing within its stroke, or the width is out of range
  kDegenerateNormals,  ///< a contact normal faces away from the finger (or no normal is known)
};

/// "ok", "in_collision", "no_contact", "degenerate_normals".
std::string_view ToString(GeometryStatus status);

enum class GripperPart { kPalm, kFingerLeft, kFingerRight, kApproach, kFingertip, kFingerLink };
/// "palm", "finger_left", "finger_right", "approach", "fingertip", "finger_link".
std::string_view ToString(GripperPart part);

enum class Obstacle { kObject, kPlane };
/// "object", "plane".
std::string_view ToString(Obstacle obstacle);

/// One detected collision. For kApproach the part collided only on the way in
/// (the swept volume from the standoff pose), not at the grasp pose.
struct CollisionHit {
  GripperPart part = GripperPart::kPalm;
  Obstacle obstacle = Obstacle::kObject;
  int index = -1;   ///< fingertip index for kFingertip and kFingerLink (and a multi-finger kApproach), else -1
};

/// Which implementation answers the box-vs-scene collision queries.
enum class CollisionBackend {
  kPointIndex,  ///< cloud: points inside the boxes (grid); mesh: FCL BVH. Default.
  kFcl,         ///< FCL everywhere: cloud boxes against the octree (needs one), mesh against the BVH
};

struct GeometryOptions {
  /// Opening (inner-face distance) the gripper approaches with, metres;
  /// <= 0 means max_opening_m; otherwise clamped to max_opening_m.
  double opening_m = 0.0;
  /// Length of the approach checked: the gripper's volume swept along +z of
  /// {G} from the pose moved back by this along -z to the grasp pose; metres,
  /// >= 0 (0 disables the approach check).
  double approach_standoff_m = 0.05;
  /// Every box is grown by this margin on each side for the collision checks
  /// (not for the contact search), metres, >= 0.
  double collision_margin_m = 0.0;
  /// The surface within this distance of the first touch (along the closing
  /// direction) forms the contact patch whose centroid and mean normal give
  /// the contact; metres, >= 0. Clouds: the points within it (when the patch
  /// is in parts and its centroid lies more than 2 mm, in the pad plane, from
  /// every patch point, the patch point nearest the centroid is the contact
  /// position). Meshes: the parts of the triangles within it, area-weighted
  /// (0: the first-touch region only, at the first touch's depth).
  double contact_band_m = 0.002;
  /// A contact whose inward normal makes more than this angle with the finger's
  /// closing direction is degenerate; radians, in (0, pi]. The default pi/2
  /// rejects surfaces that face away from the finger.
  double max_normal_angle_rad = 1.5707963267948966;
  /// Stop at the first collision found (the hits then list one part) instead
  /// of reporting every colliding part.
  bool stop_at_first_collision = true;
  /// Skip the contact search (collision checks only).
  bool collisions_only = false;
  CollisionBackend backend = CollisionBackend::kPointIndex;

  /// Throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

struct GraspGeometry;

/// Per-thread scratch memory. Reuse it across calls; never share it between
/// threads that run at the same time.
class GeometryWorkspace {
 public:
  GeometryWorkspace();
  ~GeometryWorkspace();
  GeometryWorkspace(GeometryWorkspace&&) noexcept;
  GeometryWorkspace& operator=(GeometryWorkspace&&) noexcept;
  GeometryWorkspace(const GeometryWorkspace&) = delete;
  GeometryWorkspace& operator=(const GeometryWorkspace&) = delete;

  struct Impl;  // defined in geometry.cpp

 private:
  friend GraspGeometry EvaluateGeometry(const Scene& scene, const ParallelJawGripper& gripper,
                                        const Eigen::Isometry3d& X_BG, const GeometryOptions& options,
                                        GeometryWorkspace& workspace);
  friend GraspGeometry EvaluateGeometry(const Scene& scene, const MultiFingerHand& hand,
                                        const Eigen::Isometry3d& X_BG, const GeometryOptions& options,
                                        GeometryWorkspace& workspace);
  std::unique_ptr<Impl> impl_;
};

/// The result for one candidate.
struct GraspGeometry {
  GeometryStatus status = GeometryStatus::kNoContact;
  std::string reason;                       ///< empty when ok; says which part/finger and why
  std::vector<CollisionHit> collisions;     ///< non-empty iff status == kInCollision
  /// One contact per finger (parallel jaw: left then right; multi-finger: in
  /// fingertip order), in {B}, inward normals; filled when the search found
  /// them (also for kDegenerateNormals, to show the offending normal).
  std::vector<mechanics::Contact> contacts;
  /// Parallel jaw: distance between the two contacts along y of {G}, metres.
  /// Multi-finger: 0.
  double width_m = 0.0;
  /// Per fingertip travel to contact (multi-finger), metres.
  std::vector<double> travel_m;
  /// Multi-finger: the fingertip the status is about (kNoContact: the first
  /// that finds no surface within its travel; kDegenerateNormals: the first
  /// with an unusable normal; kInCollision: the first colliding fingertip or
  /// finger link, -1 when only the palm or the approach collides); -1 when ok
  /// and always for a parallel jaw.
  int finger = -1;
  double collision_time_s = 0.0;            ///< time in the collision checks
  double contact_time_s = 0.0;              ///< time in the contact search
};

/// Checks the open parallel-jaw gripper at X_BG and along its approach, then
/// closes the fingers to find the contacts. Cloud scenes: the contact is the
/// centroid of the points first met by the finger pad within its swept
/// volume (between the open finger and the TCP plane y = 0), with the mean of
/// their inward normals; needs a scene with normals (else
/// kDegenerateNormals). Mesh scenes: the pad rectangle swept against the
/// triangles; the parts within contact_band_m of the first touch give the
/// contact (area centroid) and the area-weighted inward normal. Throws std::invalid_argument on invalid
/// options or gripper (see Validate) or a non-finite pose; otherwise the
/// outcome is the status.
///
/// Collision semantics: a cloud collides with a box when one of its object
/// points lies in the box (kPointIndex; exact on the points, so a box can slip
/// between sparse points: use collision_margin_m) or when an occupied octree
/// leaf overlaps it (kFcl; conservative by the leaf size). A mesh collides when
/// a triangle intersects the box (FCL) or, for a closed mesh
/// (Scene::is_closed_mesh), when the box lies wholly inside the solid (its
/// centre is inside, Scene::ContainsPoint); a box wholly inside an open mesh
/// is not detected. The support plane collides when a box reaches below
/// it. Checked: palm and both fingers at the opening, their approach sweep,
/// and the fingers closed at the contacts against the plane.
/// Cost on a 640x480 Kinect scene: about 7 us of CPU per candidate with
/// kPointIndex, about 30 us with kFcl (see bench/bench_collision.cpp).
GraspGeometry EvaluateGeometry(const Scene& scene, const ParallelJawGripper& gripper,
                               const Eigen::Isometry3d& X_BG, const GeometryOptions& options,
                               GeometryWorkspace& workspace);

/// The same for a multi-finger hand: palm boxes and each fingertip at full
/// opening are checked for collision (and the approach sweep), then each
/// fingertip is closed along its direction until it touches the object
/// (cloud: exact sweep of the sphere/capsule against the points; mesh:
/// conservative advancement with FCL distances, to ~1e-6 m). Every fingertip
/// must touch within its travel, else kNoContact with the reason naming the
/// first finger that misses ("fingertip[2] meets no object within its
/// travel"). Each finger's link boxes (Fingertip::link_boxes) are checked with
/// the palm at full opening and along the approach, and over their closing
/// sweep up to the fingertip's contact (the box grown along the closing
/// direction: conservative); a link that meets the object or the support plane
/// on the way is kInCollision (part kFingerLink, index = the finger).
GraspGeometry EvaluateGeometry(const Scene& scene, const MultiFingerHand& hand,
                               const Eigen::Isometry3d& X_BG, const GeometryOptions& options,
                               GeometryWorkspace& workspace);

/// The cheap part of the collision stage, for screening sampled approaches:
/// true when, at X_BG and the approach opening (options.opening_m), no box of
/// the open gripper (grown by options.collision_margin_m) reaches below the
/// scene's support plane and the palm box nearest the fingers (largest centre
/// z in {G}) holds none of the object (the points of a cloud, the triangles of
/// a mesh; options.backend). The other palm boxes, the fingers
/// against the object and the approach sweep are left to EvaluateGeometry,
/// which repeats these tests. Throws std::invalid_argument as EvaluateGeometry.
bool GripperScreenClear(const Scene& scene, const ParallelJawGripper& gripper, const Eigen::Isometry3d& X_BG,
                        const GeometryOptions& options);

/// True if `box` (in {B}) overlaps the scene's object (points of a cloud,
/// octree of a cloud with kFcl, or the mesh), ignoring the support plane.
/// For cross-checks and benchmarks.
bool BoxHitsObject(const Scene& scene, const OrientedBox& box, CollisionBackend backend,
                   GeometryWorkspace& workspace);

/// Distance from `box` to the scene's object computed by FCL (octree or BVH),
/// metres (0 or negative when they overlap). For benchmarks.
double FclBoxDistance(const Scene& scene, const OrientedBox& box);

}  // namespace graspeval::collision
