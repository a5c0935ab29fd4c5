// graspeval::pipeline: the grasp ranking pipeline for perception stacks.
//
//   candidates (sampled antipodal pairs, or given poses X_BG)
//     -> geometry: collision of the open gripper and its approach, finger contact
//        search (graspeval::collision)
//     -> mechanics: force closure, antipodal test, required force against
//        gravity for the object's mass, torques about the object's centre
//        (graspeval::mechanics, exact cones, graspeval::socp)
//     -> status, score, ranking (results.hpp)
//
// Frames and units: everything is in the cloud frame {B}, SI units. Poses are
// X_BG (gripper frame {G}: origin at the TCP between the pads, z approach, y
// closing). Normals given to the Evaluator point OUT of the object; contacts in
// the results carry INWARD normals.
//
// The object's centre c (the point torques are taken about) is the centroid of
// the object points of the cluster the grasp touches: points off the support
// plane are grouped into Euclidean clusters (cluster_tolerance_m); a grasp uses
// the cluster of the object point nearest its first contact (the whole object's
// centroid when none is near).
//
// Multi-finger hands (collision::MultiFingerHand): the same stages with the
// hand's geometry (palm, finger links and fingertips as collision bodies, each
// fingertip closing along its own path until contact), candidates from
// SampleFingertipCandidates, one contact per finger, the antipodal test only
// for two contacts, a score from the required force and the grasp matrix's
// isotropy (FingertipGraspScore in results.hpp), and the Ferrari-Canny epsilon
// of the grasps returned.
//
// Threads and determinism: Rank() and Evaluate() split the candidates over
// num_threads std::threads, each with its own geometry and metrics workspace;
// the Evaluator itself is immutable and may be shared. Candidate k's sample
// draws from a generator seeded from (seed, k) and the results are sorted with
// a total order (SortAndRank), so the output is the same for any thread count.
// The library never prints; progress goes through the callback.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "graspeval/cloud.hpp"
#include "graspeval/collision/geometry.hpp"
#include "graspeval/collision/gripper.hpp"
#include "graspeval/collision/scene.hpp"
#include "graspeval/mechanics/contact.hpp"
#include "graspeval/pipeline/pictures.hpp"
#include "graspeval/pipeline/prepare.hpp"
#include "graspeval/pipeline/results.hpp"
#include "graspeval/pipeline/sampling.hpp"

namespace graspeval::internal {
class PointGrid;
}  // namespace graspeval::internal

