#include "graspeval/pipeline/evaluator.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <unordered_map>

#include "graspeval/mechanics/grasp_matrix.hpp"
#include "graspeval/mechanics/metrics.hpp"
#include "pipeline/clusters.hpp"
#include "pipeline/pose.hpp"
#include "util/plane_basis.hpp"

namespace graspeval::pipeline {
namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

using internal::IsRigid;

Eigen::Isometry3d ToIsometry(const Eigen::Matrix4d& X) {
  Eigen::Isometry3d iso = Eigen::Isometry3d::Identity();
  iso.matrix() = X;
  return iso;
}

// The scene's support plane for a sampler's options (SamplingOptions or
// FingertipSamplingOptions): "up" is its normal, and its band is excluded
// unless the caller chose another exclusion.
template <typename SamplerOptions>
void UseSupportPlane(const collision::Scene& scene, SamplerOptions* sampling) {
  if (!scene.support_plane()) return;
  sampling->up_B = scene.support_plane()->normal.normalized();
  if (sampling->exclude_below_m == -std::numeric_limits<double>::infinity()) {
    sampling->plane_offset_m = scene.support_plane()->offset_m;
    sampling->exclude_below_m = scene.plane_inlier_distance_m();
  }
}

}  // namespace

mechanics::ContactModel DefaultContactModel() {
  mechanics::ContactModel model;
  model.type = mechanics::ContactModelType::kSoftFinger;
  model.friction_coefficient = 0.5;
  model.torsional_friction_coefficient_m = 0.003;
  return model;
}

collision::GeometryOptions DefaultGeometryOptions() {
  collision::GeometryOptions o;
  o.contact_band_m = 0.001;
  return o;
}

double DefaultMaxGripForce(const std::string& gripper_name) {
  if (gripper_name == "franka_panda") return 70.0;
  if (gripper_name == "robotiq_2f85") return 235.0;
  if (gripper_name == "robotiq_3f_basic" || gripper_name == "robotiq_3f_wide") return 60.0;
  return 100.0;
}

Eigen::Vector3d DefaultGravity(const std::optional<collision::SupportPlane>& plane) {
  if (plane) return -kStandardGravity * plane->normal.normalized();
  return Eigen::Vector3d(0.0, kStandardGravity, 0.0);
}

const char* ToString(InferredPolicy policy) {
  switch (policy) {
    case InferredPolicy::kOk: return "ok";
    case InferredPolicy::kPenalize: return "penalize";
    case InferredPolicy::kReject: return "reject";
  }
  return "unknown";
}

void EvaluatorOptions::Validate() const {
  contact_model.Validate();
  geometry.Validate();
  score.Validate();
  auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("EvaluatorOptions.") + what);
  };
  require(mass_kg >= 0.0 && std::isfinite(mass_kg), "mass_kg must be finite and >= 0");
  require(!gravity_mps2 || gravity_mps2->allFinite(), "gravity_mps2 must be finite");
  require(!max_grip_force_n || (*max_grip_force_n > 0.0 && std::isfinite(*max_grip_force_n)),
          "max_grip_force_n must be finite and > 0");
  require(cluster_tolerance_m >= 0.001 && cluster_tolerance_m <= 1.0, "cluster_tolerance_m must be in [0.001, 1]");
  require(num_threads >= 1 && num_threads <= 256, "num_threads must be in [1, 256]");
  require(inferred_score_factor >= 0.0 && inferred_score_factor <= 1.0, "inferred_score_factor must be in [0, 1]");
  require(inferred_friction_factor > 0.0 && inferred_friction_factor <= 1.0,
          "inferred_friction_factor must be in (0, 1]");
}

std::string RankSummary::BriefReport() const {
  char buf[512];
  std::snprintf(buf, sizeof(buf),
                "candidates %d, collision free %d, with contacts %d, scored %d, holding %d%s; sampling %.3f s, collision %.3f s, "
                "solve %.3f s (thread time, %d threads), evaluation %.3f s wall, total %.3f s",
                candidates, collision_free, with_contacts, scored, holding, cancelled ? " (cancelled)" : "", sampling_s,
                collision_s, solve_s, num_threads, evaluate_wall_s, total_s);
  return buf;
}

Evaluator::Evaluator(collision::Scene scene, collision::ParallelJawGripper gripper, PointsView points,
                     NormalsView normals, const EvaluatorOptions& options, const Eigen::Vector3d& viewpoint_B,
                     const std::vector<std::uint8_t>* observed)
    : scene_(std::move(scene)), gripper_(std::move(gripper)), points_(points), normals_(normals), options_(options),
      viewpoint_(viewpoint_B) {
  gripper_.Validate();
  Init(observed);
}

