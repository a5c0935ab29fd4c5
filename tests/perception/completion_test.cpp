// Shape completion on rendered single views of a cylinder, a box and a sphere
// resting on a table, with analytic answers: the fitted parameters, and every
// generated point checked against the true solid's surface.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "graspeval/perception/completion.hpp"
#include "graspeval/perception/normals.hpp"
#include "perception/render.hpp"

namespace graspeval::perception {
namespace {

using Vec3 = Eigen::Vector3d;

using test::Box;
using test::Cylinder;
using test::Hit;
using test::Render;
using test::Solid;
using test::Sphere;
using test::View;

// Normals as the pipeline would estimate them (kNN, towards the camera).
Eigen::Matrix3Xd EstimatedNormals(const View& v) {
  Cloud c;
  c.points = v.points;
  c.viewpoint = Vec3::Zero();
  NormalOptions o;
  o.method = NormalMethod::kKnn;
  o.orientation = NormalOrientation::kViewpoint;
  return EstimateNormals(c, o).normals;
}

// Checks every generated point against the true solid: on its surface within
// `max_dist_m`, normal outward (along the SDF gradient), not below the table,
// and hidden: facing away from the camera or away from every observed point.
void ExpectHiddenSurface(const CompletionResult& r, const View& v, const Solid& solid,
                         double max_dist_m,
                         double occlusion_gap_m = CompletionOptions{}.occlusion_gap_m) {
  ASSERT_GT(r.points.cols(), 0);
  ASSERT_EQ(r.normals.cols(), r.points.cols());
  int misaligned = 0;
  for (Eigen::Index i = 0; i < r.points.cols(); ++i) {
    const Vec3 p = v.ToWorld(r.points.col(i)), n = v.DirToWorld(r.normals.col(i));
    ASSERT_NEAR(n.norm(), 1.0, 1e-9) << i;
    ASSERT_LT(std::abs(solid.sdf(p)), max_dist_m) << "point " << i << " at " << p.transpose();
    ASSERT_GE(p.z(), -1e-9) << "below the table: " << i;
    ASSERT_GT(n.dot(p - solid.centre), 0.0) << "inward normal " << i;
    const double e = 1e-4;
    Vec3 grad;
    for (int k = 0; k < 3; ++k) {
      Vec3 dp = Vec3::Zero();
      dp[k] = e;
      grad[k] = (solid.sdf(p + dp) - solid.sdf(p - dp)) / (2 * e);
    }
    if (n.dot(grad.normalized()) < 0.95) ++misaligned;  // edges have no single normal
    const Vec3 p_B = r.points.col(i);
    if (r.normals.col(i).dot(-p_B) >= 0) {
      double nearest = 1e9;
      for (Eigen::Index j = 0; j < v.points.cols(); ++j)
        nearest = std::min(nearest, (v.points.col(j) - p_B).norm());
      ASSERT_GT(nearest, occlusion_gap_m - 1e-9)
          << "front-facing generated point next to observed ones: " << i;
    }
  }
  EXPECT_LT(misaligned, 0.03 * r.points.cols());
}

// A mirror completion of `solid`: at least 40% as many points as the view,
// 95% of them within `max_dist_m` of the true surface.
void ExpectCompletesTheSolid(const CompletionResult& r, const View& v, const Solid& solid, double max_dist_m) {
  int near = 0;
  for (Eigen::Index i = 0; i < r.points.cols(); ++i)
    near += std::abs(solid.sdf(v.ToWorld(r.points.col(i)))) < max_dist_m;
  EXPECT_GT(r.points.cols(), 0.4 * v.points.cols());
  EXPECT_GT(near, 0.95 * r.points.cols());
}

double AngleDeg(const Vec3& a, const Vec3& b) {
  return std::acos(std::clamp(std::abs(a.normalized().dot(b.normalized())), 0.0, 1.0)) * 180 / M_PI;
}

constexpr double kRadius = 0.036, kHeight = 0.10;

TEST(Completion, StandingCylinderCleanView) {
  const Solid solid = Cylinder(kRadius, kHeight);
  const View v = Render(solid, Vec3(0, 0, 0.05), 0.6, 35, 20);
  ASSERT_GT(v.points.cols(), 4000);
  const CompletionResult r = CompleteCluster(v.points, v.normals, Vec3::Zero(), v.support);
  ASSERT_EQ(r.shape, CompletionShape::kCylinder) << r.reason;
  EXPECT_NEAR(r.radius_m, kRadius, 0.0005);
  EXPECT_LT(AngleDeg(v.DirToWorld(r.axis), Vec3::UnitZ()), 0.5);
  EXPECT_GT(v.DirToWorld(r.axis).z(), 0);  // pointing up
  const Vec3 centre = v.ToWorld(r.center_m);
  EXPECT_LT(centre.head<2>().norm(), 0.001);
  EXPECT_NEAR(centre.z(), kHeight / 2, 0.002);
  EXPECT_NEAR(r.length_m, kHeight, 0.003);
  EXPECT_GT(r.inlier_fraction, 0.95);
  EXPECT_LT(r.rms_m, 0.0005);
  ExpectHiddenSurface(r, v, solid, 0.002);
  // The back of the side wall is covered: about half the side area at 3 mm spacing.
  int back = 0;
  const Vec3 toward_camera = Vec3(v.p_WB.x(), v.p_WB.y(), 0).normalized();
  for (Eigen::Index i = 0; i < r.points.cols(); ++i) {
    const Vec3 p = v.ToWorld(r.points.col(i));
    if (p.head<2>().dot(toward_camera.head<2>()) < -0.01 && std::abs(solid.sdf(p)) < 0.002 &&
        std::abs(p.head<2>().norm() - kRadius) < 0.002)
      ++back;
  }
  EXPECT_GT(back, 0.3 * (M_PI * kRadius * kHeight) / (0.003 * 0.003));
  // Nothing on the bottom (it rests on the table), nothing on the seen top.
  for (Eigen::Index i = 0; i < r.points.cols(); ++i) {
    const Vec3 n = v.DirToWorld(r.normals.col(i));
    EXPECT_GT(n.z(), -0.9) << i;
    EXPECT_LT(n.z(), 0.9) << i;
  }
}

TEST(Completion, StandingCylinderNoisyViewEstimatedNormals) {
  const Solid solid = Cylinder(kRadius, kHeight);
  const View v = Render(solid, Vec3(0, 0, 0.05), 0.6, 40, -30, 0.001);
  const CompletionResult r =
      CompleteCluster(v.points, EstimatedNormals(v), Vec3::Zero(), v.support);
  ASSERT_EQ(r.shape, CompletionShape::kCylinder) << r.reason;
  EXPECT_NEAR(r.radius_m, kRadius, 0.0003);
  EXPECT_LT(AngleDeg(v.DirToWorld(r.axis), Vec3::UnitZ()), 0.5);
  EXPECT_LT(v.ToWorld(r.center_m).head<2>().norm(), 0.0005);
  EXPECT_NEAR(r.length_m, kHeight, 0.004);
  ExpectHiddenSurface(r, v, solid, 0.002);
}

// A can whose front is 2 mm flatter than a circle (the cylinder cut by the
// plane x = r - flat; the camera looks along -x): a free circle through the
// visible half reads the flat front as a larger radius with its axis pushed
// back, while the silhouette, the width across the view, is still 2 r.
Solid FlatFrontCylinder(double r, double h, double flat) {
  const Solid round = Cylinder(r, h);
  const double cut = r - flat;
  Solid s = round;
  s.intersect = [round, cut](const Vec3& o, const Vec3& d) {
    // Entry into the intersection of two convex solids: the later entry,
    // where it lies inside the other one.
    Hit best;
    const Hit side = round.intersect(o, d);
    if (side.t > 0 && (o + side.t * d).x() <= cut) best = side;
    if (o.x() > cut && d.x() < 0) {
      const double t = (cut - o.x()) / d.x();
      if (round.sdf(o + t * d) <= 0 && (best.t < 0 || t > best.t || side.t < 0)) best = Hit{t, Vec3::UnitX()};
    }
    return best;
  };
  s.sdf = [round, cut](const Vec3& p) { return std::max(round.sdf(p), p.x() - cut); };
  return s;
}

TEST(Completion, StandingCylinderRadiusFromItsSilhouetteDespiteAFlatFront) {
  const Solid solid = FlatFrontCylinder(kRadius, kHeight, 0.002);
  const View v = Render(solid, Vec3(0, 0, 0.05), 0.6, 35, 0, 0.0005);
  const Eigen::Matrix3Xd normals = EstimatedNormals(v);
  const CompletionResult r = CompleteCluster(v.points, normals, Vec3::Zero(), v.support);
  ASSERT_EQ(r.shape, CompletionShape::kCylinder) << r.reason;
  EXPECT_NEAR(r.radius_m, kRadius, 0.0005);
  EXPECT_LT(v.ToWorld(r.center_m).head<2>().norm(), 0.0008);
  // The hidden back wall on the true one.
  for (Eigen::Index i = 0; i < r.points.cols(); ++i) {
    const Vec3 p = v.ToWorld(r.points.col(i));
    if (p.x() < -0.01) EXPECT_LT(std::abs(solid.sdf(p)), 0.0015) << i;
  }
  // The free fit, as before: more than a millimetre too large, the back wall further out.
  CompletionOptions free_fit;
  free_fit.cylinder_from_silhouette = false;
  const CompletionResult f = CompleteCluster(v.points, normals, Vec3::Zero(), v.support, free_fit);
  ASSERT_EQ(f.shape, CompletionShape::kCylinder) << f.reason;
  EXPECT_GT(f.radius_m - kRadius, 0.001);
}

// One silhouette edge hidden (the points beyond y = 0.5 r cut away, as a
// neighbour in front would): the outline no longer gives the width, and the
// free fit is kept.
TEST(Completion, StandingCylinderKeepsTheFreeFitWhenAnEdgeOfItsSilhouetteIsHidden) {
  const Solid solid = Cylinder(kRadius, kHeight);
  const View full = Render(solid, Vec3(0, 0, 0.05), 0.6, 35, 0);
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < full.points.cols(); ++i)
    if (full.ToWorld(full.points.col(i)).y() < 0.5 * kRadius) keep.push_back(i);
  Eigen::Matrix3Xd P(3, Eigen::Index(keep.size())), N(3, Eigen::Index(keep.size()));
  for (std::size_t k = 0; k < keep.size(); ++k) {
    P.col(Eigen::Index(k)) = full.points.col(keep[k]);
    N.col(Eigen::Index(k)) = full.normals.col(keep[k]);
  }
  const CompletionResult r = CompleteCluster(P, N, Vec3::Zero(), full.support);
  ASSERT_EQ(r.shape, CompletionShape::kCylinder) << r.reason;
  EXPECT_NEAR(r.radius_m, kRadius, 0.0005);
  EXPECT_LT(full.ToWorld(r.center_m).head<2>().norm(), 0.001);
  // Without the check the cut edge sets the width: a wrong cylinder, which
  // then explains too few of the points to be accepted.
  CompletionOptions no_check;
  no_check.max_silhouette_gap = 1.0;
  const CompletionResult u = CompleteCluster(P, N, Vec3::Zero(), full.support, no_check);
  EXPECT_TRUE(u.shape != CompletionShape::kCylinder || std::abs(u.radius_m - kRadius) > 0.003)
      << ToString(u.shape) << " radius " << u.radius_m;
}

TEST(Completion, LyingCylinderAxisInTheSupportPlane) {
  // Axis along world x, resting on the table: the same solid turned 90 degrees.
  const Solid upright = Cylinder(0.03, 0.12);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI / 2, Vec3::UnitY()).toRotationMatrix();
  const Vec3 offset(
      -0.06, 0, 0.03);  // the upright base centre goes here: centred on x = 0, side touching z = 0
  Solid lying;
  lying.centre = Vec3(0, 0, 0.03);
  lying.intersect = [=](const Vec3& o, const Vec3& d) {
    Hit h = upright.intersect(R.transpose() * (o - offset), R.transpose() * d);
    h.normal = R * h.normal;
    return h;
  };
  lying.sdf = [=](const Vec3& p) { return upright.sdf(R.transpose() * (p - offset)); };
  const View v = Render(lying, Vec3(0, 0, 0.03), 0.6, 40, 60);
  const CompletionResult r = CompleteCluster(v.points, v.normals, Vec3::Zero(), v.support);
  ASSERT_EQ(r.shape, CompletionShape::kCylinder) << r.reason;
  EXPECT_NEAR(r.radius_m, 0.03, 0.0005);
  EXPECT_LT(AngleDeg(v.DirToWorld(r.axis), Vec3::UnitX()), 0.5);
  EXPECT_NEAR(r.length_m, 0.12, 0.003);
  ExpectHiddenSurface(r, v, lying, 0.002);
}

