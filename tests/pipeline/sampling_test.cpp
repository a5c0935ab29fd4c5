// Generated scenes, antipodal sampling, the score and the ranking order.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <utility>
#include <vector>

#include "graspeval/pipeline/contour_normals.hpp"
#include "graspeval/pipeline/results.hpp"
#include "graspeval/pipeline/sampling.hpp"
#include "graspeval/pipeline/scenes.hpp"

namespace graspeval::pipeline {
namespace {

TEST(Scenes, BoxPointsLieOnTheBoxOrTheTableWithUnitOutwardNormals) {
  const GeneratedScene s = MakeBoxOnTable();
  ASSERT_GT(s.cloud.size(), 1000);
  int on_object = 0;
  for (Eigen::Index i = 0; i < s.cloud.size(); ++i) {
    const Eigen::Vector3d p = s.cloud.points.col(i), n = s.cloud.normals.col(i);
    EXPECT_NEAR(n.norm(), 1.0, 1e-9);
    const Eigen::Vector3d eye0 = s.X_BW * Eigen::Vector3d(-0.3, -0.4, 0.4), eye1 = s.X_BW * Eigen::Vector3d(0.3, -0.4, 0.4);
    EXPECT_GT(std::max(n.dot(eye0 - p), n.dot(eye1 - p)), -1e-9) << "normal faces away from both cameras, i=" << i;
    if (s.on_object[static_cast<size_t>(i)]) {
      ++on_object;
      const Eigen::Vector3d q = s.object_axes_B.transpose() * (p - s.object_center_B);
      // On the surface: one coordinate at its half extent, the others within.
      const Eigen::Vector3d r = q.cwiseAbs() - s.object_half_extents_m;
      EXPECT_NEAR(r.maxCoeff(), 0.0, 1e-9);
    } else {
      EXPECT_NEAR(s.table_normal_B.dot(p), s.table_offset_m, 1e-9);
      EXPECT_NEAR(n.dot(s.table_normal_B), 1.0, 1e-12);
    }
  }
  EXPECT_GT(on_object, 300);
}

TEST(Scenes, SingleViewNormalsFaceTheCamera) {
  const GeneratedScene s = MakeCylinderOnTable();
  ASSERT_GT(s.cloud.size(), 1000);
  for (Eigen::Index i = 0; i < s.cloud.size(); ++i) {
    const Eigen::Vector3d p = s.cloud.points.col(i), n = s.cloud.normals.col(i);
    EXPECT_GE(n.dot(-p), -1e-9) << i;   // camera at the origin of {B}
    if (s.on_object[static_cast<size_t>(i)]) {
      const Eigen::Vector3d q = s.object_axes_B.transpose() * (p - s.object_center_B);
      const double radial = std::hypot(q.x(), q.y());
      EXPECT_TRUE(std::abs(radial - 0.03) < 1e-9 || std::abs(q.z() - 0.06) < 1e-9) << i;
    }
  }
}

TEST(Scenes, RejectsBadOptions) {
  BoxOnTableOptions box;
  box.half_extents_m.x() = 0.0;
  EXPECT_THROW(MakeBoxOnTable(box), std::invalid_argument);
  CylinderOnTableOptions cyl;
  cyl.scene.views.clear();
  EXPECT_THROW(MakeCylinderOnTable(cyl), std::invalid_argument);
  EXPECT_THROW(MakeNamedScene("sphere_on_table"), std::invalid_argument);
}

TEST(Sampling, GraspPoseIsARotationWithTheGivenAxes) {
  const Eigen::Matrix4d X = GraspPose(Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(0, 2, 0), Eigen::Vector3d(0.3, 0.1, 1));
  const Eigen::Matrix3d R = X.block<3, 3>(0, 0);
  EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  EXPECT_LT((R.col(1) - Eigen::Vector3d::UnitY()).norm(), 1e-12);
  EXPECT_NEAR(R.col(2).dot(Eigen::Vector3d(0.3, 0, 1).normalized()), 1.0, 1e-12);
  EXPECT_THROW(GraspPose(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitZ()),
               std::invalid_argument);
}

TEST(Sampling, CylinderPairsCloseAcrossTheAxisThroughTheCentre) {
  const GeneratedScene s = MakeCylinderOnTable();
  SamplingOptions o;
  o.num_samples = 200;
  o.friction_coefficient = 0.5;
  o.up_B = s.table_normal_B;
  o.plane_offset_m = s.table_offset_m;
  o.exclude_below_m = 0.005;
  const auto cands = SampleAntipodalCandidates(s.cloud.points, s.cloud.normals, o, 7);
  ASSERT_GE(cands.size(), 100u);
  const Eigen::Vector3d axis = s.object_axes_B.col(2);
  for (const Candidate& c : cands) {
    const Eigen::Vector3d y = c.X_BG.block<3, 1>(0, 1), z = c.X_BG.block<3, 1>(0, 2);
    EXPECT_LT(std::abs(y.dot(axis)), std::sin(0.5)) << "closing along the axis";
    EXPECT_TRUE(s.on_object[static_cast<size_t>(c.point_a)] && s.on_object[static_cast<size_t>(c.point_b)]);
    const double across = c.pair_width_m * std::sqrt(1.0 - y.dot(axis) * y.dot(axis));
    EXPECT_LE(across, 0.06 + 1e-6);   // a chord of the circle
    EXPECT_GE(c.pair_width_m, 0.06 * std::cos(std::atan(0.5)) - 1e-3);   // chords within the friction cone
    EXPECT_LE(z.dot(s.table_normal_B), o.max_approach_up_dot + 1e-12) << "approach from below the table";
    // The centre lies near the axis.
    const Eigen::Vector3d d = c.X_BG.block<3, 1>(0, 3) - s.object_center_B;
    EXPECT_LT((d - d.dot(axis) * axis).norm(), 0.03 * std::sin(std::atan(0.5)) + 2e-3);
  }
}

TEST(Sampling, BoxPairsCloseAcrossTheNarrowSideAndNeverOnTheTable) {
  const GeneratedScene s = MakeBoxOnTable();
  SamplingOptions o;
  o.num_samples = 300;
  o.friction_coefficient = 0.5;
  const auto cands = SampleAntipodalCandidates(s.cloud.points, s.cloud.normals, o, 3);
  ASSERT_GE(cands.size(), 100u);
  for (const Candidate& c : cands) {
    const Eigen::Vector3d y = c.X_BG.block<3, 1>(0, 1);
    EXPECT_GT(std::abs(y.dot(s.object_axes_B.col(0))), std::cos(0.5));
    EXPECT_TRUE(s.on_object[static_cast<size_t>(c.point_a)]);
    EXPECT_TRUE(s.on_object[static_cast<size_t>(c.point_b)]);
    EXPECT_NEAR(c.pair_width_m, 0.05, 0.006);
  }
}

// The line search stops early on a single view (every normal faces the
// sensor): the pairs must be those of a search that cannot stop early, here the
// same points seen from a viewpoint inside the object, from where some normals
// face away. One approach per pair and none dropped, so the viewpoint changes
// nothing else. Every pair also passes the documented antipodal test.
TEST(Sampling, EarlyExitOnASingleViewFindsTheSamePairs) {
  const GeneratedScene s = MakeCylinderOnTable();
  SamplingOptions o;
  o.num_samples = 60;
  o.num_approach_angles = 1;
  o.up_B = s.table_normal_B;   // table points excluded; no approach dropped
  o.plane_offset_m = s.table_offset_m;
  o.exclude_below_m = 0.005;
  o.max_approach_up_dot = 1.0;
  SamplingOptions inside = o;
  inside.viewpoint_B = s.object_center_B;
  const AntipodalSampler sampler(s.cloud.points, s.cloud.normals, o);
  const auto a = sampler.Sample(o, 5);
  const auto b = sampler.Sample(inside, 5);
  // Built for the inside viewpoint: no early exit there either.
  const auto c = AntipodalSampler(s.cloud.points, s.cloud.normals, inside).Sample(inside, 5);
  ASSERT_EQ(a.size(), 60u);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.size(), c.size());
  const double cos_cone = std::cos(std::atan(o.friction_coefficient));
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].point_a, b[i].point_a) << i;
    EXPECT_EQ(a[i].point_b, b[i].point_b) << i;
    EXPECT_EQ(b[i].point_b, c[i].point_b) << i;
    const Eigen::Vector3d p = s.cloud.points.col(a[i].point_a), q = s.cloud.points.col(a[i].point_b);
    const Eigen::Vector3d u = (q - p).normalized();
    EXPECT_GE(-u.dot(s.cloud.normals.col(a[i].point_a)), cos_cone - 1e-9);
    EXPECT_GE(u.dot(s.cloud.normals.col(a[i].point_b)), cos_cone - 1e-9);
    EXPECT_GE((q - p).norm(), o.min_width_m);
    EXPECT_LE((q - p).norm(), o.max_width_m + o.line_radius_m);
  }
}

