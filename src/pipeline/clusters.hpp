// Euclidean object clusters of a scene's points: the finite points off the
// support plane's band, grouped by connected occupied cells of a grid whose
// cell edge is the cluster tolerance (26-neighbourhood). Used by the scene
// preparation (shape completion per object) and by the Evaluator (object
// centres, the sampler's objects). Internal.
#pragma once

#include <Eigen/Core>

#include <memory>
#include <optional>
#include <vector>

#include "graspeval/support_plane.hpp"
#include "graspeval/cloud.hpp"
#include "util/point_grid.hpp"

namespace graspeval::pipeline::internal {

using ::graspeval::internal::PointGrid;

struct ObjectClusters {
  Eigen::Matrix3Xd
      object_points;  ///< finite points above the plane band (all finite points without a plane)
  std::vector<int> input_index;       ///< per object point: its column in the input
  std::vector<int> cluster_of_point;  ///< per object point: its cluster label
  std::vector<int>
      cluster_of_input;     ///< per input column: its cluster label, -1 (table, not finite)
  std::vector<int> counts;  ///< per cluster: number of points
  std::vector<Eigen::Vector3d> centroids;  ///< per cluster
  std::shared_ptr<const PointGrid> grid;   ///< the object points, cell = tolerance_m, world lattice
  int num_clusters() const { return static_cast<int>(counts.size()); }
};

/// Labels are deterministic (ordered by grid cell key). tolerance_m > 0.
ObjectClusters ClusterObjects(PointsView points, const std::optional<SupportPlane>& plane,
                              double plane_band_m, double tolerance_m);

}  // namespace graspeval::pipeline::internal