TEST(Completion, BoxHiddenFacesAtTheirTruePositions) {
  const Vec3 size(0.06, 0.15, 0.10);
  const double yaw = 30 * M_PI / 180;
  const Solid solid = Box(size, yaw);
  const View v = Render(solid, Vec3(0, 0, 0.05), 0.6, 35, 10);
  const CompletionResult r = CompleteCluster(v.points, v.normals, Vec3::Zero(), v.support);
  ASSERT_EQ(r.shape, CompletionShape::kBox) << r.reason;
  EXPECT_GT(r.inlier_fraction, 0.95);
  const Vec3 centre = v.ToWorld(r.center_m);
  EXPECT_LT((centre - Vec3(0, 0, 0.05)).norm(), 0.002) << centre.transpose();
  // Each true axis matches one fitted axis, with its edge length.
  const Eigen::Matrix3d R_true = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
  for (int k = 0; k < 3; ++k) {
    int match = -1;
    for (int j = 0; j < 3; ++j)
      if (AngleDeg(v.DirToWorld(r.rotation.col(j)), R_true.col(k)) < 1.0) match = j;
    ASSERT_GE(match, 0) << "true axis " << k;
    EXPECT_NEAR(r.extent_m[match], size[k], 0.003) << "axis " << k;
  }
  EXPECT_NEAR(r.rotation.determinant(), 1.0, 1e-9);
  ExpectHiddenSurface(r, v, solid, 0.002);
  // The two back side faces are generated, the seen top and the bottom are not.
  int per_face[3][2] = {};
  for (Eigen::Index i = 0; i < r.points.cols(); ++i) {
    const Vec3 n = R_true.transpose() * v.DirToWorld(r.normals.col(i));
    for (int k = 0; k < 3; ++k)
      if (std::abs(n[k]) > 0.99) ++per_face[k][n[k] > 0];
  }
  const Vec3 cam_box = R_true.transpose() * (v.p_WB - Vec3(0, 0, 0.05));
  for (int k = 0; k < 2; ++k) {
    const int back = cam_box[k] > 0 ? 0 : 1;
    const double area =
        size[(k + 1) % 2] * size.z();  // side face k: the other side edge times the height
    EXPECT_GT(per_face[k][back], 0.8 * area / (0.003 * 0.003)) << "back face of axis " << k;
    EXPECT_EQ(per_face[k][1 - back], 0) << "seen face of axis " << k;
  }
  EXPECT_EQ(per_face[2][0] + per_face[2][1], 0);
}