Evaluator::Evaluator(collision::Scene scene, collision::MultiFingerHand hand, PointsView points, NormalsView normals,
                     const EvaluatorOptions& options, const Eigen::Vector3d& viewpoint_B,
                     const std::vector<std::uint8_t>* observed)
    : scene_(std::move(scene)), hand_(std::move(hand)), points_(points), normals_(normals), options_(options),
      viewpoint_(viewpoint_B) {
  hand_->Validate();
  Init(observed);
}

Evaluator::Evaluator(const PreparedScene& prepared, collision::MultiFingerHand hand, const EvaluatorOptions& options)
    : Evaluator(prepared.scene ? *prepared.scene
                               : throw std::invalid_argument("Evaluator: the prepared scene has no collision scene"),
                std::move(hand), prepared.cloud.points, prepared.cloud.normals, options, prepared.viewpoint_B,
                prepared.observed.empty() ? nullptr : &prepared.observed) {
  all_round_approaches_ = prepared.fused;
}

const collision::ParallelJawGripper& Evaluator::gripper() const {
  if (hand_) throw std::logic_error("Evaluator::gripper(): this Evaluator holds a multi-finger hand");
  return gripper_;
}

const collision::MultiFingerHand& Evaluator::hand() const {
  if (!hand_) throw std::logic_error("Evaluator::hand(): this Evaluator holds a parallel-jaw gripper");
  return *hand_;
}

collision::GraspGeometry Evaluator::EvaluateGeometry(const Eigen::Isometry3d& X_BG,
                                                     collision::GeometryWorkspace& workspace) const {
  return hand_ ? collision::EvaluateGeometry(scene_, *hand_, X_BG, options_.geometry, workspace)
               : collision::EvaluateGeometry(scene_, gripper_, X_BG, options_.geometry, workspace);
}

namespace {

// Up: the support plane's normal, else against gravity (z of {B} without either).
Eigen::Vector3d UpDirection(const std::optional<SupportPlane>& plane,
                            const Eigen::Vector3d& gravity) {
  if (plane) return plane->normal.normalized();
  if (gravity.norm() > 0.0) return -gravity.normalized();
  return Eigen::Vector3d::UnitZ();
}

// The distance between the lo and hi quantiles of v (nearest rank; v is reordered).
double Extent(std::vector<double>& v, double lo, double hi) {
  if (v.empty()) return 0.0;
  const auto at = [&](double q) {
    const size_t k =
        std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size() - 1) + 0.5));
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return v[k];
  };
  const double a = at(lo), b = at(hi);
  return b - a;
}

// ObjectInfo of every large cluster: widths across the narrow horizontal axis
// and heights. max_opening_m 0: a hand (fits_stroke false).
std::vector<ObjectInfo> DescribeObjects(const internal::ObjectClusters& c,
                                        const std::vector<char>& large, const Eigen::Vector3d& up,
                                        double max_opening_m) {
  const auto basis = ::graspeval::internal::PlaneBasis(up);
  const Eigen::Vector3d &e1 = basis.first, &e2 = basis.second;
  const int n = c.num_clusters();
  std::vector<std::vector<int>> members(static_cast<size_t>(n));
  for (size_t j = 0; j < c.cluster_of_point.size(); ++j) {
    const int l = c.cluster_of_point[j];
    if (l >= 0 && large[static_cast<size_t>(l)])
      members[static_cast<size_t>(l)].push_back(static_cast<int>(j));
  }
  std::vector<ObjectInfo> out;
  for (int l = 0; l < n; ++l) {
    if (!large[static_cast<size_t>(l)]) continue;
    const std::vector<int>& m = members[static_cast<size_t>(l)];
    ObjectInfo o;
    o.object = l;
    o.points = static_cast<int>(m.size());
    o.centroid_B = c.centroids[static_cast<size_t>(l)];
    // At most kMaxPoints of them, evenly strided: the extents are quantiles.
    constexpr size_t kMaxPoints = 1000;
    const size_t stride = std::max<size_t>(1, (m.size() + kMaxPoints - 1) / kMaxPoints);
    std::vector<Eigen::Vector2d> flat;
    std::vector<double> vertical;
    for (size_t k = 0; k < m.size(); k += stride) {
      const Eigen::Vector3d p = c.object_points.col(m[k]);
      flat.emplace_back(p.dot(e1), p.dot(e2));
      vertical.push_back(p.dot(up));
    }
    // The narrowest horizontal extent: directions 15 degrees apart, then 3
    // degrees apart around the best (within 1.5 degrees of the narrowest axis:
    // at most 2.6% of the length added).
    std::vector<double> across(flat.size());
    const auto extent_at = [&](double t) {
      const Eigen::Vector2d dir(std::cos(t), std::sin(t));
      for (size_t k = 0; k < flat.size(); ++k) across[k] = flat[k].dot(dir);
      return Extent(across, 0.02, 0.98);
    };
    double best_t = 0.0;
    o.width_m = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 12; ++a) {
      const double t = a * M_PI / 12.0, w = extent_at(t);
      if (w < o.width_m) {
        o.width_m = w;
        best_t = t;
      }
    }
    for (const int a : {-2, -1, 1, 2})
      o.width_m = std::min(o.width_m, extent_at(best_t + a * M_PI / 60.0));
    o.height_m = Extent(vertical, 0.02, 0.98);
    o.fits_stroke = max_opening_m > 0.0 && o.width_m <= max_opening_m;
    out.push_back(o);
  }
  return out;
}

}  // namespace

