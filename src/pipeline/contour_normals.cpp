#include "graspeval/pipeline/contour_normals.hpp"

#include <cmath>
#include <stdexcept>

#include "graspeval/perception/silhouette.hpp"

namespace graspeval::pipeline {

void ContourNormalOptions::Validate() const {
  if (!(depth_jump_ratio > 0.0) || !std::isfinite(depth_jump_ratio))
    throw std::invalid_argument("ContourNormalOptions.depth_jump_ratio must be finite and > 0");
  if (neighbour_px < 1 || neighbour_px > 8)
    throw std::invalid_argument("ContourNormalOptions.neighbour_px must be in [1, 8]");
  if (!(min_tangential > 0.0 && min_tangential < 1.0))
    throw std::invalid_argument("ContourNormalOptions.min_tangential must be in (0, 1)");
}

int CorrectContourNormals(Cloud* cloud, const Eigen::Vector3d& viewpoint_B,
                          const ContourNormalOptions& options) {
  options.Validate();
  if (!cloud) throw std::invalid_argument("CorrectContourNormals: null cloud");
  if (!viewpoint_B.allFinite())
    throw std::invalid_argument("CorrectContourNormals: viewpoint_B must be finite");
  if (!cloud->organized() || !cloud->has_normals()) return 0;
  perception::SilhouetteOptions so;
  so.depth_jump_ratio = options.depth_jump_ratio;
  so.neighbour_px = options.neighbour_px;
  so.min_tangential = options.min_tangential;
  so.max_lean_rad = 0.0;  // this function's contract: perpendicular to the ray
  return static_cast<int>(perception::CorrectSilhouetteNormals(cloud, viewpoint_B, so).corrected);
}

}  // namespace graspeval::pipeline
