// A z-buffer renderer of triangle meshes into depth images and organized
// clouds, for the tests and benchmarks that need a depth camera's view of a
// known shape (test tooling, not library API).
//
// Frames: meshes are given in a world frame {W}; the camera's optical frame
// {C} has x right, y down, z forward (the convention of pipeline::SceneCamera
// and of sensor clouds). The depth of a pixel is the z coordinate in {C} of
// the nearest surface hit by the ray through the pixel centre, computed
// exactly from the hit triangle's plane (not interpolated), so a planar
// surface renders to its analytic depth up to rounding.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <vector>

#include "graspeval/cloud.hpp"
#include "graspeval/mesh.hpp"
#include "graspeval/perception/depth.hpp"

namespace graspeval::test {

/// Pinhole intrinsics, pixels: the library's, with the Kinect's as defaults
/// (640 x 480, fx = fy = 525, principal point at the image centre). Pixel
/// (u, v) has its centre at column u, row v: x/z = (u - cx) / fx.
struct Intrinsics : perception::CameraIntrinsics {
  Intrinsics() : perception::CameraIntrinsics{640, 480, 525.0, 525.0, 319.5, 239.5, 1e-3} {}
  /// The unit-z ray direction through pixel (u, v) in {C}: ((u - cx)/fx, (v - cy)/fy, 1).
  Eigen::Vector3d Ray(double u, double v) const { return {(u - cx) / fx, (v - cy) / fy, 1.0}; }
};

/// One rendered frame, row-major (index = v * width + u).
struct DepthImage {
  int width = 0;
  int height = 0;
  std::vector<double> depth_m;  ///< z in {C}, metres; 0 where no surface was hit
  std::vector<int> mesh;        ///< index of the mesh hit (in the list given), -1 for none
  std::vector<int> triangle;    ///< triangle index within that mesh, -1 for none
};

/// The pose X_WC of a camera at eye_W looking at target_W with world z up:
/// z_C towards the target, x_C = z_C x z_W (right), y_C = z_C x x_C (down).
/// Throws std::invalid_argument when eye and target coincide.
Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye_W, const Eigen::Vector3d& target_W);

/// Renders the meshes (in {W}) seen by a camera at X_WC. Triangles are
/// clipped at z_C = near_m and drawn from both sides (no culling). Throws
/// std::invalid_argument on invalid intrinsics or out-of-range indices.
/// Cost: O(pixels + triangles + covered pixels).
DepthImage RenderDepth(const std::vector<Mesh>& meshes_W, const Eigen::Isometry3d& X_WC,
                       const Intrinsics& intrinsics = {}, double near_m = 0.05);

/// Back-projects a depth image into an organized cloud in {C} (viewpoint at
/// the origin, no normals; NaN where no surface was hit). With noise_sigma_m
/// > 0 each point moves along its viewing ray by a Gaussian draw of that
/// standard deviation (seeded; pixels in row-major order).
Cloud ToCloud(const DepthImage& image, const Intrinsics& intrinsics = {},
              double noise_sigma_m = 0.0, std::uint64_t seed = 1);

/// Meshes with outward (counter-clockwise) triangles, in their own frame:
/// a box of edge lengths size_m centred at the origin; a closed cylinder of
/// radius r and height h on the z axis from z = 0 to z = h (segments around);
/// the square |x|, |y| <= half_size_m at z = 0, facing +z.
Mesh BoxMesh(const Eigen::Vector3d& size_m);
Mesh CylinderMesh(double radius_m, double height_m, int segments = 128);
Mesh PlaneMesh(double half_size_m);

/// The mesh with its vertices moved by X (p -> X p).
Mesh Transformed(const Mesh& mesh, const Eigen::Isometry3d& X);

}  // namespace graspeval::test