TEST(Completion, SphereOnTheTable) {
  const Solid solid = Sphere(0.04, Vec3(0, 0, 0.04));
  const View v = Render(solid, Vec3(0, 0, 0.04), 0.6, 30, 0, 0.001);
  const CompletionResult r =
      CompleteCluster(v.points, EstimatedNormals(v), Vec3::Zero(), v.support);
  ASSERT_EQ(r.shape, CompletionShape::kSphere) << r.reason;
  EXPECT_NEAR(r.radius_m, 0.04, 0.001);
  EXPECT_LT((v.ToWorld(r.center_m) - Vec3(0, 0, 0.04)).norm(), 0.0015);
  ExpectHiddenSurface(r, v, solid, 0.002);
  // About half the sphere is hidden from one view (53 % from 0.6 m), less the
  // bit resting on the table: at least 45 % of its area is generated.
  EXPECT_GT(r.points.cols(), 0.45 * 4 * M_PI * 0.04 * 0.04 / (0.003 * 0.003));
}

TEST(Completion, SphereWithoutSupportPlane) {
  const Solid solid = Sphere(0.05, Vec3(0.1, 0, 0.2));
  const View v = Render(solid, Vec3(0.1, 0, 0.2), 0.7, 10, 45);
  const CompletionResult r = CompleteCluster(v.points, v.normals, Vec3::Zero(), std::nullopt);
  ASSERT_EQ(r.shape, CompletionShape::kSphere) << r.reason;
  EXPECT_NEAR(r.radius_m, 0.05, 0.0005);
  ExpectHiddenSurface(r, v, solid, 0.002);
}

