// Single views: silhouette normals on organized and unorganized clouds, the
// scene preparation stage, and grasps across a segmented can's silhouettes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "graspeval/collision/gripper.hpp"
#include "graspeval/perception/normals.hpp"
#include "graspeval/perception/preprocess.hpp"
#include "graspeval/perception/silhouette.hpp"
#include "graspeval/pipeline/evaluator.hpp"
#include "graspeval/pipeline/prepare.hpp"
#include "graspeval/pipeline/scenes.hpp"
#include "pipeline_test_util.hpp"

namespace graspeval::test {
namespace {

constexpr double kDeg = M_PI / 180.0;

// A Kinect-like camera 0.6 m from a can, 30 degrees above the table.
pipeline::SceneCamera CanCamera() { return KinectCamera({0.0, -0.52, 0.36}, {0.0, 0.0, 0.06}); }

pipeline::GeneratedScene Can(bool organized, double noise_m = 0.0) {
  pipeline::CylinderOnTableOptions o;
  o.radius_m = 0.0365;  // 7.3 cm across: fits the Franka hand's 8 cm stroke
  o.height_m = 0.12;
  o.scene.views = {CanCamera()};
  o.scene.organized = organized;
  o.scene.depth_noise_m = noise_m;
  return pipeline::MakeCylinderOnTable(o);
}

// The object's points only, in a shuffled order, without normals: a segmented
// object as a perception stack hands it over. `truth` receives the analytic
// normals in the same order.
Cloud Segmented(const pipeline::GeneratedScene& g, Eigen::Matrix3Xd* truth) {
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < g.cloud.size(); ++i)
    if (g.on_object[static_cast<size_t>(i)] && g.cloud.points.col(i).allFinite()) keep.push_back(i);
  std::mt19937 rng(7);
  std::shuffle(keep.begin(), keep.end(), rng);
  Cloud c;
  c.points.resize(3, static_cast<Eigen::Index>(keep.size()));
  truth->resize(3, static_cast<Eigen::Index>(keep.size()));
  for (size_t j = 0; j < keep.size(); ++j) {
    c.points.col(static_cast<Eigen::Index>(j)) = g.cloud.points.col(keep[j]);
    truth->col(static_cast<Eigen::Index>(j)) = g.cloud.normals.col(keep[j]);
  }
  c.viewpoint = Eigen::Vector3d::Zero();
  return c;
}

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) / kDeg;
}

double Median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Points on the can's wall whose true normal is within `band_deg` of
// perpendicular to the viewing ray: the silhouettes.
std::vector<Eigen::Index> SilhouettePoints(const Cloud& c, const Eigen::Matrix3Xd& truth,
                                           const Eigen::Vector3d& up_B, double band_deg) {
  std::vector<Eigen::Index> out;
  for (Eigen::Index i = 0; i < c.size(); ++i) {
    if (!c.points.col(i).allFinite() || !truth.col(i).allFinite()) continue;
    if (std::abs(truth.col(i).dot(up_B)) > 0.5) continue;  // the lid
    const Eigen::Vector3d ray = c.points.col(i).normalized();
    if (std::abs(truth.col(i).dot(ray)) < std::sin(band_deg * kDeg)) out.push_back(i);
  }
  return out;
}

// Normals that lean towards the sensor by at least `lean_deg` (as one-sided
// neighbourhoods give them at silhouettes): each truth normal turned towards
// the viewpoint in the plane of it and its ray.
Eigen::Matrix3Xd Leaning(const Cloud& c, const Eigen::Matrix3Xd& truth, double lean_deg) {
  Eigen::Matrix3Xd out = truth;
  for (Eigen::Index i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d ray = c.points.col(i).normalized(), n = truth.col(i);
    const Eigen::Vector3d across = (n - n.dot(ray) * ray).normalized();
    const double lean = std::asin(std::clamp(-n.dot(ray), -1.0, 1.0));
    if (lean >= lean_deg * kDeg || !across.allFinite()) continue;
    out.col(i) = std::cos(lean_deg * kDeg) * across - std::sin(lean_deg * kDeg) * ray;
  }
  return out;
}

