// Three-finger grasps on the shared YCB meshes and segmented object clouds
// with the three-finger presets: at least five distinct holding grasps per
// object with the best preset (one known miss, below), and each is checked
// here independently of the contact search: every contact on the surface,
// every fingertip touching it and none inside it, no palm or finger link box
// overlapping the object. The counts are printed for the README's table.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>

#include "graspeval/collision/geometry.hpp"
#include "graspeval/collision/gripper.hpp"
#include "graspeval/perception/io.hpp"
#include "graspeval/pipeline/evaluator.hpp"
#include "pipeline_io.hpp"
#include "test_util.hpp"

namespace graspeval::test {
namespace {

struct Item {
  const char* name;
  bool mesh;
  const char* rel;
  // Five distinct holding grasps are found with at least one preset (false
  // would mark a known miss: printed, not checked). The sparse 397-point
  // bunny scan is seen from one side only; its back is the hull's.
  bool expect_holding;
};

const Item kItems[] = {
    {"ycb_003_cracker_box", true, "meshes/ycb_003_cracker_box/textured_simple_reoriented.obj", true},
    {"ycb_005_tomato_soup_can", true, "meshes/ycb_005_tomato_soup_can/textured_simple_reoriented.obj", true},
    {"ycb_006_mustard_bottle", true, "meshes/ycb_006_mustard_bottle/textured_simple_reoriented.obj", true},
    {"pcl_milk_color", false, "clouds/objects/pcl_milk_color.pcd", true},
    {"gpd_krylon", false, "clouds/objects/gpd_krylon.pcd", true},
    {"pcl_bun0", false, "clouds/objects/pcl_bun0.pcd", true},
};

double SegmentPointDistance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& p) {
  const Eigen::Vector3d ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0.0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

// Distance from p to triangle abc (Ericson's closest-point regions).
double TriangleDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                        const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + d1 / (d1 - d3) * ab)).norm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + d2 / (d2 - d6) * ac)).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm();
  const double denom = 1.0 / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm();
}

// Every listed grasp of `result` checked against the surface: see the file comment.
void CheckGrasps(const pipeline::RankResult& result, const collision::MultiFingerHand& hand,
                 const pipeline::PreparedScene& prepared, const std::optional<Mesh>& mesh);

TEST(MultiFingerRealData, ListedGraspsAreValidAndFiveHoldOnEachObjectNotAKnownMiss) {
  const char* kHands[] = {"robotiq_3f_wide", "robotiq_3f_basic", "circular_3finger"};
  cli::PipelineFlags flags;
  flags.threads = 2;
  for (const Item& item : kItems) {
    SCOPED_TRACE(item.name);
    cli::SceneInput in;
    (item.mesh ? in.mesh : in.cloud) = RealData(item.rel);
    cli::LoadOptions lo;
    lo.prepare = cli::PrepareOptionsFromFlags(flags);
    const cli::LoadedScene loaded = cli::LoadScene(in, lo);
    std::optional<Mesh> mesh;
    if (item.mesh) mesh = perception::ReadMesh(RealData(item.rel));
    int best = 0;
    for (const char* hand_name : kHands) {
      SCOPED_TRACE(hand_name);
      const collision::MultiFingerHand& hand = collision::HandPreset(hand_name);
      const pipeline::Evaluator ev(loaded.prepared, hand, cli::EvaluatorOptionsFromFlags(flags));
      pipeline::RankOptions ro;
      ro.sampling.num_samples = 1000;
      ro.seed = 1;
      const pipeline::RankResult result = ev.Rank(ro);
      const pipeline::RankSummary& s = result.summary;
      auto count = [&](pipeline::GraspStatus st) { return s.status_counts[static_cast<int>(st)]; };
      std::printf("%-24s %-17s candidates %4d, holding %4d (%4.1f%%), distinct %3zu; in_collision %3d, no_contact %3d, "
                  "degenerate_normals %3d, cannot_hold %3d\n",
                  item.name, hand_name, s.candidates, s.holding, 100.0 * s.holding / std::max(1, s.candidates),
                  result.grasps.size(), count(pipeline::GraspStatus::kInCollision),
                  count(pipeline::GraspStatus::kNoContact), count(pipeline::GraspStatus::kDegenerateNormals),
                  count(pipeline::GraspStatus::kCannotHold));
      best = std::max(best, static_cast<int>(result.grasps.size()));
      CheckGrasps(result, hand, loaded.prepared, mesh);
    }
    if (item.expect_holding) {
      EXPECT_GE(best, 5) << "distinct holding three-finger grasps with the best preset";
    } else {
      std::printf("%-24s known miss: %d distinct holding grasps with the best preset\n", item.name, best);
    }
  }
}