// The sampler indexes the points every stage can use (finite, within 1e9 m):
// a point 5 km away is indexed, one at 2e9 m or NaN is not; points spread
// over +-9e8 m on every axis coarsen the line search's cells, and the pairs
// found are still antipodal pairs of the cylinder.
TEST(Sampling, FarPointsFollowTheUsablePointRule) {
  const GeneratedScene s = MakeCylinderOnTable();
  const Eigen::Index n = s.cloud.points.cols();
  SamplingOptions o;
  o.num_samples = 40;
  const int base = AntipodalSampler(s.cloud.points, s.cloud.normals, o).num_indexed();
  auto with = [&](const std::vector<Eigen::Vector3d>& extra) {
    Eigen::Matrix3Xd P(3, n + Eigen::Index(extra.size())), N(3, P.cols());
    P.leftCols(n) = s.cloud.points;
    N.leftCols(n) = s.cloud.normals;
    for (size_t k = 0; k < extra.size(); ++k) {
      P.col(n + Eigen::Index(k)) = extra[k];
      N.col(n + Eigen::Index(k)) = Eigen::Vector3d::UnitX();
    }
    return std::make_pair(P, N);
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto [P1, N1] = with({{5000.0, 0.0, 0.0}, {2e9, 0.0, 0.0}, {nan, 0.0, 0.0}});
  EXPECT_EQ(AntipodalSampler(P1, N1, o).num_indexed(), base + 1);
  const auto [P2, N2] = with({{9e8, 9e8, 9e8}, {-9e8, -9e8, -9e8}, {9e8, -9e8, 9e8}});
  const AntipodalSampler spread(P2, N2, o);
  EXPECT_EQ(spread.num_indexed(), base + 3);
  const std::vector<Candidate> c = spread.Sample(o, 3);
  ASSERT_FALSE(c.empty());
  const double cos_cone = std::cos(std::atan(o.friction_coefficient));
  for (const Candidate& g : c) {
    ASSERT_LT(g.point_a, n);
    ASSERT_LT(g.point_b, n);
    const Eigen::Vector3d p = P2.col(g.point_a), q = P2.col(g.point_b);
    const Eigen::Vector3d u = (q - p).normalized();
    EXPECT_GE(-u.dot(N2.col(g.point_a)), cos_cone - 1e-9);
    EXPECT_GE(u.dot(N2.col(g.point_b)), cos_cone - 1e-9);
  }
}

TEST(Sampling, SameSeedSameCandidatesOtherSeedOthers) {
  const GeneratedScene s = MakeCylinderOnTable();
  SamplingOptions o;
  o.num_samples = 50;
  const auto a = SampleAntipodalCandidates(s.cloud.points, s.cloud.normals, o, 11);
  const auto b = SampleAntipodalCandidates(s.cloud.points, s.cloud.normals, o, 11);
  const auto c = SampleAntipodalCandidates(s.cloud.points, s.cloud.normals, o, 12);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].X_BG, b[i].X_BG);
  ASSERT_FALSE(c.empty());
  EXPECT_NE(a[0].X_BG, c[0].X_BG);
}