TEST(SilhouetteNormals, UnorganizedCanSilhouettesTurnAcrossTheRay) {
  const pipeline::GeneratedScene g = Can(false);
  Eigen::Matrix3Xd truth;
  Cloud can = Segmented(g, &truth);
  can.normals = Leaning(can, truth, 45.0);
  const Eigen::Matrix3Xd estimated = can.normals;
  perception::SilhouetteOptions o;
  o.max_lean_rad = 20 * kDeg;  // below every simulated lean, above the true ones at the silhouette
  const perception::SilhouetteResult r =
      perception::CorrectSilhouetteNormals(&can, Eigen::Vector3d::Zero(), o);
  EXPECT_GT(r.corrected, 40);
  // Every corrected normal is at an occluding contour (the wall's sides, or
  // the lid's far rim, where the hidden back begins), leans exactly
  // max_lean_rad and is closer to the truth.
  const Eigen::Vector3d axis = g.object_axes_B.col(2);
  long left = 0, right = 0;
  for (Eigen::Index i = 0; i < can.size(); ++i) {
    if (can.normals.col(i) == estimated.col(i)) continue;
    const Eigen::Vector3d ray = can.points.col(i).normalized();
    const Eigen::Vector3d local = can.points.col(i) - g.object_center_B;
    const double radial = (local - local.dot(axis) * axis).norm();
    if (std::abs(truth.col(i).dot(axis)) > 0.5) {
      EXPECT_GT(radial, g.object_half_extents_m.x() - 0.006)
          << "lid point " << i << " is not on the rim";
      EXPECT_GT(local.dot(g.object_axes_B.col(1)), 0.0)
          << "lid point " << i << " is not on the far rim";
      continue;
    }
    EXPECT_LT(std::asin(-truth.col(i).dot(ray)), 30 * kDeg) << "point " << i << " is no silhouette";
    EXPECT_NEAR(std::asin(-can.normals.col(i).dot(ray)), o.max_lean_rad, 1e-9);
    EXPECT_LT(AngleDeg(can.normals.col(i), truth.col(i)), AngleDeg(estimated.col(i), truth.col(i)));
    const double side = (can.points.col(i) - g.object_center_B).dot(g.object_axes_B.col(0));
    left += side < 0;
    right += side > 0;
  }
  EXPECT_GT(left, 15);
  EXPECT_GT(right, 15);
  // The foot (cut from the table) and the front keep their normals: their
  // surface does not turn away from the sensor.
  long kept = 0;
  for (Eigen::Index i = 0; i < can.size(); ++i) {
    const Eigen::Vector3d ray = can.points.col(i).normalized();
    if (std::abs(truth.col(i).dot(axis)) > 0.5 || std::asin(-truth.col(i).dot(ray)) < 45 * kDeg)
      continue;
    ++kept;
    EXPECT_EQ(can.normals.col(i), estimated.col(i)) << "point " << i;
  }
  EXPECT_GT(kept, 500);
}

TEST(SilhouetteNormals, UnorganizedBoxKeepsItsFaceNormals) {
  pipeline::BoxOnTableOptions o;
  o.half_extents_m = Eigen::Vector3d(0.03, 0.075, 0.05);
  o.yaw_rad = 0.5;
  o.scene.views = {CanCamera()};
  const pipeline::GeneratedScene g = pipeline::MakeBoxOnTable(o);
  Eigen::Matrix3Xd truth;
  Cloud box = perception::WithNormals(Segmented(g, &truth));
  const Eigen::Matrix3Xd estimated = box.normals;
  const perception::SilhouetteResult r =
      perception::CorrectSilhouetteNormals(&box, Eigen::Vector3d::Zero());
  EXPECT_GT(r.rim_points, 0);
  // A face's interior (more than 1 cm from every edge) is left as estimated,
  // and every corrected normal is perpendicular to its ray and still outward.
  const Eigen::Matrix3d R = g.object_axes_B;
  long interior = 0;
  for (Eigen::Index i = 0; i < box.size(); ++i) {
    const Eigen::Vector3d local = R.transpose() * (box.points.col(i) - g.object_center_B);
    int near_edges = 0;
    for (int a = 0; a < 3; ++a)
      near_edges += std::abs(std::abs(local[a]) - o.half_extents_m[a]) < 0.01;
    if (near_edges <= 1) {  // on a face, away from its edges
      ++interior;
      EXPECT_EQ(box.normals.col(i), estimated.col(i)) << "point " << i;
    }
    if (box.normals.col(i) != estimated.col(i)) {
      EXPECT_NEAR(std::asin(-box.normals.col(i).dot(box.points.col(i).normalized())),
                  perception::SilhouetteOptions().max_lean_rad, 1e-9);
      EXPECT_GT(box.normals.col(i).dot(truth.col(i)), 0.0) << "point " << i;
    }
  }
  EXPECT_GT(interior, 1000);
}