void CheckGrasps(const pipeline::RankResult& result, const collision::MultiFingerHand& hand,
                 const pipeline::PreparedScene& prepared, const std::optional<Mesh>& mesh) {
  {
    const Eigen::Matrix3Xd& pts = prepared.cloud.points;
    collision::GeometryWorkspace ws;
    // Median nearest-neighbour distance of the observed points (on up to 300 of them).
    const Eigen::Index observed = static_cast<Eigen::Index>(std::count(prepared.observed.begin(), prepared.observed.end(), 1));
    std::vector<double> nearest;
    for (Eigen::Index i = 0; i < observed; i += std::max<Eigen::Index>(1, observed / 300)) {
      double d = std::numeric_limits<double>::infinity();
      for (Eigen::Index j = 0; j < observed; ++j)
        if (j != i && pts.col(j).allFinite()) d = std::min(d, (pts.col(j) - pts.col(i)).norm());
      if (std::isfinite(d)) nearest.push_back(d);
    }
    std::nth_element(nearest.begin(), nearest.begin() + nearest.size() / 2, nearest.end());
    const double spacing_m = nearest.empty() ? 0.0 : nearest[nearest.size() / 2];
    for (const pipeline::GraspResult& g : result.grasps) {
      ASSERT_EQ(g.status, pipeline::GraspStatus::kOk);
      ASSERT_EQ(g.contacts.size(), 3u);
      ASSERT_EQ(g.travel_m.size(), 3u);
      const Eigen::Isometry3d X(g.X_BG);
      for (size_t i = 0; i < 3; ++i) {
        const collision::Fingertip& f = hand.fingertips[i];
        const Eigen::Vector3d p = g.contacts[i].position;
        // On the surface.
        double d_surface = std::numeric_limits<double>::infinity();
        if (mesh) {
          for (Eigen::Index t = 0; t < mesh->triangles.cols(); ++t)
            d_surface = std::min(d_surface, TriangleDistance(p, mesh->vertices.col(mesh->triangles(0, t)),
                                                             mesh->vertices.col(mesh->triangles(1, t)),
                                                             mesh->vertices.col(mesh->triangles(2, t))));
          EXPECT_LT(d_surface, 1e-5) << "contact " << i << " of grasp " << g.rank;
        } else {
          for (Eigen::Index j = 0; j < pts.cols(); ++j)
            if (pts.col(j).allFinite()) d_surface = std::min(d_surface, (pts.col(j) - p).norm());
          // Within 4 mm of a point: the contact is the centroid of the points
          // in the band the fingertip first touches, and completed surface is
          // a 3 mm grid (a centroid across a completed box's edge lies 3.3 mm
          // from the nearest grid point on the carton). On a sparser scan,
          // within its median point spacing (the bunny's: 6.0 mm).
          EXPECT_LT(d_surface, std::max(0.004, spacing_m)) << "contact " << i << " of grasp " << g.rank;
        }
        // The fingertip, closed by its travel, touches the contact and holds no surface point inside.
        EXPECT_GT(g.travel_m[i], 0.0);
        EXPECT_LE(g.travel_m[i], f.travel_m);
        const Eigen::Vector3d c_G = f.position_m + g.travel_m[i] * f.closing_direction;
        const Eigen::Vector3d a = X * (c_G - 0.5 * f.length_m * f.axis), b = X * (c_G + 0.5 * f.length_m * f.axis);
        EXPECT_NEAR(SegmentPointDistance(a, b, p), f.radius_m, mesh ? 1e-4 : 0.0015) << "fingertip " << i;
        double inside = std::numeric_limits<double>::infinity();
        for (Eigen::Index j = 0; j < pts.cols(); ++j)
          if (pts.col(j).allFinite()) inside = std::min(inside, SegmentPointDistance(a, b, pts.col(j)));
        EXPECT_GT(inside, f.radius_m - (mesh ? 5e-4 : 1e-6)) << "fingertip " << i << " penetrates";
      }
      // Palm and finger links at the closed pose overlap nothing.
      const std::vector<collision::OrientedBox> boxes = collision::HandBoxes(hand, X, g.travel_m);
      size_t k = 0;
      for (; k < hand.palm_boxes.size(); ++k)
        EXPECT_FALSE(collision::BoxHitsObject(*prepared.scene, boxes[k], collision::CollisionBackend::kPointIndex, ws))
            << "palm";
      for (size_t i = 0; i < 3; ++i) {
        ++k;  // the tip's bounding box touches by design
        for (size_t l = 0; l < hand.fingertips[i].link_boxes.size(); ++l, ++k)
          EXPECT_FALSE(collision::BoxHitsObject(*prepared.scene, boxes[k], collision::CollisionBackend::kPointIndex, ws))
              << "finger " << i << " link " << l;
      }
    }
  }
}

}  // namespace
}  // namespace graspeval::test