namespace graspeval::pipeline {

/// Standard gravity, m/s^2.
inline constexpr double kStandardGravity = 9.81;

/// The default contact model: soft finger, mu = 0.5, gamma = 0.003 m (about
/// (2/3) mu a for a pad contact patch of radius a = 1 cm).
mechanics::ContactModel DefaultContactModel();

/// The largest squeeze force per finger of a preset gripper, newtons:
/// franka_panda 70 (continuous), robotiq_2f85 235, robotiq_3f_basic and
/// robotiq_3f_wide 60 (fingertip grip); any other name: 100.
double DefaultMaxGripForce(const std::string& gripper_name);

/// The gravity default of the command-line tool, m/s^2 in {B}: -9.81 times the
/// support plane's up normal when a plane is known, else 9.81 along +y of {B}
/// (the camera's down axis).
Eigen::Vector3d DefaultGravity(const std::optional<collision::SupportPlane>& plane);

/// The geometry defaults of the Evaluator: the collision stage's, with a 1 mm
/// contact band (contact_band_m). A patch averaged over a deeper band mixes the
/// sensor-facing normals of a curved surface into a silhouette contact (a 2 mm
/// band on a 4 cm radius reaches 18 degrees round it, where single-view
/// normals lean further towards the sensor); the contact is where the finger
/// first meets the surface.
collision::GeometryOptions DefaultGeometryOptions();

/// What the ranking does with grasps that touch completed (inferred, unseen)
/// surface: the shape completion guesses the hidden side of an object, and a
/// contact there is only as good as the guess.
enum class InferredPolicy {
  kOk,         ///< rank them like any other grasp
  kPenalize,   ///< hold with inferred_friction_factor, score times inferred_score_factor per inferred contact (default)
  kReject,     ///< status inferred_contact, never ranked
};
/// "ok", "penalize", "reject".
const char* ToString(InferredPolicy policy);

/// Settings of the Evaluator. Validate() throws std::invalid_argument naming the
/// first bad field.
struct EvaluatorOptions {
  mechanics::ContactModel contact_model = DefaultContactModel();
  double mass_kg = 0.5;                       ///< object mass, kg (>= 0)
  /// Gravity acceleration in {B}, m/s^2. Default: DefaultGravity(scene plane).
  std::optional<Eigen::Vector3d> gravity_mps2;
  /// Largest normal force a finger may apply, newtons (> 0); a grasp needing
  /// more is cannot_hold. Default: DefaultMaxGripForce(gripper.name).
  std::optional<double> max_grip_force_n;
  /// Compute the force-closure margin (one SOCP) for the grasps that hold
  /// (status ok) and, when rejected candidates are returned (keep_rejected,
  /// EvaluateOne), for cannot_hold ones, to say whether the grasp fails by
  /// force closure or by force; other rejected grasps carry no force-closure
  /// metric. The required force is always computed: it decides the status and
  /// the score.
  bool compute_force_closure = true;
  /// Multi-finger hands: compute the Ferrari-Canny epsilon (GraspMetrics::epsilon)
  /// of the holding grasps that are returned (after top_k and the duplicate
  /// suppression; EvaluateOne: of a holding grasp). It does not change the
  /// ranking and costs a 6-D hull each (about 10 ms for three soft fingers).
  bool compute_epsilon = true;
  /// Collision and contact search settings. Default: the collision stage's,
  /// with contact_band_m = 0.001 (DefaultGeometryOptions()).
  collision::GeometryOptions geometry = DefaultGeometryOptions();
  ScoreOptions score;
  /// Object clustering (for the centre c): points within this distance are in
  /// one cluster, metres (> 0; clusters are found on a grid of this cell size).
  double cluster_tolerance_m = 0.01;
  int num_threads = 1;                        ///< worker threads (>= 1, <= 256)
  /// Grasps with contacts on completed surface (GraspResult::inferred_contacts > 0).
  InferredPolicy inferred = InferredPolicy::kPenalize;
  /// kPenalize: score factor per inferred contact, in [0, 1]. With 0.7 a grasp
  /// closing on one guessed face ranks below every fully seen grasp of more
  /// than 70% of its score.
  double inferred_score_factor = 0.7;
  /// kPenalize: a grasp with an inferred contact must hold with the friction
  /// coefficient (and a soft finger's torsional coefficient) scaled by this
  /// factor, in (0, 1]; else it is cannot_hold. A guessed surface's normals
  /// carry the guess's error (mirrored ones the mirrored noise): 0.8 narrows a
  /// mu = 0.5 cone from 26.6 to 21.8 degrees. On the rendered single views of
  /// graspeval_bench_truth it raises the share of view-ok grasps that hold on
  /// the true shape from 0.88 to 0.95 (README, "Single views against the true
  /// shape").
  double inferred_friction_factor = 0.8;
  void Validate() const;
};

/// Settings of one Rank() call. The first point of each sampled pair is drawn
/// object by object: every object cluster with at least
/// Evaluator::kMinSampledObjectPoints points starts with an equal share of the
/// draws, which then follows its success in finding pairs (AntipodalSampler).
struct RankOptions {
  /// Sampler settings. The Evaluator fills min_width_m and max_width_m from the
  /// gripper's opening range, viewpoint_B from its own, up_B from the support
  /// plane (and, when exclude_below_m is left at -infinity, plane_offset_m and
  /// exclude_below_m from the plane and the scene's plane band, so table points
  /// are never sampled) and tcp_offset_m so that the contacts sit 3 mm inside the pads' tip
  /// edge; when the viewpoint lies inside the object's bounding box (object-
  /// centred clouds, meshes) approaches are spread all round (at least 8). The
  /// other fields are used as given. The point index built with the Evaluator
  /// is reused when line_radius_m is the default and exclude_below_m is either
  /// -infinity or, with a support plane, the scene's plane band with
  /// plane_offset_m the plane's offset; other values build an index per call.
  SamplingOptions sampling;
  std::uint64_t seed = 1;          ///< seeds the sampler
  int top_k = 0;                   ///< keep this many ranked grasps (>= 0; 0 = all)
  bool keep_rejected = false;      ///< also return rejected candidates (after the ranked ones)
  /// Near-duplicate suppression of the ranked list: a holding grasp whose
  /// tool centre point lies within min_separation_m of a better listed one and
  /// whose rotation differs from it by less than min_separation_rad is left out
  /// of the list (RankSummary::duplicates counts them), so the top k show k
  /// different grasps. min_separation_m = 0 keeps every grasp. Metres and
  /// radians (>= 0).
  double min_separation_m = 0.01;
  double min_separation_rad = 0.5;
  /// The sampler of a multi-finger hand (SampleFingertipCandidates). The
  /// number of candidates is sampling.num_samples (for either kind of
  /// gripper); the Evaluator fills up_B and, when exclude_below_m is left at
  /// -infinity, the plane band from the support plane, as for the pairs.
  FingertipSamplingOptions fingertip_sampling{};
  /// Parallel jaws: the sampler drops each approach whose palm would hold
  /// object points or whose open gripper would reach below the support plane
  /// (collision::GripperScreenClear, the collision stage's own box tests at
  /// the grasp pose), and tries the pair's other approaches, so the samples
  /// go to poses the collision stage can pass. The approaches it turned down
  /// are RankSummary::approaches_screened. false: every approach is a
  /// candidate. A screen given in sampling.approach_screen is used as is.
  bool screen_approaches = true;
};

/// One object the samples are shared among (Evaluator::objects()): a cluster
/// of at least Evaluator::kMinSampledObjectPoints points off the support plane.
struct ObjectInfo {
  int object = -1;  ///< its cluster label, as in GraspResult::object
  int points = 0;   ///< its points, completed surface included
  Eigen::Vector3d centroid_B = Eigen::Vector3d::Zero();
  /// Its width across its narrow horizontal axis, metres: the smallest 2nd to
  /// 98th percentile extent of its points along a horizontal direction (in the
  /// support plane, else normal to gravity), searched 15 then 3 degrees apart
  /// on at most 1,000 points, evenly strided. A single view sees one side:
  /// without completion the width along the line of sight is what the sensor saw.
  double width_m = 0.0;
  double height_m = 0.0;  ///< the same extent along the vertical, metres
  /// Parallel jaw: width_m is at most the gripper's max_opening_m. False for a hand.
  bool fits_stroke = false;
};

/// What one run found on one object (RankSummary::per_object).
struct ObjectSummary {
  ObjectInfo info;  ///< the object (Evaluator::objects())
  /// Rank() with a parallel jaw: the antipodal sampler's pair searches on the
  /// object and the pairs they found (SamplingStats per group; 0 when its
  /// points drew none, and for hands and Evaluate()).
  long pair_searches = 0;
  long pairs_found = 0;
  /// Candidates scored on it: both fingers touch and the first contact lies
  /// on it (GraspResult::object; candidates rejected earlier have no object).
  int scored = 0;
  int holding = 0;  ///< of them, holding
  /// Of the holding ones, those that close across the object: closing axis
  /// within 30 degrees of the horizontal plane (from the side or from above).
  int holding_across = 0;
};

/// Counts and timings of a run.
struct RankSummary {
  int candidates = 0;          ///< candidates sampled or given
  int collision_free = 0;      ///< no collision (contacts may still be missing)
  int with_contacts = 0;       ///< geometry status ok: both fingers touch
  /// Mechanics evaluated: collision free with contacts and the required-force
  /// solver ran (status ok, cannot_hold or solver_failed). scored <= collision_free.
  int scored = 0;
  int holding = 0;             ///< status ok: the grasp holds (ranked); holding <= scored
  /// Object clusters that share the samples (Evaluator::num_objects()), and
  /// those of them with at least one holding grasp among the candidates.
  int objects = 0;
  int objects_holding = 0;
  /// Per object, in the order of Evaluator::objects().
  std::vector<ObjectSummary> per_object;
  int status_counts[kNumGraspStatuses] = {};   ///< per GraspStatus, indexed by its value
  /// Holding grasps left out of the ranked list as near-duplicates of a better
  /// one (RankOptions::min_separation_m); they still count in `holding`.
  int duplicates = 0;
  bool cancelled = false;      ///< the progress callback asked to stop
  int num_threads = 1;
  double normals_s = 0.0;      ///< left 0 by the Evaluator: the caller's normal estimation
  double sampling_s = 0.0;     ///< wall time of candidate sampling
  /// Rank() with a parallel jaw: what the antipodal sampler spent
  /// (SamplingStats: pair searches, line walks, pairs found); 0 otherwise.
  long pair_searches = 0, line_walks = 0, pairs_found = 0;
  long approaches_screened = 0;  ///< approaches the sampler's screen turned down (RankOptions::screen_approaches)
  double collision_s = 0.0;    ///< thread time in collision checks and contact search (summed over threads)
  double solve_s = 0.0;        ///< thread time in the mechanics (SOCPs), summed over threads
  double evaluate_wall_s = 0.0;///< wall time of the parallel evaluation
  double robust_s = 0.0;       ///< wall time of the robust estimates (pipeline/robust.hpp), 0 without
  double total_s = 0.0;        ///< wall time of the call
  /// One line: counts and timings.
  std::string BriefReport() const;
};

struct RankResult {
  std::vector<GraspResult> grasps;   ///< best first (SortAndRank), truncated to top_k ranked + rejected if kept
  RankSummary summary;
};

/// Progress: called on the calling thread with (candidates done, total) every
/// few candidates and at the end; return false to cancel (the result then holds
/// what was done and summary.cancelled is set).
using ProgressCallback = std::function<bool(int done, int total)>;

/// The pipeline on one scene and gripper. Immutable after construction: Rank()
/// and Evaluate() are const and may run concurrently.
class Evaluator {
 public:
  /// `scene` holds the geometry the gripper is checked against (built from the
  /// same cloud, or a mesh); `points` and `normals` (3 x N, {B}, outward unit
  /// normals, NaN allowed) are the surface the sampler draws from and the object
  /// points used for the centre; they are copied. `viewpoint_B` is the sensor
  /// position (the central approach comes from it). Throws std::invalid_argument
  /// on mismatched sizes, an invalid gripper or invalid options.
  /// `observed` (optional, one flag per point): 0 marks points the shape
  /// completion generated (PreparedScene::observed); without it every point
  /// counts as seen.
  Evaluator(collision::Scene scene, collision::ParallelJawGripper gripper, PointsView points, NormalsView normals,
            const EvaluatorOptions& options = {}, const Eigen::Vector3d& viewpoint_B = Eigen::Vector3d::Zero(),
            const std::vector<std::uint8_t>* observed = nullptr);

