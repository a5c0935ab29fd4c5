// Known-answer tests of the collision checks and the contact search on boxes
// and cylinders, as meshes (exact) and as sampled clouds (within resolution).
#include "graspeval/collision/geometry.hpp"

#include "primitives.hpp"

#include <gtest/gtest.h>

#include <random>

namespace graspeval::collision {
namespace {

using test::BoxCloud;
using test::BoxMesh;
using test::CylinderCloud;
using test::CylinderMesh;
using test::TestGripper;
using test::Translation;

// Object box in {G} at the reference grasp: x +-0.02, y +-half_y, z from
// -0.07 + gap (the palm's top face is z = -0.07) to 0.03 + gap.
Eigen::Isometry3d ObjectPose(double gap) { return Translation(0, 0, -0.02 + gap); }
Eigen::Vector3d ObjectHalf(double half_y = 0.025) { return {0.02, half_y, 0.05}; }

Scene MeshBoxScene(double gap, const Eigen::Isometry3d& X_BG, double half_y = 0.025) {
  return Scene::FromMesh(BoxMesh(ObjectHalf(half_y), X_BG * ObjectPose(gap)));
}
Scene CloudBoxScene(double gap, const Eigen::Isometry3d& X_BG, double half_y = 0.025) {
  return Scene::FromCloud(BoxCloud(ObjectHalf(half_y), 0.002, X_BG * ObjectPose(gap)));
}

void ExpectBoxContacts(const GraspGeometry& r, const Eigen::Isometry3d& X_BG, double tol) {
  ASSERT_EQ(r.status, GeometryStatus::kOk) << r.reason;
  ASSERT_EQ(r.contacts.size(), 2u);
  EXPECT_NEAR(r.width_m, 0.05, 1e-9);
  const Eigen::Vector3d y = X_BG.linear().col(1);
  EXPECT_LT((r.contacts[0].position - X_BG * Eigen::Vector3d(0, 0.025, 0)).norm(), tol);
  EXPECT_LT((r.contacts[1].position - X_BG * Eigen::Vector3d(0, -0.025, 0)).norm(), tol);
  EXPECT_LT((r.contacts[0].inward_normal + y).norm(), 1e-9);
  EXPECT_LT((r.contacts[1].inward_normal - y).norm(), 1e-9);
}

// The box contacts at the identity and at four random poses of box and
// gripper together (scene_at(X) is the box moved by X), within `tolerance_m`.
void ExpectBoxContactsAtPoses(const std::function<Scene(const Eigen::Isometry3d&)>& scene_at, unsigned seed,
                              double tolerance_m) {
  std::mt19937 rng(seed);
  GeometryWorkspace ws;
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::Isometry3d X_BG = trial == 0 ? Eigen::Isometry3d::Identity() : test::RandomPose(rng);
    ExpectBoxContacts(EvaluateGeometry(scene_at(X_BG), TestGripper(), X_BG, {}, ws), X_BG, tolerance_m);
  }
}

TEST(CollisionGeometry, MeshBoxContactsAreExact) {
  ExpectBoxContactsAtPoses([](const Eigen::Isometry3d& X) { return MeshBoxScene(0.001, X); }, 7, 1e-9);
}

TEST(CollisionGeometry, CloudBoxContactsWithinResolution) {
  ExpectBoxContactsAtPoses([](const Eigen::Isometry3d& X) { return CloudBoxScene(0.001, X); }, 11, 0.002);
}

// Coordinates no sensor produces (a corrupt file: 1e300 m) are left out like
// NaN ones, by the same rule as every other index: the scene is the rest, and
// building it ends (the grid's extent would otherwise be infinite).
TEST(CollisionGeometry, UnusableCoordinatesAreLeftOutOfTheCloudScene) {
  Cloud cloud = BoxCloud(ObjectHalf(0.02), 0.002, Eigen::Isometry3d::Identity());
  const Eigen::Index n = cloud.points.cols();
  Cloud corrupt = cloud;
  corrupt.points.conservativeResize(3, n + 2);
  corrupt.points.col(n) = Eigen::Vector3d(1e300, -1.7e308, 0.0);
  corrupt.points.col(n + 1) = Eigen::Vector3d(-1.7e308, 1e300, 2e9);
  if (corrupt.normals.cols() > 0) {
    corrupt.normals.conservativeResize(3, n + 2);
    corrupt.normals.rightCols(2).setZero();
  }
  const Scene scene = Scene::FromCloud(corrupt);
  EXPECT_EQ(scene.num_object_points(), n);
  EXPECT_EQ(scene.grid_cell_m(), Scene::FromCloud(cloud).grid_cell_m());
  Cloud none;
  none.points = corrupt.points.rightCols(2);
  if (corrupt.normals.cols() > 0) none.normals = corrupt.normals.rightCols(2);
  EXPECT_THROW(Scene::FromCloud(none), std::invalid_argument);
}

TEST(CollisionGeometry, CylinderContactsMeshExactCloudWithinResolution) {
  // Cylinder axis along x of {G}, radius 0.03, a vertex line at +-y.
  const double r = 0.03;
  std::mt19937 rng(3);
  GeometryWorkspace ws;
  for (int trial = 0; trial < 3; ++trial) {
    const Eigen::Isometry3d X_BG = trial == 0 ? Eigen::Isometry3d::Identity() : test::RandomPose(rng);
    for (int kind = 0; kind < 2; ++kind) {
      const Scene scene = kind == 0 ? Scene::FromMesh(CylinderMesh(r, 0.05, 64, 0, X_BG))
                                    : Scene::FromCloud(CylinderCloud(r, 0.05, 180, 0.002, 0, X_BG));
      const double tol = kind == 0 ? 1e-9 : 0.002;
      GeometryOptions exact;
      exact.contact_band_m = 0.0;  // meshes: the first-touch region, exactly on the vertex line
      const GraspGeometry g = EvaluateGeometry(scene, TestGripper(), X_BG, kind == 0 ? exact : GeometryOptions{}, ws);
      ASSERT_EQ(g.status, GeometryStatus::kOk) << g.reason;
      EXPECT_NEAR(g.width_m, 2 * r, 1e-9);
      EXPECT_LT((g.contacts[0].position - X_BG * Eigen::Vector3d(0, r, 0)).norm(), tol);
      EXPECT_LT((g.contacts[1].position - X_BG * Eigen::Vector3d(0, -r, 0)).norm(), tol);
      EXPECT_LT((g.contacts[0].inward_normal + X_BG.linear().col(1)).norm(), kind == 0 ? 1e-9 : 0.01);
    }
  }
}

TEST(CollisionGeometry, PalmCollidesExactlyWhenItOverlaps) {
  GeometryWorkspace ws;
  std::mt19937 rng(5);
  const Eigen::Isometry3d X_BG = test::RandomPose(rng);
  for (int kind = 0; kind < 2; ++kind) {
    for (double gap : {0.001, -0.001}) {
      const Scene scene = kind == 0 ? MeshBoxScene(gap, X_BG) : CloudBoxScene(gap, X_BG);
      GeometryOptions o;
      o.approach_standoff_m = 0.0;
      const GraspGeometry g = EvaluateGeometry(scene, TestGripper(), X_BG, o, ws);
      if (gap > 0) {
        EXPECT_EQ(g.status, GeometryStatus::kOk) << kind << " " << g.reason;
      } else {
        ASSERT_EQ(g.status, GeometryStatus::kInCollision) << kind;
        ASSERT_EQ(g.collisions.size(), 1u);
        EXPECT_EQ(g.collisions[0].part, GripperPart::kPalm);
        EXPECT_EQ(g.collisions[0].obstacle, Obstacle::kObject);
        EXPECT_NE(g.reason.find("palm hits object"), std::string::npos) << g.reason;
      }
    }
  }
}

TEST(CollisionGeometry, ApproachSweepIsChecked) {
  // An obstacle box behind the palm: clear at the grasp pose, hit on the way in.
  GeometryWorkspace ws;
  Mesh obstacle = BoxMesh({0.01, 0.01, 0.01}, Translation(0, 0, -0.11));
  const Scene scene = Scene::FromMesh(obstacle);
  GeometryOptions o;
  o.collisions_only = true;
  o.approach_standoff_m = 0.0;
  EXPECT_EQ(EvaluateGeometry(scene, TestGripper(), Eigen::Isometry3d::Identity(), o, ws).status, GeometryStatus::kOk);
  o.approach_standoff_m = 0.05;
  const GraspGeometry g = EvaluateGeometry(scene, TestGripper(), Eigen::Isometry3d::Identity(), o, ws);
  ASSERT_EQ(g.status, GeometryStatus::kInCollision);
  EXPECT_EQ(g.collisions[0].part, GripperPart::kApproach);
}

TEST(CollisionGeometry, FingerThroughTableIsInCollision) {
  // Top-down grasp of a box standing on the plane z = 0 of {B}.
  Eigen::Isometry3d X_BG = Eigen::Isometry3d::Identity();
  X_BG.linear() << -1, 0, 0, 0, 1, 0, 0, 0, -1;
  SceneOptions so;
  so.support_plane = SupportPlane{Eigen::Vector3d::UnitZ(), 0.0};
  const Eigen::Vector3d half(0.02, 0.025, 0.03);
  GeometryWorkspace ws;
  for (int kind = 0; kind < 2; ++kind) {
    const Scene scene = kind == 0 ? Scene::FromMesh(BoxMesh(half, Translation(0, 0, 0.03)), so)
                                  : Scene::FromCloud(BoxCloud(half, 0.002, Translation(0, 0, 0.03)), so);
    X_BG.translation() = Eigen::Vector3d(0, 0, 0.005);  // fingertips 5 mm below the table
    GraspGeometry g = EvaluateGeometry(scene, TestGripper(), X_BG, {}, ws);
    ASSERT_EQ(g.status, GeometryStatus::kInCollision) << kind;
    EXPECT_EQ(g.collisions[0].part, GripperPart::kFingerLeft);
    EXPECT_EQ(g.collisions[0].obstacle, Obstacle::kPlane);
    X_BG.translation() = Eigen::Vector3d(0, 0, 0.02);   // fingertips 10 mm above it
    g = EvaluateGeometry(scene, TestGripper(), X_BG, {}, ws);
    EXPECT_EQ(g.status, GeometryStatus::kOk) << kind << " " << g.reason;
    EXPECT_NEAR(g.width_m, 0.05, 1e-9);
  }
  // The plane's points are not object points.
  Cloud floor = BoxCloud({0.2, 0.2, 0.001}, 0.01, Translation(0, 0, -0.001));
  const Scene scene = Scene::FromCloud(floor, so);
  EXPECT_EQ(scene.num_object_points(), 0);
}

TEST(CollisionGeometry, NoContactWhenTooWideAbsentOrTooNarrow) {
  GeometryWorkspace ws;
  const Eigen::Isometry3d X_BG = Eigen::Isometry3d::Identity();
  for (int kind = 0; kind < 2; ++kind) {
    // 0.11 m wide, wider than the 0.08 m stroke: the open fingers run into it.
    const Scene wide = kind == 0 ? MeshBoxScene(0.001, X_BG, 0.055) : CloudBoxScene(0.001, X_BG, 0.055);
    GraspGeometry w = EvaluateGeometry(wide, TestGripper(), X_BG, {}, ws);
    ASSERT_EQ(w.status, GeometryStatus::kInCollision) << kind;
    EXPECT_EQ(w.collisions[0].part, GripperPart::kFingerLeft);
    // 0.05 m wide with the candidate's opening set to 0.04 m: likewise.
    GeometryOptions narrow;
    narrow.opening_m = 0.04;
    const Scene box = kind == 0 ? MeshBoxScene(0.001, X_BG) : CloudBoxScene(0.001, X_BG);
    EXPECT_EQ(EvaluateGeometry(box, TestGripper(), X_BG, narrow, ws).status, GeometryStatus::kInCollision);
    // Entirely on the left of the TCP plane: the right finger meets nothing.
    const Scene side = kind == 0 ? Scene::FromMesh(BoxMesh({0.02, 0.01, 0.05}, Translation(0, 0.015, -0.019)))
                                 : Scene::FromCloud(BoxCloud({0.02, 0.01, 0.05}, 0.002, Translation(0, 0.015, -0.019)));
    w = EvaluateGeometry(side, TestGripper(), X_BG, {}, ws);
    EXPECT_EQ(w.status, GeometryStatus::kNoContact);
    EXPECT_NE(w.reason.find("finger_right"), std::string::npos) << w.reason;
    // Nothing between the fingers.
    const Scene absent = kind == 0 ? Scene::FromMesh(BoxMesh(ObjectHalf(), Translation(1, 1, 1)))
                                   : Scene::FromCloud(BoxCloud(ObjectHalf(), 0.002, Translation(1, 1, 1)));
    const GraspGeometry g = EvaluateGeometry(absent, TestGripper(), X_BG, {}, ws);
    EXPECT_EQ(g.status, GeometryStatus::kNoContact);
    EXPECT_NE(g.reason.find("finger_left"), std::string::npos);
    // 6 mm thin plate: below min_opening_m = 0.01.
    const Scene thin = kind == 0 ? MeshBoxScene(0.001, X_BG, 0.003) : CloudBoxScene(0.001, X_BG, 0.003);
    const GraspGeometry t = EvaluateGeometry(thin, TestGripper(), X_BG, {}, ws);
    EXPECT_EQ(t.status, GeometryStatus::kNoContact);
    EXPECT_NE(t.reason.find("min_opening_m"), std::string::npos) << t.reason;
  }
}

TEST(CollisionGeometry, DegenerateNormals) {
  GeometryWorkspace ws;
  const Eigen::Isometry3d X_BG = Eigen::Isometry3d::Identity();
  // Cloud with normals pointing into the object.
  Cloud c = BoxCloud(ObjectHalf(), 0.002, ObjectPose(0.001));
  c.normals = -c.normals;
  GraspGeometry g = EvaluateGeometry(Scene::FromCloud(c), TestGripper(), X_BG, {}, ws);
  EXPECT_EQ(g.status, GeometryStatus::kDegenerateNormals) << g.reason;
  EXPECT_EQ(g.contacts.size(), 2u);
  // Mesh with inverted winding.
  Mesh m = BoxMesh(ObjectHalf(), ObjectPose(0.001));
  m.triangles.row(1).swap(m.triangles.row(2));
  g = EvaluateGeometry(Scene::FromMesh(m), TestGripper(), X_BG, {}, ws);
  EXPECT_EQ(g.status, GeometryStatus::kDegenerateNormals) << g.reason;
  // Cloud without normals.
  c.normals.resize(3, 0);
  g = EvaluateGeometry(Scene::FromCloud(c), TestGripper(), X_BG, {}, ws);
  EXPECT_EQ(g.status, GeometryStatus::kDegenerateNormals);
  // Faces tilted by 0.5 rad about x: degenerate under a 0.3 rad limit, fine under 0.6.
  Eigen::Isometry3d tilt = ObjectPose(0.001);
  tilt.linear() = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()).toRotationMatrix();
  GeometryOptions o;
  o.approach_standoff_m = 0.0;
  o.max_normal_angle_rad = 0.3;
  g = EvaluateGeometry(Scene::FromMesh(BoxMesh({0.02, 0.01, 0.05}, tilt)), TestGripper(), X_BG, o, ws);
  EXPECT_EQ(g.status, GeometryStatus::kDegenerateNormals) << g.reason;
  o.max_normal_angle_rad = 0.6;
  g = EvaluateGeometry(Scene::FromMesh(BoxMesh({0.02, 0.01, 0.05}, tilt)), TestGripper(), X_BG, o, ws);
  EXPECT_EQ(g.status, GeometryStatus::kOk) << g.reason;
}