void Evaluator::Init(const std::vector<std::uint8_t>* observed) {
  options_.Validate();
  if (points_.cols() != normals_.cols())
    throw std::invalid_argument("Evaluator: " + std::to_string(points_.cols()) + " points but " +
                                std::to_string(normals_.cols()) + " normals");
  if (!viewpoint_.allFinite()) throw std::invalid_argument("Evaluator: viewpoint_B must be finite");
  gravity_ = options_.gravity_mps2 ? *options_.gravity_mps2 : DefaultGravity(scene_.support_plane());
  max_grip_force_n_ = options_.max_grip_force_n ? *options_.max_grip_force_n : DefaultMaxGripForce(gripper_name());

  // Object points: finite and off the support plane, in Euclidean clusters.
  const auto& plane = scene_.support_plane();
  internal::ObjectClusters clusters =
      internal::ClusterObjects(points_, plane, scene_.plane_inlier_distance_m(), options_.cluster_tolerance_m);
  if (clusters.object_points.cols() > 0) object_centroid_ = clusters.object_points.rowwise().mean();
  const int num_labels = clusters.num_clusters();
  num_large_clusters_ = 0;
  large_cluster_.assign(static_cast<size_t>(num_labels), 0);
  for (int l = 0; l < num_labels; ++l)
    if (clusters.counts[static_cast<size_t>(l)] >= kMinSampledObjectPoints) {
      large_cluster_[static_cast<size_t>(l)] = 1;
      ++num_large_clusters_;
    }
  objects_ = DescribeObjects(clusters, large_cluster_, UpDirection(plane, gravity_),
                             hand_ ? 0.0 : gripper_.max_opening_m);
  cluster_centroids_ = std::move(clusters.centroids);
  object_observed_.assign(clusters.input_index.size(), 1);
  if (observed) {
    if (observed->size() != static_cast<size_t>(points_.cols()))
      throw std::invalid_argument("Evaluator: " + std::to_string(observed->size()) + " observed flags for " +
                                  std::to_string(points_.cols()) + " points");
    for (size_t j = 0; j < clusters.input_index.size(); ++j)
      object_observed_[j] = (*observed)[static_cast<size_t>(clusters.input_index[j])] != 0;
  }
  has_inferred_points_ = std::find(object_observed_.begin(), object_observed_.end(), 0) != object_observed_.end();
  object_points_ = std::move(clusters.object_points);
  cluster_of_point_ = std::move(clusters.cluster_of_point);
  cluster_of_input_ = std::move(clusters.cluster_of_input);
  grid_ = std::move(clusters.grid);
  if (has_inferred_points_ && grid_) {
    cell_has_inferred_.assign(static_cast<size_t>(grid_->num_cells()), 0);
    const std::vector<int>& ids = grid_->ids();
    for (Eigen::Index c = 0; c < grid_->num_cells(); ++c) {
      const auto [b, e] = grid_->CellRange(c);
      for (int k = b; k < e; ++k)
        if (!object_observed_[static_cast<size_t>(ids[static_cast<size_t>(k)])]) {
          cell_has_inferred_[static_cast<size_t>(c)] = 1;
          break;
        }
    }
  }

  SamplingOptions index;
  index.viewpoint_B = viewpoint_;
  if (plane) {
    index.up_B = plane->normal.normalized();
    index.plane_offset_m = plane->offset_m;
    index.exclude_below_m = scene_.plane_inlier_distance_m();
  }
  sampler_ = std::make_shared<const AntipodalSampler>(points_, normals_, index, &cluster_of_input_, kMinSampledObjectPoints);
}

Evaluator::Evaluator(const PreparedScene& prepared, collision::ParallelJawGripper gripper,
                     const EvaluatorOptions& options)
    : Evaluator(prepared.scene ? *prepared.scene
                               : throw std::invalid_argument("Evaluator: the prepared scene has no collision scene"),
                std::move(gripper), prepared.cloud.points, prepared.cloud.normals,
                options, prepared.viewpoint_B,
                prepared.observed.empty() ? nullptr : &prepared.observed) {
  all_round_approaches_ = prepared.fused;
}

