// graspeval::pipeline results: per-grasp statuses, metrics, the score and the
// ranking order. Frames: every vector is in the cloud frame {B}; poses are X_BG.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <limits>
#include <optional>

#include <string>
#include <string_view>
#include <vector>

#include "graspeval/mechanics/contact.hpp"
#include "graspeval/mechanics/metrics.hpp"

namespace graspeval::pipeline {

/// Why a candidate was kept or rejected, in the order the stages run.
enum class GraspStatus {
  kOk,                 ///< contacts found, no collision, the grasp resists the external wrench
  kInvalidPose,        ///< the pose is not a rigid transform (given poses only)
  kInCollision,        ///< the gripper (palm or fingers) intersects the scene or the support plane
  kNoContact,          ///< closing the fingers does not touch the object with both fingers
  kDegenerateNormals,  ///< contacts found but their normals are missing or unusable
  kInferredContact,    ///< a contact lies on completed (unseen) surface and the policy rejects those
  kSolverFailed,       ///< the required-force problem ended without an answer (numerical trouble)
  kCannotHold,         ///< the required force is infinite (infeasible) or above the gripper's max force
  kLast = kCannotHold, ///< the last status above (not a status of its own); a new status goes before it
};

/// The number of statuses: their values are 0, 1, ..., kNumGraspStatuses - 1.
inline constexpr int kNumGraspStatuses = static_cast<int>(GraspStatus::kLast) + 1;

/// "ok", "invalid_pose", "in_collision", "no_contact", "degenerate_normals",
/// "inferred_contact", "solver_failed", "cannot_hold".
std::string_view ToString(GraspStatus status);

/// The robust estimate of one grasp (pipeline/robust.hpp: the noise model).
struct RobustResult {
  int samples = 0;          ///< S
  int holding = 0;          ///< samples that hold
  int force_closure = 0;    ///< samples in force closure
  int geometry_failed = 0;  ///< samples whose perturbed pose collides, misses or has unusable normals
  int solver_failed = 0;    ///< samples whose required-force solve ended without an answer
  /// Under InferredPolicy::kReject: samples with a contact on completed
  /// (unseen) surface, which count as not holding, as the policy rejects such
  /// a grasp (0 under the other policies).
  int inferred_rejected = 0;
  double p_hold = 0.0;           ///< holding / samples
  double p_force_closure = 0.0;  ///< force_closure / samples
  /// Mean required largest normal force, newtons, over the samples where it is
  /// finite (NaN when none is).
  double mean_required_force_n = std::numeric_limits<double>::quiet_NaN();
  /// 10th, 50th and 90th percentiles of the required largest normal force over
  /// all samples (nearest rank: the ceil(p S)-th smallest), newtons; +infinity
  /// where that sample cannot hold at any force.
  std::array<double, 3> required_force_quantiles_n{{0.0, 0.0, 0.0}};
  /// Standard error of p_hold, sqrt(p (1 - p) / S).
  double p_hold_standard_error() const;
};

/// Mechanics of a grasp with contacts (see graspeval::mechanics for the
/// definitions). Empty when the candidate stopped before the mechanics stage.
struct GraspMetrics {
  std::optional<mechanics::ForceClosureResult> force_closure;
  std::optional<mechanics::AntipodalResult> antipodal;
  std::vector<mechanics::RequiredForceResult> required_force;   ///< one per external wrench (gravity)
  /// Ferrari-Canny epsilon (L1, linearised cones, the contact model's): set
  /// for the listed holding grasps of a multi-finger hand
  /// (EvaluatorOptions::compute_epsilon); not computed for parallel jaws.
  std::optional<mechanics::EpsilonResult> epsilon;
  /// Multi-finger holding grasps: the isotropy their score uses (see
  /// FingertipGraspScore), in [0, 1].
  std::optional<double> isotropy;
  std::optional<RobustResult> robust;   ///< set by EvaluateRobust (pipeline/robust.hpp)
  bool evaluated() const {
    return force_closure.has_value() || antipodal.has_value() || epsilon.has_value() || isotropy.has_value() ||
           !required_force.empty();
  }
};

/// One evaluated candidate.
struct GraspResult {
  int candidate_index = -1;   ///< position in the candidate list (sampled or given)
  int rank = 0;               ///< 1 = best; 0 for rejected candidates
  double score = 0.0;         ///< in [0, 1]; 0 for rejected candidates (see ScoreOptions)
  GraspStatus status = GraspStatus::kNoContact;
  Eigen::Matrix4d X_BG = Eigen::Matrix4d::Identity();   ///< gripper pose in {B}
  double width_m = 0.0;       ///< finger opening at contact (from the contact search)
  /// In {B}, inward normals (from the contact search): parallel jaw left then
  /// right, multi-finger one per fingertip in the hand's order.
  std::vector<mechanics::Contact> contacts;
  /// Multi-finger: each fingertip's travel from full opening to its contact,
  /// metres (collision::GraspGeometry::travel_m; for pictures). Empty for a
  /// parallel jaw.
  std::vector<double> travel_m;
  /// Per contact: 1 when it lies on surface the sensor saw, 0 when on surface
  /// the shape completion generated (the nearest object point to the contact
  /// decides). Same size as `contacts`.
  std::vector<std::uint8_t> contact_observed;
  int inferred_contacts = 0;  ///< contacts with contact_observed 0
  /// Multi-finger hands: the fingertip a rejection is about (no_contact: the
  /// first finger that finds no surface within its travel; in_collision: the
  /// first colliding fingertip or finger link; degenerate_normals: the finger
  /// with the unusable normal), -1 otherwise and always for parallel jaws
  /// (collision::GraspGeometry::finger). JSON key "finger", written only when >= 0.
  int finger = -1;
  /// Why a rejected candidate was rejected, in words: the colliding part and
  /// obstacle, the finger that found no surface, the contact whose normal is
  /// unusable, or the wrench the contacts cannot resist. Empty for a grasp that
  /// holds. JSON key "reason", written only when non-empty.
  std::string reason;
  GraspMetrics metrics;
  /// The object cluster the grasp touches (the cluster of the object point
  /// nearest its first contact; see Evaluator), -1 when none is near.
  int object = -1;
};

/// The score of a grasp that holds (status ok):
///
///   score = force_weight * 1 / (1 + f_max / (m g))
///         + (1 - force_weight) * antipodal_margin,
///   antipodal_margin = clamp(1 - max_i(angle_i) / atan(mu), 0, 1),
///
/// with f_max the required largest normal force (newtons) against the external
/// wrench, m g the weight (mass_kg * |gravity|, newtons; when it is 0, f_max / (m g)
/// is taken as 0), angle_i the angle between contact i's inward normal and the
/// contact line, mu the friction coefficient. So the grasp that holds with the
/// least squeeze and the most centred contacts ranks first. Range [0, 1]; a
/// rejected candidate scores 0.
///
/// A multi-finger grasp that holds is scored by FingertipGraspScore instead:
///
///   score = force_weight * 1 / (1 + f_max / (m g))
///         + (1 - force_weight) * isotropy,
///   isotropy = sigma_min(G~) / sigma_max(G~)  (in [0, 1]),
///
/// with G~ the torque-scaled grasp matrix of the contacts with point-contact
/// friction (3 force columns a contact, torque rows divided by the torque
/// reference length; GraspMetrics::isotropy). The antipodal margin means
/// nothing for three or more contacts; the isotropy rewards contacts whose
/// forces reach every wrench direction about equally (0 when some direction
/// cannot be resisted at all). It costs one 6 x 3k SVD, where the
/// Ferrari-Canny epsilon costs a 6-D convex hull (about 10 ms for three soft
/// fingers), so epsilon is reported for the listed grasps but does not rank.
struct ScoreOptions {
  double force_weight = 0.75;   ///< in [0, 1]
  void Validate() const;        ///< throws std::invalid_argument naming the field
};

/// The formula above. weight_n = m g in newtons (>= 0), max_normal_force_n >= 0,
/// angles in radians, mu > 0.
double GraspScore(double max_normal_force_n, double weight_n, const std::vector<double>& antipodal_angles_rad,
                  double friction_coefficient, const ScoreOptions& options = {});

/// The multi-finger formula above. weight_n >= 0, max_normal_force_n >= 0,
/// isotropy in [0, 1].
double FingertipGraspScore(double max_normal_force_n, double weight_n, double isotropy,
                           const ScoreOptions& options = {});

/// Orders results best first: status ok before any rejection, then higher score,
/// then lower candidate_index (a total order, so the ranking does not depend on
/// how the work was split). Sets rank = 1, 2, ... on the ok results and 0 on the
/// rejected ones (which follow in candidate order).
void SortAndRank(std::vector<GraspResult>* results);

/// Puts ranked results back in candidate order (lower candidate_index first),
/// keeping their ranks: how `evaluate` returns given poses when no top K is asked
/// for, every pose where it was given, with its status.
void OrderByCandidate(std::vector<GraspResult>* results);

}  // namespace graspeval::pipeline
