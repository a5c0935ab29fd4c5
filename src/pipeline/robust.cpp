#include "graspeval/pipeline/robust.hpp"

#include "pipeline/pose.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

#include "graspeval/pipeline/sampling.hpp"

namespace graspeval::pipeline {
namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

constexpr double kInf = std::numeric_limits<double>::infinity();

// Standard normals from a SplitMix64 stream (Box-Muller in pairs): a fixed
// number of 64-bit draws per normal, the same on every platform, so sample j
// sees the same numbers whatever the sigmas or the standard library.
class NormalStream {
 public:
  explicit NormalStream(std::uint64_t seed) : state_(seed) {}
  double Next() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = Uniform(), u2 = Uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double a = 2.0 * M_PI * u2;
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }
  Eigen::Vector3d Next3() {
    const double x = Next(), y = Next(), z = Next();
    return {x, y, z};
  }

 private:
  std::uint64_t Bits() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // In (0, 1): never 0, so the logarithm is finite.
  double Uniform() { return (static_cast<double>(Bits() >> 11) + 0.5) * 0x1.0p-53; }

  std::uint64_t state_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

using internal::IsRigid;

Eigen::Matrix3d RotationOf(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (!(angle > 0.0)) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

// The nearest-rank quantile of sorted values: the ceil(p n)-th smallest.
double NearestRank(const std::vector<double>& sorted, double p) {
  const auto n = static_cast<double>(sorted.size());
  const long rank = std::max(1L, static_cast<long>(std::ceil(p * n - 1e-12)));
  return sorted[static_cast<size_t>(std::min<long>(rank, static_cast<long>(sorted.size())) - 1)];
}

// A sufficient test of force closure for two soft-finger contacts (gamma > 0):
// when the contact line lies inside both friction cones with an angular slack
// of kSlackRad, the squeeze along the line (f_n,i = F cos theta_i, tangential
// F sin theta_i, no torsion) is an equilibrium strictly inside every cone, and
// G has rank 6 (the forces of one contact span R^3, those of the other the
// torques across the line, the torsions the torque about it, since no normal
// is perpendicular to the line). Then the force-closure SOCP's margin is at
// least about F (mu cos theta - sin theta) ~ delta / 2 = 5e-5, far above
// kForceClosureMarginTolerance, and its verdict is true. Anything else
// (including a grasp just outside the cones, which torsion can still close)
// is left to the SOCP.
bool CertainlyForceClosure(const mechanics::GraspInput& input) {
  constexpr double kSlackRad = 1e-4;
  const mechanics::ContactModel& m = input.model;
  if (input.contacts.size() != 2 || m.type != mechanics::ContactModelType::kSoftFinger)
    return false;
  if (!(m.friction_coefficient > 0.0 && m.torsional_friction_coefficient_m > 0.0)) return false;
  const Eigen::Vector3d line = input.contacts[1].position - input.contacts[0].position;
  const double length = line.norm();
  if (!(length > 1e-6)) return false;
  const Eigen::Vector3d d = line / length;
  const double limit = std::atan(m.friction_coefficient) - kSlackRad;
  const auto angle = [](const Eigen::Vector3d& n, const Eigen::Vector3d& dir) {
    const Eigen::Vector3d u = n.normalized();
    return std::atan2(u.cross(dir).norm(), u.dot(dir));
  };
  return angle(input.contacts[0].inward_normal, d) < limit &&
         angle(input.contacts[1].inward_normal, -d) < limit;
}

}  // namespace

bool internal::CertainlyForceClosureForTesting(const mechanics::GraspInput& input) {
  return CertainlyForceClosure(input);
}

void RobustOptions::Validate() const {
  auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("RobustOptions.") + what);
  };
  require(samples >= 1 && samples <= 1000000, "samples must be in [1, 1000000]");
  require(pose_sigma_m >= 0.0 && pose_sigma_m <= 1.0, "pose_sigma_m must be in [0, 1] (metres)");
  require(pose_sigma_rad >= 0.0 && pose_sigma_rad <= 1.0,
          "pose_sigma_rad must be in [0, 1] (radians)");
  require(mu_sigma >= 0.0 && mu_sigma <= 10.0, "mu_sigma must be in [0, 10]");
  require(normal_sigma_rad >= 0.0 && normal_sigma_rad <= 1.0,
          "normal_sigma_rad must be in [0, 1] (radians)");
  require(mass_sigma_kg >= 0.0 && std::isfinite(mass_sigma_kg),
          "mass_sigma_kg must be finite and >= 0");
  require(com_sigma_m >= 0.0 && com_sigma_m <= 1.0, "com_sigma_m must be in [0, 1] (metres)");
}