TEST(CollisionGeometry, OctreeBackendAgreesAndFclDistanceMatches) {
  GeometryWorkspace ws;
  const Eigen::Isometry3d X_BG = Eigen::Isometry3d::Identity();
  GeometryOptions o;
  o.backend = CollisionBackend::kFcl;
  o.approach_standoff_m = 0.0;
  // Octree leaves are 5 mm: overlap by 3 mm collides, clearance of 10 mm does not.
  EXPECT_EQ(EvaluateGeometry(CloudBoxScene(-0.003, X_BG), TestGripper(), X_BG, o, ws).status,
            GeometryStatus::kInCollision);
  const GraspGeometry g = EvaluateGeometry(CloudBoxScene(0.01, X_BG), TestGripper(), X_BG, o, ws);
  EXPECT_EQ(g.status, GeometryStatus::kOk) << g.reason;
  // FCL distance between the palm box and the mesh box: the gap.
  const Scene mesh = MeshBoxScene(0.004, X_BG);
  EXPECT_NEAR(FclBoxDistance(mesh, TestGripper().palm_boxes[0]), 0.004, 1e-6);
  EXPECT_TRUE(BoxHitsObject(mesh, GripperBoxes(TestGripper(), X_BG, 0.04)[1], CollisionBackend::kFcl, ws));
}