  /// The Evaluator of a prepared scene (PrepareScene()): its collision scene,
  /// points, outward normals, observed flags and viewpoint. The sampler and the
  /// object clusters take the table band from the collision scene
  /// (Scene::plane_inlier_distance_m), so all three share one plane band.
  Evaluator(const PreparedScene& prepared, collision::ParallelJawGripper gripper, const EvaluatorOptions& options = {});

  /// The same for a multi-finger hand (throws std::invalid_argument when
  /// hand.Validate() does).
  Evaluator(collision::Scene scene, collision::MultiFingerHand hand, PointsView points, NormalsView normals,
            const EvaluatorOptions& options = {}, const Eigen::Vector3d& viewpoint_B = Eigen::Vector3d::Zero(),
            const std::vector<std::uint8_t>* observed = nullptr);
  Evaluator(const PreparedScene& prepared, collision::MultiFingerHand hand, const EvaluatorOptions& options = {});

  /// Samples candidates (antipodal pairs for a parallel-jaw gripper, fingertip
  /// approaches for a hand), evaluates and ranks them.
  RankResult Rank(const RankOptions& options = {}, const ProgressCallback& progress = {}) const;

  /// Evaluates the given poses (candidate_index = position in `poses`) and ranks
  /// them; top_k and keep_rejected as in RankOptions.
  RankResult Evaluate(const std::vector<Eigen::Matrix4d>& poses, int top_k = 0, bool keep_rejected = true,
                      const ProgressCallback& progress = {}) const;