TEST(SilhouetteNormals, OrganizedFramesKeepDepthEdgePixels) {
  const pipeline::GeneratedScene g = Can(true);
  Cloud frame = g.cloud;
  const Eigen::Matrix3Xd truth = frame.normals;
  frame.normals.resize(3, 0);
  perception::NormalOptions no;
  no.method = perception::NormalMethod::kOrganized;
  no.organized_edge_normals = false;
  const perception::NormalResult without = perception::EstimateNormals(frame, no);
  no.organized_edge_normals = true;
  const perception::NormalResult with = perception::EstimateNormals(frame, no);
  frame.normals = with.normals;
  const std::vector<Eigen::Index> rim = SilhouettePoints(frame, truth, g.table_normal_B, 10.0);
  ASSERT_GT(rim.size(), 20u);
  long lost_without = 0, lost_with = 0;
  for (Eigen::Index i : rim) {
    lost_without += !without.normals.col(i).allFinite();
    lost_with += !with.normals.col(i).allFinite();
  }
  EXPECT_GT(lost_without, static_cast<long>(rim.size() / 2))
      << "the window sums leave silhouettes without normals";
  EXPECT_LE(lost_with, static_cast<long>(rim.size() / 20));
  perception::CorrectSilhouetteNormals(&frame, Eigen::Vector3d::Zero());
  // Silhouette pixels end up within a few degrees of the truth, the rest too.
  std::vector<double> err, err_all;
  for (Eigen::Index i : rim)
    if (frame.normals.col(i).allFinite())
      err.push_back(AngleDeg(frame.normals.col(i), truth.col(i)));
  for (Eigen::Index i = 0; i < frame.size(); ++i)
    if (g.on_object[static_cast<size_t>(i)] && frame.normals.col(i).allFinite())
      err_all.push_back(AngleDeg(frame.normals.col(i), truth.col(i)));
  EXPECT_LT(Median(err), 10.0);
  EXPECT_LT(Median(err_all), 1.0);
}

TEST(PrepareScene, FindsTheTableAndRefusesASegmentedObjectsFace) {
  const pipeline::GeneratedScene g = Can(true);
  Cloud frame = g.cloud;
  frame.normals.resize(3, 0);
  const pipeline::PreparedScene table = pipeline::PrepareScene(frame);
  ASSERT_TRUE(table.support_plane.has_value());
  EXPECT_GT(table.support_plane->normal.dot(g.table_normal_B), 0.999);
  EXPECT_NEAR(table.support_plane->offset_m, g.table_offset_m, 0.003);
  EXPECT_TRUE(table.single_view);
  EXPECT_TRUE(table.normals_estimated);
  EXPECT_GT(table.silhouette_corrected, 0);
  ASSERT_TRUE(table.scene.has_value());
  EXPECT_TRUE(table.scene->support_plane().has_value());

  Eigen::Matrix3Xd truth;
  const pipeline::PreparedScene can = pipeline::PrepareScene(Segmented(g, &truth));
  EXPECT_FALSE(can.support_plane.has_value()) << "the can's lid is no table";
  EXPECT_GT(can.silhouette_corrected, 0);
}