TEST(Sampling, ApproachScreenDropsApproachesAndTheSamplerMakesUpForThem) {
  const GeneratedScene s = MakeCylinderOnTable();
  SamplingOptions o;
  o.num_samples = 300;
  o.up_B = s.table_normal_B;
  o.plane_offset_m = s.table_offset_m;
  o.exclude_below_m = 0.005;
  o.viewpoint_B = s.object_center_B + Eigen::Vector3d(0.0, -0.5, 0.5);
  SamplingStats plain_stats;
  const AntipodalSampler sampler(s.cloud.points, s.cloud.normals, o);
  const std::vector<Candidate> plain = sampler.Sample(o, 4, &plain_stats);
  ASSERT_EQ(static_cast<int>(plain.size()), o.num_samples);
  EXPECT_EQ(plain_stats.approaches_screened, 0);
  // A screen keeping the approaches that lean towards -x only: about half.
  std::atomic<long> calls{0};
  o.approach_screen = [&calls](const Eigen::Matrix4d& X) {
    ++calls;
    return X(0, 2) < 0.0;
  };
  for (int threads : {1, 2}) {
    o.num_threads = threads;
    SamplingStats stats;
    calls = 0;
    const std::vector<Candidate> screened = sampler.Sample(o, 4, &stats);
    ASSERT_EQ(static_cast<int>(screened.size()), o.num_samples) << "more pairs make up for the dropped approaches";
    for (const Candidate& c : screened) EXPECT_LT(c.X_BG(0, 2), 0.0);
    EXPECT_GT(stats.approaches_screened, 50);
    EXPECT_GT(stats.pair_searches, plain_stats.pair_searches);
    EXPECT_GE(calls.load(), static_cast<long>(screened.size()) + stats.approaches_screened);
    // The kept approaches are the plain sampler's that pass, in its order, for
    // the pairs both used.
    std::vector<Candidate> passing;
    for (const Candidate& c : plain)
      if (c.X_BG(0, 2) < 0.0) passing.push_back(c);
    ASSERT_FALSE(passing.empty());
    for (size_t i = 0; i < passing.size(); ++i) EXPECT_EQ(passing[i].X_BG, screened[i].X_BG) << i;
  }
  // A screen that throws: the exception reaches the caller, from any thread.
  o.approach_screen = [](const Eigen::Matrix4d& X) {
    if (X(0, 2) > 0.5) throw std::runtime_error("screen failed");
    return true;
  };
  for (int threads : {1, 2}) {
    o.num_threads = threads;
    EXPECT_THROW(sampler.Sample(o, 4), std::runtime_error) << threads;
  }
  // A screen that turns every approach down: no candidate, and the sampling ends.
  o.approach_screen = [](const Eigen::Matrix4d&) { return false; };
  SamplingStats none_stats;
  EXPECT_TRUE(sampler.Sample(o, 4, &none_stats).empty());
  EXPECT_GT(none_stats.approaches_screened, 0);
  EXPECT_GT(none_stats.pairs_found, 0);
}

