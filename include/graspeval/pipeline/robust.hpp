// graspeval::pipeline robust grasp quality: the probability that a grasp holds
// when the world differs from the nominal one by the usual uncertainties of a
// perception and grasping stack (after the "probability of force closure" of
// Dex-Net; Mahler et al. 2016, 2017).
//
// Noise model. Sample j of a grasp at X_BG draws, independently:
//   - a gripper pose error relative to the object, a twist in {G}: the pose is
//     X_BG * [Exp(w) | d] with d ~ N(0, pose_sigma_m^2 I_3) (metres) and the
//     rotation vector w ~ N(0, pose_sigma_rad^2 I_3) (radians, about the TCP);
//   - the friction coefficient mu' = max(0, mu + mu_sigma z) (truncated at 0);
//     a soft finger's torsional coefficient gamma, which grows with mu for a
//     pad contact (gamma about (2/3) mu a), is scaled by mu' / mu;
//   - each contact's inward normal tilted by the rotation vector
//     normal_sigma_rad (z_1 t + z_2 o) (t, o its contact frame's tangents);
//   - the object mass m' = max(0, m + mass_sigma_kg z);
//   - the centre of mass c' = c + com_sigma_m z_3 (z_3 ~ N(0, I_3)).
// The perturbed pose is checked and closed again (collision::EvaluateGeometry
// on the Evaluator's scene: a pose error can move the gripper into the table
// or off the object), then the mechanics run on the perturbed contacts, model,
// mass and centre. A sample holds when its required largest normal force
// against gravity is finite and at most the gripper's limit
// (Evaluator::max_grip_force_n()); a sample whose geometry fails (collision,
// no contact, unusable normals) or whose solver fails does not hold, and its
// required force counts as +infinity. Force closure is evaluated for every
// sample with contacts and a finite required force (a grasp in force closure
// resists every wrench, so an infinite required force rules it out); for two
// soft-finger contacts whose contact line lies inside both friction cones the
// verdict is known without the SOCP (a strictly interior squeeze exists).
//
// Determinism: sample j of the grasp with candidate index k draws its standard
// normals, always the same number in the same order whatever the sigmas, from
// a generator seeded from (seed, k, j). So results do not depend on the thread
// count or the order grasps are evaluated in, and estimates for different
// sigmas share their random numbers (common random numbers: with everything
// else fixed, a larger pose_sigma_m scales the same pose errors).
//
// Cost: samples x (one contact search + one or two small SOCPs). The SOCPs
// keep their pattern across samples of a grasp (and across grasps), so each is
// an Update + Solve of the kept solver (mechanics::MetricsWorkspace). With all
// pose sigmas 0 the contact search runs once per grasp.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "graspeval/collision/geometry.hpp"
#include "graspeval/mechanics/metrics.hpp"
#include "graspeval/pipeline/evaluator.hpp"
#include "graspeval/pipeline/results.hpp"