// A table seen from above with the room past its far edge: the room's floor
// lies below the table plane's extension but outside its footprint, so the
// table is still the support; the same points under the table (a segmented
// object's face has the object behind it) turn the plane down.
TEST(PrepareScene, PointsBelowThePlaneCountOnlyUnderItsFootprint) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i <= 80; ++i)  // the table, y = 0.3 (camera y is down)
    for (int k = 0; k <= 80; ++k) pts.emplace_back(-0.2 + 0.005 * i, 0.3, 0.6 + 0.005 * k);
  for (int a = 0; a < 36; ++a)  // a can on it, 3 cm radius, 10 cm tall
    for (int h = 1; h <= 20; ++h) {
      const double t = a * M_PI / 18.0;
      pts.emplace_back(0.03 * std::cos(t), 0.3 - 0.005 * h, 0.8 + 0.03 * std::sin(t));
    }
  const size_t table_and_can = pts.size();
  Cloud room = [&] {
    std::vector<Eigen::Vector3d> p = pts;
    for (int i = 0; i < 40; ++i)  // the floor past the table's far edge, 45 cm lower
      for (int k = 0; k < 45; ++k) p.emplace_back(-0.4 + 0.02 * i, 0.75, 1.1 + 0.02 * k);
    Cloud c;
    c.points.resize(3, Eigen::Index(p.size()));
    for (size_t j = 0; j < p.size(); ++j) c.points.col(Eigen::Index(j)) = p[j];
    return c;
  }();
  ASSERT_GT(room.size() - Eigen::Index(table_and_can), 720);  // more below than the can has above
  pipeline::PrepareOptions po;
  po.completion.method = perception::CompletionMethod::kNone;
  const pipeline::PreparedScene with_room = pipeline::PrepareScene(room, po);
  ASSERT_TRUE(with_room.support_plane.has_value());
  EXPECT_GT(with_room.support_plane->normal.dot(-Eigen::Vector3d::UnitY()), 0.999);
  EXPECT_NEAR(with_room.support_plane->offset_m, -0.3, 0.003);

  Cloud under = room;
  under.points.conservativeResize(3, Eigen::Index(table_and_can) + 400);
  for (int i = 0; i < 20; ++i)  // now under the table instead: 5 cm below it
    for (int k = 0; k < 20; ++k)
      under.points.col(Eigen::Index(table_and_can) + 20 * i + k) =
          Eigen::Vector3d(-0.15 + 0.015 * i, 0.35, 0.65 + 0.015 * k);
  const pipeline::PreparedScene with_under = pipeline::PrepareScene(under, po);
  EXPECT_FALSE(with_under.support_plane.has_value())
      << "400 points under the plane, 720 above: not a support";
}

TEST(PrepareScene, RejectsAViewpointInsideTheSceneAndTooFewPoints) {
  Eigen::Matrix3Xd truth;
  const Cloud can = Segmented(Can(false), &truth);
  pipeline::PrepareOptions o;
  o.viewpoint_B = can.points.rowwise().mean();
  try {
    pipeline::PrepareScene(can, o);
    FAIL() << "a viewpoint inside the can was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("viewpoint_B"), std::string::npos) << e.what();
  }
  Cloud few;
  few.points = can.points.leftCols(9);
  EXPECT_THROW(pipeline::PrepareScene(few), std::invalid_argument);
  o.viewpoint_B = Eigen::Vector3d(0.0, 0.0, std::nan(""));
  EXPECT_THROW(pipeline::PrepareScene(can, o), std::invalid_argument);
}

// A whole sphere of radius r about c, seen from the origin: n points on a
// Fibonacci lattice with their outward normals, or, with towards_viewpoint,
// every normal flipped to face the origin (as PCL orients the normals of any
// cloud towards its VIEWPOINT, whole objects included).
Cloud WholeSphere(const Eigen::Vector3d& c, double r, int n, bool towards_viewpoint) {
  Cloud s;
  s.points.resize(3, n);
  s.normals.resize(3, n);
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n, rho = std::sqrt(1.0 - z * z), a = golden * i;
    const Eigen::Vector3d u(rho * std::cos(a), rho * std::sin(a), z);
    s.points.col(i) = c + r * u;
    s.normals.col(i) = towards_viewpoint && u.dot(-s.points.col(i)) < 0.0 ? Eigen::Vector3d(-u) : u;
  }
  s.viewpoint = Eigen::Vector3d::Zero();
  return s;
}

double OutwardShare(const Cloud& cloud, const Eigen::Vector3d& c, long count) {
  long out = 0;
  for (long i = 0; i < count; ++i) out += cloud.normals.col(i).dot(cloud.points.col(i) - c) > 0.0;
  return double(out) / double(count);
}