TEST(Sampling, FlatTableAloneGivesNoCandidates) {
  BoxOnTableOptions o;
  GeneratedScene s = MakeBoxOnTable(o);
  std::vector<Eigen::Index> table;
  for (Eigen::Index i = 0; i < s.cloud.size(); ++i)
    if (!s.on_object[static_cast<size_t>(i)]) table.push_back(i);
  Eigen::Matrix3Xd p(3, static_cast<Eigen::Index>(table.size())), n(3, static_cast<Eigen::Index>(table.size()));
  for (size_t i = 0; i < table.size(); ++i) {
    p.col(static_cast<Eigen::Index>(i)) = s.cloud.points.col(table[i]);
    n.col(static_cast<Eigen::Index>(i)) = s.cloud.normals.col(table[i]);
  }
  SamplingOptions so;
  so.num_samples = 100;
  EXPECT_TRUE(SampleAntipodalCandidates(p, n, so, 1).empty());
}

TEST(Sampling, RejectsBadInput) {
  SamplingOptions o;
  Eigen::Matrix3Xd p = Eigen::Matrix3Xd::Zero(3, 4), n = Eigen::Matrix3Xd::Zero(3, 3);
  EXPECT_THROW(SampleAntipodalCandidates(p, n, o, 1), std::invalid_argument);
  o.max_width_m = -1.0;
  EXPECT_THROW(o.Validate(), std::invalid_argument);
  // NaN everywhere: nothing to sample, no crash.
  SamplingOptions ok;
  Eigen::Matrix3Xd nan = Eigen::Matrix3Xd::Constant(3, 5, std::nan(""));
  EXPECT_TRUE(SampleAntipodalCandidates(nan, nan, ok, 1).empty());
}