// The visibility check on the cylinder view: the plane through the axis facing
// the camera is consistent; planes that would put mirrored points in front of
// the observed surface, or beside its silhouette, are rejected.
TEST(Completion, MirrorVisibilityAcceptsTrueRejectsFalse) {
  const Solid solid = Cylinder(kRadius, kHeight);
  const View v = Render(solid, Vec3(0, 0, 0.05), 0.6, 35, 0);
  const CompletionOptions o;
  const Vec3 m_W = Vec3(v.p_WB.x(), v.p_WB.y(), 0).normalized();  // horizontal, towards the camera
  const Vec3 m_B = v.R_WB.transpose() * m_W;
  // Plane m_W . x_W = s  ->  m_B . p_B + (m_W . p_WB - s) = 0.
  auto score = [&](double s) {
    return ScoreMirrorPlane(v.points, v.normals, Vec3::Zero(), m_B, m_W.dot(v.p_WB) - s, o);
  };
  const MirrorScore truth = score(0.0);
  EXPECT_TRUE(truth.accepted);
  EXPECT_LT(truth.violation_fraction, 0.02);
  EXPECT_GT(truth.behind_fraction, 0.5);
  const MirrorScore in_front = score(0.08);  // between the camera and the object
  EXPECT_FALSE(in_front.accepted);
  EXPECT_GT(in_front.violation_fraction, 0.5);
  const MirrorScore far_behind = score(-0.05);
  EXPECT_FALSE(far_behind.accepted);
  EXPECT_GT(far_behind.violation_fraction, 0.2);
}

TEST(Completion, SymmetryMirrorsTheCylinderAboutItsAxis) {
  const Solid solid = Cylinder(kRadius, kHeight);
  const View v = Render(solid, Vec3(0, 0, 0.05), 0.6, 35, 20);
  CompletionOptions o;
  o.method = CompletionMethod::kSymmetry;
  const CompletionResult r = CompleteCluster(v.points, v.normals, Vec3::Zero(), v.support, o);
  ASSERT_EQ(r.shape, CompletionShape::kMirror) << r.reason;
  const Vec3 m = v.DirToWorld(r.mirror_normal);
  EXPECT_LT(std::abs(m.z()), 1e-9);  // perpendicular to the table
  // Mirror plane near the axis: its distance from the axis (world origin).
  const double offset_W = r.mirror_offset_m - m.dot(v.p_WB);  // m . x_W + offset_W = 0
  EXPECT_LT(std::abs(offset_W), 0.004);
  EXPECT_LE(r.violation_fraction, o.max_violation_fraction);
  ExpectCompletesTheSolid(r, v, solid, 0.005);
}