TEST(OccludedFraction, SingleViewsHideNothingAndWholeObjectsHalf) {
  Eigen::Matrix3Xd truth;
  const Cloud can = Segmented(Can(false), &truth);
  EXPECT_LT(perception::OccludedFraction(can.points, Eigen::Vector3d::Zero()), 0.01);
  const Cloud sphere = WholeSphere({0.05, -0.02, 0.6}, 0.05, 4000, false);
  const double hidden = perception::OccludedFraction(sphere.points, Eigen::Vector3d::Zero());
  EXPECT_GT(hidden, 0.4);
  EXPECT_LT(hidden, 0.6);
  // Non-finite points are left out; too few points hide nothing.
  Eigen::Matrix3Xd with_nan = sphere.points;
  with_nan.col(3).setConstant(std::nan(""));
  EXPECT_NEAR(perception::OccludedFraction(with_nan, Eigen::Vector3d::Zero()), hidden, 0.01);
  EXPECT_EQ(perception::OccludedFraction(sphere.points.leftCols(1), Eigen::Vector3d::Zero()), 0.0);
  EXPECT_THROW(perception::OccludedFraction(sphere.points, Eigen::Vector3d(0, 0, std::nan(""))),
               std::invalid_argument);
  EXPECT_THROW(perception::OccludedFraction(sphere.points, Eigen::Vector3d::Zero(), -1.0), std::invalid_argument);
}

// A whole object whose viewpoint lies outside it is fused, not a single view:
// normals that were oriented towards the viewpoint are oriented outward again,
// estimated ones come out outward, nothing is completed, and the Evaluator
// takes approaches from all round.
TEST(PrepareScene, AWholeObjectSeenFromOutsideIsFused) {
  const Eigen::Vector3d c(0.05, -0.02, 0.6);
  const Cloud towards = WholeSphere(c, 0.03, 3000, true);
  ASSERT_LT(OutwardShare(towards, c, towards.size()), 0.6);
  pipeline::PrepareOptions po;
  po.detect_plane = false;
  const pipeline::PreparedScene fused = pipeline::PrepareScene(towards, po);
  EXPECT_FALSE(fused.single_view);
  EXPECT_TRUE(fused.fused);
  EXPECT_TRUE(fused.normals_reoriented);
  EXPECT_GT(fused.occluded_fraction, 0.3);  // the rim within the 5 mm tolerance counts as seen
  EXPECT_EQ(fused.num_inferred, 0);
  EXPECT_GT(OutwardShare(fused.cloud, c, towards.size()), 0.97);

  Cloud bare = towards;
  bare.normals.resize(3, 0);
  const pipeline::PreparedScene estimated = pipeline::PrepareScene(bare, po);
  EXPECT_TRUE(estimated.fused);
  EXPECT_TRUE(estimated.normals_estimated);
  EXPECT_FALSE(estimated.normals_reoriented);
  EXPECT_GT(OutwardShare(estimated.cloud, c, bare.size()), 0.97);

  // Outward file normals on a fused cloud are kept as they are.
  const Cloud outward = WholeSphere(c, 0.03, 3000, false);
  const pipeline::PreparedScene kept = pipeline::PrepareScene(outward, po);
  EXPECT_TRUE(kept.fused);
  EXPECT_FALSE(kept.normals_reoriented);
  EXPECT_EQ(kept.cloud.normals, outward.normals);

  // With the test off the same cloud is a single view, its normals as given.
  pipeline::PrepareOptions as_view = po;
  as_view.max_occluded_fraction = 1.0;
  const pipeline::PreparedScene view = pipeline::PrepareScene(towards, as_view);
  EXPECT_TRUE(view.single_view);
  EXPECT_FALSE(view.fused);
  EXPECT_EQ(view.cloud.normals, towards.normals);
  as_view.max_occluded_fraction = 1.5;
  EXPECT_THROW(pipeline::PrepareScene(towards, as_view), std::invalid_argument);

  // A segmented single view stays one.
  Eigen::Matrix3Xd truth;
  const pipeline::PreparedScene can = pipeline::PrepareScene(Segmented(Can(false), &truth));
  EXPECT_TRUE(can.single_view);
  EXPECT_FALSE(can.fused);
  EXPECT_LT(can.occluded_fraction, 0.01);

  // Approaches: from the sensor's side only on the single view, from all
  // round (some from behind the sphere) on the fused one.
  pipeline::EvaluatorOptions eo;
  eo.num_threads = 2;
  pipeline::RankOptions ro;
  ro.sampling.num_samples = 400;
  ro.keep_rejected = true;
  ro.min_separation_m = 0.0;
  auto from_behind = [&](const pipeline::PreparedScene& p) {
    const pipeline::RankResult r = pipeline::Evaluator(p, collision::GripperPreset("franka_panda"), eo).Rank(ro);
    int n = 0;
    for (const pipeline::GraspResult& g : r.grasps) n += g.X_BG.block<3, 1>(0, 2).dot(c.normalized()) < -0.3;
    return std::make_pair(n, static_cast<int>(r.grasps.size()));
  };
  const auto [behind_fused, all_fused] = from_behind(fused);
  const auto [behind_view, all_view] = from_behind(view);
  ASSERT_GT(all_fused, 0);
  ASSERT_GT(all_view, 0);
  EXPECT_GT(behind_fused, all_fused / 10);
  EXPECT_EQ(behind_view, 0);
}