TEST(ContourNormals, SilhouetteNormalsTurnPerpendicularToTheViewRay) {
  // A 20 x 10 organized image: a vertical cylinder (radius 4 cm, axis at x = 0,
  // z = 0.8) in columns 5..14, background 1 m further back elsewhere. The
  // normals lean 40 degrees towards the camera, as one-sided estimates do.
  Cloud c;
  c.width = 20;
  c.height = 10;
  c.points.resize(3, 200);
  c.normals.resize(3, 200);
  const double radius = 0.04;
  for (int v = 0; v < 10; ++v)
    for (int u = 0; u < 20; ++u) {
      const Eigen::Index i = v * 20 + u;
      const double y = 0.005 * (v - 5);
      if (u >= 5 && u <= 14) {
        const double x = radius * (u - 9.5) / 4.5;   // -r .. r
        const double z = 0.8 - std::sqrt(std::max(0.0, radius * radius - x * x));
        c.points.col(i) = Eigen::Vector3d(x, y, z);
        const double side = x < 0 ? -1.0 : 1.0;
        c.normals.col(i) = Eigen::Vector3d(side * std::sin(0.87), 0.0, -std::cos(0.87));   // 50 deg from -z
      } else {
        c.points.col(i) = Eigen::Vector3d(0.01 * (u - 10), y, 1.8);
        c.normals.col(i) = Eigen::Vector3d(0, 0, -1);
      }
    }
  // A hole: its neighbours face the camera, so they are left alone.
  c.points.col(0).setConstant(std::nan(""));
  const Cloud before = c;
  // Coarse pixels (9 mm across a 4 cm radius): neighbours on the cylinder
  // differ by up to 3 % in range, so the test asks for a 5 % jump.
  ContourNormalOptions o;
  o.depth_jump_ratio = 0.05;
  const int changed = CorrectContourNormals(&c, Eigen::Vector3d::Zero(), o);
  // Columns 5 and 14 (the silhouette) in every row.
  EXPECT_EQ(changed, 20);
  for (int v = 0; v < 10; ++v)
    for (int u : {5, 14}) {
      const Eigen::Index i = v * 20 + u;
      const Eigen::Vector3d ray = c.points.col(i).normalized(), n = c.normals.col(i);
      EXPECT_NEAR(n.norm(), 1.0, 1e-12);
      EXPECT_NEAR(n.dot(ray), 0.0, 1e-12);
      EXPECT_GT(n.x() * c.points(0, i), 0.0) << "keeps pointing out of the object";
    }
  // Interior and background pixels are untouched.
  EXPECT_EQ(c.normals.col(7 + 20 * 3), before.normals.col(7 + 20 * 3));
  EXPECT_EQ(c.normals.col(2 + 20 * 3), before.normals.col(2 + 20 * 3));
  ContourNormalOptions bad;
  bad.neighbour_px = 0;
  EXPECT_THROW(CorrectContourNormals(&c, Eigen::Vector3d::Zero(), bad), std::invalid_argument);
  Cloud unorganized = before;
  unorganized.width = unorganized.height = 0;
  EXPECT_EQ(CorrectContourNormals(&unorganized, Eigen::Vector3d::Zero()), 0);
}