double RobustResult::p_hold_standard_error() const {
  if (samples <= 0) return std::numeric_limits<double>::quiet_NaN();
  return std::sqrt(p_hold * (1.0 - p_hold) / samples);
}

const char* ToString(RankBy rank_by) {
  switch (rank_by) {
    case RankBy::kNominal:
      return "nominal";
    case RankBy::kRobust:
      return "robust";
  }
  return "unknown";
}

RobustResult EvaluateRobust(const Evaluator& evaluator, const GraspResult& nominal,
                            const RobustOptions& options, RobustWorkspace& ws) {
  options.Validate();
  if (!IsRigid(nominal.X_BG))
    throw std::invalid_argument("EvaluateRobust: the grasp's X_BG is not a rigid transform");
  const EvaluatorOptions& eo = evaluator.options();
  const Eigen::Vector3d p_ref = nominal.contacts.empty()
                                    ? Eigen::Vector3d(nominal.X_BG.block<3, 1>(0, 3))
                                    : nominal.contacts[0].position;
  const Eigen::Vector3d center = evaluator.ObjectCenter(p_ref);
  const Eigen::Vector3d gravity = evaluator.gravity_mps2();
  const double limit_n = evaluator.max_grip_force_n();
  const mechanics::ContactModel seen_model = evaluator.ContactModelFor(0);
  // Contacts on completed surface get another model under penalize and fail
  // the sample under reject; under ok they are like any other.
  const bool check_observed = eo.inferred != InferredPolicy::kOk && evaluator.has_inferred_points();
  const bool reject_inferred = eo.inferred == InferredPolicy::kReject;
  const bool pose_noise = options.pose_sigma_m > 0.0 || options.pose_sigma_rad > 0.0;
  const std::uint64_t grasp_seed = DeriveSeed(
      options.seed, static_cast<std::uint64_t>(static_cast<std::int64_t>(nominal.candidate_index)));

  Eigen::Isometry3d X_BG = Eigen::Isometry3d::Identity();
  X_BG.matrix() = nominal.X_BG;
  // Without pose noise every sample closes on the same contacts: search once.
  collision::GraspGeometry fixed_geometry;
  if (!pose_noise)
    fixed_geometry = evaluator.EvaluateGeometry(X_BG, ws.geometry_ws);

  RobustResult out;
  out.samples = options.samples;
  ws.forces.assign(static_cast<size_t>(options.samples), kInf);
  double force_sum = 0.0;
  int finite = 0;
  mechanics::GraspInput& input = ws.input;
  mechanics::ExternalWrench wrench;
  wrench.name = "gravity";
  for (int j = 0; j < options.samples; ++j) {
    NormalStream z(DeriveSeed(grasp_seed, static_cast<std::uint64_t>(j)));
    // Every draw, in a fixed order, whatever the sigmas (common random numbers).
    const Eigen::Vector3d z_d = z.Next3(), z_w = z.Next3();
    const double z_mu = z.Next(), z_mass = z.Next();
    const Eigen::Vector3d z_com = z.Next3();

    collision::GraspGeometry sampled;
    if (pose_noise) {
      Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
      delta.linear() = RotationOf(options.pose_sigma_rad * z_w);
      delta.translation() = options.pose_sigma_m * z_d;
      sampled = evaluator.EvaluateGeometry(X_BG * delta, ws.geometry_ws);
    }
    const collision::GraspGeometry& g = pose_noise ? sampled : fixed_geometry;
    if (g.status != collision::GeometryStatus::kOk || g.contacts.empty()) {
      ++out.geometry_failed;
      continue;
    }
    input.contacts = g.contacts;
    for (mechanics::Contact& c : input.contacts) {
      const double z1 = z.Next(), z2 = z.Next();
      if (options.normal_sigma_rad > 0.0 && c.inward_normal.allFinite() &&
          c.inward_normal.norm() > 1e-12) {
        const Eigen::Matrix3d R = mechanics::ContactFrame(c.inward_normal);
        c.inward_normal = RotationOf(options.normal_sigma_rad * (z1 * R.col(0) + z2 * R.col(1))) *
                          c.inward_normal.normalized();
      }
    }
    // A sample touching completed surface is held to the nominal rule for it.
    int inferred = 0;
    if (check_observed)
      for (const mechanics::Contact& c : input.contacts) inferred += evaluator.IsObserved(c.position) ? 0 : 1;
    if (reject_inferred && inferred > 0) {
      ++out.inferred_rejected;
      continue;
    }
    const mechanics::ContactModel model = inferred > 0 ? evaluator.ContactModelFor(inferred) : seen_model;
    input.model = model;
    if (model.friction_coefficient > 0.0 && options.mu_sigma > 0.0) {
      const double mu = std::max(0.0, model.friction_coefficient + options.mu_sigma * z_mu);
      const double scale = mu / model.friction_coefficient;
      input.model.friction_coefficient = mu;
      input.model.torsional_friction_coefficient_m = model.torsional_friction_coefficient_m * scale;
    }
    const double mass = std::max(0.0, eo.mass_kg + options.mass_sigma_kg * z_mass);
    input.center = center + options.com_sigma_m * z_com;
    wrench.force_n = mass * gravity;
    mechanics::RequiredForceResult rf;
    try {
      input.Validate();
      rf = mechanics::EvaluateRequiredForce(input, wrench, &ws.metrics_ws);
    } catch (const std::invalid_argument&) {
      ++out.geometry_failed;  // contacts the mechanics cannot use (coincident points)
      continue;
    }
    if (rf.status == mechanics::RequiredForceStatus::kSolverFailed) {
      ++out.solver_failed;
      continue;
    }
    if (rf.status == mechanics::RequiredForceStatus::kInfeasible)
      continue;  // no force closure either
    const double f = std::max(0.0, rf.max_normal_force_n);
    ws.forces[static_cast<size_t>(j)] = f;
    force_sum += f;
    ++finite;
    if (f <= limit_n) ++out.holding;
    if (CertainlyForceClosure(input)) {
      ++out.force_closure;
      continue;
    }
    try {
      if (mechanics::EvaluateForceClosure(input, &ws.metrics_ws).value) ++out.force_closure;
    } catch (const std::invalid_argument&) {
    }
  }
  out.p_hold = static_cast<double>(out.holding) / options.samples;
  out.p_force_closure = static_cast<double>(out.force_closure) / options.samples;
  if (finite > 0) out.mean_required_force_n = force_sum / finite;
  std::sort(ws.forces.begin(), ws.forces.end());
  out.required_force_quantiles_n = {NearestRank(ws.forces, 0.1), NearestRank(ws.forces, 0.5),
                                    NearestRank(ws.forces, 0.9)};
  return out;
}

