// Gripper models: presets, validation, box layout.
#include "graspeval/collision/gripper.hpp"

#include "primitives.hpp"

#include <gtest/gtest.h>

namespace graspeval::collision {
namespace {

TEST(CollisionGripper, PresetsValidateWithPublishedStrokes) {
  EXPECT_EQ(PresetNames(), (std::vector<std::string>{"franka_panda", "robotiq_2f85"}));
  for (const std::string& n : PresetNames()) EXPECT_NO_THROW(GripperPreset(n).Validate()) << n;
  EXPECT_DOUBLE_EQ(GripperPreset("franka_panda").max_opening_m, 0.08);
  EXPECT_DOUBLE_EQ(GripperPreset("robotiq_2f85").max_opening_m, 0.085);
  try {
    GripperPreset("panda");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("franka_panda, robotiq_2f85"), std::string::npos) << e.what();
  }
}

TEST(CollisionGripper, FrankaPresetMatchesTheHandDescription) {
  const ParallelJawGripper& g = GripperPreset("franka_panda");
  // Palm: the hand.stl extent 0.063 x 0.204 x 0.092 m, ending 0.1034 m behind the TCP.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (const OrientedBox& b : g.palm_boxes) {
    lo = lo.cwiseMin(b.center - b.half_extents);
    hi = hi.cwiseMax(b.center + b.half_extents);
  }
  EXPECT_NEAR(hi.x() - lo.x(), 0.063, 5e-4);
  EXPECT_NEAR(hi.y() - lo.y(), 0.204, 5e-4);
  EXPECT_NEAR(hi.z() - lo.z(), 0.092, 5e-4);
  EXPECT_NEAR(lo.z(), -0.1034 - 0.0259, 1e-9);
  // Rubber tip spans z = 0.0584 + 0.04525 -+ 0.00925 in the hand frame.
  const auto boxes = GripperBoxes(g, Eigen::Isometry3d::Identity(), 0.06);
  const OrientedBox& left = boxes[g.palm_boxes.size()];
  EXPECT_NEAR(left.center.y() - left.half_extents.y(), 0.03, 1e-12);
  EXPECT_NEAR(left.center.z() + left.half_extents.z(), 0.0584 + 0.04525 + 0.00925 - 0.1034, 1e-12);
  // The right finger mirrors the left (extra boxes included).
  const size_t n = 1 + g.finger_extra_boxes.size();
  for (size_t i = 0; i < n; ++i) {
    const OrientedBox& l = boxes[g.palm_boxes.size() + i];
    const OrientedBox& r = boxes[g.palm_boxes.size() + n + i];
    EXPECT_NEAR(l.center.y(), -r.center.y(), 1e-12);
    EXPECT_NEAR(l.center.z(), r.center.z(), 1e-12);
    EXPECT_NEAR(std::abs(l.R(1, 2)), std::abs(r.R(1, 2)), 1e-12);
  }
}

TEST(CollisionGripper, GripperBoxesFollowThePose) {
  const ParallelJawGripper g = test::TestGripper();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(0.1, -0.2, 0.3);
  const auto local = GripperBoxes(g, Eigen::Isometry3d::Identity(), 0.05);
  const auto posed = GripperBoxes(g, X, 0.05);
  ASSERT_EQ(local.size(), 3u);
  for (size_t i = 0; i < local.size(); ++i) {
    EXPECT_LT((posed[i].center - X * local[i].center).norm(), 1e-12);
    EXPECT_LT((posed[i].R - X.linear() * local[i].R).norm(), 1e-12);
  }
  EXPECT_NEAR(local[1].center.y() - local[1].half_extents.y(), 0.025, 1e-12);
  EXPECT_NEAR(local[2].center.y() + local[2].half_extents.y(), -0.025, 1e-12);
  // Openings beyond the stroke are clamped.
  EXPECT_NEAR(GripperBoxes(g, Eigen::Isometry3d::Identity(), 1.0)[1].center.y(), 0.045, 1e-12);
}

TEST(CollisionGripper, ValidateNamesTheField) {
  auto expect_field = [](const ParallelJawGripper& g, const std::string& field) {
    try {
      g.Validate();
      ADD_FAILURE() << "no throw for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  ParallelJawGripper g = test::TestGripper();
  g.max_opening_m = -1;
  expect_field(g, "max_opening_m");
  g = test::TestGripper();
  g.min_opening_m = 0.09;
  expect_field(g, "min_opening_m");
  g = test::TestGripper();
  g.pad_width_m = std::nan("");
  expect_field(g, "pad_width_m");
  g = test::TestGripper();
  g.finger_length_m = 0.01;
  expect_field(g, "finger_length_m");
  g = test::TestGripper();
  g.palm_boxes[0].R(0, 1) = 0.5;
  expect_field(g, "palm_boxes[0].R");
  g = test::TestGripper();
  g.palm_boxes.push_back(g.palm_boxes[0]);
  g.palm_boxes[1].center.x() = std::nan("");
  expect_field(g, "palm_boxes[1].center");
  g = test::TestGripper();
  g.finger_extra_boxes.push_back(g.palm_boxes[0]);
  g.finger_extra_boxes[0].half_extents.z() = 0.0;
  expect_field(g, "finger_extra_boxes[0].half_extents");
  g = test::TestGripper();
  g.palm_boxes.clear();
  expect_field(g, "palm_boxes");

  MultiFingerHand h = CircularHand(3, 0.05, 0.01);
  EXPECT_NO_THROW(h.Validate());
  h.fingertips[2].radius_m = 0;
  try {
    h.Validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("fingertips[2].radius_m"), std::string::npos);
  }
  EXPECT_THROW(CircularHand(5, 0.05, 0.01), std::invalid_argument);
}

}  // namespace
}  // namespace graspeval::collision
