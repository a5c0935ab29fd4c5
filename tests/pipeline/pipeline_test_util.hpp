// Set-up shared by the pipeline tests: generated scenes as Evaluators.
#pragma once

#include <optional>

#include "graspeval/collision/gripper.hpp"
#include "graspeval/collision/scene.hpp"
#include "graspeval/pipeline/evaluator.hpp"
#include "graspeval/pipeline/robust.hpp"
#include "graspeval/pipeline/scenes.hpp"

namespace graspeval::test {

/// A Kinect-like camera (640 x 480 pixels, 525 px focal length) at eye_W
/// looking at target_W.
inline pipeline::SceneCamera KinectCamera(const Eigen::Vector3d& eye_W, const Eigen::Vector3d& target_W) {
  return pipeline::SceneCamera{eye_W, target_W, 640, 480, 525.0};
}

/// The collision scene of a generated scene: its cloud, its known table as the
/// support plane, no octree.
inline collision::Scene SceneOf(const pipeline::GeneratedScene& g) {
  collision::SceneOptions so;
  so.build_octree = false;
  so.support_plane = collision::SupportPlane{g.table_normal_B, g.table_offset_m};
  return collision::Scene::FromCloud(g.cloud, so);
}

/// A Franka hand Evaluator on a generated scene's points and exact normals.
inline pipeline::Evaluator MakeEvaluator(const pipeline::GeneratedScene& g, int threads = 1,
                               std::optional<double> max_grip_force_n = {}) {
  pipeline::EvaluatorOptions o;
  o.num_threads = threads;
  o.max_grip_force_n = max_grip_force_n;
  return pipeline::Evaluator(SceneOf(g), collision::GripperPreset("franka_panda"), g.cloud.points, g.cloud.normals, o);
}

/// Robust options with every sigma 0: each of the `samples` worlds is the nominal one.
inline pipeline::RobustOptions NoNoise(int samples) {
  pipeline::RobustOptions o;
  o.samples = samples;
  o.pose_sigma_m = o.pose_sigma_rad = o.mu_sigma = o.normal_sigma_rad = o.mass_sigma_kg =
      o.com_sigma_m = 0.0;
  return o;
}

}  // namespace graspeval::test