Eigen::Vector3d Evaluator::ObjectCenter(const Eigen::Vector3d& p_B) const {
  const int cluster = ObjectCluster(p_B);
  return cluster < 0 ? object_centroid_ : cluster_centroids_[static_cast<size_t>(cluster)];
}

int Evaluator::ObjectCluster(const Eigen::Vector3d& p_B) const {
  const int j = NearestObjectPoint(p_B);
  return j < 0 ? -1 : cluster_of_point_[static_cast<size_t>(j)];
}

bool Evaluator::IsObserved(const Eigen::Vector3d& p_B) const {
  if (!has_inferred_points_) return true;
  // No completed point in the 27 cells the nearest-point search visits: the
  // nearest point, if any, was seen.
  if (grid_ && p_B.allFinite() &&
      grid_->ForEachNearCell(grid_->CellOf(p_B), [&](std::int64_t cell) {
        return cell_has_inferred_[static_cast<size_t>(cell)] == 0;
      }))
    return true;
  const int j = NearestObjectPoint(p_B);
  return j < 0 || object_observed_[static_cast<size_t>(j)] != 0;
}

mechanics::ContactModel Evaluator::ContactModelFor(int inferred_contacts) const {
  mechanics::ContactModel model = options_.contact_model;
  if (inferred_contacts > 0 && options_.inferred == InferredPolicy::kPenalize) {
    model.friction_coefficient *= options_.inferred_friction_factor;
    model.torsional_friction_coefficient_m *= options_.inferred_friction_factor;
  }
  return model;
}

int Evaluator::NearestObjectPoint(const Eigen::Vector3d& p_B) const {
  if (!p_B.allFinite() || object_points_.cols() == 0) return -1;
  int best = -1;
  double best_d2 = std::numeric_limits<double>::infinity();
  grid_->ForEachNear(grid_->CellOf(p_B), [&](int j) {
    const double d2 = (object_points_.col(j) - p_B).squaredNorm();
    if (d2 < best_d2 || (d2 == best_d2 && j < best)) {
      best_d2 = d2;
      best = j;
    }
  });
  return best;
}

GraspResult Evaluator::EvaluateOne(const Eigen::Matrix4d& X_BG, int candidate_index,
                                   collision::GeometryWorkspace& geometry_ws,
                                   mechanics::MetricsWorkspace& metrics_ws) const {
  GraspResult r = EvaluateCandidate(X_BG, candidate_index, geometry_ws, metrics_ws, /*explain_rejected=*/true, nullptr);
  AddEpsilon(&r);
  return r;
}

void Evaluator::AddEpsilon(GraspResult* r) const {
  if (!hand_ || !options_.compute_epsilon || r->status != GraspStatus::kOk) return;
  mechanics::GraspInput input;
  input.contacts = r->contacts;
  input.model = options_.contact_model;
  input.center = r->object < 0 ? object_centroid_ : cluster_centroids_[static_cast<size_t>(r->object)];
  try {
    r->metrics.epsilon = mechanics::EvaluateEpsilon(input);
  } catch (const std::invalid_argument&) {
    // More primitive wrenches than the hull allows (a hand with many fingers): none reported.
  }
}

