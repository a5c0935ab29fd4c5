// The truth benchmark's pieces: one object mesh standing on a table, rendered
// from a depth camera; the single-view ranking (PrepareScene with a shape
// completion method, Evaluator::Rank); and the same poses evaluated on the
// true mesh in the same camera frame, with the table, so a view's verdict can
// be checked against the shape it only partly saw. Test and benchmark
// tooling (bench/bench_truth.cpp, tests/pipeline/truth_test.cpp), not library API.
//
// Frames: the world {W} has z up and the table top at z = 0, the object
// standing on it centred on the z axis; everything evaluated is in the
// camera's optical frame {C} (x right, y down, z forward, the viewpoint at the
// origin), as for a sensor cloud. SI units.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "graspeval/cloud.hpp"
#include "graspeval/collision/gripper.hpp"
#include "graspeval/collision/scene.hpp"
#include "graspeval/mesh.hpp"
#include "graspeval/perception/completion.hpp"
#include "graspeval/pipeline/evaluator.hpp"
#include "graspeval/pipeline/results.hpp"
#include "mesh_render.hpp"

namespace graspeval::test {

/// An object of the benchmark, standing on the table in {W}.
struct TruthObject {
  enum class Kind { kMesh, kBox, kCylinder };
  std::string name;
  Kind kind = Kind::kMesh;
  Mesh mesh_W;  ///< lowest point at z = 0, bounding box centred on the z axis
  /// kBox: edge lengths along the box's axes, turned by yaw_rad about z_W.
  Eigen::Vector3d box_size_m = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
  /// kCylinder (also a can read from a mesh): radius and height, axis z_W.
  double radius_m = 0.0;
  double height_m = 0.0;
  /// Half height of the object: the cameras look at (0, 0, center_height_m).
  double center_height_m = 0.0;
};

TruthObject BoxObject(const std::string& name, const Eigen::Vector3d& size_m, double yaw_rad = 0.0);
TruthObject CylinderObject(const std::string& name, double radius_m, double height_m);
/// A mesh placed upright: translated so that its lowest vertex is at z = 0 and
/// its bounding box is centred on the z axis (the mesh's z axis must be up).
TruthObject MeshObject(const std::string& name, const Mesh& mesh,
                       TruthObject::Kind kind = TruthObject::Kind::kMesh);

/// The truth benchmark's objects, in its order: the three shared YCB meshes
/// (realdata_dir/meshes/NAME/textured_simple_reoriented.obj; the soup can judged
/// as a cylinder), boxes of 6 x 15 x 10 and 5 x 8 x 12 cm and a cylinder of radius
/// 3.5 cm, 12 cm tall. `wanted` keeps those named (empty: all). A mesh that cannot
/// be read throws, or with skip_unreadable is left out with a line on stderr; one
/// whose extent is not in metres throws std::runtime_error.
std::vector<TruthObject> TruthBenchmarkObjects(const std::string& realdata_dir,
                                               const std::vector<std::string>& wanted = {},
                                               bool skip_unreadable = false);

/// A camera position around the object: azimuth about z_W from +x_W,
/// elevation above the table, distance from the object's centre.
struct ViewPose {
  double azimuth_deg = 0.0;
  double elevation_deg = 35.0;
  double distance_m = 0.7;
};

/// num_views poses: the elevations alternate over the list (35 and 60
/// degrees by default); per elevation the azimuths start at -90 degrees (the
/// camera on -y_W) and step by 360 / n + 13 degrees, so that no two views of
/// an elevation are 90 or 180 degrees apart (a box or cylinder would look the
/// same from both), the second elevation turned by 360 / (2 n); distances
/// 0.65 and 0.75 m alternate.
std::vector<ViewPose> ViewPoses(int num_views,
                                const std::vector<double>& elevations_deg = {35.0, 60.0});

/// One rendered view with what the truth evaluation needs.
struct TruthView {
  ViewPose pose;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  Cloud cloud;                      ///< organized, {C}, viewpoint origin, no normals
  Mesh object_C;                    ///< the true object in {C}
  collision::SupportPlane table_C;  ///< the table top in {C}, normal up
  Eigen::Vector3d gravity_C = Eigen::Vector3d::Zero();  ///< -9.81 m/s^2 along the table's up normal
  long object_pixels = 0;                               ///< pixels that see the object
};

/// Renders the object and a table (the square |x|, |y| <= table_half_size_m)
/// from the pose, with Gaussian depth noise of noise_sigma_m along each ray.
TruthView RenderTruthView(const TruthObject& object, const ViewPose& pose, double noise_sigma_m,
                          std::uint64_t seed, const Intrinsics& intrinsics = {},
                          double table_half_size_m = 0.5);

/// Unsigned distance from points to a triangle mesh's surface (exact
/// point-triangle distances over a uniform grid of the triangles).
class MeshDistance {
 public:
  explicit MeshDistance(const Mesh& mesh, double cell_m = 0.01);
  double operator()(const Eigen::Vector3d& p) const;