void EvaluateRobust(const Evaluator& evaluator, const RobustOptions& options,
                    std::vector<GraspResult>* grasps, bool only_holding) {
  if (!grasps) throw std::invalid_argument("EvaluateRobust: null grasps");
  options.Validate();
  std::vector<size_t> todo;
  for (size_t i = 0; i < grasps->size(); ++i) {
    const GraspResult& g = (*grasps)[i];
    if (g.status == GraspStatus::kInvalidPose || !IsRigid(g.X_BG)) continue;
    if (only_holding && g.status != GraspStatus::kOk) continue;
    todo.push_back(i);
  }
  const int n = static_cast<int>(todo.size());
  const int threads = std::max(1, std::min(evaluator.options().num_threads, n));
  std::atomic<int> next{0};
  std::atomic<bool> stop{false};
  std::mutex error_mutex;
  std::exception_ptr error;
  auto work = [&]() {
    try {
      RobustWorkspace ws;
      for (int i = next.fetch_add(1); i < n && !stop.load(std::memory_order_relaxed);
           i = next.fetch_add(1)) {
        GraspResult& g = (*grasps)[todo[static_cast<size_t>(i)]];
        g.metrics.robust = EvaluateRobust(evaluator, g, options, ws);
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      stop = true;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

void SortAndRankRobust(std::vector<GraspResult>* results) {
  if (!results) throw std::invalid_argument("SortAndRankRobust: null results");
  const auto p_hold = [](const GraspResult& g) {
    return g.metrics.robust ? g.metrics.robust->p_hold : 0.0;
  };
  std::sort(results->begin(), results->end(), [&](const GraspResult& a, const GraspResult& b) {
    const bool ok_a = a.status == GraspStatus::kOk, ok_b = b.status == GraspStatus::kOk;
    if (ok_a != ok_b) return ok_a;
    if (ok_a && p_hold(a) != p_hold(b)) return p_hold(a) > p_hold(b);
    if (ok_a && a.score != b.score) return a.score > b.score;
    return a.candidate_index < b.candidate_index;
  });
  int rank = 0;
  for (GraspResult& r : *results) r.rank = r.status == GraspStatus::kOk ? ++rank : 0;
}

namespace {

// Keeps the first top_k ranked grasps (0: all) and the rejected ones.
void CutRanked(std::vector<GraspResult>* grasps, int top_k) {
  if (top_k == 0) return;
  std::vector<GraspResult> kept;
  int ranked = 0;
  for (GraspResult& g : *grasps) {
    if (g.status == GraspStatus::kOk && ranked++ >= top_k) continue;
    kept.push_back(std::move(g));
  }
  *grasps = std::move(kept);
}

}  // namespace

RankResult RankRobust(const Evaluator& evaluator, const RankOptions& rank,
                      const RobustOptions& robust, RankBy rank_by,
                      const ProgressCallback& progress) {
  robust.Validate();
  if (rank.top_k < 0) throw std::invalid_argument("top_k must be >= 0");
  RankOptions all = rank;
  if (rank_by == RankBy::kRobust) all.top_k = 0;
  RankResult out = evaluator.Rank(all, progress);
  const auto t0 = Clock::now();
  EvaluateRobust(evaluator, robust, &out.grasps, /*only_holding=*/true);
  if (rank_by == RankBy::kRobust) {
    SortAndRankRobust(&out.grasps);
    CutRanked(&out.grasps, rank.top_k);
  }
  out.summary.robust_s = Seconds(t0, Clock::now());
  out.summary.total_s += out.summary.robust_s;
  return out;
}

RankResult EvaluateRobustPoses(const Evaluator& evaluator,
                               const std::vector<Eigen::Matrix4d>& poses, int top_k,
                               bool keep_rejected, const RobustOptions& robust, RankBy rank_by,
                               const ProgressCallback& progress) {
  robust.Validate();
  if (top_k < 0) throw std::invalid_argument("top_k must be >= 0");
  RankResult out =
      evaluator.Evaluate(poses, rank_by == RankBy::kRobust ? 0 : top_k, keep_rejected, progress);
  const auto t0 = Clock::now();
  EvaluateRobust(evaluator, robust, &out.grasps, /*only_holding=*/false);
  if (rank_by == RankBy::kRobust) {
    SortAndRankRobust(&out.grasps);
    CutRanked(&out.grasps, top_k);
  }
  out.summary.robust_s = Seconds(t0, Clock::now());
  out.summary.total_s += out.summary.robust_s;
  return out;
}

}  // namespace graspeval::pipeline