TEST(Score, KnownValues) {
  // f_max = m g and perfectly aligned contacts: 0.75 * 1/2 + 0.25 * 1.
  EXPECT_DOUBLE_EQ(GraspScore(4.905, 4.905, {0.0, 0.0}, 0.5), 0.625);
  // At the edge of the friction cone the margin is 0.
  EXPECT_DOUBLE_EQ(GraspScore(0.0, 4.905, {std::atan(0.5), 0.0}, 0.5), 0.75);
  // Less squeeze, better score.
  EXPECT_GT(GraspScore(2.0, 4.905, {0.1, 0.1}, 0.5), GraspScore(8.0, 4.905, {0.1, 0.1}, 0.5));
  EXPECT_THROW(GraspScore(-1.0, 1.0, {}, 0.5), std::invalid_argument);
}

TEST(Ranking, OkFirstByScoreThenIndexRejectedLast) {
  std::vector<GraspResult> r(5);
  const double scores[5] = {0.3, 0.9, 0.5, 0.9, 0.0};
  const GraspStatus st[5] = {GraspStatus::kOk, GraspStatus::kOk, GraspStatus::kInCollision, GraspStatus::kOk,
                             GraspStatus::kNoContact};
  for (int i = 0; i < 5; ++i) {
    r[static_cast<size_t>(i)].candidate_index = 4 - i;
    r[static_cast<size_t>(i)].score = scores[i];
    r[static_cast<size_t>(i)].status = st[i];
  }
  SortAndRank(&r);
  // ok: (idx 4, 0.3), (idx 3, 0.9), (idx 1, 0.9) -> 1, 3, 4; rejected: idx 0, 2.
  const int order[5] = {1, 3, 4, 0, 2};
  const int ranks[5] = {1, 2, 3, 0, 0};
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(r[static_cast<size_t>(i)].candidate_index, order[i]);
    EXPECT_EQ(r[static_cast<size_t>(i)].rank, ranks[i]);
  }
  EXPECT_EQ(ToString(GraspStatus::kCannotHold), "cannot_hold");
}

}  // namespace
}  // namespace graspeval::pipeline