TEST(CollisionGeometry, MultiFingerHandOnCylinder) {
  const double r = 0.03, tip = 0.008, circle = 0.06;
  GeometryWorkspace ws;
  std::mt19937 rng(13);
  for (int fingers : {3, 4}) {
    const MultiFingerHand hand = CircularHand(fingers, circle, tip);
    for (int trial = 0; trial < 2; ++trial) {
      const Eigen::Isometry3d X_BG = trial == 0 ? Eigen::Isometry3d::Identity() : test::RandomPose(rng);
      for (int kind = 0; kind < 2; ++kind) {
        // Axis along z of {G}; 96 segments put a vertex edge in front of every tip.
        const Scene scene = kind == 0 ? Scene::FromMesh(CylinderMesh(r, 0.03, 96, 2, X_BG))
                                      : Scene::FromCloud(CylinderCloud(r, 0.03, 240, 0.002, 2, X_BG));
        const GraspGeometry g = EvaluateGeometry(scene, hand, X_BG, {}, ws);
        ASSERT_EQ(g.status, GeometryStatus::kOk) << g.reason;
        ASSERT_EQ(int(g.contacts.size()), fingers);
        const double tol = kind == 0 ? 1e-6 : 0.002;
        for (int i = 0; i < fingers; ++i) {
          const Eigen::Vector3d dir_G = hand.fingertips[i].position_m.normalized();
          EXPECT_NEAR(g.travel_m[i], circle - tip - r, kind == 0 ? 1e-6 : 5e-4);
          EXPECT_LT((g.contacts[i].position - X_BG * Eigen::Vector3d(r * dir_G)).norm(), tol);
          EXPECT_LT((g.contacts[i].inward_normal + X_BG.linear() * dir_G).norm(), kind == 0 ? 0.05 : 1e-3);
        }
      }
    }
  }
  // A cylinder off to the side, out of every fingertip's path: no contact.
  const Scene thin = Scene::FromMesh(CylinderMesh(0.005, 0.03, 24, 2, Translation(0.045, 0.045, 0)));
  EXPECT_EQ(EvaluateGeometry(thin, CircularHand(3, circle, tip), Eigen::Isometry3d::Identity(), {}, ws).status,
            GeometryStatus::kNoContact);
}

