// graspeval::pipeline candidate sampling: antipodal grasp candidates for a
// parallel-jaw gripper from points and outward normals (the approach of Dex-Net
// and GPD, on a point cloud).
//
// For each sample: a random point p with outward normal n; the closing axis runs
// into the object, along -n or (as Dex-Net does) along a direction v drawn
// uniformly from the friction cone about -n. Points q on the line p + t v (t
// within the gripper's stroke, within line_radius_m of the line) are candidates
// for the opposite finger when their normal is nearly opposite to n and the line
// pq lies inside the friction cone at both points (Nguyen's antipodal
// condition, mu = friction_coefficient). Drawing v from the cone finds chords
// between visible points of a single view (a cylinder's front), where the
// exact antipode through the centre is hidden. The nearest such q along the line is taken; the grasp
// centre (the tool centre point of {G}) is the midpoint of p and q and the
// closing axis y is the unit vector from q to p. Around y, num_approach_angles
// approach directions z (perpendicular to y) are generated, centred on the
// direction from the sensor towards the grasp (so the palm comes from the
// sensor's side) and rejected when they would come from under the table or
// when SamplingOptions::approach_screen turns them down (the Evaluator's: the
// palm in the points, the open gripper under the support plane); the sampler
// then searches further pairs, within its bound on searches.
//
// The line search walks the line in steps of line_radius_m through a grid of
// cell 2 line_radius_m and stops early when no nearer q can remain: after the
// best q so far, when the line leaves the points' bounds, and when every q
// further along would have to face away from the viewpoint more than any
// indexed normal does (on a single view, whose normals all face the sensor,
// lines that run away from the sensor have no visible partner beyond a few
// millimetres). These exits never change the pair found.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "graspeval/cloud.hpp"