 private:
  Mesh mesh_;
  double cell_;
  Eigen::Vector3d origin_;
  Eigen::Vector3i dims_;
  std::vector<std::vector<int>> cells_;
};

/// Settings of one evaluation, the same for the view and the truth.
struct TruthOptions {
  int num_samples = 2000;
  std::uint64_t rank_seed = 1;
  int num_threads = 2;
  double mass_kg = 0.5;
  /// Contacts within this of the true face or wall count as on it (top-5 checks), metres.
  double face_tolerance_m = 0.005;
  /// A cylinder grasp closes across the axis when its contact line passes
  /// within this distance of the axis, metres.
  double axis_tolerance_m = 0.01;
  int top_k_checked = 5;
  /// Mean spacing of the dense truth's surface samples, metres (> 0).
  double dense_spacing_m = 0.001;
  /// The view's policy for grasps touching completed surface (the truth has none).
  pipeline::InferredPolicy inferred = pipeline::InferredPolicy::kPenalize;
  /// EvaluatorOptions::inferred_friction_factor of the view's ranking.
  double inferred_friction_factor = pipeline::EvaluatorOptions{}.inferred_friction_factor;
  /// RankOptions::screen_approaches of the view's ranking.
  bool screen_approaches = true;
};

/// The true scene of a view: the mesh in {C} with the table as support plane,
/// evaluated with the view's gravity; plus the mesh without the table (to tell
/// a table collision from an object one) and the distance to its surface.
///
/// Two contact models. On a mesh scene a finger's contact is its exact first
/// touch: where a flat pad meets a flat face at the slightest tilt, a sliver
/// at the pad's rim, so the two contacts of a grasp across parallel faces can
/// sit at opposite pad corners. On a cloud scene (the view) a contact is the
/// centroid of the points within the 1 mm band of the first touch. The dense
/// truth samples the mesh's surface (TruthOptions::dense_spacing_m, exact face
/// normals) into a cloud scene, so its contacts follow the view's rule; its
/// collisions are the mesh's (a gripper box wholly inside the solid, with no
/// surface point in it, still collides).
class TruthScene {
 public:
  TruthScene(const TruthView& view, const collision::ParallelJawGripper& gripper,
             const TruthOptions& options);
  /// The poses evaluated on the mesh with the table, in the given order.
  std::vector<pipeline::GraspResult> Evaluate(const std::vector<Eigen::Matrix4d>& poses) const;
  /// The same without the table.
  std::vector<pipeline::GraspResult> EvaluateWithoutTable(
      const std::vector<Eigen::Matrix4d>& poses) const;
  /// The poses on the dense truth: in_collision when the mesh says so, else
  /// the dense cloud's verdict.
  std::vector<pipeline::GraspResult> EvaluateDense(const std::vector<Eigen::Matrix4d>& poses) const;
  const MeshDistance& distance() const { return *distance_; }
  const pipeline::Evaluator& evaluator() const { return *with_table_; }
  const pipeline::Evaluator& dense_evaluator() const { return *dense_; }

