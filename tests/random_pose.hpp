// Random rigid transforms for the tests (test tooling, not library API).
#pragma once

#include <random>

#include <Eigen/Geometry>

namespace graspeval::test {

/// A random rigid transform from a fixed-seed generator: a uniform rotation
/// and a translation of 0.3 m standard deviation per axis.
inline Eigen::Isometry3d RandomPose(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  q.normalize();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q.toRotationMatrix();
  X.translation() = Eigen::Vector3d(n(rng), n(rng), n(rng)) * 0.3;
  return X;
}

}  // namespace graspeval::test