TEST(CollisionGeometry, CapsuleFingertipOnBoxCloud) {
  MultiFingerHand hand;
  for (int s = -1; s <= 1; s += 2) {
    Fingertip f;
    f.shape = FingertipShape::kCapsule;
    f.position_m = Eigen::Vector3d(0, s * 0.05, 0);
    f.closing_direction = Eigen::Vector3d(0, -s, 0);
    f.travel_m = 0.05;
    f.radius_m = 0.005;
    f.length_m = 0.02;
    f.axis = Eigen::Vector3d::UnitZ();
    hand.fingertips.push_back(f);
  }
  GeometryWorkspace ws;
  const Scene scene = Scene::FromCloud(BoxCloud({0.02, 0.025, 0.04}, 0.002, Eigen::Isometry3d::Identity()));
  const GraspGeometry g = EvaluateGeometry(scene, hand, Eigen::Isometry3d::Identity(), {}, ws);
  ASSERT_EQ(g.status, GeometryStatus::kOk) << g.reason;
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(g.travel_m[i], 0.05 - 0.005 - 0.025, 1e-9);
    EXPECT_NEAR(g.contacts[i].position.y(), -hand.fingertips[i].closing_direction.y() * 0.025, 1e-9);
    EXPECT_LT((g.contacts[i].inward_normal - hand.fingertips[i].closing_direction).norm(), 1e-9);
  }
  // Tilted capsule axis: the end sphere touches first, one radius nearer.
  hand.fingertips[0].axis = Eigen::Vector3d(0, 1, 1).normalized();
  const GraspGeometry t = EvaluateGeometry(scene, hand, Eigen::Isometry3d::Identity(), {}, ws);
  ASSERT_EQ(t.status, GeometryStatus::kOk) << t.reason;
  // The touch point (z = 7.07 mm) falls between samples 2 mm apart: the
  // nearest sample is met up to r - sqrt(r^2 - 1.07 mm^2) = 0.12 mm later.
  EXPECT_NEAR(t.travel_m[0], 0.05 - 0.025 - 0.005 - 0.01 * std::sqrt(0.5), 1.2e-4);
  EXPECT_GE(t.travel_m[0], 0.05 - 0.025 - 0.005 - 0.01 * std::sqrt(0.5));
}