 private:
  std::unique_ptr<Mesh> mesh_C_;
  std::unique_ptr<pipeline::Evaluator> with_table_;
  std::unique_ptr<pipeline::Evaluator> without_table_;
  std::unique_ptr<pipeline::Evaluator> dense_;
  std::unique_ptr<MeshDistance> distance_;
};

/// A view's verdicts against the mesh's, pose by pose.
struct VerdictCounts {
  int view_ok = 0;  ///< grasps ok on the view
  int both_ok = 0;  ///< ... and ok on the mesh
  /// Status on the mesh of the view's ok grasps, indexed by GraspStatus.
  std::array<int, pipeline::kNumGraspStatuses> truth_status{};
  /// both_ok / view_ok, NaN when view_ok is 0.
  double Precision() const;
};

/// `view` and `truth` hold the results of the same poses, index by index.
/// Throws std::invalid_argument when their sizes differ.
VerdictCounts CountVerdicts(const std::vector<pipeline::GraspResult>& view,
                            const std::vector<pipeline::GraspResult>& truth);

/// Where a top-ranked grasp's contacts lie on the true shape (kBox: both on
/// the two opposite narrow side faces; kCylinder: both on the wall, the
/// contact line across the axis). False for other kinds.
bool ClosesAcrossNarrowSide(const TruthObject& object, const TruthView& view,
                            const pipeline::GraspResult& grasp, const TruthOptions& options);

/// One completion method on one view.
struct MethodOutcome {
  perception::CompletionMethod method = perception::CompletionMethod::kNone;
  VerdictCounts verdicts;        ///< against TruthScene::Evaluate (the mesh's contacts, 1 mm band)
  VerdictCounts dense_verdicts;  ///< against TruthScene::EvaluateDense
  int candidates = 0;
  /// View-ok grasps that fail on the dense truth, by cause (a grasp may count in several):
  int wrong_inferred = 0;     ///< at least one contact on completed (inferred) surface
  int wrong_off_surface = 0;  ///< a view contact more than face_tolerance_m from the mesh
  int wrong_table_only = 0;   ///< in collision on the mesh with the table, free without it
  /// cannot_hold on the dense truth with both fingers touching: its
  /// mechanics redone with one of the view's quantities swapped in. Held with
  /// the view's centre c (the centroid of the seen and completed points) in
  /// place of the true one; held with the view's contact normals in place of
  /// the true ones (contact positions and centre from the truth).
  int wrong_held_with_view_centre = 0;
  int wrong_held_with_view_normals = 0;
  /// Largest angle between a view contact's inward normal and the dense
  /// truth's of the same finger, degrees, for view-ok grasps that are wrong
  /// (not ok on the dense truth) and right, when both fingers touch.
  std::vector<double> normal_error_wrong_deg;
  std::vector<double> normal_error_right_deg;
  /// Distance from the view's centre c to the true one, metres, per view-ok grasp.
  std::vector<double> centre_error_m;
  int view_ok_inferred = 0;     ///< view-ok grasps with at least one inferred contact
  int inferred_ok_on_mesh = 0;  ///< ... of them ok on the dense truth
  /// Distance from each completed point (observed == 0) to the mesh, metres.
  std::vector<double> completed_distance_m;
  /// Completion of the object's cluster (the cluster with the most observed points):
  /// "box", "cylinder", "mirror", "none (reason)", or "no cluster".
  std::string completion;
  /// The fitted parameters of that completion (cylinder radius and length,
  /// box edges, mirror plane), in millimetres, for the diagnosis.
  std::string completion_detail;
  int num_clusters = 0;
  /// Top-k grasps of the ranking and those closing across the narrow side / axis.
  int top_checked = 0;
  int top_across = 0;
  double prepare_s = 0.0;
  double rank_s = 0.0;
};

/// PrepareScene with `method`, Rank, and the view-ok poses evaluated on the truth.
MethodOutcome EvaluateMethod(const TruthObject& object, const TruthView& view,
                             const TruthScene& truth, const collision::ParallelJawGripper& gripper,
                             perception::CompletionMethod method, const TruthOptions& options);

}  // namespace graspeval::test