namespace graspeval::pipeline {

/// Settings of the robust evaluation. Defaults: a calibrated arm and a depth
/// camera (5 mm, about 3 degrees), friction known to +-0.1, the centre of mass
/// to 1 cm; mass and normal noise off (the pose error already moves the
/// contacts over the measured normals). Validate() throws
/// std::invalid_argument naming the first bad field.
struct RobustOptions {
  int samples = 64;               ///< S, perturbed worlds per grasp, in [1, 1000000]
  double pose_sigma_m = 0.005;    ///< gripper translation error per axis, metres (>= 0, <= 1)
  double pose_sigma_rad = 0.05;   ///< gripper rotation error per axis, radians (>= 0, <= 1)
  double mu_sigma = 0.1;          ///< friction coefficient error, dimensionless (>= 0, <= 10)
  double normal_sigma_rad = 0.0;  ///< contact normal tilt per tangent axis, radians (>= 0, <= 1)
  double mass_sigma_kg = 0.0;     ///< object mass error, kg (>= 0, finite)
  double com_sigma_m = 0.01;      ///< centre-of-mass error per axis, metres (>= 0, <= 1)
  std::uint64_t seed = 1;         ///< with the candidate index and the sample, seeds each sample
  void Validate() const;
};

/// Per-thread scratch memory of the robust evaluation (a contact-search
/// workspace and the kept SOCPs). Never share one between threads running at
/// the same time.
struct RobustWorkspace {
  RobustWorkspace() = default;
  /// metrics.reuse_solvers = false gives a fresh solver Setup for every SOCP
  /// (for measuring the reuse).
  explicit RobustWorkspace(const mechanics::MetricsWorkspace::Options& metrics)
      : metrics_ws(metrics) {}
  collision::GeometryWorkspace geometry_ws;
  mechanics::MetricsWorkspace metrics_ws;
  mechanics::GraspInput input;  // reused per sample
  std::vector<double> forces;   // per sample
};

/// The robust estimate of one grasp: `nominal` is the Evaluator's result for
/// it (its pose, candidate index and the object it touches; rejected grasps
/// too, as long as the pose is rigid). The centre of mass c is the nominal
/// grasp's object centre. Throws std::invalid_argument on invalid options or
/// a pose that is not rigid.
RobustResult EvaluateRobust(const Evaluator& evaluator, const GraspResult& nominal,
                            const RobustOptions& options, RobustWorkspace& workspace);

/// Sets metrics.robust of every grasp in `grasps` whose status is not
/// invalid_pose (and, with only_holding, whose status is ok), on
/// evaluator.options().num_threads threads. The result does not depend on the
/// thread count.
void EvaluateRobust(const Evaluator& evaluator, const RobustOptions& options,
                    std::vector<GraspResult>* grasps, bool only_holding = false);

/// What orders the ranked grasps.
enum class RankBy {
  kNominal,  ///< the nominal score (SortAndRank)
  kRobust,   ///< p_hold, then the nominal score, then the candidate index
};
/// "nominal", "robust".
const char* ToString(RankBy rank_by);

/// Orders results as SortAndRank does, with the holding grasps ordered by
/// robust p_hold first (a grasp without a robust estimate counts as p_hold 0),
/// then score, then candidate index. Sets rank = 1, 2, ... on the ok results.
void SortAndRankRobust(std::vector<GraspResult>* results);

/// Evaluator::Rank with robust estimates for the reported grasps:
///   kNominal: the top_k ranked grasps (rejected ones kept with keep_rejected
///             get none); cost top_k x S samples.
///   kRobust:  every holding candidate that Rank lists (near-duplicates of
///             better-scored grasps are left out first, RankOptions::
///             min_separation_m) is estimated, then ranked by p_hold and cut
///             to top_k; cost (listed holding candidates) x S samples,
///             typically under 10% of the candidates on single views.
/// summary.robust_s is the wall time of the robust part.
RankResult RankRobust(const Evaluator& evaluator, const RankOptions& rank,
                      const RobustOptions& robust, RankBy rank_by = RankBy::kNominal,
                      const ProgressCallback& progress = {});

/// Evaluator::Evaluate with a robust estimate for every returned grasp with a
/// rigid pose; kRobust orders the holding grasps by p_hold (before top_k).
RankResult EvaluateRobustPoses(const Evaluator& evaluator,
                               const std::vector<Eigen::Matrix4d>& poses, int top_k,
                               bool keep_rejected, const RobustOptions& robust,
                               RankBy rank_by = RankBy::kNominal,
                               const ProgressCallback& progress = {});

namespace internal {
/// The two-contact shortcut of the robust force-closure count (true only when
/// the force-closure SOCP's verdict is certainly true), exposed for its test.
bool CertainlyForceClosureForTesting(const mechanics::GraspInput& input);
}  // namespace internal

}  // namespace graspeval::pipeline
