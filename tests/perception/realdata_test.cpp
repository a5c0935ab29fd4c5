// Every recording in the shared real-data folder loads and gets sensible
// normals; cross-checks against PCL and against the depth/PCD pair.
#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Geometry>

#include "graspeval/perception/perception.hpp"
#include "support/reference.hpp"
#include "perception/shapes.hpp"
#include "test_util.hpp"

namespace graspeval::perception {
namespace {

using test::RealData;

Cloud Finite(const Cloud& c) {
  std::vector<Eigen::Index> idx;
  for (Eigen::Index i = 0; i < c.size(); ++i)
    if (c.points.col(i).allFinite()) idx.push_back(i);
  return ExtractIndices(c, idx);
}

Eigen::Index CountFinite(const Eigen::Matrix3Xd& m) {
  Eigen::Index n = 0;
  for (Eigen::Index i = 0; i < m.cols(); ++i) n += m.col(i).allFinite();
  return n;
}

TEST(RealData, KinectDepthPngMatchesOrganizedPcd) {
  const std::string dir = RealData("depth/pcl_kinect_frame/");
  const Cloud d = ReadDepthCloud(dir + "frame_20121214T142255.814212_depth.png", dir + "frame_20121214T142255.814212_depth.intrinsics.json");
  const Cloud p = ReadPcd(dir + "frame_20121214T142255.814212.pcd");
  ASSERT_EQ(d.width, 640);
  ASSERT_EQ(d.height, 480);
  ASSERT_EQ(p.width, 640);
  ASSERT_EQ(p.height, 480);
  double max_err = 0;
  Eigen::Index valid = 0;
  for (Eigen::Index i = 0; i < d.size(); ++i) {
    const bool a = d.points.col(i).allFinite(), b = p.points.col(i).allFinite();
    ASSERT_EQ(a, b) << "pixel " << i;
    if (!a) continue;
    ++valid;
    max_err = std::max(max_err, (d.points.col(i) - p.points.col(i)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(max_err, 1e-5);
  EXPECT_GT(valid, 100000);
}

TEST(RealData, CompressedPcdMatchesPclAndAscii) {
  for (const char* rel : {"clouds/objects/pcl_milk_color.pcd", "clouds/scenes/pcl_milk_cartoon_all_small_clorox.pcd",
                          "clouds/scenes/pcl_table_scene_mug_stereo_textured.pcd"}) {
    const Cloud ours = ReadPcd(RealData(rel));
    Cloud pcl;
    ASSERT_TRUE(internal::PclLoadPcd(RealData(rel), &pcl)) << rel;
    ASSERT_EQ(ours.size(), pcl.size()) << rel;
    EXPECT_EQ(ours.width, pcl.width);
    EXPECT_EQ(ours.height, pcl.height);
    const std::string ascii = test::TmpPath("ascii_copy.pcd");
    WritePcd(ours, ascii, PcdEncoding::kAscii);
    const Cloud back = ReadPcd(ascii);
    for (Eigen::Index i = 0; i < ours.size(); ++i) {
      for (int r = 0; r < 3; ++r) {
        const double a = ours.points(r, i), b = pcl.points(r, i), c = back.points(r, i);
        if (std::isnan(b)) { ASSERT_TRUE(std::isnan(a) && std::isnan(c)) << rel << " " << i; continue; }
        ASSERT_EQ(a, b) << rel << " " << i;
        ASSERT_EQ(float(a), float(c)) << rel << " " << i;  // the writer stores float32
      }
    }
  }
}

struct CloudCase {
  const char* rel;
  bool single_view;
};

TEST(RealData, EveryCloudLoadsAndGetsOutwardNormals) {
  for (const CloudCase& cc : {CloudCase{"clouds/objects/pcl_milk_color.pcd", true}, CloudCase{"clouds/objects/gpd_krylon.pcd", false},
                              CloudCase{"clouds/objects/pcl_bun0.pcd", true},
                              CloudCase{"clouds/scenes/pcl_milk_cartoon_all_small_clorox.pcd", true},
                              CloudCase{"clouds/scenes/pcl_table_scene_mug_stereo_textured.pcd", true},
                              CloudCase{"depth/pcl_kinect_frame/frame_20121214T142255.814212.pcd", true}}) {
    SCOPED_TRACE(cc.rel);
    const Cloud c = ReadCloud(RealData(cc.rel));
    const Eigen::Index finite = CountFinite(c.points);
    ASSERT_GT(finite, 300);
    const NormalResult r = EstimateNormals(c);
    EXPECT_GT(r.num_valid, (c.organized() ? 0.6 : 0.95) * finite);
    const Eigen::Vector3d vp = c.viewpoint.value_or(Eigen::Vector3d::Zero());
    if (cc.single_view) {
      EXPECT_EQ(r.orientation, NormalOrientation::kViewpoint);
      for (Eigen::Index i = 0; i < c.size(); ++i)
        if (r.normals.col(i).allFinite()) {
          ASSERT_GE(r.normals.col(i).dot(vp - c.points.col(i)), 0.0) << i;
        }
    } else {
      EXPECT_EQ(r.orientation, NormalOrientation::kOutward);
      const Cloud f = Finite(c);
      const Eigen::Vector3d centroid = f.points.rowwise().mean();
      Eigen::Index away = 0;
      for (Eigen::Index i = 0; i < c.size(); ++i)
        if (r.normals.col(i).allFinite()) away += r.normals.col(i).dot(c.points.col(i) - centroid) > 0;
      EXPECT_GT(away, 0.9 * r.num_valid);
    }
    for (Eigen::Index i = 0; i < c.size(); ++i) {
      if (r.normals.col(i).allFinite()) {
        ASSERT_NEAR(r.normals.col(i).norm(), 1.0, 1e-9);
        ASSERT_GE(r.curvature[i], 0.0);
        ASSERT_LE(r.curvature[i], 1.0 / 3.0 + 1e-9);
      }
    }
  }
}

TEST(RealData, BunnyNormalsAgreeWithTheFile) {
  const Cloud c = ReadPcd(RealData("clouds/objects/pcl_bun0.pcd"));
  ASSERT_TRUE(c.has_normals());
  NormalOptions o;
  o.k = 10;
  const NormalResult r = EstimateNormals(c, o);
  EXPECT_LT(test::Median(test::AngleErrorsDeg(r.normals, c.normals, true)), 10.0);
}

TEST(RealData, EveryDepthImageLoadsAndGetsNormals) {
  const char* cases[][2] = {
      {"depth/arc_suction/test-image.depth.png", "depth/arc_suction/test-image.depth.intrinsics.json"},
      {"depth/arc_parallel_jaw/input-0.depth.png", "depth/arc_parallel_jaw/input-0.depth.intrinsics.json"},
      {"depth/pcl_kinect_frame/frame_20121214T142255.814212_depth.png", "depth/pcl_kinect_frame/frame_20121214T142255.814212_depth.intrinsics.json"},
      {"depth/tum_fr1/freiburg1.png", "depth/tum_fr1/freiburg1.intrinsics.json"}};
  for (const auto& cs : cases) {
    SCOPED_TRACE(cs[0]);
    const Cloud c = ReadDepthCloud(RealData(cs[0]), RealData(cs[1]));
    EXPECT_TRUE(c.organized());
    const Eigen::Index finite = CountFinite(c.points);
    ASSERT_GT(finite, 50000);
    const NormalResult r = EstimateNormals(c);
    EXPECT_EQ(r.method, NormalMethod::kOrganized);
    EXPECT_GT(r.num_valid, 0.6 * finite);
    for (Eigen::Index i = 0; i < c.size(); ++i)
      if (r.normals.col(i).allFinite()) {
        ASSERT_GE(r.normals.col(i).dot(-c.points.col(i)), 0.0);
      }
  }
}

double SignedVolume(const Mesh& m) {
  double v = 0;
  for (Eigen::Index t = 0; t < m.num_triangles(); ++t)
    v += m.vertices.col(m.triangles(0, t)).dot(m.vertices.col(m.triangles(1, t)).cross(m.vertices.col(m.triangles(2, t)))) / 6;
  return v;
}

TEST(RealData, EveryMeshLoadsSamplesAndGetsOutwardNormals) {
  struct MeshCase { const char* rel; double volume_m3; double min_agree = 0.95; };  // volume 0: not closed
  for (const MeshCase& mc : {MeshCase{"meshes/ycb_006_mustard_bottle/textured_simple_reoriented.obj", 611.7e-6},
                             MeshCase{"meshes/ycb_005_tomato_soup_can/textured_simple_reoriented.obj", 319.2e-6, 0.8},
                             MeshCase{"meshes/ycb_003_cracker_box/textured_simple_reoriented.obj", 2172.7e-6},
                             MeshCase{"meshes/stanford_bunny.obj", 0}, MeshCase{"meshes/franka_hand/hand.stl", 708.9e-6},
                             MeshCase{"meshes/pcl_cube.ply", 8.0}}) {
    SCOPED_TRACE(mc.rel);
    const Mesh m = ReadMesh(RealData(mc.rel));
    ASSERT_GT(m.num_triangles(), 10);
    if (mc.volume_m3 > 0) {
      EXPECT_NEAR(SignedVolume(m), mc.volume_m3, 0.01 * mc.volume_m3);
    }
    MeshSamplingOptions so;
    so.num_points = 5000;
    const Cloud s = SampleMeshSurface(m, so);
    NormalOptions o;
    o.orientation = NormalOrientation::kOutward;
    const NormalResult r = EstimateNormals(s, o);
    EXPECT_GT(r.num_valid, 4900);
    if (mc.volume_m3 > 0) {
      // Outward estimated normals agree in sign with the outward face normals.
      Eigen::Index agree = 0;
      for (Eigen::Index i = 0; i < s.size(); ++i) agree += r.normals.col(i).dot(s.normals.col(i)) > 0;
      // Known limitation: the soup can's recessed lid (about 16% of the area)
      // comes out inverted by the outward propagation.
      EXPECT_GT(agree, mc.min_agree * s.size());
    }
  }
}

TEST(RealData, FloorFoundInCloroxScene) {
  const Cloud c = ReadPcd(RealData("clouds/scenes/pcl_milk_cartoon_all_small_clorox.pcd"));
  const PlaneResult p = DetectDominantPlane(c, PlaneOptions{});
  ASSERT_TRUE(p.found);
  const Eigen::Index finite = CountFinite(c.points);
  EXPECT_GT(double(p.inliers.size()), 0.4 * finite);
  EXPECT_GT(p.offset_m, 0.0);  // the camera (origin) is on the normal's side
  EXPECT_LT(p.normal.y(), -0.5);  // the floor faces up: -y in the optical frame
  const Cloud objects = RemovePlane(c, p, true, true);
  EXPECT_TRUE(objects.organized());
  const auto clusters = EuclideanClusters(objects, ClusterOptions{0.01, 500});
  EXPECT_GE(clusters.size(), 3u);  // milk, clorox, detergent bottles
}

TEST(RealData, KnnNormalsAgreeWithPcl) {
  const Cloud c = Finite(ReadPcd(RealData("clouds/scenes/pcl_milk_cartoon_all_small_clorox.pcd")));
  NormalOptions o;
  o.method = NormalMethod::kKnn;
  o.orientation = NormalOrientation::kViewpoint;
  const NormalResult ours = EstimateNormals(c, o);
  internal::PclReference ref(c);
  ref.RunKnn(30, 2);
  const Eigen::Matrix3Xd theirs = ref.Normals();
  std::vector<int> both;
  for (Eigen::Index i = 0; i < c.size(); ++i)
    if (ours.normals.col(i).allFinite() && theirs.col(i).allFinite()) both.push_back(int(i));
  EXPECT_GT(both.size(), 0.99 * c.size());
  const auto err = test::AngleErrorsDeg(ours.normals, theirs, true, both);
  EXPECT_LT(test::Median(err), 0.1);
}

}  // namespace
}  // namespace graspeval::perception