// A spherical cap of half angle `half_angle` about axis u (the side a scanner
// on u saw), golden-spiral sampled by area; normals as WholeSphere's.
Cloud SphereCap(const Eigen::Vector3d& c, double r, const Eigen::Vector3d& u, double half_angle, int n,
                bool towards_viewpoint) {
  const Eigen::Vector3d e1 = u.unitOrthogonal(), e2 = u.cross(e1);
  Cloud s;
  s.points.resize(3, n);
  s.normals.resize(3, n);
  const double golden = M_PI * (3.0 - std::sqrt(5.0)), z0 = std::cos(half_angle);
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - (1.0 - z0) * (i + 0.5) / n, rho = std::sqrt(1.0 - z * z), a = golden * i;
    const Eigen::Vector3d d = rho * std::cos(a) * e1 + rho * std::sin(a) * e2 + z * u;
    s.points.col(i) = c + r * d;
    s.normals.col(i) = towards_viewpoint && d.dot(-s.points.col(i)) < 0.0 ? Eigen::Vector3d(-d) : d;
  }
  s.viewpoint = Eigen::Vector3d::Zero();
  return s;
}

// A scan of one side saved with PCL's default VIEWPOINT (the origin, here
// beside it, so that the scan's rays from there cross it twice) looks fused;
// its outward normals share a direction (mean length (1 + cos 70 deg) / 2 =
// 0.67), which a closed surface's never do: the sensor is put along them and
// the cloud is a single view, completed as one. A whole sphere stays fused,
// and a given viewpoint is never second-guessed.
TEST(PrepareScene, AOneSidedScanSavedWithoutItsSensorIsASingleView) {
  const Eigen::Vector3d c(0.05, -0.02, 0.6), side = Eigen::Vector3d::UnitX();
  const Cloud cap = SphereCap(c, 0.04, side, 70 * kDeg, 1500, true);
  pipeline::PrepareOptions po;
  po.detect_plane = false;
  pipeline::PrepareOptions off = po;
  off.infer_viewpoint_min_normal_resultant = 1.0;
  const pipeline::PreparedScene as_fused = pipeline::PrepareScene(cap, off);
  ASSERT_TRUE(as_fused.fused);  // what the origin alone says
  EXPECT_FALSE(as_fused.viewpoint_inferred);

  const pipeline::PreparedScene view = pipeline::PrepareScene(cap, po);
  EXPECT_TRUE(view.viewpoint_inferred);
  EXPECT_TRUE(view.single_view);
  EXPECT_FALSE(view.fused);
  EXPECT_LT(view.occluded_fraction, 0.01);
  Eigen::Vector3d centroid = cap.points.rowwise().mean();
  const Eigen::Vector3d towards = (view.viewpoint_B - centroid).normalized();
  EXPECT_GT(towards.dot(side), std::cos(2 * kDeg)) << view.viewpoint_B.transpose();
  EXPECT_GT((view.viewpoint_B - centroid).norm(), po.inferred_viewpoint_distance_m);
  EXPECT_EQ(view.cloud.viewpoint.value_or(Eigen::Vector3d::Zero()), view.viewpoint_B);
  EXPECT_GT(OutwardShare(view.cloud, c, cap.size()), 0.99);
  ASSERT_EQ(view.completions.size(), 1u);
  EXPECT_EQ(view.completions[0].result.shape, perception::CompletionShape::kSphere)
      << view.completions[0].result.reason;
  EXPECT_GT(view.num_inferred, 0);

  // A closed surface's normals cancel: the whole sphere stays fused.
  const pipeline::PreparedScene whole = pipeline::PrepareScene(WholeSphere(c, 0.04, 3000, true), po);
  EXPECT_TRUE(whole.fused);
  EXPECT_FALSE(whole.viewpoint_inferred);
  // A viewpoint given by the caller stands.
  pipeline::PrepareOptions given = po;
  given.viewpoint_B = Eigen::Vector3d::Zero();
  const pipeline::PreparedScene kept = pipeline::PrepareScene(cap, given);
  EXPECT_TRUE(kept.fused);
  EXPECT_FALSE(kept.viewpoint_inferred);
  EXPECT_EQ(kept.viewpoint_B, Eigen::Vector3d::Zero());

  pipeline::PrepareOptions bad = po;
  bad.infer_viewpoint_min_normal_resultant = 0.0;
  EXPECT_THROW(pipeline::PrepareScene(cap, bad), std::invalid_argument);
  bad = po;
  bad.inferred_viewpoint_distance_m = -1.0;
  EXPECT_THROW(pipeline::PrepareScene(cap, bad), std::invalid_argument);
}