  /// One candidate, with caller-owned workspaces (for custom loops); a
  /// cannot_hold result carries its force-closure metric.
  GraspResult EvaluateOne(const Eigen::Matrix4d& X_BG, int candidate_index, collision::GeometryWorkspace& geometry,
                          mechanics::MetricsWorkspace& metrics) const;

  /// The centre c for a contact at p_B (see the file comment).
  Eigen::Vector3d ObjectCenter(const Eigen::Vector3d& p_B) const;
  /// The object cluster of the object point nearest p_B (-1 when none is within a cell).
  int ObjectCluster(const Eigen::Vector3d& p_B) const;
  /// Whether the object point nearest p_B was seen by the sensor (true when
  /// no object point is within a cell).
  bool IsObserved(const Eigen::Vector3d& p_B) const;
  /// The contact model a grasp with this many inferred contacts is evaluated
  /// with: options().contact_model, with the friction and torsional
  /// coefficients scaled by inferred_friction_factor when inferred_contacts > 0
  /// and the policy is kPenalize. The robust estimates use it per sample.
  mechanics::ContactModel ContactModelFor(int inferred_contacts) const;
  /// Whether the scene has completed (unobserved) object points at all.
  bool has_inferred_points() const { return has_inferred_points_; }

  const EvaluatorOptions& options() const { return options_; }
  /// True when the Evaluator holds a multi-finger hand.
  bool is_multi_finger() const { return hand_.has_value(); }
  /// The parallel-jaw gripper; throws std::logic_error for a multi-finger hand.
  const collision::ParallelJawGripper& gripper() const;
  /// The multi-finger hand; throws std::logic_error for a parallel-jaw gripper.
  const collision::MultiFingerHand& hand() const;
  /// The gripper's or the hand's name.
  const std::string& gripper_name() const { return hand_ ? hand_->name : gripper_.name; }
  /// The geometry stage for this Evaluator's gripper or hand and its geometry
  /// options (collision::EvaluateGeometry).
  collision::GraspGeometry EvaluateGeometry(const Eigen::Isometry3d& X_BG,
                                            collision::GeometryWorkspace& workspace) const;
  const collision::Scene& scene() const { return scene_; }
  Eigen::Vector3d gravity_mps2() const { return gravity_; }
  double max_grip_force_n() const { return max_grip_force_n_; }
  int num_object_clusters() const { return static_cast<int>(cluster_centroids_.size()); }
  /// Object clusters of at least kMinSampledObjectPoints points: the objects
  /// that share the samples and that RankSummary::objects counts.
  int num_objects() const { return num_large_clusters_; }
  /// Those objects, by ascending label.
  const std::vector<ObjectInfo>& objects() const { return objects_; }
  static constexpr int kMinSampledObjectPoints = 50;