namespace graspeval::pipeline {

/// Settings of SampleAntipodalCandidates(). Validate() throws
/// std::invalid_argument naming the first bad field.
struct SamplingOptions {
  int num_samples = 500;                 ///< candidates wanted (>= 0); fewer when the cloud has too few antipodal pairs
  int max_attempts_per_sample = 64;      ///< random points drawn per wanted pair before giving up (>= 1)
  double min_width_m = 0.002;            ///< smallest accepted |pq|, metres (>= 0)
  double max_width_m = 0.08;             ///< largest accepted |pq| (the gripper's stroke), metres (> min_width_m)
  /// mu of the sampler's antipodal test (> 0): cone half-angle atan(mu), 35
  /// degrees by default. Wider than a typical contact model's (0.5, 26.6
  /// degrees) on purpose: on a single view the visible chords across an object
  /// rarely pass a 26.6 degree cone with estimated normals, and the mechanics
  /// stage decides with the real mu. Not much wider: the finger contacts
  /// (first touch of each pad) lean further than the sampled pair, so pairs
  /// near a 45 degree cone rarely hold (with 1.0 instead of 0.7 the share of
  /// holding candidates falls from 3.2% to 0.9% on the Kinect floor scene and
  /// from 21% to 8% on the generated cylinder), while a tighter cone needs many
  /// more draws per pair.
  double friction_coefficient = 0.7;
  double line_radius_m = 0.004;          ///< how far from the line p - t n a point q may lie, metres (> 0)
  int num_approach_angles = 5;           ///< approach directions per pair (>= 1), spread over +-approach_spread_rad
  double approach_spread_rad = 1.0471975511965976;  ///< half range of the roll about y (pi/3 default, in [0, pi])
  /// The TCP is placed at the pair's midpoint plus this along the approach z,
  /// metres: negative values put the contacts nearer the fingertips (the palm
  /// further from the object). |value| <= 0.1.
  double tcp_offset_m = 0.0;
  /// Sensor position in {B}; the central approach direction points from it to
  /// the grasp. Default: the origin of {B} (a camera frame).
  Eigen::Vector3d viewpoint_B = Eigen::Vector3d::Zero();
  /// Unit normal of the support plane pointing up (out of the table), when known:
  /// approaches with z . up > max_approach_up_dot (from below) are dropped.
  std::optional<Eigen::Vector3d> up_B;
  double max_approach_up_dot = 0.2;      ///< in [-1, 1]
  /// Optional screen of each approach: called with the candidate's pose X_BG
  /// (in {B}); an approach for which it returns false is not emitted, and the
  /// pair's other approaches are tried. It must depend on the pose only and
  /// be safe to call from several threads at once (it runs in the pair
  /// searches' threads), so the candidates stay the same for any num_threads.
  /// The Evaluator's Rank() keeps the palm off the scene's points and the
  /// open gripper above the support plane with it
  /// (collision::GripperScreenClear). Empty: every approach is emitted.
  std::function<bool(const Eigen::Matrix4d& X_BG)> approach_screen;
  int num_threads = 1;                   ///< threads searching pairs (>= 1); the result does not depend on it
  /// With up_B: the support plane is up_B . p = plane_offset_m, and points with
  /// up_B . p - plane_offset_m <= exclude_below_m (table points, within the
  /// plane's inlier band) are neither sampled as p nor used as q. -infinity
  /// (default) keeps every point.
  double plane_offset_m = 0.0;
  double exclude_below_m = -std::numeric_limits<double>::infinity();
  void Validate() const;
};

/// One candidate pose with the pair it came from.
struct Candidate {
  Eigen::Matrix4d X_BG = Eigen::Matrix4d::Identity();   ///< pose of the gripper frame {G} in {B}
  double pair_width_m = 0.0;   ///< |pq|
  int point_a = -1;            ///< index of p (the sampled point)
  int point_b = -1;            ///< index of q (the opposite point)
};

/// What one AntipodalSampler::Sample() call spent: pair searches (each draws
/// up to max_attempts_per_sample points p and walks a line from each), line
/// walks over all searches, and the searches that found a pair. Per group
/// (in the sampler's group order; empty without groups): its searches and the
/// pairs they found. With an approach screen, the approaches it turned down.
struct SamplingStats {
  long pair_searches = 0;
  long line_walks = 0;
  long pairs_found = 0;
  /// Approaches of the pairs used that SamplingOptions::approach_screen
  /// turned down (0 without a screen).
  long approaches_screened = 0;
  std::vector<long> group_searches, group_pairs;
};

/// The sampler with its point index built once (the Evaluator keeps one): the
/// points with finite coordinates and normals, minus the support-plane band,
/// stored in grid-cell order on a grid of cell 2 line_radius_m. Immutable;
/// Sample() is const and may run concurrently. Memory: about 56 bytes a point,
/// plus 2 to 4 bytes an occupied cell for a cell filter.
class AntipodalSampler {
 public:
  /// Builds the index from the index fields of `index_options` (line_radius_m,
  /// up_B, plane_offset_m, exclude_below_m; the others are ignored) and, for
  /// index_options.viewpoint_B, the largest angle between an indexed normal
  /// and the direction to that viewpoint (see Sample()). Throws
  /// std::invalid_argument when the sizes differ or those fields are invalid.
  /// Cost: O(N log N) for N points.
  ///
  /// `groups` (optional, one label a point: an object cluster >= 0, or -1)
  /// shares the draws between objects: each pair search first picks one of the
  /// groups with at least min_group_points indexed points, then draws its
  /// first points p from it, so a small object in clutter gets as many
  /// candidates as a large one. The groups start with equal weights; after
  /// each batch of pair searches a group's weight becomes the share of its
  /// searches that found a pair (with a prior of one half), so groups without
  /// antipodal pairs (a wall, a floor fragment) stop taking the draws. The
  /// first batch is a pilot of 16 searches per group, in turn; in clutter
  /// fewer per group, down to 4, so that it stays within half the searches
  /// allowed (beyond that there is no pilot). A group whose pilot searches all
  /// failed gets none after them, since each of its searches spends every
  /// attempt (on the Kinect depth frame 7 of 14 groups: the sampling took 40
  /// ms of a frame before, 17 ms after); the only group is never given up.
  /// Points labelled -1 are never p but may be the partner q.
  AntipodalSampler(PointsView points, NormalsView normals, const SamplingOptions& index_options,
                   const std::vector<int>* groups = nullptr, int min_group_points = 50);

  /// True when `options` has the index fields this sampler was built with
  /// (line_radius_m exactly; the plane fields within 1e-9).
  bool Matches(const SamplingOptions& options) const;

  /// As SampleAntipodalCandidates(points, normals, options, seed) for the points
  /// given at construction. Throws std::invalid_argument when the options are
  /// invalid or !Matches(options). A viewpoint_B other than the index's costs
  /// one O(N) pass for its facing angle.
  /// `stats`, when given, receives what the call spent (SamplingStats).
  std::vector<Candidate> Sample(const SamplingOptions& options, std::uint64_t seed,
                                SamplingStats* stats = nullptr) const;

  /// Points the sampler may draw from (finite point and normal, off the plane band).
  int num_indexed() const;
  /// Groups that share the draws (0 without groups, or when one group holds every point).
  int num_groups() const;
  /// Per group, in the sampler's group order (SamplingStats::group_searches):
  /// its label in the `groups` given to the constructor. When one group holds
  /// every point (num_groups() 0, every search on it): that group's label alone.
  const std::vector<int>& group_labels() const;

  struct Index;