TEST(CollisionGeometry, BadArgumentsThrowNamingTheField) {
  GeometryWorkspace ws;
  const Scene scene = MeshBoxScene(0.001, Eigen::Isometry3d::Identity());
  GeometryOptions o;
  o.contact_band_m = -1;
  try {
    EvaluateGeometry(scene, TestGripper(), Eigen::Isometry3d::Identity(), o, ws);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("contact_band_m"), std::string::npos);
  }
  Eigen::Isometry3d bad = Eigen::Isometry3d::Identity();
  bad.linear() *= 2.0;
  EXPECT_THROW(EvaluateGeometry(scene, TestGripper(), bad, {}, ws), std::invalid_argument);
  SceneOptions so;
  so.octree_resolution_m = 0;
  try {
    Scene::FromCloud(BoxCloud(ObjectHalf(), 0.01, Eigen::Isometry3d::Identity()), so);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("octree_resolution_m"), std::string::npos);
  }
  Cloud empty;
  empty.points = Eigen::Matrix3Xd::Constant(3, 2, std::nan(""));
  EXPECT_THROW(Scene::FromCloud(empty), std::invalid_argument);
  Mesh m = BoxMesh(ObjectHalf(), Eigen::Isometry3d::Identity());
  m.triangles(0, 0) = 99;
  EXPECT_THROW(Scene::FromMesh(m), std::invalid_argument);
}

}  // namespace
}  // namespace graspeval::collision

