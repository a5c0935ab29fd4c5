// Every recording in the shared real-data folder runs through the pipeline:
// candidates are sampled and evaluated, contacts lie on the recorded surface and
// no grasp that holds touches the support plane.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "graspeval/pipeline/evaluator.hpp"
#include "pipeline_io.hpp"
#include "test_util.hpp"

namespace graspeval::test {
namespace {

struct Recording {
  const char* name;
  cli::SceneInput input;
  bool expect_holding_grasp;   // a grasp that holds is known to exist with the defaults (mu 0.5, 0.5 kg)
};

std::vector<Recording> Recordings() {
  auto cloud = [](const char* rel) {
    cli::SceneInput in;
    in.cloud = RealData(rel);
    return in;
  };
  auto mesh = [](const char* rel) {
    cli::SceneInput in;
    in.mesh = RealData(rel);
    return in;
  };
  auto depth = [](const char* png, const char* json) {
    cli::SceneInput in;
    in.depth = RealData(png);
    in.intrinsics = RealData(json);
    return in;
  };
  return {
      {"milk_cartoon_scene", cloud("clouds/scenes/pcl_milk_cartoon_all_small_clorox.pcd"), true},
      {"mug_stereo_scene", cloud("clouds/scenes/pcl_table_scene_mug_stereo_textured.pcd"), true},
      // A segmented carton seen from one corner: pairs across its silhouettes.
      {"milk_object", cloud("clouds/objects/pcl_milk_color.pcd"), true},
      {"krylon_object", cloud("clouds/objects/gpd_krylon.pcd"), true},
      // The Stanford bunny merged from all sides, its normals oriented towards
      // a VIEWPOINT outside it: taken as fused, its normals oriented outward.
      {"bunny_scan", cloud("clouds/objects/pcl_bun0.pcd"), true},
      // A tote filled to the rim: no support plane is in view, so gravity is
      // the camera's +y guess, about 35 degrees off, and 0 to 5 of 2,000
      // candidates hold depending on the seed.
      {"arc_suction_depth", depth("depth/arc_suction/test-image.depth.png", "depth/arc_suction/test-image.depth.intrinsics.json"), false},
      {"arc_parallel_jaw_depth", depth("depth/arc_parallel_jaw/input-0.depth.png", "depth/arc_parallel_jaw/input-0.depth.intrinsics.json"), true},
      {"kinect_frame_depth", depth("depth/pcl_kinect_frame/frame_20121214T142255.814212_depth.png",
                                   "depth/pcl_kinect_frame/frame_20121214T142255.814212_depth.intrinsics.json"), true},
      {"tum_fr1_depth", depth("depth/tum_fr1/freiburg1.png", "depth/tum_fr1/freiburg1.intrinsics.json"), true},
      {"mustard_mesh", mesh("meshes/ycb_006_mustard_bottle/textured_simple_reoriented.obj"), true},
      {"soup_can_mesh", mesh("meshes/ycb_005_tomato_soup_can/textured_simple_reoriented.obj"), true},
      {"cracker_box_mesh", mesh("meshes/ycb_003_cracker_box/textured_simple_reoriented.obj"), false},
      {"bunny_mesh", mesh("meshes/stanford_bunny.obj"), false},
      {"franka_hand_mesh", mesh("meshes/franka_hand/hand.stl"), false},
  };
}

void PrintTo(const Recording& r, std::ostream* os) { *os << r.name; }

class RealRecording : public ::testing::TestWithParam<Recording> {};

TEST_P(RealRecording, RanksWithContactsOnTheSurfaceAndNoneOnThePlane) {
  const Recording& rec = GetParam();
  cli::LoadOptions lo;
  const cli::LoadedScene loaded = cli::LoadScene(rec.input, lo);
  const pipeline::PreparedScene& scene = loaded.prepared;
  pipeline::EvaluatorOptions eo;
  eo.num_threads = 2;
  const pipeline::Evaluator ev(scene, collision::GripperPreset("franka_panda"), eo);
  pipeline::RankOptions ro;
  // Single views need more candidates: most meet the object's front or the
  // support, and only pairs across a silhouette hold with mu = 0.5.
  ro.sampling.num_samples = rec.expect_holding_grasp && rec.input.mesh.empty() ? 2000 : 200;
  ro.keep_rejected = true;
  const pipeline::RankResult r = ev.Rank(ro);
  // Without a known holding grasp a view may have no pair inside the sampler's
  // cone at all (the front and side of a carton seen from one corner).
  if (rec.expect_holding_grasp) {
    EXPECT_GT(r.summary.candidates, 0) << rec.name << ": " << r.summary.BriefReport();
    EXPECT_GT(r.summary.holding, 0) << rec.name << ": " << r.summary.BriefReport();
  }
  // The per-object summary recounts the ranked list (keep_rejected lists
  // every candidate; near-duplicates are the only holding grasps left out).
  ASSERT_EQ(r.summary.per_object.size(), ev.objects().size());
  int listed_holding_on_objects = 0, summed_holding = 0, summed_across = 0;
  long summed_searches = 0, summed_pairs = 0;
  for (const pipeline::GraspResult& g : r.grasps)
    listed_holding_on_objects += g.status == pipeline::GraspStatus::kOk && g.object >= 0;
  for (const pipeline::ObjectSummary& o : r.summary.per_object) {
    EXPECT_LE(o.holding_across, o.holding) << rec.name;
    EXPECT_LE(o.holding, o.scored) << rec.name;
    EXPECT_GT(o.info.points, 0) << rec.name;
    EXPECT_TRUE(std::isfinite(o.info.width_m) && o.info.width_m >= 0.0) << rec.name;
    summed_holding += o.holding;
    summed_across += o.holding_across;
    EXPECT_LE(o.pairs_found, o.pair_searches) << rec.name;
    summed_searches += o.pair_searches;
    summed_pairs += o.pairs_found;
  }
  // Searches are drawn on the objects (and on smaller clusters the summary
  // does not list): never more than the sampler's total.
  EXPECT_LE(summed_searches, r.summary.pair_searches) << rec.name;
  EXPECT_LE(summed_pairs, r.summary.pairs_found) << rec.name;
  if (r.summary.pair_searches > 0 && !ev.objects().empty()) EXPECT_GT(summed_searches, 0) << rec.name;
  EXPECT_GE(summed_holding, listed_holding_on_objects) << rec.name;
  EXPECT_LE(summed_holding, listed_holding_on_objects + r.summary.duplicates) << rec.name;
  if (std::string(rec.name) == "krylon_object") {
    // A fused can without a support plane: gravity along the camera's y, and
    // holding grasps close at every tilt, so only some close across it.
    ASSERT_EQ(r.summary.per_object.size(), 1u);
    EXPECT_GT(summed_across, 3);
    EXPECT_LT(summed_across, summed_holding);
    EXPECT_TRUE(r.summary.per_object[0].info.fits_stroke);
  }
  int checked = 0;
  for (const pipeline::GraspResult& g : r.grasps) {
    if (g.contacts.empty() || checked > 40) continue;
    ++checked;
    for (const mechanics::Contact& c : g.contacts) {
      double best = std::numeric_limits<double>::infinity();
      for (Eigen::Index i = 0; i < scene.cloud.size(); ++i) {
        const Eigen::Vector3d p = scene.cloud.points.col(i);
        if (p.allFinite()) best = std::min(best, (p - c.position).squaredNorm());
      }
      EXPECT_LT(std::sqrt(best), 0.005) << rec.name << ": contact off the surface, status " << pipeline::ToString(g.status);
      if (scene.support_plane && g.status == pipeline::GraspStatus::kOk) {
        EXPECT_GT(scene.support_plane->Height(c.position), 0.003) << rec.name << ": contact on the plane";
      }
    }
  }
}

// The bunny scan is one range scan (Stanford's bun000, whose scanner looks
// down -z of the mesh's frame) saved with PCL's default VIEWPOINT 0 0 0, below
// the bunny, from where it hides half of its points. Its outward normals share
// a direction (mean length 0.71), as one view's do and a closed surface's
// never: the sensor is inferred along them, within 20 degrees of the
// scanner's axis, and the scan is a single view whose hidden back is closed
// by the convex hull. With the origin given as the viewpoint it is fused, its
// file normals (all facing the origin, so inward on the far side) oriented
// outward. The CLI's loader and the library agree.
TEST(RealRecordingBunny, TheOneSidedScanIsASingleViewFromItsNormals) {
  cli::SceneInput in;
  in.cloud = RealData("clouds/objects/pcl_bun0.pcd");
  const cli::LoadedScene loaded = cli::LoadScene(in, cli::LoadOptions{});
  const pipeline::PreparedScene& scene = loaded.prepared;
  EXPECT_TRUE(scene.single_view);
  EXPECT_FALSE(scene.fused);
  EXPECT_TRUE(scene.viewpoint_inferred);
  EXPECT_LT(scene.occluded_fraction, 0.25);
  const long observed = static_cast<long>(std::count(scene.observed.begin(), scene.observed.end(), 1));
  const Eigen::Vector3d c = scene.cloud.points.leftCols(observed).rowwise().mean();
  EXPECT_GT((scene.viewpoint_B - c).normalized().z(), std::cos(20.0 * M_PI / 180.0)) << scene.viewpoint_B.transpose();
  ASSERT_EQ(scene.completions.size(), 1u);
  EXPECT_EQ(scene.completions[0].result.shape, perception::CompletionShape::kHull) << scene.completions[0].result.reason;
  EXPECT_GT(scene.num_inferred, observed);  // the hidden back, at 3 mm spacing
  auto outward_share = [&](const pipeline::PreparedScene& p) {
    long outward = 0, n = 0;
    for (Eigen::Index i = 0; i < observed; ++i) {
      if (!p.cloud.normals.col(i).allFinite()) continue;
      ++n;
      outward += p.cloud.normals.col(i).dot(p.cloud.points.col(i) - c) > 0.0;
    }
    return double(outward) / double(n);
  };
  // Away from the centroid: 20% of the file's normals, 82% after the
  // orientation (the ears and the concave neck face their own way).
  EXPECT_GT(outward_share(scene), 0.75);

  cli::LoadOptions origin;
  origin.prepare.viewpoint_B = Eigen::Vector3d::Zero();
  const pipeline::PreparedScene fused = cli::LoadScene(in, origin).prepared;
  EXPECT_FALSE(fused.single_view);
  EXPECT_TRUE(fused.fused);
  EXPECT_FALSE(fused.viewpoint_inferred);
  EXPECT_TRUE(fused.normals_reoriented);
  EXPECT_GT(fused.occluded_fraction, 0.4);
  EXPECT_EQ(fused.num_inferred, 0);
  EXPECT_GT(outward_share(fused), 0.75);
}

// A support plane is a flat patch, not the 1 cm band of a plane through a
// curved object: the bunny scan's best plane (49% of its points, normals 37
// degrees off it at the median) and the Krylon can's (a slab along its side)
// are refused, while the floor and the office floor keep theirs.
TEST(RealRecordingPlanes, CurvedObjectsAloneHaveNoSupportAndFloorsKeepTheirs) {
  auto prepare = [](const char* cloud, const char* depth = nullptr, const char* intrinsics = nullptr) {
    cli::SceneInput in;
    if (cloud != nullptr) in.cloud = RealData(cloud);
    if (depth != nullptr) {
      in.depth = RealData(depth);
      in.intrinsics = RealData(intrinsics);
    }
    return cli::LoadScene(in, cli::LoadOptions{}).prepared;
  };
  EXPECT_FALSE(prepare("clouds/objects/pcl_bun0.pcd").support_plane.has_value());
  EXPECT_FALSE(prepare("clouds/objects/gpd_krylon.pcd").support_plane.has_value());
  EXPECT_TRUE(prepare("clouds/scenes/pcl_milk_cartoon_all_small_clorox.pcd").support_plane.has_value());
  EXPECT_TRUE(prepare(nullptr, "depth/pcl_kinect_frame/frame_20121214T142255.814212_depth.png",
                      "depth/pcl_kinect_frame/frame_20121214T142255.814212_depth.intrinsics.json")
                  .support_plane.has_value());
  // The test can be turned off.
  cli::SceneInput in;
  in.cloud = RealData("clouds/objects/gpd_krylon.pcd");
  cli::LoadOptions lo;
  lo.prepare.plane_min_normal_agreement = 0.0;
  EXPECT_TRUE(cli::LoadScene(in, lo).prepared.support_plane.has_value());
}

// The milk carton is a box with a gable top whose side faces meet at about
// 87 degrees. Segmented (no support plane), its box explains 0.71 of its
// points and completes it; on the floor scene the box explains 0.69, under
// the 0.8 a box needs where the visibility-checked mirror is the fallback.
TEST(RealRecordingCarton, TheSegmentedCartonIsCompletedAsABox) {
  auto carton = [](const char* rel) {
    cli::SceneInput in;
    in.cloud = RealData(rel);
    const pipeline::PreparedScene scene = cli::LoadScene(in, cli::LoadOptions{}).prepared;
    const pipeline::CompletedObject* best = nullptr;
    for (const pipeline::CompletedObject& c : scene.completions)
      if ((c.centroid_m - Eigen::Vector3d(-0.056, -0.137, 0.774)).norm() < 0.03) best = &c;
    EXPECT_NE(best, nullptr) << rel;
    return best != nullptr ? best->result : perception::CompletionResult{};
  };
  const perception::CompletionResult r = carton("clouds/objects/pcl_milk_color.pcd");
  ASSERT_EQ(r.shape, perception::CompletionShape::kBox) << r.reason;
  EXPECT_GT(r.inlier_fraction, 0.65);
  // Two edges of about 9.5 cm across (the carton's square section) and the height.
  Eigen::Vector3d e = r.extent_m;
  std::sort(e.data(), e.data() + 3);
  EXPECT_NEAR(e[0], 0.095, 0.015) << r.extent_m.transpose();
  EXPECT_NEAR(e[1], 0.095, 0.015) << r.extent_m.transpose();
  EXPECT_GT(e[2], 0.18);
  const perception::CompletionResult floor = carton("clouds/scenes/pcl_milk_cartoon_all_small_clorox.pcd");
  EXPECT_EQ(floor.shape, perception::CompletionShape::kMirror) << floor.reason;
  EXPECT_NE(floor.reason.find("box: explains 0.6"), std::string::npos) << floor.reason;
}

INSTANTIATE_TEST_SUITE_P(AllRecordings, RealRecording, ::testing::ValuesIn(Recordings()),
                         [](const ::testing::TestParamInfo<Recording>& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace graspeval::test