GraspResult Evaluator::EvaluateCandidate(const Eigen::Matrix4d& X_BG, int candidate_index,
                                         collision::GeometryWorkspace& geometry_ws,
                                         mechanics::MetricsWorkspace& metrics_ws, bool explain_rejected,
                                         double* geometry_s) const {
  GraspResult r;
  r.candidate_index = candidate_index;
  r.X_BG = X_BG;
  if (!IsRigid(X_BG)) {
    r.status = GraspStatus::kInvalidPose;
    return r;
  }
  const collision::GraspGeometry g = EvaluateGeometry(ToIsometry(X_BG), geometry_ws);
  if (geometry_s) *geometry_s = g.collision_time_s + g.contact_time_s;
  r.contacts = g.contacts;
  r.width_m = g.width_m;
  r.travel_m = g.travel_m;
  r.finger = g.finger;
  r.contact_observed.resize(r.contacts.size());
  for (size_t i = 0; i < r.contacts.size(); ++i) {
    r.contact_observed[i] = IsObserved(r.contacts[i].position) ? 1 : 0;
    if (!r.contact_observed[i]) ++r.inferred_contacts;
  }
  r.reason = g.reason;
  switch (g.status) {
    case collision::GeometryStatus::kInCollision: r.status = GraspStatus::kInCollision; return r;
    case collision::GeometryStatus::kNoContact: r.status = GraspStatus::kNoContact; return r;
    case collision::GeometryStatus::kDegenerateNormals: r.status = GraspStatus::kDegenerateNormals; return r;
    case collision::GeometryStatus::kOk: break;
  }
  if (r.inferred_contacts > 0 && options_.inferred == InferredPolicy::kReject) {
    r.status = GraspStatus::kInferredContact;
    r.reason = std::to_string(r.inferred_contacts) + " of " + std::to_string(r.contacts.size()) +
               " contacts lie on completed (unseen) surface";
    return r;
  }
  mechanics::GraspInput input;
  input.contacts = g.contacts;
  input.model = ContactModelFor(r.inferred_contacts);
  r.object = ObjectCluster(g.contacts.empty() ? Eigen::Vector3d(X_BG.block<3, 1>(0, 3)) : g.contacts[0].position);
  input.center = r.object < 0 ? object_centroid_ : cluster_centroids_[static_cast<size_t>(r.object)];
  mechanics::ExternalWrench gravity;
  gravity.name = "gravity";
  gravity.force_n = options_.mass_kg * gravity_;
  try {
    input.Validate();
    r.metrics.required_force.push_back(mechanics::EvaluateRequiredForce(input, gravity, &metrics_ws));
    if (input.contacts.size() == 2) r.metrics.antipodal = mechanics::EvaluateAntipodal(input);
  } catch (const std::invalid_argument& e) {
    // Contacts the mechanics cannot use (coincident points, zero normal).
    r.status = GraspStatus::kDegenerateNormals;
    r.reason = std::string("the mechanics cannot use the contacts: ") + e.what();
    return r;
  }
  // Force closure is evaluated for grasps that hold, and for cannot_hold ones
  // only when they are reported (on single views most scored candidates cannot
  // hold, and for the ranking their second SOCP would decide nothing).
  const auto force_closure = [&]() -> bool {
    if (!options_.compute_force_closure) return true;
    try {
      r.metrics.force_closure = mechanics::EvaluateForceClosure(input, &metrics_ws);
      return true;
    } catch (const std::invalid_argument&) {
      return false;
    }
  };
  const mechanics::RequiredForceResult& rf = r.metrics.required_force.front();
  switch (rf.status) {
    case mechanics::RequiredForceStatus::kSolverFailed:
      r.status = GraspStatus::kSolverFailed;
      r.reason = "the required-force problem against " + rf.name + " was not solved to tolerance";
      return r;
    case mechanics::RequiredForceStatus::kInfeasible: break;
    case mechanics::RequiredForceStatus::kSolved: break;
  }
  if (rf.status == mechanics::RequiredForceStatus::kInfeasible || !(rf.max_normal_force_n <= max_grip_force_n_)) {
    r.status = GraspStatus::kCannotHold;
    if (explain_rejected) force_closure();
    if (rf.status == mechanics::RequiredForceStatus::kInfeasible) {
      r.reason = "no contact forces inside the friction cones resist " + rf.name;
    } else {
      char buf[160];
      std::snprintf(buf, sizeof buf, "resisting %s takes %.4g N at one contact, above the %.4g N limit",
                    rf.name.c_str(), rf.max_normal_force_n, max_grip_force_n_);
      r.reason = buf;
    }
    return r;
  }
  if (!force_closure()) {
    r.status = GraspStatus::kDegenerateNormals;
    r.reason = "the force-closure test cannot use the contacts";
    return r;
  }
  r.status = GraspStatus::kOk;
  if (hand_) {
    // The isotropy of the torque-scaled point-friction grasp matrix.
    const Eigen::MatrixXd G(mechanics::GraspMatrix(input.contacts, mechanics::ContactModelType::kPointFriction,
                                                   input.center, input.TorqueReferenceLength()));
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(G);
    const Eigen::VectorXd sv = svd.singularValues();
    const double isotropy = sv.size() >= 6 && sv[0] > 0.0 ? std::clamp(sv[5] / sv[0], 0.0, 1.0) : 0.0;
    r.metrics.isotropy = isotropy;
    r.score = FingertipGraspScore(std::max(0.0, rf.max_normal_force_n), options_.mass_kg * gravity_.norm(), isotropy,
                                  options_.score);
  } else {
    std::vector<double> angles;
    if (r.metrics.antipodal) angles.assign(r.metrics.antipodal->angles_rad.begin(), r.metrics.antipodal->angles_rad.end());
    r.score = GraspScore(std::max(0.0, rf.max_normal_force_n), options_.mass_kg * gravity_.norm(), angles,
                         std::max(options_.contact_model.TangentialFriction(), 1e-9), options_.score);
  }
  if (options_.inferred == InferredPolicy::kPenalize)
    r.score *= std::pow(options_.inferred_score_factor, r.inferred_contacts);
  return r;
}