TEST(Completion, AutoFallsBackToSymmetryWhenNoPrimitiveFits) {
  // A bottle: a body (radius 3.5 cm, 7 cm tall) under a neck (radius 1.5 cm,
  // 7 cm more). No single cylinder, box or sphere explains 80 % of it.
  const Solid body = Cylinder(0.035, 0.07), neck_at_origin = Cylinder(0.015, 0.07);
  const Vec3 lift(0, 0, 0.07);
  Solid bottle;
  bottle.centre = Vec3(0, 0, 0.05);
  bottle.intersect = [=](const Vec3& o, const Vec3& d) {
    const Hit a = body.intersect(o, d), b = neck_at_origin.intersect(o - lift, d);
    if (a.t < 0) return b;
    if (b.t < 0) return a;
    return a.t < b.t ? a : b;
  };
  bottle.sdf = [=](const Vec3& p) { return std::min(body.sdf(p), neck_at_origin.sdf(p - lift)); };
  const View v = Render(bottle, Vec3(0, 0, 0.07), 0.6, 35, 0);
  const CompletionResult r = CompleteCluster(v.points, v.normals, Vec3::Zero(), v.support);
  ASSERT_EQ(r.shape, CompletionShape::kMirror) << r.reason;
  EXPECT_NE(r.reason.find("no primitive accepted"), std::string::npos) << r.reason;
  ExpectCompletesTheSolid(r, v, bottle, 0.003);
}

// An ellipsoid (no cylinder, box or sphere explains it) seen from one side
// with no support plane: auto closes the convex hull of the view. The true
// solid contains that hull, so every generated point lies inside it or on it;
// each lies behind the observed surface, faces away from the sensor or has
// no observed point near it, and the cap covers the silhouette.
TEST(Completion, HullClosesAConvexObjectWithoutASupport) {
  const Vec3 a(0.05, 0.03, 0.02), c(0.0, 0.0, 0.2);
  const Solid solid = test::Ellipsoid(a, c);
  const View v = Render(solid, c, 0.6, 10, 0);
  ASSERT_GT(v.points.cols(), 1000);
  const CompletionResult r = CompleteCluster(v.points, v.normals, Vec3::Zero(), std::nullopt);
  ASSERT_EQ(r.shape, CompletionShape::kHull) << r.reason;
  EXPECT_NE(r.reason.find("no primitive accepted"), std::string::npos) << r.reason;
  EXPECT_GT(r.inlier_fraction, 0.95);
  ASSERT_GT(r.points.cols(), 0);
  const CompletionOptions o;
  for (Eigen::Index i = 0; i < r.points.cols(); ++i) {
    const Vec3 p_B = r.points.col(i), n_B = r.normals.col(i);
    ASSERT_LT(solid.sdf(v.ToWorld(p_B)), 1e-4) << "outside the true solid: " << i;
    ASSERT_NEAR(n_B.norm(), 1.0, 1e-9);
    // On a ray that meets the solid, and not before it does (not in seen free space).
    const Hit first = solid.intersect(v.p_WB, v.R_WB * p_B.normalized());
    ASSERT_GE(first.t, 0) << i;
    EXPECT_GE(p_B.norm(), first.t - 1e-6) << i;
    if (n_B.dot(-p_B) >= 0) {
      double nearest = 1e9;
      for (Eigen::Index j = 0; j < v.points.cols(); ++j) nearest = std::min(nearest, (v.points.col(j) - p_B).norm());
      ASSERT_GT(nearest, o.occlusion_gap_m - 1e-9) << "front-facing generated point next to observed ones: " << i;
    }
  }
  // Seen from +x (10 degrees up), the silhouette is about pi * 0.03 * 0.02;
  // the hidden cap spans at least that area at one point per 3 mm square.
  EXPECT_GT(r.points.cols(), 0.7 * M_PI * a.y() * a.z() / (o.point_spacing_m * o.point_spacing_m));
  // The same with the hull asked for, and with a support plane only when asked.
  CompletionOptions hull;
  hull.method = CompletionMethod::kHull;
  EXPECT_EQ(CompleteCluster(v.points, v.normals, Vec3::Zero(), std::nullopt, hull).points, r.points);
  const CompletionResult on_table = CompleteCluster(v.points, v.normals, Vec3::Zero(), v.support);
  EXPECT_NE(on_table.shape, CompletionShape::kHull);
}

