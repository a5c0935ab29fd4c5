// The truth benchmark's goal as a test: on rendered single views with 1 mm
// depth noise of the shared YCB meshes and of generated boxes and a cylinder,
// the grasps a view calls ok with shape completion (auto) hold on the true
// shape at least 90% of the time (over all six and over the three YCB
// objects alone), and completion finds more of them per view
// than ranking the view as seen (none). The same set-up as
// graspeval_bench_truth (8 views an object, 2,000 samples, seed 1), which
// reports the figures in the README.

#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "graspeval/collision/gripper.hpp"
#include "truth.hpp"
#include "test_util.hpp"

namespace graspeval::test {
namespace {

TEST(TruthRealData, CompletedViewsHoldOnTheTrueShapeNineTimesInTen) {
  const collision::ParallelJawGripper& franka = collision::GripperPreset("franka_panda");
  TruthOptions options;
  options.num_threads = 2;
  const std::vector<ViewPose> poses = ViewPoses(8);
  long view_ok = 0, held = 0, dense_held = 0, held_none = 0, views = 0, ycb_ok = 0, ycb_held = 0;
  for (const TruthObject& object : TruthBenchmarkObjects(GRASPEVAL_REALDATA_DIR)) {
    long object_ok = 0, object_held = 0;
    for (size_t v = 0; v < poses.size(); ++v) {
      const TruthView view = RenderTruthView(object, poses[v], 0.001, 1 + v);
      const TruthScene truth(view, franka, options);
      const MethodOutcome none =
          EvaluateMethod(object, view, truth, franka, perception::CompletionMethod::kNone, options);
      const MethodOutcome aut =
          EvaluateMethod(object, view, truth, franka, perception::CompletionMethod::kAuto, options);
      ++views;
      view_ok += aut.verdicts.view_ok;
      held += aut.verdicts.both_ok;
      dense_held += aut.dense_verdicts.both_ok;
      held_none += none.verdicts.both_ok;
      object_ok += aut.verdicts.view_ok;
      object_held += aut.verdicts.both_ok;
    }
    std::printf("%-26s auto: %ld of %ld view-ok grasps hold on the mesh\n", object.name.c_str(), object_held,
                object_ok);
    if (object.name.rfind("ycb_", 0) == 0) {
      ycb_ok += object_ok;
      ycb_held += object_held;
    }
  }
  ASSERT_GT(view_ok, 0);
  const double precision = double(held) / double(view_ok), dense = double(dense_held) / double(view_ok);
  std::printf("precision %.3f (mesh) / %.3f (dense); held per view %.1f with auto, %.1f with none\n", precision,
              dense, double(held) / double(views), double(held_none) / double(views));
  EXPECT_GE(precision, 0.9);
  ASSERT_GT(ycb_ok, 0);
  EXPECT_GE(double(ycb_held) / double(ycb_ok), 0.9) << "the three YCB objects alone";
  EXPECT_GE(dense, 0.9);
  EXPECT_GE(held, held_none) << "completion must not find fewer holding grasps per view than none";
}

}  // namespace
}  // namespace graspeval::test
