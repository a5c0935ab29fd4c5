// The Evaluator on generated scenes with known answers.
#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Geometry>

#include "graspeval/collision/geometry.hpp"
#include "graspeval/collision/gripper.hpp"
#include "graspeval/collision/scene.hpp"
#include "graspeval/pipeline/evaluator.hpp"
#include "graspeval/pipeline/scenes.hpp"
#include "pipeline_test_util.hpp"

namespace graspeval::pipeline {
namespace {

using test::MakeEvaluator;
using test::SceneOf;

RankOptions Sampling(int n, std::uint64_t seed, const GeneratedScene& g) {
  RankOptions r;
  r.sampling.num_samples = n;
  r.seed = seed;
  r.keep_rejected = true;
  r.sampling.plane_offset_m = g.table_offset_m;
  r.sampling.exclude_below_m = 0.005;
  return r;
}

double HeightAboveTable(const GeneratedScene& g, const Eigen::Vector3d& p) {
  return g.table_normal_B.dot(p) - g.table_offset_m;
}

TEST(Evaluator, BoxTopGraspsCloseAcrossTheNarrowSide) {
  const GeneratedScene g = MakeBoxOnTable();
  const Evaluator ev = MakeEvaluator(g);
  const RankResult r = ev.Rank(Sampling(150, 1, g));
  ASSERT_GT(r.summary.holding, 3) << r.summary.BriefReport();
  int checked = 0;
  for (const GraspResult& gr : r.grasps) {
    if (gr.status != GraspStatus::kOk) continue;
    const Eigen::Vector3d y = gr.X_BG.block<3, 1>(0, 1);
    if (checked < 5) {
      EXPECT_GT(std::abs(y.dot(g.object_axes_B.col(0))), std::cos(0.35)) << "rank " << gr.rank;
      EXPECT_NEAR(gr.width_m, 0.05, 0.006);
    }
    ++checked;
    ASSERT_EQ(gr.contacts.size(), 2u);
    for (const auto& c : gr.contacts) EXPECT_GT(HeightAboveTable(g, c.position), 0.003) << "contact on the table";
    EXPECT_GT(gr.score, 0.0);
    EXPECT_LE(gr.score, 1.0);
    ASSERT_EQ(gr.metrics.required_force.size(), 1u);
    // Two soft fingers with mu = 0.5 hold a 0.5 kg box with at least m g / (2 mu) each.
    EXPECT_GE(gr.metrics.required_force[0].max_normal_force_n, 0.5 * 9.81 / (2 * 0.5) - 1e-3);
  }
  // Ranked strictly by score, ranks 1..n.
  for (size_t i = 1; i < r.grasps.size(); ++i) {
    if (r.grasps[i].status != GraspStatus::kOk) break;
    EXPECT_GE(r.grasps[i - 1].score, r.grasps[i].score);
    EXPECT_EQ(r.grasps[i].rank, static_cast<int>(i) + 1);
  }
}

// The sampler's default cone (mu 0.7) gives pairs whose finger contacts hold
// more often than a 45 degree cone's (mu 1.0): with seed 1 and 200 samples,
// 19% against 6.5% of the candidates on the single-view cylinder; on the
// two-view box, whose faces are both seen, 9% against 7.5% (over seeds 1-5
// and 400 samples: cylinder 21% / 8%, box 6.0% / 4.4%).
TEST(Evaluator, DefaultSamplerConeRaisesTheHoldingShare) {
  constexpr int kSamples = 200;
  struct Case {
    GeneratedScene scene;
    double min_default, max_wide;
  };
  const Case cases[] = {{MakeCylinderOnTable(), 0.15, 0.10}, {MakeBoxOnTable(), 0.05, 1.0}};
  for (const Case& c : cases) {
    const Evaluator ev = MakeEvaluator(c.scene);
    RankOptions ro = Sampling(kSamples, 1, c.scene);
    ro.screen_approaches = false;  // the shares above were measured without it
    const RankResult by_default = ev.Rank(ro);
    ro.sampling.friction_coefficient = 1.0;
    const RankResult wide = ev.Rank(ro);
    ASSERT_EQ(by_default.summary.candidates, kSamples) << by_default.summary.BriefReport();
    ASSERT_EQ(wide.summary.candidates, kSamples) << wide.summary.BriefReport();
    const double share = by_default.summary.holding / double{kSamples};
    const double wide_share = wide.summary.holding / double{kSamples};
    EXPECT_GT(share, c.min_default) << by_default.summary.BriefReport();
    EXPECT_LT(wide_share, c.max_wide) << wide.summary.BriefReport();
    EXPECT_GT(share, wide_share);
  }
}

TEST(Evaluator, CylinderGraspsClosePerpendicularToItsAxis) {
  const GeneratedScene g = MakeCylinderOnTable();
  const Evaluator ev = MakeEvaluator(g);
  const RankResult r = ev.Rank(Sampling(150, 2, g));
  ASSERT_GT(r.summary.holding, 0) << r.summary.BriefReport();
  for (const GraspResult& gr : r.grasps) {
    if (gr.status != GraspStatus::kOk) continue;
    const Eigen::Vector3d y = gr.X_BG.block<3, 1>(0, 1);
    EXPECT_LT(std::abs(y.dot(g.object_axes_B.col(2))), std::sin(0.5)) << "rank " << gr.rank;
    for (const auto& c : gr.contacts) EXPECT_GT(HeightAboveTable(g, c.position), 0.003);
  }
}

TEST(Evaluator, SameRankingForOneAndTwoThreads) {
  const GeneratedScene g = MakeCylinderOnTable();
  const RankResult a = MakeEvaluator(g, 1).Rank(Sampling(120, 5, g));
  const RankResult b = MakeEvaluator(g, 2).Rank(Sampling(120, 5, g));
  ASSERT_EQ(a.grasps.size(), b.grasps.size());
  for (size_t i = 0; i < a.grasps.size(); ++i) {
    EXPECT_EQ(a.grasps[i].candidate_index, b.grasps[i].candidate_index) << i;
    EXPECT_EQ(a.grasps[i].status, b.grasps[i].status) << i;
    EXPECT_EQ(a.grasps[i].score, b.grasps[i].score) << i;
    EXPECT_EQ(a.grasps[i].rank, b.grasps[i].rank) << i;
  }
  EXPECT_EQ(b.summary.num_threads, 2);
}

TEST(Evaluator, NothingGraspsTheTableAlone) {
  GeneratedScene g = MakeBoxOnTable();
  // Keep the table points only.
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < g.cloud.size(); ++i)
    if (!g.on_object[static_cast<size_t>(i)]) keep.push_back(i);
  Cloud table;
  table.points.resize(3, static_cast<Eigen::Index>(keep.size()));
  table.normals.resize(3, static_cast<Eigen::Index>(keep.size()));
  for (size_t i = 0; i < keep.size(); ++i) {
    table.points.col(static_cast<Eigen::Index>(i)) = g.cloud.points.col(keep[i]);
    table.normals.col(static_cast<Eigen::Index>(i)) = g.cloud.normals.col(keep[i]);
  }
  g.cloud = table;
  const Evaluator ev = MakeEvaluator(g);
  RankOptions ro = Sampling(100, 1, g);
  ro.sampling.exclude_below_m = -std::numeric_limits<double>::infinity();   // even sampling the table itself
  const RankResult r = ev.Rank(ro);
  EXPECT_EQ(r.summary.holding, 0);
  // Given poses closing on the table from above: the fingers hit the plane or touch nothing.
  const Eigen::Vector3d p = g.cloud.points.col(0);
  const Eigen::Matrix4d X = GraspPose(p, g.object_axes_B.col(0), -g.table_normal_B);
  const RankResult e = ev.Evaluate({X});
  ASSERT_EQ(e.grasps.size(), 1u);
  EXPECT_NE(e.grasps[0].status, GraspStatus::kOk);
}

TEST(Evaluator, GivenPosesGetTheirStatus) {
  const GeneratedScene g = MakeBoxOnTable();
  const Evaluator ev = MakeEvaluator(g);
  const Eigen::Vector3d up = g.table_normal_B, ax = g.object_axes_B.col(0);
  // From above, closing across the narrow side, pads 3 cm below the top face.
  const Eigen::Vector3d top = g.object_center_B + up * g.object_half_extents_m.z();
  const Eigen::Matrix4d good = GraspPose(top - 0.03 * up, ax, -up);
  // The same, sunk 5 cm into the table.
  const Eigen::Matrix4d low = GraspPose(g.object_center_B - 0.11 * up, ax, -up);
  // Far from everything.
  const Eigen::Matrix4d away = GraspPose(top + 0.5 * up, ax, -up);
  Eigen::Matrix4d sheared = good;
  sheared(0, 1) += 0.3;
  const RankResult r = ev.Evaluate({good, low, away, sheared});
  ASSERT_EQ(r.grasps.size(), 4u);
  auto status_of = [&](int k) {
    for (const auto& gr : r.grasps)
      if (gr.candidate_index == k) return gr.status;
    return GraspStatus::kSolverFailed;
  };
  EXPECT_EQ(status_of(0), GraspStatus::kOk);
  EXPECT_EQ(status_of(1), GraspStatus::kInCollision);
  EXPECT_EQ(status_of(2), GraspStatus::kNoContact);
  EXPECT_EQ(status_of(3), GraspStatus::kInvalidPose);
  EXPECT_EQ(r.grasps[0].candidate_index, 0);
  EXPECT_EQ(r.grasps[0].rank, 1);
  EXPECT_NEAR(r.grasps[0].width_m, 0.05, 0.004);
  // The required force grows with the mass, f_max / (m g) does not: the same
  // score for a heavier object, until the squeeze exceeds the gripper's force.
  EvaluatorOptions heavy;
  heavy.mass_kg = 2.0;
  const RankResult h = Evaluator(SceneOf(g), collision::GripperPreset("franka_panda"), g.cloud.points, g.cloud.normals, heavy)
                           .Evaluate({good});
  EXPECT_NEAR(h.grasps[0].score, r.grasps[0].score, 1e-6);
  EXPECT_NEAR(h.grasps[0].metrics.required_force[0].max_normal_force_n,
              4.0 * r.grasps[0].metrics.required_force[0].max_normal_force_n, 1e-4);
  heavy.mass_kg = 50.0;
  const RankResult t = Evaluator(SceneOf(g), collision::GripperPreset("franka_panda"), g.cloud.points, g.cloud.normals, heavy)
                           .Evaluate({good});
  EXPECT_EQ(t.grasps[0].status, GraspStatus::kCannotHold);
  // A reported cannot_hold grasp says whether it fails by force closure or by
  // force: this one is in force closure and only needs too much squeeze.
  ASSERT_TRUE(t.grasps[0].metrics.force_closure.has_value());
  EXPECT_TRUE(t.grasps[0].metrics.force_closure->value);
  ASSERT_TRUE(r.grasps[0].metrics.force_closure.has_value());
  EXPECT_TRUE(r.grasps[0].metrics.force_closure->value);
}

// The sampler's approach screen is part of the collision stage: every
// approach it turns down is one the stage rejects, and with it the candidates
// go to poses that pass.
TEST(Evaluator, ApproachScreenDropsOnlyApproachesTheCollisionStageRejects) {
  const GeneratedScene g = MakeBoxOnTable();
  const Evaluator ev = MakeEvaluator(g, 2);
  RankOptions off = Sampling(400, 3, g);
  off.screen_approaches = false;
  const RankResult plain = ev.Rank(off);
  EXPECT_EQ(plain.summary.approaches_screened, 0);
  int failing = 0;
  for (const GraspResult& r : plain.grasps) {
    if (collision::GripperScreenClear(ev.scene(), ev.gripper(), Eigen::Isometry3d(r.X_BG), ev.options().geometry))
      continue;
    ++failing;
    EXPECT_EQ(r.status, GraspStatus::kInCollision) << r.candidate_index << ": " << r.reason;
  }
  EXPECT_GT(failing, 40) << "the box's palm collisions";
  const RankResult screened = ev.Rank(Sampling(400, 3, g));
  EXPECT_GT(screened.summary.approaches_screened, 0);
  EXPECT_EQ(screened.summary.candidates, 400);
  for (const GraspResult& r : screened.grasps)
    EXPECT_TRUE(collision::GripperScreenClear(ev.scene(), ev.gripper(), Eigen::Isometry3d(r.X_BG), ev.options().geometry))
        << r.candidate_index;
  EXPECT_GT(screened.summary.collision_free, plain.summary.collision_free + failing / 2);
  EXPECT_GT(screened.summary.holding, plain.summary.holding);
}

TEST(Evaluator, SummaryCountsEvaluatedMechanicsAsScored) {
  const GeneratedScene g = MakeBoxOnTable();
  const Eigen::Vector3d up = g.table_normal_B, ax = g.object_axes_B.col(0);
  const Eigen::Vector3d top = g.object_center_B + up * g.object_half_extents_m.z();
  const Eigen::Matrix4d good = GraspPose(top - 0.03 * up, ax, -up);
  const Eigen::Matrix4d low = GraspPose(g.object_center_B - 0.11 * up, ax, -up);
  const Eigen::Matrix4d away = GraspPose(top + 0.5 * up, ax, -up);
  // 10 kg: the same grasp needs about 10 * 9.81 / (2 * 0.5) = 98 N per finger,
  // more than the Panda's 70 N: the solver runs (scored) but it cannot hold.
  EvaluatorOptions heavy;
  heavy.mass_kg = 10.0;
  const Evaluator ev(SceneOf(g), collision::GripperPreset("franka_panda"), g.cloud.points, g.cloud.normals, heavy);
  const RankResult r = ev.Evaluate({good, low, away, good});
  EXPECT_EQ(r.summary.candidates, 4);
  EXPECT_EQ(r.summary.collision_free, 3);
  EXPECT_EQ(r.summary.with_contacts, 2);
  EXPECT_EQ(r.summary.scored, 2);
  EXPECT_EQ(r.summary.holding, 0);
  const RankResult light = MakeEvaluator(g).Evaluate({good, low, away, good});
  EXPECT_EQ(light.summary.scored, 2);
  EXPECT_EQ(light.summary.holding, 2);
  // A sampled run: the counts nest.
  const RankResult s = MakeEvaluator(g).Rank(Sampling(150, 1, g));
  EXPECT_LE(s.summary.holding, s.summary.scored);
  EXPECT_LE(s.summary.scored, s.summary.collision_free);
  EXPECT_LE(s.summary.collision_free, s.summary.candidates);
  EXPECT_EQ(s.summary.scored, s.summary.status_counts[static_cast<int>(GraspStatus::kOk)] +
                                  s.summary.status_counts[static_cast<int>(GraspStatus::kCannotHold)] +
                                  s.summary.status_counts[static_cast<int>(GraspStatus::kSolverFailed)]);
}

TEST(Evaluator, DefaultsAndCentre) {
  const GeneratedScene g = MakeBoxOnTable();
  const Evaluator ev = MakeEvaluator(g);
  EXPECT_LT((ev.gravity_mps2() + 9.81 * g.table_normal_B).norm(), 1e-12);
  EXPECT_EQ(ev.max_grip_force_n(), 70.0);
  EXPECT_EQ(ev.num_object_clusters(), 1);
  // The centre is the centroid of the visible box points: inside the box.
  const Eigen::Vector3d c = ev.ObjectCenter(g.object_center_B);
  const Eigen::Vector3d q = g.object_axes_B.transpose() * (c - g.object_center_B);
  EXPECT_TRUE((q.cwiseAbs().array() <= g.object_half_extents_m.array()).all()) << q.transpose();
  EXPECT_EQ(DefaultGravity(std::nullopt), Eigen::Vector3d(0, 9.81, 0));
  EvaluatorOptions bad;
  bad.mass_kg = -1.0;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
}

TEST(Evaluator, ProgressCanCancel) {
  const GeneratedScene g = MakeCylinderOnTable();
  const Evaluator ev = MakeEvaluator(g);
  int calls = 0;
  const RankResult r = ev.Rank(Sampling(300, 1, g), [&](int, int) {
    ++calls;
    return false;
  });
  EXPECT_GE(calls, 1);
  EXPECT_TRUE(r.summary.cancelled);
  EXPECT_LT(r.summary.candidates, 300);
}

}  // namespace
}  // namespace graspeval::pipeline