// On a single view, file normals that mostly face away from the sensor
// (inward by their file's convention) are turned towards it; a minority facing
// away (a cloud merged from more than one view) is left as it is.
TEST(PrepareScene, SingleViewFileNormalsFacingAwayAreTurnedTowardsTheSensor) {
  const Eigen::Vector3d c(0.0, 0.0, 0.6), towards_sensor = -Eigen::Vector3d::UnitZ();
  Cloud inward = SphereCap(c, 0.04, towards_sensor, 60 * kDeg, 1200, false);
  inward.normals = -inward.normals;
  pipeline::PrepareOptions po;
  po.detect_plane = false;
  po.completion.method = perception::CompletionMethod::kNone;
  const pipeline::PreparedScene turned = pipeline::PrepareScene(inward, po);
  ASSERT_TRUE(turned.single_view);
  EXPECT_TRUE(turned.normals_reoriented);
  EXPECT_EQ(OutwardShare(turned.cloud, c, inward.size()), 1.0);

  Cloud mixed = SphereCap(c, 0.04, towards_sensor, 60 * kDeg, 1200, false);
  for (Eigen::Index i = 0; i < mixed.size(); i += 5) mixed.normals.col(i) *= -1.0;  // 20% facing away
  const pipeline::PreparedScene left = pipeline::PrepareScene(mixed, po);
  ASSERT_TRUE(left.single_view);
  EXPECT_FALSE(left.normals_reoriented);
  EXPECT_EQ(left.cloud.normals, mixed.normals);
}

// Grasps that close across the can and hold on its true shape: the contact
// line perpendicular to the can's axis (within 17 degrees) and a chord whose
// true normals lie inside the mu = 0.5 cone, i.e. passing within
// sin(atan 0.5) r = 0.447 r of the axis.
int AcrossTheCan(const pipeline::RankResult& r, const pipeline::GeneratedScene& g) {
  const double max_off_axis = std::sin(std::atan(0.5)) * g.object_half_extents_m.x();
  const Eigen::Vector3d axis = g.object_axes_B.col(2), c = g.object_center_B;
  int n = 0;
  for (const pipeline::GraspResult& gr : r.grasps) {
    if (gr.status != pipeline::GraspStatus::kOk || gr.contacts.size() != 2) continue;
    const Eigen::Vector3d a = gr.contacts[0].position, b = gr.contacts[1].position;
    const Eigen::Vector3d y = (b - a).normalized();
    if (std::abs(y.dot(axis)) > 0.3) continue;
    const Eigen::Vector3d mid = 0.5 * (a + b) - c;
    const double off_axis = (mid - mid.dot(axis) * axis).norm();
    n += off_axis < max_off_axis;
  }
  return n;
}