 private:
  std::shared_ptr<const Index> index_;
};

/// Samples up to options.num_samples candidates. Points with a NaN coordinate or
/// normal are never sampled. Deterministic: the candidates for a seed are the
/// same on every run (pair k draws from its own std::mt19937_64 seeded from
/// (seed, k)), for any num_threads. Throws std::invalid_argument when the sizes differ or an option is
/// invalid. Cost: O(N log N) to index the points (an AntipodalSampler built for
/// the call), then about num_samples * (max_width_m / line_radius_m) grid look-ups.
std::vector<Candidate> SampleAntipodalCandidates(PointsView points, NormalsView normals,
                                                 const SamplingOptions& options, std::uint64_t seed);

/// Settings of SampleFingertipCandidates(), the sampler of multi-finger hands.
/// Validate() throws std::invalid_argument naming the first bad field.
///
/// Each candidate draws one surface point p with outward normal n (finite
/// point and normal, off the support-plane band; n is turned round when it
/// points towards the centroid of p's group, for recorded normals of either
/// sign), takes the approach z of {G} as -n tilted at random within
/// approach_tilt_rad (the palm comes from the free side of the surface,
/// towards the object), rolls the hand about z by a
/// uniform angle and puts the tool centre point depth beyond p along z, depth
/// uniform in [min_depth_m, max_depth_m]: the fingertips (around the TCP in the
/// hand's frame) then straddle the object around the line through p, and each
/// closes along its own path until the contact search finds the surface (or
/// reports the finger that finds none). The hand's preshape (e.g. a
/// Robotiq 3-finger's basic or wide mode) is the hand model itself
/// (collision::Robotiq3FingerHand).
struct FingertipSamplingOptions {
  int num_samples = 500;                 ///< candidates wanted (>= 0, <= 1e8)
  int max_attempts_per_sample = 16;      ///< points drawn per candidate before it is given up (>= 1)
  double min_depth_m = 0.012;            ///< TCP beyond the sampled point along the approach, metres (>= 0)
  double max_depth_m = 0.04;             ///< metres (>= min_depth_m, <= 0.5)
  double approach_tilt_rad = 0.26;       ///< largest tilt of the approach from -n, radians, in [0, pi/2)
  /// Unit normal of the support plane pointing up, when known: approaches with
  /// z . up > max_approach_up_dot (from below the table) are redrawn.
  std::optional<Eigen::Vector3d> up_B;
  double max_approach_up_dot = 0.2;      ///< in [-1, 1]
  /// With up_B: points with up_B . p - plane_offset_m <= exclude_below_m are
  /// never drawn (the table band); -infinity keeps every point.
  double plane_offset_m = 0.0;
  double exclude_below_m = -std::numeric_limits<double>::infinity();
  /// With up_B: points of the hand in {G} (its bodies' corners at full
  /// opening, say) that must stay at least min_clearance_m above the support
  /// plane (up_B . p >= plane_offset_m + min_clearance_m); an attempt that
  /// puts one lower is redrawn, so a hand beside a small object on a table is
  /// not posed with its fingers in the table. Empty: no check.
  std::vector<Eigen::Vector3d> clearance_points_G;
  double min_clearance_m = 0.0;  ///< metres, finite
  void Validate() const;
};

/// Samples up to options.num_samples multi-finger candidates (see
/// FingertipSamplingOptions). `groups` (optional, one label a point: an object
/// cluster >= 0, or -1 never drawn) shares the draws between objects: each
/// candidate first picks one of the groups with at least min_group_points
/// drawable points uniformly, then a point in it. Deterministic: candidate k
/// draws from its own std::mt19937_64 seeded from (seed, k), so the list does
/// not depend on threads or on the other candidates; a candidate whose draws
/// all fail (approach from below the table) is left out. Candidate::point_a is
/// the drawn point, point_b -1, pair_width_m 0. Throws std::invalid_argument
/// when the sizes differ or an option is invalid. Cost: O(N) to list the
/// drawable points, then O(1) a candidate.
std::vector<Candidate> SampleFingertipCandidates(PointsView points, NormalsView normals,
                                                 const FingertipSamplingOptions& options, std::uint64_t seed,
                                                 const std::vector<int>* groups = nullptr,
                                                 int min_group_points = 50);

/// The gripper frame for a grasp centre, closing axis y and approach z (z is
/// made perpendicular to y; throws std::invalid_argument when they are parallel).
Eigen::Matrix4d GraspPose(const Eigen::Vector3d& center_B, const Eigen::Vector3d& closing_y_B,
                          const Eigen::Vector3d& approach_z_B);

/// A well-mixed 64-bit seed for stream `index` of `seed` (SplitMix64).
std::uint64_t DeriveSeed(std::uint64_t seed, std::uint64_t index);

}  // namespace graspeval::pipeline
