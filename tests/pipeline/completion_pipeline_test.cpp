// Shape completion in the scene preparation: the hidden side joins the cloud
// with observed = 0, grasps say which contacts were seen, the inferred policy
// ranks or rejects them, and the pictures draw completed points apart.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "graspeval/collision/gripper.hpp"
#include "graspeval/pipeline/evaluator.hpp"
#include "graspeval/pipeline/pictures.hpp"
#include "graspeval/pipeline/prepare.hpp"
#include "graspeval/pipeline/robust.hpp"
#include "graspeval/pipeline/scenes.hpp"
#include "pipeline_test_util.hpp"
#include "test_util.hpp"

namespace graspeval::test {
namespace {

// One Kinect-like camera 0.6 m from the object, 35 degrees above the table.
pipeline::SceneOptions OneView(double noise_m = 0.0) {
  pipeline::SceneOptions s;
  s.views = {KinectCamera({0.15, -0.47, 0.4}, {0.0, 0.0, 0.05})};
  s.organized = true;
  s.depth_noise_m = noise_m;
  return s;
}

// A 6 x 15 x 10 cm box: only its 6 cm side fits the Franka hand's 8 cm stroke.
pipeline::GeneratedScene Box(double noise_m = 0.0) {
  pipeline::BoxOnTableOptions o;
  o.half_extents_m = Eigen::Vector3d(0.03, 0.075, 0.05);
  o.yaw_rad = 0.35;
  o.scene = OneView(noise_m);
  return pipeline::MakeBoxOnTable(o);
}

pipeline::GeneratedScene Can() {
  pipeline::CylinderOnTableOptions o;
  o.radius_m = 0.035;
  o.height_m = 0.12;
  o.scene = OneView();
  return pipeline::MakeCylinderOnTable(o);
}

// Distance of p to the surface of the scene's box (0 on a face).
double BoxSurfaceDistance(const pipeline::GeneratedScene& g, const Eigen::Vector3d& p) {
  const Eigen::Vector3d x = g.object_axes_B.transpose() * (p - g.object_center_B);
  const Eigen::Vector3d q = x.cwiseAbs() - g.object_half_extents_m;
  const double outside = q.cwiseMax(0.0).norm();
  return outside > 0 ? outside : -q.maxCoeff();
}

TEST(PrepareCompletion, BoxViewGetsItsHiddenFacesFlaggedUnobserved) {
  const pipeline::GeneratedScene g = Box();
  pipeline::PrepareOptions none;
  none.completion.method = perception::CompletionMethod::kNone;
  const pipeline::PreparedScene seen = pipeline::PrepareScene(g.cloud, none);
  EXPECT_EQ(seen.num_inferred, 0);
  EXPECT_TRUE(seen.completions.empty());
  ASSERT_EQ(seen.observed.size(), static_cast<size_t>(seen.cloud.size()));
  EXPECT_TRUE(std::all_of(seen.observed.begin(), seen.observed.end(),
                          [](std::uint8_t o) { return o == 1; }));
  EXPECT_TRUE(seen.cloud.organized());

  pipeline::PrepareOptions o;  // kAuto
  o.num_threads = 2;
  const pipeline::PreparedScene done = pipeline::PrepareScene(g.cloud, o);
  ASSERT_TRUE(done.support_plane.has_value());
  ASSERT_EQ(done.completions.size(), 1u);
  const pipeline::CompletedObject& box = done.completions[0];
  EXPECT_EQ(box.result.shape, perception::CompletionShape::kBox) << box.result.reason;
  EXPECT_GT(done.num_inferred, 500);
  EXPECT_EQ(done.cloud.size(), g.cloud.size() + done.num_inferred);
  EXPECT_EQ(box.first_inferred, static_cast<long>(g.cloud.size()));
  EXPECT_EQ(box.num_inferred, done.num_inferred);
  EXPECT_FALSE(done.cloud.organized()) << "a grown cloud is no image";
  ASSERT_EQ(done.observed.size(), static_cast<size_t>(done.cloud.size()));
  // The input's points keep observed = 1, the generated ones are 0 and lie on
  // the true box, on faces turned away from the camera.
  std::vector<double> dist;
  int facing_away = 0;
  for (Eigen::Index i = 0; i < done.cloud.size(); ++i) {
    const bool generated = i >= g.cloud.size();
    EXPECT_EQ(done.observed[static_cast<size_t>(i)], generated ? 0 : 1);
    if (!generated) continue;
    const Eigen::Vector3d p = done.cloud.points.col(i), n = done.cloud.normals.col(i);
    dist.push_back(std::abs(BoxSurfaceDistance(g, p)));
    facing_away += n.dot(p - done.viewpoint_B) > 0;
  }
  std::sort(dist.begin(), dist.end());
  EXPECT_LT(dist[dist.size() / 2], 0.002);
  EXPECT_LT(dist[dist.size() * 95 / 100], 0.005);
  EXPECT_GT(facing_away, 0.8 * static_cast<double>(dist.size()));
  EXPECT_NEAR(box.result.extent_m.minCoeff(), 0.06, 0.006);
}

// IsObserved answers for the object point nearest the query (found here by
// testing every point of the prepared cloud), on queries near the seen and
// near the completed faces of a box.
TEST(PrepareCompletion, IsObservedIsTheNearestPointsFlag) {
  const pipeline::GeneratedScene g = Box();
  pipeline::PrepareOptions o;
  o.num_threads = 2;
  const pipeline::PreparedScene done = pipeline::PrepareScene(g.cloud, o);
  ASSERT_TRUE(done.support_plane.has_value());
  ASSERT_GT(done.num_inferred, 500);
  const pipeline::Evaluator ev(done, collision::GripperPreset("franka_panda"));
  const collision::SupportPlane& plane = *done.support_plane;
  std::mt19937 rng(77);
  // Half the queries near the input's points, half near the completed ones.
  std::uniform_int_distribution<Eigen::Index> pick_seen(0, g.cloud.size() - 1);
  std::uniform_int_distribution<Eigen::Index> pick_inferred(g.cloud.size(), done.cloud.size() - 1);
  std::uniform_real_distribution<double> u(-0.004, 0.004);
  int seen = 0, inferred = 0;
  for (int t = 0; t < 20000 && seen + inferred < 600; ++t) {
    const Eigen::Vector3d p = done.cloud.points.col(t % 2 ? pick_inferred(rng) : pick_seen(rng));
    if (!p.allFinite() || plane.Height(p) < 0.03) continue;  // away from the table band (its points are no object's)
    const Eigen::Vector3d q = p + Eigen::Vector3d(u(rng), u(rng), u(rng));
    Eigen::Index best = -1;
    double best_d2 = std::numeric_limits<double>::infinity();
    for (Eigen::Index i = 0; i < done.cloud.size(); ++i) {
      if (!done.cloud.points.col(i).allFinite() || plane.Height(done.cloud.points.col(i)) < 0.012) continue;
      const double d2 = (done.cloud.points.col(i) - q).squaredNorm();
      if (d2 < best_d2) {
        best_d2 = d2;
        best = i;
      }
    }
    const bool expected = done.observed[static_cast<size_t>(best)] != 0;
    ASSERT_EQ(ev.IsObserved(q), expected) << "query " << t;
    (expected ? seen : inferred) += 1;
  }
  EXPECT_GT(seen, 30) << inferred;
  EXPECT_GT(inferred, 100) << seen;
}

TEST(PrepareCompletion, MeshesAndFusedCloudsAreNotCompleted) {
  const pipeline::GeneratedScene g = Box();
  Cloud cloud = g.cloud;
  cloud.viewpoint = g.object_center_B;  // inside the points: an object-centred fused cloud
  const pipeline::PreparedScene fused = pipeline::PrepareScene(cloud);
  EXPECT_FALSE(fused.single_view);
  EXPECT_EQ(fused.num_inferred, 0);
  EXPECT_TRUE(fused.completions.empty());
}

TEST(PrepareCompletion, BadOptionsNameTheField) {
  const pipeline::GeneratedScene g = Box();
  auto expect_field = [&](pipeline::PrepareOptions o, const std::string& field) {
    try {
      pipeline::PrepareScene(g.cloud, o);
      ADD_FAILURE() << field << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  pipeline::PrepareOptions o;
  o.num_threads = 0;
  expect_field(o, "num_threads");
  o = {};
  o.max_completed_extent_m = -1;
  expect_field(o, "max_completed_extent_m");
  o = {};
  o.completion.inlier_distance_m = 0;
  expect_field(o, "inlier_distance_m");
}

TEST(PrepareCompletion, SameResultForAnyThreadCount) {
  const pipeline::GeneratedScene g = Box(0.001);
  pipeline::PrepareOptions one, two;
  two.num_threads = 2;
  const pipeline::PreparedScene a = pipeline::PrepareScene(g.cloud, one);
  const pipeline::PreparedScene b = pipeline::PrepareScene(g.cloud, two);
  ASSERT_EQ(a.cloud.size(), b.cloud.size());
  ASSERT_GT(a.num_inferred, 0);
  // Bit for bit (NaN pixels included).
  EXPECT_EQ(std::memcmp(a.cloud.points.data(), b.cloud.points.data(),
                        sizeof(double) * 3 * a.cloud.size()),
            0);
  EXPECT_EQ(std::memcmp(a.cloud.normals.data(), b.cloud.normals.data(),
                        sizeof(double) * 3 * a.cloud.size()),
            0);
  EXPECT_EQ(a.observed, b.observed);
}

struct Ranked {
  pipeline::RankResult result;
  int with_inferred = 0;
};

Ranked RankCan(pipeline::InferredPolicy policy, perception::CompletionMethod method,
               double friction_factor = pipeline::EvaluatorOptions{}.inferred_friction_factor) {
  const pipeline::GeneratedScene g = Can();
  pipeline::PrepareOptions po;
  po.completion.method = method;
  pipeline::EvaluatorOptions eo;
  eo.num_threads = 2;
  eo.inferred = policy;
  eo.inferred_friction_factor = friction_factor;
  pipeline::RankOptions ro;
  ro.sampling.num_samples = 600;
  ro.keep_rejected = true;
  ro.min_separation_m = 0.0;  // every candidate listed
  const pipeline::Evaluator ev(pipeline::PrepareScene(g.cloud, po),
                               collision::GripperPreset("franka_panda"), eo);
  Ranked r;
  r.result = ev.Rank(ro);
  for (const auto& gr : r.result.grasps) {
    EXPECT_EQ(gr.contact_observed.size(), gr.contacts.size());
    int inferred = 0;
    for (const std::uint8_t o : gr.contact_observed) inferred += o == 0;
    EXPECT_EQ(inferred, gr.inferred_contacts);
    if (gr.status == pipeline::GraspStatus::kOk && gr.inferred_contacts > 0) ++r.with_inferred;
  }
  return r;
}

TEST(InferredPolicy, ContactsOnCompletedSurfaceAreCountedPenalizedOrRejected) {
  const Ranked ok = RankCan(pipeline::InferredPolicy::kOk, perception::CompletionMethod::kAuto);
  // Penalize with the full friction: only the score changes.
  const Ranked pen =
      RankCan(pipeline::InferredPolicy::kPenalize, perception::CompletionMethod::kAuto, 1.0);
  const Ranked rej =
      RankCan(pipeline::InferredPolicy::kReject, perception::CompletionMethod::kAuto);
  const Ranked none = RankCan(pipeline::InferredPolicy::kOk, perception::CompletionMethod::kNone);
  EXPECT_GT(ok.with_inferred, 0) << "the completed back of the can gives contacts";
  EXPECT_EQ(none.with_inferred, 0);
  // The same candidates: penalize scales the score by 0.7 per inferred contact.
  ASSERT_EQ(ok.result.summary.candidates, pen.result.summary.candidates);
  EXPECT_EQ(ok.result.summary.holding, pen.result.summary.holding);
  auto by_candidate = [](const pipeline::RankResult& r) {
    std::vector<const pipeline::GraspResult*> v(static_cast<size_t>(r.summary.candidates), nullptr);
    for (const auto& g : r.grasps) v[static_cast<size_t>(g.candidate_index)] = &g;
    return v;
  };
  const auto a = by_candidate(ok.result), b = by_candidate(pen.result),
             c = by_candidate(rej.result);
  int compared = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    ASSERT_TRUE(a[k] && b[k] && c[k]);
    if (a[k]->status != pipeline::GraspStatus::kOk) continue;
    EXPECT_NEAR(b[k]->score, a[k]->score * std::pow(0.7, a[k]->inferred_contacts), 1e-12);
    if (a[k]->inferred_contacts > 0) {
      EXPECT_EQ(c[k]->status, pipeline::GraspStatus::kInferredContact);
      ++compared;
    } else {
      EXPECT_EQ(c[k]->status, pipeline::GraspStatus::kOk);
    }
  }
  EXPECT_EQ(compared, ok.with_inferred);
  EXPECT_EQ(rej.with_inferred, 0);
  // Rejected before the mechanics: also grasps that would not have held.
  int rejected = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    if (c[k]->status != pipeline::GraspStatus::kInferredContact) continue;
    ++rejected;
    EXPECT_GT(a[k]->inferred_contacts, 0);
    EXPECT_TRUE(a[k]->status == pipeline::GraspStatus::kOk ||
                a[k]->status == pipeline::GraspStatus::kCannotHold ||
                a[k]->status == pipeline::GraspStatus::kSolverFailed ||
                a[k]->status == pipeline::GraspStatus::kDegenerateNormals)
        << pipeline::ToString(a[k]->status);
  }
  EXPECT_GE(rejected, ok.with_inferred);
  EXPECT_EQ(
      rej.result.summary.status_counts[static_cast<int>(pipeline::GraspStatus::kInferredContact)],
      rejected);
  EXPECT_EQ(pipeline::ToString(pipeline::GraspStatus::kInferredContact), "inferred_contact");
}

// By default a grasp with an inferred contact must hold with 0.8 of the
// friction: its required force is that of the mechanics with mu and gamma
// scaled, fully seen grasps are unchanged, and some grasps that hold with the
// full friction no longer do.
TEST(InferredPolicy, PenalizeMakesInferredGraspsHoldWithLessFriction) {
  const Ranked full =
      RankCan(pipeline::InferredPolicy::kPenalize, perception::CompletionMethod::kAuto, 1.0);
  const Ranked less = RankCan(pipeline::InferredPolicy::kPenalize, perception::CompletionMethod::kAuto);
  ASSERT_EQ(full.result.summary.candidates, less.result.summary.candidates);
  std::vector<const pipeline::GraspResult*> a(static_cast<size_t>(full.result.summary.candidates)),
      b(a.size());
  for (const auto& g : full.result.grasps) a[static_cast<size_t>(g.candidate_index)] = &g;
  for (const auto& g : less.result.grasps) b[static_cast<size_t>(g.candidate_index)] = &g;
  const pipeline::EvaluatorOptions defaults;
  const double max_force = pipeline::DefaultMaxGripForce("franka_panda");
  int lost = 0, checked = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    ASSERT_TRUE(a[k] && b[k]);
    if (a[k]->inferred_contacts == 0) {
      EXPECT_EQ(a[k]->status, b[k]->status);
      EXPECT_EQ(a[k]->score, b[k]->score);
      continue;
    }
    if (a[k]->status != pipeline::GraspStatus::kOk) continue;
    if (b[k]->status != pipeline::GraspStatus::kOk) ++lost;
    ASSERT_FALSE(b[k]->metrics.required_force.empty());
    const mechanics::RequiredForceResult& rf = b[k]->metrics.required_force.front();
    const bool holds = rf.status == mechanics::RequiredForceStatus::kSolved && rf.max_normal_force_n <= max_force;
    EXPECT_EQ(holds, b[k]->status == pipeline::GraspStatus::kOk);
    // The solution's forces lie in the scaled cones, (f_t, f_o, f_n, tau_n).
    if (rf.status == mechanics::RequiredForceStatus::kSolved) {
      ++checked;
      const double mu = defaults.contact_model.friction_coefficient;
      const double gamma = defaults.contact_model.torsional_friction_coefficient_m;
      for (const Eigen::VectorXd& f : rf.contact_forces) {
        ASSERT_EQ(f.size(), 4);
        EXPECT_LE(std::hypot(f[0], f[1]), 0.8 * mu * f[2] + 1e-6);
        EXPECT_LE(std::abs(f[3]), 0.8 * gamma * f[2] + 1e-6);
      }
    }
  }
  EXPECT_GT(checked, 0);
  EXPECT_GT(lost, 0) << "some grasps on the completed back hold only with the full friction";
  EXPECT_LT(less.result.summary.holding, full.result.summary.holding);
}

// The robust estimate applies the same rule per sample: with every sigma 0 it
// returns the nominal verdict, also for grasps on completed surface that hold
// only with the full friction.
TEST(InferredPolicy, RobustEstimateWithoutNoiseKeepsTheNominalVerdictOnCompletedSurface) {
  pipeline::PrepareOptions po;
  po.completion.method = perception::CompletionMethod::kAuto;
  pipeline::EvaluatorOptions eo;
  eo.num_threads = 2;
  const pipeline::Evaluator ev(pipeline::PrepareScene(Can().cloud, po), collision::GripperPreset("franka_panda"),
                               eo);
  ASSERT_TRUE(ev.has_inferred_points());
  pipeline::RankOptions ro;
  ro.sampling.num_samples = 600;
  ro.keep_rejected = true;
  ro.min_separation_m = 0.0;
  const pipeline::RankResult ranked = ev.Rank(ro);
  const pipeline::RobustOptions exact = NoNoise(4);
  pipeline::RobustWorkspace ws;
  int inferred_ok = 0, inferred_cannot_hold = 0;
  for (const pipeline::GraspResult& g : ranked.grasps) {
    if (g.inferred_contacts == 0) continue;
    const bool ok = g.status == pipeline::GraspStatus::kOk;
    if (!ok && g.status != pipeline::GraspStatus::kCannotHold) continue;
    const pipeline::RobustResult r = pipeline::EvaluateRobust(ev, g, exact, ws);
    EXPECT_EQ(r.p_hold, ok ? 1.0 : 0.0) << g.candidate_index;
    (ok ? inferred_ok : inferred_cannot_hold)++;
  }
  EXPECT_GT(inferred_ok, 0);
  EXPECT_GT(inferred_cannot_hold, 0);
  // The same model as the nominal evaluation.
  const mechanics::ContactModel seen = ev.ContactModelFor(0), guessed = ev.ContactModelFor(1);
  EXPECT_EQ(seen.friction_coefficient, eo.contact_model.friction_coefficient);
  EXPECT_DOUBLE_EQ(guessed.friction_coefficient, 0.8 * eo.contact_model.friction_coefficient);
  EXPECT_DOUBLE_EQ(guessed.torsional_friction_coefficient_m,
                   0.8 * eo.contact_model.torsional_friction_coefficient_m);
}

// Under reject, a perturbed world whose contacts land on completed surface
// does not hold, as the nominal grasp there would be rejected; under ok it is
// any other sample.
TEST(InferredPolicy, RobustSamplesOnCompletedSurfaceFailUnderReject) {
  pipeline::PrepareOptions po;
  po.completion.method = perception::CompletionMethod::kAuto;
  const pipeline::PreparedScene scene = pipeline::PrepareScene(Can().cloud, po);
  pipeline::EvaluatorOptions eo;
  eo.num_threads = 2;
  eo.inferred = pipeline::InferredPolicy::kOk;
  const pipeline::Evaluator ok_ev(scene, collision::GripperPreset("franka_panda"), eo);
  eo.inferred = pipeline::InferredPolicy::kReject;
  const pipeline::Evaluator reject_ev(scene, collision::GripperPreset("franka_panda"), eo);
  pipeline::RankOptions ro;
  ro.sampling.num_samples = 600;
  ro.min_separation_m = 0.0;
  const pipeline::RankResult ranked = ok_ev.Rank(ro);
  const pipeline::RobustOptions exact = NoNoise(4);
  pipeline::RobustWorkspace ws;
  int inferred = 0, seen = 0;
  for (const pipeline::GraspResult& g : ranked.grasps) {
    if (g.status != pipeline::GraspStatus::kOk) continue;
    const pipeline::RobustResult a = pipeline::EvaluateRobust(ok_ev, g, exact, ws);
    const pipeline::RobustResult r = pipeline::EvaluateRobust(reject_ev, g, exact, ws);
    EXPECT_EQ(a.p_hold, 1.0) << g.candidate_index;
    EXPECT_EQ(a.inferred_rejected, 0);
    if (g.inferred_contacts > 0) {
      EXPECT_EQ(r.p_hold, 0.0) << g.candidate_index;
      EXPECT_EQ(r.p_force_closure, 0.0);
      EXPECT_EQ(r.inferred_rejected, exact.samples);
      ++inferred;
    } else {
      EXPECT_EQ(r.p_hold, 1.0) << g.candidate_index;
      EXPECT_EQ(r.inferred_rejected, 0);
      ++seen;
    }
  }
  EXPECT_GT(inferred, 0);
  EXPECT_GT(seen, 0);
}

TEST(InferredPolicy, BadFactorIsRejected) {
  pipeline::EvaluatorOptions eo;
  eo.inferred_score_factor = 1.5;
  EXPECT_THROW(eo.Validate(), std::invalid_argument);
  eo = {};
  for (const double f : {0.0, -0.5, 1.5, std::nan("")}) {
    eo.inferred_friction_factor = f;
    EXPECT_THROW(eo.Validate(), std::invalid_argument) << f;
  }
}

// A picture that cannot be written is a file error naming it, as for every writer.
TEST(Pictures, AnUnwritablePathIsAnIoError) {
  Eigen::Matrix3Xd p(3, 2);
  p << 0, 0.1, 0, 0, 0.5, 0.5;
  const std::string path = TmpPath("no_such_dir/grasps.ply");
  try {
    pipeline::WriteGraspsPly(path, p, {});
    FAIL() << "no error";
  } catch (const IoError& e) {
    EXPECT_EQ(e.file(), path);
  }
  Cloud cloud;
  cloud.points = p;
  EXPECT_THROW(pipeline::WriteGraspsPng(TmpPath("no_such_dir/grasps.png"), cloud, {}), IoError);
}

TEST(Pictures, CompletedPointsAreBlueInThePly) {
  Eigen::Matrix3Xd p(3, 2);
  p << 0, 0.1, 0, 0, 0.5, 0.5;
  const std::vector<std::uint8_t> observed = {1, 0};
  const std::string path = TmpPath("observed.ply");
  pipeline::WriteGraspsPly(path, p, {}, &observed);
  std::ifstream f(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const size_t body = bytes.find("end_header\n");
  ASSERT_NE(body, std::string::npos);
  ASSERT_EQ(bytes.size(), body + 11 + 2 * 15);
  auto rgb = [&](int k) {
    const size_t at = body + 11 + static_cast<size_t>(k) * 15 + 12;
    return Eigen::Vector3i(static_cast<unsigned char>(bytes[at]),
                           static_cast<unsigned char>(bytes[at + 1]),
                           static_cast<unsigned char>(bytes[at + 2]));
  };
  EXPECT_EQ(rgb(0).x(), rgb(0).z()) << "observed points are grey";
  EXPECT_GT(rgb(1).z(), rgb(1).x() + 40) << "completed points are blue";
  const std::vector<std::uint8_t> wrong = {1};
  EXPECT_THROW(pipeline::WriteGraspsPly(path, p, {}, &wrong), std::invalid_argument);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace graspeval::test

namespace graspeval::test {
namespace {

// Observed points on an accepted box take the box's face normals: at the edges
// the estimated normals blend two faces.
TEST(PrepareCompletion, NormalsOnAFittedBoxBecomeItsFaceNormals) {
  const pipeline::GeneratedScene g = Box(0.001);
  Cloud frame = g.cloud;
  frame.normals.resize(3, 0);  // estimated here
  pipeline::PrepareOptions off;
  off.snap_normals_to_primitives = false;
  const pipeline::PreparedScene raw = pipeline::PrepareScene(frame, off);
  const pipeline::PreparedScene snapped = pipeline::PrepareScene(frame);
  ASSERT_EQ(snapped.completions.size(), 1u);
  ASSERT_EQ(snapped.completions[0].result.shape, perception::CompletionShape::kBox);
  EXPECT_EQ(raw.normals_snapped, 0);
  EXPECT_GT(snapped.normals_snapped, 1000);
  // Angle to the true face normal of the nearest face, over the object's observed points.
  auto errors = [&](const pipeline::PreparedScene& s) {
    std::vector<double> e;
    for (Eigen::Index i = 0; i < g.cloud.size(); ++i) {
      if (!g.on_object[static_cast<size_t>(i)] || !s.cloud.normals.col(i).allFinite()) continue;
      const Eigen::Vector3d x =
          g.object_axes_B.transpose() * (s.cloud.points.col(i) - g.object_center_B);
      int k = 0;
      double best = 1e9;
      for (int j = 0; j < 3; ++j) {
        const double d = std::abs(std::abs(x[j]) - g.object_half_extents_m[j]);
        if (d < best) best = d, k = j;
      }
      const Eigen::Vector3d n = (x[k] > 0 ? 1.0 : -1.0) * g.object_axes_B.col(k);
      e.push_back(std::acos(std::clamp(n.dot(s.cloud.normals.col(i)), -1.0, 1.0)));
    }
    std::sort(e.begin(), e.end());
    return e;
  };
  const std::vector<double> a = errors(raw), b = errors(snapped);
  ASSERT_GT(a.size(), 1000u);
  const double p90_raw = a[a.size() * 9 / 10], p90_snapped = b[b.size() * 9 / 10];
  EXPECT_LT(p90_snapped, 2.0 * M_PI / 180) << "raw p90 " << p90_raw * 180 / M_PI << " deg";
  EXPECT_GT(p90_raw, 2.0 * p90_snapped);
}

TEST(PrimitiveSurface, ExactDistancesAndNormals) {
  perception::CompletionResult box;
  box.shape = perception::CompletionShape::kBox;
  box.center_m = Eigen::Vector3d(1, 0, 0);
  box.rotation = Eigen::Matrix3d::Identity();
  box.extent_m = Eigen::Vector3d(0.2, 0.4, 0.6);
  Eigen::Vector3d n;
  EXPECT_NEAR(perception::PrimitiveSurface(box, Eigen::Vector3d(1.12, 0.0, 0.0), &n), 0.02, 1e-12);
  EXPECT_EQ(n, Eigen::Vector3d(1, 0, 0));
  EXPECT_NEAR(perception::PrimitiveSurface(box, Eigen::Vector3d(1.0, -0.19, 0.1), &n), 0.01, 1e-12);
  EXPECT_EQ(n, Eigen::Vector3d(0, -1, 0));
  perception::CompletionResult can;
  can.shape = perception::CompletionShape::kCylinder;
  can.center_m = Eigen::Vector3d::Zero();
  can.axis = Eigen::Vector3d::UnitZ();
  can.radius_m = 0.03;
  can.length_m = 0.1;
  EXPECT_NEAR(perception::PrimitiveSurface(can, Eigen::Vector3d(0.0, 0.032, 0.01), &n), 0.002,
              1e-12);
  EXPECT_NEAR((n - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
  EXPECT_NEAR(perception::PrimitiveSurface(can, Eigen::Vector3d(0.01, 0.0, 0.049), &n), 0.001,
              1e-12);
  EXPECT_EQ(n, Eigen::Vector3d::UnitZ());
  perception::CompletionResult ball;
  ball.shape = perception::CompletionShape::kSphere;
  ball.center_m = Eigen::Vector3d::Zero();
  ball.radius_m = 0.05;
  EXPECT_NEAR(perception::PrimitiveSurface(ball, Eigen::Vector3d(0, 0, -0.04), &n), 0.01, 1e-12);
  EXPECT_EQ(n, -Eigen::Vector3d::UnitZ());
  perception::CompletionResult mirror;
  mirror.shape = perception::CompletionShape::kMirror;
  EXPECT_EQ(perception::PrimitiveSurface(mirror, Eigen::Vector3d::Zero(), &n),
            std::numeric_limits<double>::infinity());
}

}  // namespace
}  // namespace graspeval::test
