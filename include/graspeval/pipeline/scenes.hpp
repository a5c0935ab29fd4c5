// graspeval::pipeline generated scenes: simple objects on a table, sampled the way
// a depth sensor sees them (ray cast through a pinhole camera), with analytic
// outward normals. They give the tests and the demo scenes with known answers.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

#include "graspeval/cloud.hpp"

namespace graspeval::pipeline {

/// A pinhole camera that looks at the scene. Positions are in the scene's world
/// frame {W} (z up, the table top is the plane z = 0, the object stands at the
/// origin).
struct SceneCamera {
  Eigen::Vector3d eye_W{0.0, -0.45, 0.45};    ///< optical centre, metres
  Eigen::Vector3d target_W{0.0, 0.0, 0.05};   ///< point the optical axis passes through, metres
  int width_px = 160;                         ///< image width, pixels (> 0)
  int height_px = 120;                        ///< image height, pixels (> 0)
  double focal_px = 300.0;                    ///< fx = fy, pixels (> 0); cx, cy at the image centre
};

/// Options shared by the generated scenes.
struct SceneOptions {
  /// The cameras that see the scene. The cloud is expressed in the optical frame
  /// of views[0] (x right, y down, z forward); further views are fused into it,
  /// as a multi-camera rig or a turntable capture would. At least one.
  std::vector<SceneCamera> views{SceneCamera{}};
  double table_half_size_m = 0.25;   ///< the table is the square |x|, |y| <= this at z = 0
  double depth_noise_m = 0.0;        ///< standard deviation of Gaussian noise along each ray (>= 0)
  std::uint64_t seed = 1;            ///< seeds the noise
  /// One view only: return the image-ordered cloud of views[0] (width x height
  /// pixels, NaN points and normals where a ray hits nothing), as a depth
  /// camera delivers it, instead of the hits alone.
  bool organized = false;
};

/// A generated scene: the cloud in {B} (camera frame of views[0]) plus the facts
/// a test needs to check answers.
struct GeneratedScene {
  Cloud cloud;                       ///< points, outward unit normals, viewpoint = origin
  Eigen::Isometry3d X_BW;            ///< pose of the world frame in {B}
  Eigen::Vector3d table_normal_B;    ///< unit, out of the table (up, towards the sensor)
  double table_offset_m = 0.0;       ///< table plane: table_normal_B . p = table_offset_m
  Eigen::Vector3d object_center_B;   ///< centre of the object's volume in {B}
  /// Object axes in {B}, columns: for a box its x, y, z edges (half extents in
  /// object_half_extents_m); for a cylinder column 2 is its axis.
  Eigen::Matrix3d object_axes_B;
  Eigen::Vector3d object_half_extents_m;   ///< box: half edge lengths; cylinder: (r, r, h/2)
  std::vector<bool> on_object;       ///< per point: true on the object, false on the table (and on no-hit pixels)
};

/// A box standing on the table, its edges along the world axes rotated by
/// yaw_rad about z. By default 5 cm (x) by 10 cm (y) by 12 cm tall: only its
/// narrow side fits in a parallel-jaw gripper's stroke. A box's opposite faces are
/// never both visible from one camera, so the default views are two cameras, in
/// front and to the left and right, that together see both narrow-side faces.
struct BoxOnTableOptions {
  Eigen::Vector3d half_extents_m{0.025, 0.05, 0.06};   ///< half edge lengths (each > 0)
  double yaw_rad = 0.0;                                ///< rotation about the world z axis
  SceneOptions scene = DefaultViews();
  static SceneOptions DefaultViews();
};

/// A cylinder standing on the table (axis along world z). Default: radius 3 cm,
/// 12 cm tall, seen from one camera above and in front (its silhouettes give
/// antipodal pairs).
struct CylinderOnTableOptions {
  double radius_m = 0.03;   ///< > 0
  double height_m = 0.12;   ///< > 0
  SceneOptions scene;
};

/// Ray-casts the scene through every view. Throws std::invalid_argument on a
/// non-positive size or an empty view list. Deterministic for a given seed.
GeneratedScene MakeBoxOnTable(const BoxOnTableOptions& options = {});
GeneratedScene MakeCylinderOnTable(const CylinderOnTableOptions& options = {});

/// "box_on_table" or "cylinder_on_table" with default options; throws
/// std::invalid_argument naming the known scenes on anything else.
GeneratedScene MakeNamedScene(const std::string& name);

/// The names MakeNamedScene() accepts.
std::vector<std::string> NamedScenes();

}  // namespace graspeval::pipeline