namespace graspeval::pipeline {
namespace {

// Points on a whole sphere (centre c, radius r) on a Fibonacci lattice, with outward normals.
void AddSphere(const Eigen::Vector3d& c, double r, int n, std::vector<Eigen::Vector3d>* pts,
               std::vector<Eigen::Vector3d>* nrm) {
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n, rho = std::sqrt(1.0 - z * z), phi = golden * i;
    const Eigen::Vector3d u(rho * std::cos(phi), rho * std::sin(phi), z);
    pts->push_back(c + r * u);
    nrm->push_back(u);
  }
}

// A large dense sphere, a small sparse one and eight flat plates (no antipodal
// pair at all), each its own group: the two spheres share the candidates, and
// the plates, whose pair searches fail, stop taking the draws (with equal
// shares throughout, 8 of 10 pair searches would fail and the sampler would
// give up short of the candidates wanted).
TEST(Sampling, GroupsShareTheCandidatesByTheirSuccess) {
  std::vector<Eigen::Vector3d> pts, nrm;
  std::vector<int> group;
  AddSphere(Eigen::Vector3d(0.0, 0.0, 0.6), 0.035, 8000, &pts, &nrm);
  group.resize(pts.size(), 0);
  AddSphere(Eigen::Vector3d(0.2, 0.0, 0.6), 0.015, 600, &pts, &nrm);
  group.resize(pts.size(), 1);
  for (int plate = 0; plate < 8; ++plate) {
    for (int i = 0; i < 20; ++i)
      for (int j = 0; j < 20; ++j) {
        pts.emplace_back(-0.3 + 0.003 * i, -0.3 + 0.08 * plate + 0.003 * j, 0.7);
        nrm.emplace_back(0.0, 0.0, -1.0);
      }
    group.resize(pts.size(), 2 + plate);
  }
  Eigen::Matrix3Xd P(3, static_cast<Eigen::Index>(pts.size())), N(3, static_cast<Eigen::Index>(pts.size()));
  for (size_t i = 0; i < pts.size(); ++i) {
    P.col(static_cast<Eigen::Index>(i)) = pts[i];
    N.col(static_cast<Eigen::Index>(i)) = nrm[i];
  }
  SamplingOptions o;
  o.num_samples = 600;
  o.viewpoint_B = Eigen::Vector3d(0.0, 0.0, -1.0);   // outside every object
  auto shares = [&](const std::vector<Candidate>& c) {
    std::vector<double> share(3, 0.0);
    for (const Candidate& k : c)
      share[static_cast<size_t>(std::min(2, group[static_cast<size_t>(k.point_a)]))] += 1.0 / c.size();
    return share;
  };
  const std::vector<Candidate> plain = AntipodalSampler(P, N, o).Sample(o, 3);
  const AntipodalSampler grouped(P, N, o, &group, 50);
  EXPECT_EQ(grouped.num_groups(), 10);
  const std::vector<Candidate> shared = grouped.Sample(o, 3);
  ASSERT_EQ(static_cast<int>(shared.size()), o.num_samples);
  const std::vector<double> a = shares(plain), b = shares(shared);
  EXPECT_LT(a[1], 0.15) << "without groups the small sphere gets its share of the points";
  EXPECT_GT(b[1], 0.35) << "with groups it gets about half of the candidates";
  EXPECT_GT(b[0], 0.35);
  EXPECT_EQ(b[2], 0.0) << "the plates have no antipodal pair";
  // The same candidates for any thread count.
  SamplingOptions two = o;
  two.num_threads = 2;
  const std::vector<Candidate> shared2 = grouped.Sample(two, 3);
  ASSERT_EQ(shared2.size(), shared.size());
  for (size_t k = 0; k < shared.size(); ++k) {
    EXPECT_EQ(shared2[k].point_a, shared[k].point_a);
    EXPECT_EQ(shared2[k].point_b, shared[k].point_b);
  }

  // What it spent: a pilot of 16 searches per group, in turn; each plate's 16
  // fail, spending every attempt, and it gets no more; the spheres take the
  // rest and find a pair in nearly every search.
  SamplingStats st;
  ASSERT_EQ(grouped.Sample(o, 3, &st).size(), shared.size());
  ASSERT_EQ(st.group_searches.size(), 10u);
  ASSERT_EQ(st.group_pairs.size(), 10u);
  long plate_searches = 0;
  for (size_t g = 2; g < 10; ++g) {
    EXPECT_EQ(st.group_searches[g], 16) << "plate " << g;
    EXPECT_EQ(st.group_pairs[g], 0) << "plate " << g;
    plate_searches += st.group_searches[g];
  }
  EXPECT_GE(st.group_pairs[0], 16);
  EXPECT_GE(st.group_pairs[1], 16);
  EXPECT_EQ(st.pairs_found, st.group_pairs[0] + st.group_pairs[1]);
  EXPECT_EQ(st.pair_searches, plate_searches + st.group_searches[0] + st.group_searches[1]);
  const long sphere_walks = st.line_walks - plate_searches * o.max_attempts_per_sample;
  EXPECT_LT(sphere_walks, 4 * (st.group_searches[0] + st.group_searches[1])) << st.line_walks;
  // Plates alone: the pilot finds nothing, and the sampling stops there.
  std::vector<int> plates_only = group;
  for (int& g : plates_only) g = g >= 2 ? g : -1;
  const AntipodalSampler plates(P, N, o, &plates_only, 50);
  EXPECT_TRUE(plates.Sample(o, 3, &st).empty());
  EXPECT_EQ(st.pair_searches, 8 * 16);
  EXPECT_EQ(st.line_walks, 8 * 16 * o.max_attempts_per_sample);
}

TEST(Sampling, GroupLabelsMustMatchThePoints) {
  const Eigen::Matrix3Xd P = Eigen::Matrix3Xd::Random(3, 10), N = Eigen::Matrix3Xd::Random(3, 10);
  const std::vector<int> labels(9, 0);
  EXPECT_THROW(AntipodalSampler(P, N, SamplingOptions{}, &labels), std::invalid_argument);
}

}  // namespace
}  // namespace graspeval::pipeline
