// The scene the grippers are checked against: built once from a cloud or a
// mesh, immutable afterwards and safe to share between threads (copies share
// the same data).
//
// A cloud scene holds
//  - a uniform dense grid of the object points with their outward normals
//    (the point index used by the collision checks and the contact search),
//  - an octree of the object points (octomap::OcTree wrapped as fcl::OcTree),
//    used when GeometryOptions asks for FCL checks,
// a mesh scene holds the triangles (for exact contacts) and an FCL BVH
// (OBBRSS) of them. Either may have a support plane, an FCL half-space.
// Everything is in the cloud/object frame {B}, in metres.
#pragma once

#include "graspeval/cloud.hpp"
#include "graspeval/mesh.hpp"
#include "graspeval/support_plane.hpp"

#include <Eigen/Core>

#include <memory>
#include <optional>

namespace graspeval::collision {

/// The support plane {p : n . p = d} (graspeval/support_plane.hpp).
using SupportPlane = graspeval::SupportPlane;

struct SceneOptions {
  /// Leaf size of the octree built from a cloud, metres, > 0.
  double octree_resolution_m = 0.005;
  /// Build the octree at all (it is only used by FCL-backed checks).
  bool build_octree = true;
  /// Cell edge of the point grid, metres, > 0. It is enlarged automatically
  /// when the cloud's bounding box would need more than max_grid_cells cells.
  double grid_cell_m = 0.02;
  /// Upper bound on the number of grid cells (memory: 4 bytes a cell), >= 1.
  long max_grid_cells = 8'000'000;
  /// Support plane (from the perception stage), if any.
  std::optional<SupportPlane> support_plane;
  /// Cloud points at most this high above the support plane (or below it)
  /// belong to the plane, not to the object; metres, >= 0. Ignored without a
  /// plane. The Evaluator's sampler and object clusters use the same band
  /// (Scene::plane_inlier_distance_m).
  double plane_inlier_distance_m = 0.005;
};

class SceneData;  // internal

class Scene {
 public:
  /// A scene from a cloud in {B}. Points that are not finite or lie beyond
  /// 1e9 m on an axis (no sensor's reading: the rule of every spatial index)
  /// are left out; points whose normal is NaN are kept for collisions.
  /// Normals, when present, are the perception stage's OUTWARD normals.
  /// Throws std::invalid_argument on bad options (naming the field),
  /// mismatched normals, or a cloud without any usable point.
  static Scene FromCloud(const Cloud& cloud, const SceneOptions& options = {});

  /// A scene from a closed or open triangle mesh in {B} (triangles counter-
  /// clockwise seen from outside). Throws std::invalid_argument on bad options,
  /// an empty mesh or out-of-range indices.
  static Scene FromMesh(const Mesh& mesh, const SceneOptions& options = {});

  bool is_mesh() const;
  /// Mesh scenes: every edge is shared by as many triangles in one direction
  /// as in the other, so the mesh bounds a solid (then boxes wholly inside it
  /// count as collisions).
  bool is_closed_mesh() const;
  /// Closed mesh scenes: true if p_B (in {B}) is inside the solid, by the
  /// winding number of the surface around p_B (a ray cast along +z with
  /// consistent tie-breaking on shared edges). False for open meshes and
  /// cloud scenes; a point on the surface may go either way.
  bool ContainsPoint(const Eigen::Vector3d& p_B) const;
  bool has_octree() const;
  bool has_normals() const;               ///< cloud scenes: normals were given
  const std::optional<SupportPlane>& support_plane() const;
  /// The plane band the scene was built with (SceneOptions::plane_inlier_distance_m).
  double plane_inlier_distance_m() const;
  long num_object_points() const;         ///< cloud scenes: usable points not on the plane
  long num_octree_leaves() const;         ///< 0 without an octree
  double grid_cell_m() const;             ///< the cell edge actually used

  const SceneData& data() const { return *data_; }  ///< internal

 private:
  explicit Scene(std::shared_ptr<const SceneData> data) : data_(std::move(data)) {}
  std::shared_ptr<const SceneData> data_;
};

}  // namespace graspeval::collision