RankResult Evaluator::Run(const std::vector<Eigen::Matrix4d>& poses, int top_k, bool keep_rejected,
                          const ProgressCallback& progress, double min_separation_m,
                          double min_separation_rad) const {
  if (top_k < 0) throw std::invalid_argument("top_k must be >= 0");
  if (!(min_separation_m >= 0.0) || !std::isfinite(min_separation_m))
    throw std::invalid_argument("RankOptions.min_separation_m must be finite and >= 0");
  if (!(min_separation_rad >= 0.0) || !std::isfinite(min_separation_rad))
    throw std::invalid_argument("RankOptions.min_separation_rad must be finite and >= 0");
  const auto t0 = Clock::now();
  const int n = static_cast<int>(poses.size());
  std::vector<GraspResult> results(static_cast<size_t>(n));
  std::vector<char> done_flags(static_cast<size_t>(n), 0);
  const int threads = std::max(1, std::min(options_.num_threads, std::max(1, n)));
  std::atomic<int> next{0}, done{0};
  std::atomic<bool> cancel{false};
  std::vector<double> collision_s(static_cast<size_t>(threads), 0.0), solve_s(static_cast<size_t>(threads), 0.0);
  std::mutex error_mutex;
  std::exception_ptr error;
  constexpr int kChunk = 8;

  auto work = [&](int tid, bool report) {
    try {
      collision::GeometryWorkspace geometry_ws;
      mechanics::MetricsWorkspace metrics_ws;
      int since_report = 0;
      while (!cancel.load(std::memory_order_relaxed)) {
        const int begin = next.fetch_add(kChunk);
        if (begin >= n) break;
        const int end = std::min(n, begin + kChunk);
        for (int i = begin; i < end; ++i) {
          const auto a = Clock::now();
          double geometry_s = 0.0;
          results[static_cast<size_t>(i)] =
              EvaluateCandidate(poses[static_cast<size_t>(i)], i, geometry_ws, metrics_ws, keep_rejected, &geometry_s);
          const double total = Seconds(a, Clock::now());
          collision_s[static_cast<size_t>(tid)] += std::min(total, geometry_s);
          solve_s[static_cast<size_t>(tid)] += std::max(0.0, total - geometry_s);
          done_flags[static_cast<size_t>(i)] = 1;
        }
        const int d = done.fetch_add(end - begin) + (end - begin);
        since_report += end - begin;
        if (report && progress && since_report >= 64) {
          since_report = 0;
          if (!progress(d, n)) cancel = true;
        }
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      cancel = true;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work, t, false);
  work(0, true);
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);

  RankResult out;
  RankSummary& s = out.summary;
  s.cancelled = cancel.load();
  s.num_threads = threads;
  for (int t = 0; t < threads; ++t) {
    s.collision_s += collision_s[static_cast<size_t>(t)];
    s.solve_s += solve_s[static_cast<size_t>(t)];
  }
  std::vector<GraspResult> kept;
  kept.reserve(results.size());
  for (int i = 0; i < n; ++i) {
    if (!done_flags[static_cast<size_t>(i)]) continue;
    GraspResult& r = results[static_cast<size_t>(i)];
    ++s.candidates;
    ++s.status_counts[static_cast<int>(r.status)];
    if (r.status != GraspStatus::kInCollision && r.status != GraspStatus::kInvalidPose) ++s.collision_free;
    if (r.status == GraspStatus::kOk || r.status == GraspStatus::kSolverFailed || r.status == GraspStatus::kCannotHold) {
      ++s.with_contacts;
      ++s.scored;
    }
    if (r.status == GraspStatus::kOk) ++s.holding;
    kept.push_back(std::move(r));
  }
  {
    std::vector<char> holds(cluster_centroids_.size(), 0);
    for (const GraspResult& r : kept)
      if (r.status == GraspStatus::kOk && r.object >= 0 && large_cluster_[static_cast<size_t>(r.object)])
        holds[static_cast<size_t>(r.object)] = 1;
    s.objects = num_large_clusters_;
    for (const char h : holds) s.objects_holding += h;
    // Per object: its scored candidates, holding ones, and those closing across it.
    std::vector<int> slot(cluster_centroids_.size(), -1);
    for (size_t k = 0; k < objects_.size(); ++k) {
      slot[static_cast<size_t>(objects_[k].object)] = static_cast<int>(k);
      ObjectSummary o;
      o.info = objects_[k];
      s.per_object.push_back(o);
    }
    const Eigen::Vector3d up = UpDirection(scene_.support_plane(), gravity_);
    const double sin_max_tilt = std::sin(M_PI / 6.0);
    for (const GraspResult& r : kept) {
      if (r.object < 0 || static_cast<size_t>(r.object) >= slot.size() ||
          slot[static_cast<size_t>(r.object)] < 0)
        continue;
      ObjectSummary& o = s.per_object[static_cast<size_t>(slot[static_cast<size_t>(r.object)])];
      if (r.status == GraspStatus::kOk || r.status == GraspStatus::kSolverFailed ||
          r.status == GraspStatus::kCannotHold)
        ++o.scored;
      if (r.status != GraspStatus::kOk) continue;
      ++o.holding;
      const Eigen::Vector3d closing = r.X_BG.block<3, 1>(0, 1);
      if (std::abs(closing.dot(up)) <= sin_max_tilt * closing.norm()) ++o.holding_across;
    }
  }
  SortAndRank(&kept);
  std::vector<GraspResult>& grasps = out.grasps;
  int ranked = 0;
  // A listed grasp near r (tool centre within min_separation_m, relative
  // rotation below min_separation_rad): r is a near-duplicate.
  const double cos_half = std::cos(0.5 * min_separation_rad);
  auto duplicate = [&](const GraspResult& r) {
    if (!(min_separation_m > 0.0)) return false;
    const Eigen::Quaterniond q(Eigen::Matrix3d(r.X_BG.block<3, 3>(0, 0)));
    for (int k = 0; k < ranked; ++k) {
      const GraspResult& g = grasps[static_cast<size_t>(k)];
      if ((g.X_BG.block<3, 1>(0, 3) - r.X_BG.block<3, 1>(0, 3)).norm() >= min_separation_m) continue;
      const Eigen::Quaterniond p(Eigen::Matrix3d(g.X_BG.block<3, 3>(0, 0)));
      if (std::abs(p.dot(q)) > cos_half) return true;  // angle between them < min_separation_rad
    }
    return false;
  };
  for (GraspResult& r : kept) {
    if (r.status == GraspStatus::kOk) {
      if (duplicate(r)) {
        ++s.duplicates;
        continue;
      }
      if (top_k == 0 || ranked < top_k) {
        r.rank = ranked + 1;
        grasps.push_back(std::move(r));
        ++ranked;
      }
    } else if (keep_rejected) {
      grasps.push_back(std::move(r));
    }
  }
  if (hand_ && options_.compute_epsilon) {
    // The epsilon of the returned holding grasps, over the same threads.
    std::atomic<size_t> next_grasp{0};
    auto eps_work = [&]() {
      for (size_t i = next_grasp.fetch_add(1); i < grasps.size(); i = next_grasp.fetch_add(1)) AddEpsilon(&grasps[i]);
    };
    std::vector<std::thread> eps_pool;
    for (int t = 1; t < threads; ++t) eps_pool.emplace_back(eps_work);
    eps_work();
    for (auto& th : eps_pool) th.join();
  }
  if (progress && !s.cancelled) progress(s.candidates, n);
  s.evaluate_wall_s = Seconds(t0, Clock::now());
  s.total_s = s.evaluate_wall_s;
  return out;
}

RankResult Evaluator::RankCandidates(const std::vector<Candidate>& candidates, double sampling_s,
                                     const RankOptions& options, const ProgressCallback& progress) const {
  const auto t0 = Clock::now();
  std::vector<Eigen::Matrix4d> poses;
  poses.reserve(candidates.size());
  for (const Candidate& c : candidates) poses.push_back(c.X_BG);
  RankResult out = Run(poses, options.top_k, options.keep_rejected, progress, options.min_separation_m,
                       options.min_separation_rad);
  out.summary.sampling_s = sampling_s;
  out.summary.total_s = sampling_s + Seconds(t0, Clock::now());
  return out;
}

RankResult Evaluator::Rank(const RankOptions& options, const ProgressCallback& progress) const {
  if (hand_) return RankHand(options, progress);
  const auto t0 = Clock::now();
  SamplingOptions sampling = options.sampling;
  sampling.min_width_m = std::max(gripper_.min_opening_m, 0.002);
  sampling.max_width_m = gripper_.max_opening_m;
  sampling.viewpoint_B = viewpoint_;
  sampling.num_threads = options_.num_threads;
  // Contacts towards the fingertips, 3 mm inside the pad's edge.
  sampling.tcp_offset_m = -std::max(0.0, 0.5 * gripper_.pad_height_m - 0.003);
  // A viewpoint inside the object's bounds (object-centred clouds, meshes), or
  // a fused cloud seen from outside, says nothing about where the gripper can
  // come from: approaches all round.
  if (object_points_.cols() > 0) {
    const Eigen::Vector3d lo = object_points_.rowwise().minCoeff(), hi = object_points_.rowwise().maxCoeff();
    if (all_round_approaches_ ||
        ((viewpoint_.array() >= lo.array()).all() && (viewpoint_.array() <= hi.array()).all())) {
      sampling.num_approach_angles = std::max(sampling.num_approach_angles, 8);
      const int n = sampling.num_approach_angles;
      sampling.approach_spread_rad = M_PI * (n - 1) / n;
    }
  }
  UseSupportPlane(scene_, &sampling);
  if (options.screen_approaches && !sampling.approach_screen) {
    sampling.approach_screen = [this](const Eigen::Matrix4d& X_BG) {
      return collision::GripperScreenClear(scene_, gripper_, Eigen::Isometry3d(X_BG), options_.geometry);
    };
  }
  SamplingStats stats;
  std::optional<AntipodalSampler> own;
  if (!sampler_->Matches(sampling))
    own.emplace(points_, normals_, sampling, &cluster_of_input_, kMinSampledObjectPoints);
  const AntipodalSampler& sampler = own ? *own : *sampler_;
  const std::vector<Candidate> candidates = sampler.Sample(sampling, options.seed, &stats);
  RankResult out = RankCandidates(candidates, Seconds(t0, Clock::now()), options, progress);
  // The sampler's spending per object (its groups are the clusters).
  const std::vector<int>& labels = sampler.group_labels();
  for (ObjectSummary& o : out.summary.per_object) {
    if (stats.group_searches.empty()) {  // one group held every point
      if (labels.size() == 1 && labels[0] == o.info.object) {
        o.pair_searches = stats.pair_searches;
        o.pairs_found = stats.pairs_found;
      }
      continue;
    }
    for (size_t g = 0; g < labels.size() && g < stats.group_searches.size(); ++g) {
      if (labels[g] != o.info.object) continue;
      o.pair_searches = stats.group_searches[g];
      o.pairs_found = stats.group_pairs[g];
    }
  }
  out.summary.pair_searches = stats.pair_searches;
  out.summary.line_walks = stats.line_walks;
  out.summary.pairs_found = stats.pairs_found;
  out.summary.approaches_screened = stats.approaches_screened;
  return out;
}

RankResult Evaluator::RankHand(const RankOptions& options, const ProgressCallback& progress) const {
  const auto t0 = Clock::now();
  FingertipSamplingOptions sampling = options.fingertip_sampling;
  sampling.num_samples = options.sampling.num_samples;
  UseSupportPlane(scene_, &sampling);
  // Keep the open hand, and its approach path, off the support: the corners
  // of its bodies at full opening, and the same swept back by the standoff.
  if (sampling.up_B && sampling.clearance_points_G.empty()) {
    for (const collision::OrientedBox& b : collision::HandBoxes(*hand_, Eigen::Isometry3d::Identity())) {
      for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3d sign((k & 1) ? 1.0 : -1.0, (k & 2) ? 1.0 : -1.0, (k & 4) ? 1.0 : -1.0);
        const Eigen::Vector3d corner = b.center + b.R * sign.cwiseProduct(b.half_extents);
        sampling.clearance_points_G.push_back(corner);
        if (options_.geometry.approach_standoff_m > 0.0)
          sampling.clearance_points_G.push_back(corner - options_.geometry.approach_standoff_m * Eigen::Vector3d::UnitZ());
      }
    }
    sampling.min_clearance_m = options_.geometry.collision_margin_m;
  }
  const std::vector<Candidate> candidates =
      SampleFingertipCandidates(points_, normals_, sampling, options.seed, &cluster_of_input_, kMinSampledObjectPoints);
  return RankCandidates(candidates, Seconds(t0, Clock::now()), options, progress);
}

RankResult Evaluator::Evaluate(const std::vector<Eigen::Matrix4d>& poses, int top_k, bool keep_rejected,
                               const ProgressCallback& progress) const {
  const auto t0 = Clock::now();
  RankResult out = Run(poses, top_k, keep_rejected, progress);
  out.summary.total_s = Seconds(t0, Clock::now());
  return out;
}

std::vector<DrawnGrasp> Evaluator::DrawGrasps(const std::vector<GraspResult>& grasps, int max_count) const {
  std::vector<DrawnGrasp> out;
  for (const GraspResult& g : grasps) {
    if (max_count > 0 && static_cast<int>(out.size()) >= max_count) break;
    if (g.status != GraspStatus::kOk || !IsRigid(g.X_BG)) continue;
    DrawnGrasp d;
    d.boxes = hand_ ? collision::HandBoxes(*hand_, ToIsometry(g.X_BG), g.travel_m)
                    : collision::GripperBoxes(gripper_, ToIsometry(g.X_BG), g.width_m);
    d.score = g.score;
    d.rank = g.rank;
    d.object = g.object;
    out.push_back(std::move(d));
  }
  return out;
}

}  // namespace graspeval::pipeline
