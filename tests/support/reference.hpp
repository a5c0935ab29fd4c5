// Test support: PCL's own estimators on a graspeval::Cloud, for cross-checks in
// the tests and for the benchmarks (the public API never exposes PCL). The
// cloud is converted once at construction; Run* time only PCL's work.
#pragma once

#include <memory>
#include <string>

#include <Eigen/Core>

#include "graspeval/cloud.hpp"

namespace graspeval::perception::internal {

class PclReference {
 public:
  enum class IntegralMethod { kAverage3dGradient, kCovarianceMatrix };

  explicit PclReference(const Cloud& cloud);
  ~PclReference();
  PclReference(const PclReference&) = delete;
  PclReference& operator=(const PclReference&) = delete;

  /// pcl::IntegralImageNormalEstimation (organized clouds), PCL defaults otherwise.
  void RunIntegral(IntegralMethod method, float smoothing_size = 10.0f, float max_depth_change = 0.02f);
  /// pcl::NormalEstimationOMP with a KdTreeFLANN, k neighbours, viewpoint = the cloud's.
  void RunKnn(int k, int threads);
  /// The last result (3 x N, NaN where PCL gave none); curvature likewise.
  Eigen::Matrix3Xd Normals() const;
  Eigen::VectorXd Curvature() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// pcl::io::loadPCDFile into a Cloud (x y z only), for cross-checking the reader.
/// Returns false when PCL fails.
bool PclLoadPcd(const std::string& path, Cloud* cloud);

}  // namespace graspeval::perception::internal