// Points scattered through a volume (foliage, a cloud of sensor noise) are no
// surface: most of them lie deep inside their hull, so the hull is refused,
// naming the threshold.
TEST(Completion, HullRefusesPointsFarFromItsSurface) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Matrix3Xd p(3, 3000), n(3, 3000);
  for (int i = 0; i < 3000;) {
    const Vec3 x(u(rng), u(rng), u(rng)), d(u(rng), u(rng), u(rng));
    if (x.norm() > 1.0 || d.norm() < 0.1) continue;
    p.col(i) = Vec3(0, 0, 0.6) + 0.05 * x;
    n.col(i++) = d.normalized();
  }
  CompletionOptions o;
  o.method = CompletionMethod::kHull;
  const CompletionResult r = CompleteCluster(p, n, Vec3::Zero(), std::nullopt, o);
  EXPECT_EQ(r.shape, CompletionShape::kNone);
  EXPECT_NE(r.reason.find("min_hull_inlier_fraction"), std::string::npos) << r.reason;
  EXPECT_EQ(r.points.cols(), 0);
  o.min_hull_inlier_fraction = 0.1;  // taken at a lower bar (a 3 mm shell of a 5 cm ball: 17% of its volume)
  EXPECT_EQ(CompleteCluster(p, n, Vec3::Zero(), std::nullopt, o).shape, CompletionShape::kHull);
}

TEST(Completion, RefusesThinSheet) {
  // A flat 10 x 10 cm card facing the camera, 1 mm noise.
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.0005);
  Eigen::Matrix3Xd p(3, 2500), n(3, 2500);
  for (int i = 0; i < 50; ++i)
    for (int j = 0; j < 50; ++j) {
      p.col(i * 50 + j) = Vec3(-0.05 + 0.002 * i, -0.05 + 0.002 * j, 0.6 + noise(rng));
      n.col(i * 50 + j) = Vec3(0, 0, -1);
    }
  const CompletionResult r = CompleteCluster(p, n, Vec3::Zero(), std::nullopt);
  EXPECT_EQ(r.shape, CompletionShape::kNone);
  EXPECT_NE(r.reason.find("thin sheet"), std::string::npos) << r.reason;
  EXPECT_EQ(r.points.cols(), 0);
}

TEST(Completion, RefusesTooFewOrNonFinitePoints) {
  const Solid solid = Sphere(0.04, Vec3(0, 0, 0.04));
  const View v = Render(solid, Vec3(0, 0, 0.04), 0.6, 30, 0);
  const CompletionResult small =
      CompleteCluster(v.points.leftCols(60), v.normals.leftCols(60), Vec3::Zero(), v.support);
  EXPECT_EQ(small.shape, CompletionShape::kNone);
  EXPECT_NE(small.reason.find("too few usable points: 60"), std::string::npos) << small.reason;
  // All but 80 points corrupt (NaN, infinite or absurd coordinates, NaN normals).
  Eigen::Matrix3Xd p = v.points, n = v.normals;
  for (Eigen::Index i = 80; i < p.cols(); ++i) {
    if (i % 3 == 0)
      p(0, i) = std::nan("");
    else if (i % 3 == 1)
      p(1, i) = 1e30;
    else
      n(2, i) = std::numeric_limits<double>::infinity();
  }
  const CompletionResult bad = CompleteCluster(p, n, Vec3::Zero(), v.support);
  EXPECT_EQ(bad.shape, CompletionShape::kNone);
  EXPECT_EQ(bad.num_used, 80);
  EXPECT_NE(bad.reason.find("too few usable points: 80"), std::string::npos) << bad.reason;
  // The same corrupt columns among enough good ones are skipped, not fatal.
  Eigen::Matrix3Xd p2 = v.points, n2 = v.normals;
  for (Eigen::Index i = 0; i < p2.cols(); i += 50) p2(2, i) = std::nan("");
  const CompletionResult ok = CompleteCluster(p2, n2, Vec3::Zero(), v.support);
  EXPECT_EQ(ok.shape, CompletionShape::kSphere) << ok.reason;
  CompletionOptions none;
  none.method = CompletionMethod::kNone;
  EXPECT_EQ(CompleteCluster(v.points, v.normals, Vec3::Zero(), v.support, none).shape,
            CompletionShape::kNone);
}

TEST(Completion, BadArgumentsThrowNamingTheField) {
  const Eigen::Matrix3Xd p = Eigen::Matrix3Xd::Random(3, 200), n = Eigen::Matrix3Xd::Random(3, 200);
  auto throws_with = [&](const CompletionOptions& o, const std::string& field) {
    try {
      CompleteCluster(p, n, Vec3::Zero(), std::nullopt, o);
      ADD_FAILURE() << field << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("'" + field + "'"), std::string::npos) << e.what();
    }
  };
  CompletionOptions o;
  o.inlier_distance_m = 0;
  throws_with(o, "inlier_distance_m");
  o = {};
  o.min_inlier_fraction = 1.5;
  throws_with(o, "min_inlier_fraction");
  o = {};
  o.min_box_inlier_fraction_no_support = 0.0;
  throws_with(o, "min_box_inlier_fraction_no_support");
  o = {};
  o.min_hull_inlier_fraction = 1.5;
  throws_with(o, "min_hull_inlier_fraction");
  o = {};
  o.max_radius_m = o.min_radius_m;
  throws_with(o, "max_radius_m");
  o = {};
  o.point_spacing_m = std::nan("");
  throws_with(o, "point_spacing_m");
  o = {};
  o.max_violation_fraction = 1.0;
  throws_with(o, "max_violation_fraction");
  EXPECT_THROW(CompleteCluster(p, n.leftCols(199), Vec3::Zero(), std::nullopt),
               std::invalid_argument);
  EXPECT_THROW(CompleteCluster(p, n, Vec3(std::nan(""), 0, 0), std::nullopt),
               std::invalid_argument);
  EXPECT_THROW(CompleteCluster(p, n, Vec3::Zero(), SupportPlane{Vec3::Zero(), 0.0}),
               std::invalid_argument);
  EXPECT_THROW(SupportFromPlaneResult(PlaneResult{}), std::invalid_argument);
}

