// Internal representation of a collision::Scene (not installed).
#pragma once

#include "graspeval/collision/gripper.hpp"
#include "graspeval/collision/scene.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/octree/octree.h>
#include <fcl/math/bv/OBBRSS.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

namespace graspeval::collision {

/// The object points in the cells of the shared point index
/// (util/point_grid.hpp, bounding-box lattice), with a dense per-cell table
/// over the bounding box for the box queries: points are stored sorted by cell
/// (CSR), so a cell's points are contiguous.
struct PointGrid {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  ///< min corner
  double cell = 0.02;
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();
  std::vector<std::uint32_t> cell_start;  ///< size num_cells + 1
  std::vector<Eigen::Vector3d> points;    ///< sorted by cell, {B}
  std::vector<Eigen::Vector3d> normals;   ///< outward, NaN when unknown; empty without normals
  /// Per cell, the box its points occupy within it, in 1/255ths of the cell
  /// from its min corner (lo x, y, z, hi x, y, z; rounded outwards), so that
  /// the box queries skip a cell whose points all miss the box although the
  /// cell meets it (a surface crossing a cell fills a thin slab of it). Empty
  /// (every cell taken whole) when the table would exceed kMaxTightCells.
  std::vector<std::array<std::uint8_t, 6>> tight;
  static constexpr long kMaxTightCells = 4'000'000;  // 24 MB

  long CellIndex(int i, int j, int k) const {
    return (long(k) * dims.y() + j) * dims.x() + i;
  }
};

/// Triangles of a mesh binned by their footprint in the x-y plane, for the
/// point-in-mesh test: a ray from a point along +z only meets the triangles of
/// the column holding the point.
struct ColumnGrid {
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();  ///< min corner (x, y)
  double cell = 1.0;
  int nx = 0, ny = 0;
  std::vector<std::uint32_t> cell_start;  ///< size nx * ny + 1
  std::vector<std::uint32_t> tris;        ///< triangle indices, sorted by cell
};

class SceneData {
 public:
  bool is_mesh = false;
  std::optional<SupportPlane> plane;
  double plane_band_m = 0.0;  // SceneOptions::plane_inlier_distance_m

  // Cloud scenes.
  PointGrid grid;
  bool has_normals = false;
  std::shared_ptr<fcl::OcTreed> octree;
  long octree_leaves = 0;

  // Mesh scenes.
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;
  std::vector<Eigen::Vector3d> face_normals;  ///< outward unit (zero for degenerate faces)
  std::shared_ptr<fcl::BVHModel<fcl::OBBRSSd>> bvh;
  /// Every directed edge has exactly one opposite twin: the mesh bounds a
  /// solid, and ContainsPoint is meaningful.
  bool closed = false;
  ColumnGrid columns;  ///< built for closed meshes only