namespace graspeval::collision {
namespace {

// The point index's box query (the cells' point boxes prune whole cells) finds
// a point inside exactly when one of the points is inside, on surfaces that
// cross cells as thin slabs, for 1,000 boxes of every size and orientation;
// the coarser cells of a large scene (budget) give the same answers.
TEST(BoxHitsObject, PointIndexAgreesWithEveryPointTested) {
  std::mt19937 rng(1218);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  // A sphere shell and a plane patch: surfaces through many cells.
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 1500; ++i) {
    Eigen::Vector3d d(u(rng), u(rng), u(rng));
    if (d.norm() < 1e-3) continue;
    pts.push_back(0.05 * d.normalized());
    pts.push_back(Eigen::Vector3d(0.3 * u(rng), 0.3 * u(rng), -0.08 + 1e-4 * u(rng)));
  }
  Cloud cloud;
  cloud.points.resize(3, static_cast<Eigen::Index>(pts.size()));
  for (size_t i = 0; i < pts.size(); ++i) cloud.points.col(static_cast<Eigen::Index>(i)) = pts[i];
  for (long budget : {8'000'000L, 2'000L}) {
    SceneOptions so;
    so.max_grid_cells = budget;
    const Scene scene = Scene::FromCloud(cloud, so);
    GeometryWorkspace ws;
    int hits = 0;
    for (int t = 0; t < 1000; ++t) {
      OrientedBox b;
      b.center = Eigen::Vector3d(0.12 * u(rng), 0.12 * u(rng), 0.12 * u(rng));
      b.half_extents = Eigen::Vector3d(0.001 + 0.03 * std::abs(u(rng)), 0.001 + 0.03 * std::abs(u(rng)),
                                       0.001 + 0.03 * std::abs(u(rng)));
      b.R = Eigen::AngleAxisd(M_PI * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized())
                .toRotationMatrix();
      bool brute = false;
      for (const Eigen::Vector3d& p : pts) {
        const Eigen::Vector3d q = b.R.transpose() * (p - b.center);
        if ((q.cwiseAbs() - b.half_extents).maxCoeff() <= 0.0) {
          brute = true;
          break;
        }
      }
      ASSERT_EQ(BoxHitsObject(scene, b, CollisionBackend::kPointIndex, ws), brute)
          << "budget " << budget << ", box " << t;
      hits += brute;
    }
    EXPECT_GT(hits, 100);
    EXPECT_LT(hits, 900);
  }
}

}  // namespace
}  // namespace graspeval::collision