namespace graspeval::pipeline {
namespace {

// The ranked list leaves out near-duplicates of better grasps: no two listed
// grasps within 1 cm and 0.5 rad, every holding grasp either listed or counted
// as a duplicate, and with the separation 0 every holding grasp listed.
TEST(Evaluator, RankedListLeavesOutNearDuplicates) {
  const GeneratedScene g = MakeCylinderOnTable();
  const Evaluator ev = MakeEvaluator(g, 2);
  RankOptions o;
  o.sampling.num_samples = 400;
  const RankResult all = [&] {
    RankOptions a = o;
    a.min_separation_m = 0.0;
    return ev.Rank(a);
  }();
  const RankResult distinct = ev.Rank(o);
  ASSERT_GT(all.summary.holding, 20);
  EXPECT_EQ(all.summary.duplicates, 0);
  EXPECT_EQ(static_cast<int>(all.grasps.size()), all.summary.holding);
  EXPECT_EQ(distinct.summary.holding, all.summary.holding);
  EXPECT_GT(distinct.summary.duplicates, 0);
  EXPECT_EQ(static_cast<int>(distinct.grasps.size()) + distinct.summary.duplicates, distinct.summary.holding);
  for (size_t i = 0; i < distinct.grasps.size(); ++i) {
    EXPECT_EQ(distinct.grasps[i].rank, static_cast<int>(i) + 1);
    for (size_t j = 0; j < i; ++j) {
      const Eigen::Matrix4d& a = distinct.grasps[i].X_BG;
      const Eigen::Matrix4d& b = distinct.grasps[j].X_BG;
      const double d = (a.block<3, 1>(0, 3) - b.block<3, 1>(0, 3)).norm();
      const Eigen::AngleAxisd rel(Eigen::Matrix3d(a.block<3, 3>(0, 0).transpose() * b.block<3, 3>(0, 0)));
      EXPECT_FALSE(d < 0.01 && std::abs(rel.angle()) < 0.5) << i << " " << j;
    }
  }
  // The best grasp is the same either way.
  EXPECT_EQ(distinct.grasps[0].candidate_index, all.grasps[0].candidate_index);
  o.min_separation_m = -1;
  EXPECT_THROW(ev.Rank(o), std::invalid_argument);
}

}  // namespace
}  // namespace graspeval::pipeline