  /// Closed meshes: true if p lies inside the solid (winding number of the
  /// surface around p is nonzero). Points on the surface may go either way.
  /// Always false for open meshes and cloud scenes.
  bool ContainsPoint(const Eigen::Vector3d& p) const;
};

/// Calls f(point_index, q) for each grid point inside `box` (q = the point in
/// the box frame, R^T (p - c)); f returns false to stop. Returns false if it
/// was stopped. Cells wholly outside the box are skipped.
template <typename F>
bool ForEachPointInBox(const PointGrid& g, const OrientedBox& box, F&& f) {
  if (g.points.empty()) return true;
  const Eigen::Matrix3d& R = box.R;
  const Eigen::Vector3d& h = box.half_extents;
  // Extent of the box along the world axes.
  const Eigen::Vector3d ext = R.cwiseAbs() * h;
  const Eigen::Vector3d lo = (box.center - ext - g.origin) / g.cell;
  const Eigen::Vector3d hi = (box.center + ext - g.origin) / g.cell;
  int i0[3], i1[3];
  for (int a = 0; a < 3; ++a) {
    if (!(hi[a] >= 0.0) || !(lo[a] < g.dims[a])) return true;
    i0[a] = std::max(0, int(std::floor(lo[a])));
    i1[a] = std::min(g.dims[a] - 1, int(std::floor(hi[a])));
  }
  const double e = 0.5 * g.cell;
  // Radius of a cell projected on each box axis.
  const Eigen::Matrix3d absR_T = R.cwiseAbs().transpose();
  const Eigen::Vector3d cell_r = e * absR_T.rowwise().sum();
  // The point test's axis order: thinnest half extent first.
  int order[3] = {0, 1, 2};
  std::sort(order, order + 3, [&](int a, int b) { return h[a] < h[b]; });
  const Eigen::Vector3d axis0 = R.col(order[0]), axis1 = R.col(order[1]), axis2 = R.col(order[2]);
  const double h0 = h[order[0]], h1 = h[order[1]], h2 = h[order[2]];
  // Rounding slack of the tight boxes (they are rounded outwards already).
  const Eigen::Vector3d slack = Eigen::Vector3d::Constant(1e-9 * (1.0 + g.cell));
  for (int k = i0[2]; k <= i1[2]; ++k) {
    for (int j = i0[1]; j <= i1[1]; ++j) {
      const long row = g.CellIndex(0, j, k);
      // The row's cells i0..i1 hold points [cell_start[row + i0], cell_start[row + i1 + 1]):
      // an empty run is skipped with two loads.
      if (g.cell_start[row + i0[0]] == g.cell_start[row + i1[0] + 1]) continue;
      for (int i = i0[0]; i <= i1[0]; ++i) {
        const long c = row + i;
        const std::uint32_t b = g.cell_start[c], en = g.cell_start[c + 1];
        if (b == en) continue;
        if (g.tight.empty()) {
          const Eigen::Vector3d cc = g.origin + g.cell * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
          const Eigen::Vector3d q = R.transpose() * (cc - box.center);
          if ((q.cwiseAbs() - cell_r - h).maxCoeff() > 0.0) continue;  // separated on a box axis
        } else {
          // The points' box within the cell: separated on a world axis, or on a box axis.
          const std::array<std::uint8_t, 6>& t = g.tight[static_cast<size_t>(c)];
          const Eigen::Vector3d corner = g.origin + g.cell * Eigen::Vector3d(i, j, k);
          const Eigen::Vector3d tlo(t[0], t[1], t[2]), thi(t[3], t[4], t[5]);
          const Eigen::Vector3d tc = corner + (0.5 * g.cell / 255.0) * (tlo + thi);
          const Eigen::Vector3d th = (0.5 * g.cell / 255.0) * (thi - tlo) + slack;
          if (((tc - box.center).cwiseAbs() - th - ext).maxCoeff() > 0.0) continue;
          const Eigen::Vector3d q = R.transpose() * (tc - box.center);
          if ((q.cwiseAbs() - absR_T * th - h).maxCoeff() > 0.0) continue;
        }
        for (std::uint32_t p = b; p < en; ++p) {
          // The box's thinnest axis first: most points near a box miss it there.
          const Eigen::Vector3d d = g.points[p] - box.center;
          const double q0 = axis0.dot(d);
          if (!(std::abs(q0) <= h0)) continue;
          const double q1 = axis1.dot(d);
          if (!(std::abs(q1) <= h1)) continue;
          const double q2 = axis2.dot(d);
          if (!(std::abs(q2) <= h2)) continue;
          Eigen::Vector3d qp;
          qp[order[0]] = q0;
          qp[order[1]] = q1;
          qp[order[2]] = q2;
          if (!f(p, qp)) return false;
        }
      }
    }
  }
  return true;
}

/// True if any grid point lies inside the box.
inline bool AnyPointInBox(const PointGrid& g, const OrientedBox& box) {
  return !ForEachPointInBox(g, box, [](std::uint32_t, const Eigen::Vector3d&) { return false; });
}

/// fcl transform of a box pose.
inline fcl::Transform3d FclPose(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  fcl::Transform3d X = fcl::Transform3d::Identity();
  X.linear() = R;
  X.translation() = t;
  return X;
}

}  // namespace graspeval::collision