TEST(Completion, SameInputSameOutput) {
  const Solid solid = Box(Vec3(0.06, 0.15, 0.10), 0.4);
  const View v = Render(solid, Vec3(0, 0, 0.05), 0.6, 40, 0, 0.001, 3);
  const Eigen::Matrix3Xd normals = EstimatedNormals(v);
  for (CompletionMethod method : {CompletionMethod::kAuto, CompletionMethod::kSymmetry}) {
    CompletionOptions o;
    o.method = method;
    const CompletionResult a = CompleteCluster(v.points, normals, Vec3::Zero(), v.support, o);
    const CompletionResult b = CompleteCluster(v.points, normals, Vec3::Zero(), v.support, o);
    ASSERT_NE(a.shape, CompletionShape::kNone) << ToString(method) << ": " << a.reason;
    EXPECT_EQ(a.shape, b.shape);
    ASSERT_EQ(a.points.cols(), b.points.cols());
    EXPECT_TRUE(a.points == b.points) << ToString(method);
    EXPECT_TRUE(a.normals == b.normals) << ToString(method);
    EXPECT_EQ(a.inlier_fraction, b.inlier_fraction);
  }
  // Another seed draws other RANSAC samples but finds the same box.
  CompletionOptions o2;
  o2.seed = 77;
  const CompletionResult a = CompleteCluster(v.points, normals, Vec3::Zero(), v.support);
  const CompletionResult c = CompleteCluster(v.points, normals, Vec3::Zero(), v.support, o2);
  ASSERT_EQ(a.shape, CompletionShape::kBox) << a.reason;
  ASSERT_EQ(c.shape, CompletionShape::kBox) << c.reason;
  EXPECT_LT((a.center_m - c.center_m).norm(), 0.002);
}

// A carton-like prism whose side faces meet at `angle_deg` (a real box is a
// degree or two off square), a x b across, h tall, standing on the table; with
// `gable`, a 45-degree roof over the a side rises a / 2 above h.
Solid Carton(double a, double b, double h, double angle_deg, bool gable) {
  const double d = (90.0 - angle_deg) * M_PI / 180;
  const Vec3 n0(1, 0, 0), n1(std::sin(d), std::cos(d), 0);
  std::vector<std::pair<Vec3, double>> planes = {
      {n0, a / 2}, {-n0, a / 2}, {n1, b / 2}, {-n1, b / 2}, {Vec3(0, 0, -1), 0.0}};
  if (gable) {
    const double r = a / 2, s = std::sqrt(0.5);
    planes.push_back({Vec3(s, 0, s), s * (h + r)});
    planes.push_back({Vec3(-s, 0, s), s * (h + r)});
    planes.push_back({Vec3(0, 0, 1), h + r});
  } else {
    planes.push_back({Vec3(0, 0, 1), h});
  }
  return test::Polyhedron(planes, Vec3(0, 0, h / 2));
}

// Side faces 87 degrees apart: snapping one of them square to the other tilted
// it 3 degrees out of its own points (4 mm over its width), and the box fit
// found fewer than two faces. Without a support plane the error is shared by
// both faces; with one, the first side face sets the yaw (each face is now
// refitted to its own points first), and the other face's hidden twin leans
// by the full 3 degrees.
TEST(Completion, BoxFaces87DegreesApartAreABox) {
  const Solid solid = Carton(0.09, 0.09, 0.16, 87.0, false);
  const View v = Render(solid, Vec3(0, 0, 0.08), 0.7, 30, 40, 0.001);
  const Eigen::Matrix3Xd normals = EstimatedNormals(v);
  for (const bool support : {true, false}) {
    const CompletionResult r =
        CompleteCluster(v.points, normals, Vec3::Zero(),
                        support ? std::optional<SupportPlane>(v.support) : std::nullopt);
    ASSERT_EQ(r.shape, CompletionShape::kBox) << "support " << support << ": " << r.reason;
    int near = 0;
    for (Eigen::Index i = 0; i < r.points.cols(); ++i)
      near += std::abs(solid.sdf(v.ToWorld(r.points.col(i)))) < 0.005;
    EXPECT_GT(near, (support ? 0.9 : 0.95) * r.points.cols()) << "support " << support;
    // Both hidden side faces, 9 x 16 cm each at 3 mm spacing.
    EXPECT_GT(r.points.cols(), 0.8 * 2 * 0.09 * 0.16 / (0.003 * 0.003)) << "support " << support;
  }
}

