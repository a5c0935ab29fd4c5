// Grasps across a real YCB mesh (closed, read with the project's OBJ reader):
// the contact search must meet the near wall on each side with inward normals,
// and a gripper buried in the can is in collision.
#include "graspeval/collision/geometry.hpp"
#include "graspeval/perception/io.hpp"

#include "primitives.hpp"
#include "test_util.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace graspeval::collision {
namespace {

Mesh LoadSoupCan() {
  return perception::ReadMesh(
      graspeval::test::RealData("meshes/ycb_005_tomato_soup_can/textured_simple_reoriented.obj"));
}

// Side grasp of the can (axis z of {B}): TCP at `tcp`, closing along
// (cos phi, sin phi, 0), approaching horizontally, turned by `yaw` about the
// approach direction.
Eigen::Isometry3d SideGrasp(const Eigen::Vector3d& tcp, double phi, double yaw) {
  Eigen::Matrix3d R;
  R.col(1) = Eigen::Vector3d(std::cos(phi), std::sin(phi), 0.0);
  R.col(2) = Eigen::Vector3d(std::sin(phi), -std::cos(phi), 0.0);
  R.col(0) = R.col(1).cross(R.col(2));
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X.translation() = tcp;
  return X;
}

TEST(CollisionMeshRealdata, SoupCanSideGraspsHaveInwardNormals) {
  const Mesh mesh = LoadSoupCan();
  ASSERT_GT(mesh.num_triangles(), 1000);
  const Eigen::Vector3d lo = mesh.vertices.rowwise().minCoeff(), hi = mesh.vertices.rowwise().maxCoeff();
  const Eigen::Vector3d mid = 0.5 * (lo + hi);
  const double radius = 0.25 * ((hi - lo).x() + (hi - lo).y());  // ~0.034 m
  ASSERT_NEAR(radius, 0.034, 0.002);
  const Scene scene = Scene::FromMesh(mesh);
  EXPECT_TRUE(scene.is_closed_mesh());
  const ParallelJawGripper& panda = GripperPreset("franka_panda");
  GeometryWorkspace ws;
  GeometryOptions o;
  int n = 0;
  for (double yaw : {0.0, 0.25}) {
    for (int k = 0; k < 36; ++k, ++n) {
      const double phi = 0.05 + 2.0 * M_PI * k / 36.0;
      const Eigen::Isometry3d X = SideGrasp(mid, phi, yaw);
      const GraspGeometry g = EvaluateGeometry(scene, panda, X, o, ws);
      ASSERT_EQ(g.status, GeometryStatus::kOk) << "phi " << phi << " yaw " << yaw << ": " << g.reason;
      ASSERT_EQ(g.contacts.size(), 2u);
      EXPECT_GT(g.width_m, 2.0 * radius - 0.01);
      EXPECT_LT(g.width_m, (2.0 * radius + 0.01) / std::cos(yaw));
      for (int side = 0; side < 2; ++side) {
        const mechanics::Contact& c = g.contacts[side];
        const Eigen::Vector3d closing = (side == 0 ? -1.0 : 1.0) * X.linear().col(1);
        Eigen::Vector3d to_axis = mid - c.position;
        to_axis.z() = 0.0;
        // On the near wall, the normal pointing into the can and along the closing
        // direction (within 0.6 rad: the scanned wall is not a perfect cylinder).
        EXPECT_NEAR(to_axis.norm(), radius, 0.004) << "phi " << phi << " side " << side;
        EXPECT_GT(c.inward_normal.dot(to_axis.normalized()), std::cos(0.6)) << "phi " << phi << " side " << side;
        EXPECT_GT(c.inward_normal.dot(closing), std::cos(yaw + 0.6)) << "phi " << phi << " side " << side;
      }
    }
  }
  EXPECT_EQ(n, 72);
}

TEST(CollisionMeshRealdata, SoupCanInsideTestAndBuriedGripper) {
  const Mesh mesh = LoadSoupCan();
  const Scene scene = Scene::FromMesh(mesh);
  ASSERT_TRUE(scene.is_closed_mesh());
  const Eigen::Vector3d lo = mesh.vertices.rowwise().minCoeff(), hi = mesh.vertices.rowwise().maxCoeff();
  const Eigen::Vector3d mid = 0.5 * (lo + hi);
  EXPECT_TRUE(scene.ContainsPoint(mid));
  EXPECT_TRUE(scene.ContainsPoint(mid + Eigen::Vector3d(0.02, -0.015, 0.04)));
  EXPECT_FALSE(scene.ContainsPoint(mid + Eigen::Vector3d(0.04, 0.0, 0.0)));
  EXPECT_FALSE(scene.ContainsPoint(mid + Eigen::Vector3d(0.0, 0.0, 0.06)));
  EXPECT_FALSE(scene.ContainsPoint(mid + Eigen::Vector3d(0.0, 0.0, -0.06)));
  // A small gripper (the finger pads and palm well inside the can's radius)
  // buried at the can's centre touches no triangle but is in collision.
  const ParallelJawGripper g = test::ScaledGripper(test::TestGripper(), 0.25);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = mid;
  GeometryWorkspace ws;
  GeometryOptions o;
  o.approach_standoff_m = 0.0;
  const GraspGeometry res = EvaluateGeometry(scene, g, X, o, ws);
  EXPECT_EQ(res.status, GeometryStatus::kInCollision) << res.reason;
  o.backend = CollisionBackend::kFcl;
  EXPECT_EQ(EvaluateGeometry(scene, g, X, o, ws).status, GeometryStatus::kInCollision);
}

}  // namespace
}  // namespace graspeval::collision