TEST(SingleView, SegmentedCanGetsGraspsAcrossItsSilhouettes) {
  const pipeline::GeneratedScene g = Can(false, 0.001);
  Eigen::Matrix3Xd truth;
  const Cloud can = Segmented(g, &truth);
  pipeline::EvaluatorOptions eo;
  eo.num_threads = 2;
  eo.gravity_mps2 = -9.81 * g.table_normal_B;
  pipeline::RankOptions ro;
  ro.sampling.num_samples = 500;
  ro.top_k = 10;
  const pipeline::Evaluator evaluator(pipeline::PrepareScene(can),
                                      collision::GripperPreset("franka_panda"), eo);
  const pipeline::RankResult r = evaluator.Rank(ro);
  EXPECT_GE(AcrossTheCan(r, g), 3) << r.summary.BriefReport();
  EXPECT_EQ(r.summary.objects, 1);
  EXPECT_EQ(r.summary.objects_holding, 1);
}

// The summary's per-object entries: the object's size (width across its
// narrow horizontal axis, height) and what the run found on it.
struct PerObjectCase {
  const char* name;
  pipeline::GeneratedScene scene;
  double width_m, height_m;
  bool fits;
};

TEST(SingleView, PerObjectSummaryGivesEachObjectsSizeAndItsHoldingGrasps) {
  pipeline::CylinderOnTableOptions can;
  pipeline::BoxOnTableOptions narrow;
  pipeline::BoxOnTableOptions wide;
  wide.half_extents_m = Eigen::Vector3d(0.06, 0.07, 0.05);  // 12 cm across its narrow side
  const std::vector<PerObjectCase> cases = {
      {"can", pipeline::MakeCylinderOnTable(can), 0.06, 0.12, true},
      {"narrow box", pipeline::MakeBoxOnTable(narrow), 0.05, 0.12, true},
      {"wide box", pipeline::MakeBoxOnTable(wide), 0.12, 0.10, false},
  };
  for (const PerObjectCase& c : cases) {
    SCOPED_TRACE(c.name);
    pipeline::EvaluatorOptions eo;
    eo.num_threads = 2;
    const pipeline::Evaluator evaluator(pipeline::PrepareScene(c.scene.cloud),
                                        collision::GripperPreset("franka_panda"), eo);
    ASSERT_EQ(evaluator.objects().size(), 1u);
    const pipeline::ObjectInfo& o = evaluator.objects()[0];
    // Within a centimetre: the completed hidden side and the table band.
    EXPECT_NEAR(o.width_m, c.width_m, 0.01);
    EXPECT_NEAR(o.height_m, c.height_m, 0.01);
    EXPECT_EQ(o.fits_stroke, c.fits);
    EXPECT_LT((o.centroid_B - c.scene.object_center_B).norm(), 0.03);
    pipeline::RankOptions ro;
    ro.sampling.num_samples = 500;
    ro.top_k = 0;
    ro.min_separation_m = 0.0;  // list every holding grasp
    const pipeline::RankResult r = evaluator.Rank(ro);
    ASSERT_EQ(r.summary.per_object.size(), 1u);
    const pipeline::ObjectSummary& s = r.summary.per_object[0];
    EXPECT_EQ(s.info.object, o.object);
    // Every holding grasp lies on the one object; count them again here.
    int holding = 0, across = 0, scored = 0;
    for (const pipeline::GraspResult& g : r.grasps) {
      if (g.object != o.object) continue;
      const bool ok = g.status == pipeline::GraspStatus::kOk;
      scored += ok || g.status == pipeline::GraspStatus::kCannotHold ||
                g.status == pipeline::GraspStatus::kSolverFailed;
      holding += ok;
      const Eigen::Vector3d y = g.X_BG.block<3, 1>(0, 1);
      across += ok && std::abs(y.dot(c.scene.table_normal_B)) <= 0.5;
    }
    EXPECT_EQ(s.holding, r.summary.holding);
    EXPECT_EQ(s.holding, holding);
    EXPECT_EQ(s.holding_across, across);
    EXPECT_LE(s.scored, r.summary.scored);
    EXPECT_GE(s.scored, holding);
    // The one object took every pair search.
    EXPECT_EQ(s.pair_searches, r.summary.pair_searches);
    EXPECT_EQ(s.pairs_found, r.summary.pairs_found);
    EXPECT_GT(s.pair_searches, 0);
    if (c.fits) {
      EXPECT_GE(s.holding_across, 3) << r.summary.BriefReport();
    } else {
      EXPECT_EQ(s.holding, 0) << "a 12 cm side does not fit the 8 cm stroke";
    }
  }
}

}  // namespace
}  // namespace graspeval::test