  /// The gripper's boxes at each ranked grasp (for pictures), at the contact
  /// width; for a hand, its palm, fingertips (at their contacts) and links
  /// (collision::HandBoxes).
  std::vector<DrawnGrasp> DrawGrasps(const std::vector<GraspResult>& grasps, int max_count) const;

 private:
  void Init(const std::vector<std::uint8_t>* observed);
  RankResult RankHand(const RankOptions& options, const ProgressCallback& progress) const;
  // The tail of Rank and RankHand: the candidates' poses through Run, with the
  // sampling time (seconds) added to the summary.
  RankResult RankCandidates(const std::vector<Candidate>& candidates, double sampling_s,
                            const RankOptions& options, const ProgressCallback& progress) const;
  void AddEpsilon(GraspResult* grasp) const;
  int NearestObjectPoint(const Eigen::Vector3d& p_B) const;
  RankResult Run(const std::vector<Eigen::Matrix4d>& poses, int top_k, bool keep_rejected,
                 const ProgressCallback& progress, double min_separation_m = 0.0,
                 double min_separation_rad = 0.0) const;
  GraspResult EvaluateCandidate(const Eigen::Matrix4d& X_BG, int candidate_index,
                                collision::GeometryWorkspace& geometry, mechanics::MetricsWorkspace& metrics,
                                bool explain_rejected, double* geometry_s) const;

  collision::Scene scene_;
  collision::ParallelJawGripper gripper_;   // unused with a hand
  std::optional<collision::MultiFingerHand> hand_;
  Eigen::Matrix3Xd points_;
  Eigen::Matrix3Xd normals_;
  EvaluatorOptions options_;
  Eigen::Vector3d viewpoint_;
  Eigen::Vector3d gravity_;
  double max_grip_force_n_ = 100.0;
  std::vector<ObjectInfo> objects_;
  Eigen::Matrix3Xd object_points_;               // finite points off the support plane
  std::vector<int> cluster_of_point_;            // per object point
  std::vector<std::uint8_t> object_observed_;    // per object point: seen by the sensor
  std::vector<std::uint8_t> cell_has_inferred_;  // per occupied cell of grid_: holds a completed point
  bool has_inferred_points_ = false;
  bool all_round_approaches_ = false;  // PreparedScene::fused
  std::vector<int> cluster_of_input_;            // per input point (-1: table or not finite)
  std::vector<char> large_cluster_;              // per cluster: at least kMinSampledObjectPoints points
  int num_large_clusters_ = 0;
  std::vector<Eigen::Vector3d> cluster_centroids_;
  Eigen::Vector3d object_centroid_ = Eigen::Vector3d::Zero();
  std::shared_ptr<const ::graspeval::internal::PointGrid> grid_;   // the object points
  // The sampler's index for the default line radius, excluding the plane band
  // (the scene's plane band) when there is a plane; Rank() builds a temporary
  // one when its sampling options need another index.
  std::shared_ptr<const AntipodalSampler> sampler_;
};

}  // namespace graspeval::pipeline