// A segmented gable-topped carton (no support plane): the roof, which no box
// face explains, holds about a fifth of the view. The box is accepted at
// min_box_inlier_fraction_no_support (0.65), and refused at the 0.8 the other
// primitives need, and with a support plane (where a mirror is the fallback).
TEST(Completion, GableTopCartonIsABoxAtTheBoxShare) {
  const Solid solid = Carton(0.09, 0.09, 0.16, 90.0, true);
  const View v = Render(solid, Vec3(0, 0, 0.08), 0.7, 35, 40, 0.001);
  const Eigen::Matrix3Xd normals = EstimatedNormals(v);
  const CompletionResult r = CompleteCluster(v.points, normals, Vec3::Zero(), std::nullopt);
  ASSERT_EQ(r.shape, CompletionShape::kBox) << r.reason;
  EXPECT_GT(r.inlier_fraction, 0.65);
  EXPECT_LT(r.inlier_fraction, 0.8);
  // The hidden side faces lie on the carton's walls up to the eaves. (A box
  // does not model the roof: it encloses it, its top at the ridge, so above
  // the eaves its hidden walls stand outside the roof.)
  int sides = 0, near = 0;
  for (Eigen::Index i = 0; i < r.points.cols(); ++i) {
    const Vec3 p = v.ToWorld(r.points.col(i));
    if (std::abs(v.DirToWorld(r.normals.col(i)).z()) > 0.5 || p.z() > 0.16) continue;
    ++sides;
    near += std::abs(solid.sdf(p)) < 0.004;
  }
  EXPECT_GT(sides, 0.8 * 2 * 0.09 * 0.16 / (0.003 * 0.003));
  EXPECT_GT(near, 0.95 * sides);
  CompletionOptions strict;
  strict.method = CompletionMethod::kPrimitive;
  strict.min_box_inlier_fraction_no_support = 0.8;
  const CompletionResult refused = CompleteCluster(v.points, normals, Vec3::Zero(), std::nullopt, strict);
  EXPECT_NE(refused.shape, CompletionShape::kBox);
  EXPECT_NE(refused.reason.find("box: explains"), std::string::npos) << refused.reason;
  EXPECT_NE(refused.reason.find("min_box_inlier_fraction_no_support 0.8"), std::string::npos)
      << refused.reason;
  CompletionOptions primitive;
  primitive.method = CompletionMethod::kPrimitive;
  const CompletionResult supported = CompleteCluster(v.points, normals, Vec3::Zero(), v.support, primitive);
  EXPECT_NE(supported.shape, CompletionShape::kBox);
  EXPECT_NE(supported.reason.find("min_inlier_fraction 0.8"), std::string::npos) << supported.reason;
}

}  // namespace
}  // namespace graspeval::perception

namespace graspeval::test {
namespace {

// A gently curved patch (50 degrees of a 10 cm radius) says little about the
// cylinder it may belong to: the cylinder fit refuses it by its arc.
TEST(Completion, CylinderPatchCoveringASmallArcIsRefused) {
  const int rows = 40, cols = 40;
  Eigen::Matrix3Xd p(3, rows * cols), n(3, rows * cols);
  const double r = 0.1;
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) {
      const double phi = (-25.0 + 50.0 * j / (cols - 1)) * M_PI / 180, z = 0.1 * i / (rows - 1);
      const Eigen::Vector3d radial(std::sin(phi), 0.0,
                                   -std::cos(phi));  // facing the sensor at the origin
      p.col(i * cols + j) = Eigen::Vector3d(0.0, z - 0.05, 0.8) + r * radial;
      n.col(i * cols + j) = radial;
    }
  perception::CompletionOptions o;
  o.method = perception::CompletionMethod::kPrimitive;
  const perception::CompletionResult res =
      perception::CompleteCluster(p, n, Eigen::Vector3d::Zero(), std::nullopt, o);
  EXPECT_NE(res.shape, perception::CompletionShape::kCylinder) << res.radius_m;
  EXPECT_NE(res.reason.find("min_cylinder_arc_rad"), std::string::npos) << res.reason;
  o.min_cylinder_arc_rad = 0.0;
  const perception::CompletionResult loose =
      perception::CompleteCluster(p, n, Eigen::Vector3d::Zero(), std::nullopt, o);
  EXPECT_EQ(loose.shape, perception::CompletionShape::kCylinder) << loose.reason;
}

}  // namespace
}  // namespace graspeval::test
