#include "graspeval/collision/scene.hpp"

#include "collision/scene_data.hpp"
#include "util/point_grid.hpp"
#include "util/usable_point.hpp"

#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace graspeval::collision {
namespace {

[[noreturn]] void Fail(const std::string& what) { throw std::invalid_argument(what); }

void ValidateOptions(const SceneOptions& o) {
  if (!std::isfinite(o.octree_resolution_m) || o.octree_resolution_m <= 0.0) {
    Fail("SceneOptions.octree_resolution_m must be finite and > 0");
  }
  if (!std::isfinite(o.grid_cell_m) || o.grid_cell_m <= 0.0) Fail("SceneOptions.grid_cell_m must be finite and > 0");
  if (o.max_grid_cells < 1) Fail("SceneOptions.max_grid_cells must be >= 1");
  if (!std::isfinite(o.plane_inlier_distance_m) || o.plane_inlier_distance_m < 0.0) {
    Fail("SceneOptions.plane_inlier_distance_m must be finite and >= 0");
  }
  if (o.support_plane) {
    const SupportPlane& p = *o.support_plane;
    if (!p.normal.allFinite() || std::abs(p.normal.norm() - 1.0) > 1e-6) {
      Fail("SceneOptions.support_plane.normal must be a unit vector");
    }
    if (!std::isfinite(p.offset_m)) Fail("SceneOptions.support_plane.offset_m must be finite");
  }
}

// The box the points of each cell occupy, in 1/255ths of the cell, rounded
// outwards (a point the index placed in a cell it lies just outside of, by
// rounding, widens its cell's box to the whole cell).
void BuildTightBoxes(PointGrid& g) {
  g.tight.clear();
  const long n_cells = long(g.dims.x()) * g.dims.y() * g.dims.z();
  if (n_cells > PointGrid::kMaxTightCells) return;
  g.tight.assign(size_t(n_cells), {0, 0, 0, 255, 255, 255});
  for (int k = 0; k < g.dims.z(); ++k)
    for (int j = 0; j < g.dims.y(); ++j)
      for (int i = 0; i < g.dims.x(); ++i) {
        const long c = g.CellIndex(i, j, k);
        const std::uint32_t b = g.cell_start[size_t(c)], e = g.cell_start[size_t(c) + 1];
        if (b == e) continue;
        const Eigen::Vector3d corner = g.origin + g.cell * Eigen::Vector3d(i, j, k);
        Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
        Eigen::Vector3d hi = -lo;
        for (std::uint32_t p = b; p < e; ++p) {
          const Eigen::Vector3d f = (g.points[p] - corner) / g.cell * 255.0;
          lo = lo.cwiseMin(f);
          hi = hi.cwiseMax(f);
        }
        std::array<std::uint8_t, 6> t{};
        for (int a = 0; a < 3; ++a) {
          const double l = std::floor(lo[a]), h = std::ceil(hi[a]);
          const bool inside = l >= 0.0 && h <= 255.0;
          t[size_t(a)] = inside ? std::uint8_t(l) : 0;
          t[size_t(a) + 3] = inside ? std::uint8_t(h) : 255;
        }
        g.tight[size_t(c)] = t;
      }
}

// Sorts the points into a dense grid over their bounding box.
void BuildGrid(const std::vector<Eigen::Vector3d>& pts, const std::vector<Eigen::Vector3d>& nrm,
               const SceneOptions& o, PointGrid& g) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (const auto& p : pts) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  double cell = o.grid_cell_m;
  const Eigen::Vector3d span = (hi - lo).cwiseMax(Eigen::Vector3d::Constant(1e-9));
  // Enlarge the cell until the grid fits the cell budget (and an int index).
  for (;;) {
    const Eigen::Vector3d d = (span / cell).array().floor() + 1.0;
    if (d.prod() <= double(o.max_grid_cells) && d.maxCoeff() < 1e6) break;
    cell *= 1.25;
  }
  // The shared point index sorts the points by cell (bounding-box lattice, the
  // same cells as g's); g adds the dense per-cell table its box queries walk.
  const Eigen::Map<const Eigen::Matrix3Xd> P(pts.empty() ? nullptr : pts.front().data(), 3, Eigen::Index(pts.size()));
  using Index = ::graspeval::internal::PointGrid;  // not this file's PointGrid (g's type)
  const Index index(P, cell, Index::Lattice::kBoundingBox, Index::Use::kCells);
  g.cell = index.cell();
  g.origin = lo;
  const Eigen::Matrix<std::int64_t, 3, 1> dims = index.dims();
  for (int a = 0; a < 3; ++a) g.dims[a] = int(dims[a]);
  const long n_cells = long(g.dims.x()) * g.dims.y() * g.dims.z();
  g.cell_start.assign(size_t(n_cells) + 1, 0);
  for (std::int64_t c = 0; c < index.num_cells(); ++c) {
    const auto [b, e] = index.CellRange(c);
    g.cell_start[size_t(index.CellKey(c)) + 1] = std::uint32_t(e - b);
  }
  std::partial_sum(g.cell_start.begin(), g.cell_start.end(), g.cell_start.begin());
  const std::vector<int>& ids = index.ids();
  g.points.resize(ids.size());
  if (!nrm.empty()) g.normals.resize(ids.size());
  for (size_t j = 0; j < ids.size(); ++j) {
    g.points[j] = pts[size_t(ids[j])];
    if (!nrm.empty()) g.normals[j] = nrm[size_t(ids[j])];
  }
  BuildTightBoxes(g);
}

// True if every undirected edge is used as often in one direction as in the
// other (triangles with a repeated vertex ignored): the surface is a cycle and
// bounds a solid whose winding number is well defined.
bool IsClosed(const std::vector<Eigen::Vector3i>& tris) {
  std::vector<std::pair<std::uint64_t, int>> edges;
  edges.reserve(3 * tris.size());
  for (const Eigen::Vector3i& f : tris) {
    if (f[0] == f[1] || f[1] == f[2] || f[2] == f[0]) continue;
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = std::uint32_t(f[e]), b = std::uint32_t(f[(e + 1) % 3]);
      edges.emplace_back((std::uint64_t(std::min(a, b)) << 32) | std::max(a, b), a < b ? 1 : -1);
    }
  }
  if (edges.empty()) return false;
  std::sort(edges.begin(), edges.end());
  for (size_t i = 0; i < edges.size();) {
    int balance = 0;
    size_t j = i;
    for (; j < edges.size() && edges[j].first == edges[i].first; ++j) balance += edges[j].second;
    if (balance != 0) return false;
    i = j;
  }
  return true;
}

// Bins the triangles by their x-y bounding boxes into about one cell per
// triangle, coarsening the grid if long triangles would fill too many cells.
void BuildColumns(const std::vector<Eigen::Vector3d>& v, const std::vector<Eigen::Vector3i>& tris, ColumnGrid& g) {
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const Eigen::Vector3d& p : v) {
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  }
  const Eigen::Vector2d span = (hi - lo).cwiseMax(Eigen::Vector2d::Constant(1e-12));
  const double target_cells = std::clamp(double(tris.size()), 1.0, 4e6);
  double cell = std::sqrt(span.x() * span.y() / target_cells);
  cell = std::max({cell, span.x() / 4096.0, span.y() / 4096.0});
  const std::uint64_t budget = 64 * std::uint64_t(tris.size()) + 1'000'000;
  for (;;) {
    g.origin = lo;
    g.cell = cell;
    g.nx = int(std::floor(span.x() / cell)) + 1;
    g.ny = int(std::floor(span.y() / cell)) + 1;
    std::uint64_t total = 0;
    for (const Eigen::Vector3i& f : tris) {
      const Eigen::Vector2d a = v[f[0]].head<2>(), b = v[f[1]].head<2>(), c = v[f[2]].head<2>();
      const Eigen::Vector2d tl = a.cwiseMin(b).cwiseMin(c), th = a.cwiseMax(b).cwiseMax(c);
      const int i0 = std::clamp(int(std::floor((tl.x() - lo.x()) / cell)), 0, g.nx - 1);
      const int i1 = std::clamp(int(std::floor((th.x() - lo.x()) / cell)), 0, g.nx - 1);
      const int j0 = std::clamp(int(std::floor((tl.y() - lo.y()) / cell)), 0, g.ny - 1);
      const int j1 = std::clamp(int(std::floor((th.y() - lo.y()) / cell)), 0, g.ny - 1);
      total += std::uint64_t(i1 - i0 + 1) * std::uint64_t(j1 - j0 + 1);
    }
    if (total <= budget) break;
    cell *= 2.0;
  }
  std::vector<std::uint32_t> count(size_t(g.nx) * g.ny + 1, 0);
  auto for_cells = [&](const Eigen::Vector3i& f, auto&& fn) {
    const Eigen::Vector2d a = v[f[0]].head<2>(), b = v[f[1]].head<2>(), c = v[f[2]].head<2>();
    const Eigen::Vector2d tl = a.cwiseMin(b).cwiseMin(c), th = a.cwiseMax(b).cwiseMax(c);
    const int i0 = std::clamp(int(std::floor((tl.x() - lo.x()) / g.cell)), 0, g.nx - 1);
    const int i1 = std::clamp(int(std::floor((th.x() - lo.x()) / g.cell)), 0, g.nx - 1);
    const int j0 = std::clamp(int(std::floor((tl.y() - lo.y()) / g.cell)), 0, g.ny - 1);
    const int j1 = std::clamp(int(std::floor((th.y() - lo.y()) / g.cell)), 0, g.ny - 1);
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) fn(size_t(j) * g.nx + i);
    }
  };
  for (const Eigen::Vector3i& f : tris) for_cells(f, [&](size_t c) { ++count[c + 1]; });
  std::partial_sum(count.begin(), count.end(), count.begin());
  g.cell_start = count;
  g.tris.resize(count.back());
  std::vector<std::uint32_t> fill(count.begin(), count.end() - 1);
  for (size_t t = 0; t < tris.size(); ++t) for_cells(tris[t], [&](size_t c) { g.tris[fill[c]++] = std::uint32_t(t); });
}

// Sign (+1 / -1) of the 2-D edge function of the directed edge (i, j) at p,
// i.e. of (b - a) x (p - a). Evaluated on the edge with its lower vertex index
// first and negated for the other direction, so that the two triangles sharing
// an edge see exactly opposite signs; an exact zero is broken as if p were
// moved by (eps, eps^2). 0 only when a and b coincide in x-y.
int EdgeSign(const std::vector<Eigen::Vector3d>& v, int i, int j, const Eigen::Vector3d& p) {
  const bool flip = i > j;
  const Eigen::Vector3d& a = v[flip ? j : i];
  const Eigen::Vector3d& b = v[flip ? i : j];
  const double e = (b.x() - a.x()) * (p.y() - a.y()) - (b.y() - a.y()) * (p.x() - a.x());
  int s = e > 0.0 ? 1 : e < 0.0 ? -1 : 0;
  if (s == 0) {
    const double dy = -(b.y() - a.y()), dx = b.x() - a.x();
    s = dy > 0.0 ? 1 : dy < 0.0 ? -1 : dx > 0.0 ? 1 : dx < 0.0 ? -1 : 0;
  }
  return flip ? -s : s;
}

}  // namespace

bool SceneData::ContainsPoint(const Eigen::Vector3d& p) const {
  if (!is_mesh || !closed || !p.allFinite()) return false;
  const ColumnGrid& g = columns;
  const double fx = (p.x() - g.origin.x()) / g.cell, fy = (p.y() - g.origin.y()) / g.cell;
  if (!(fx >= 0.0 && fy >= 0.0 && fx < g.nx && fy < g.ny)) return false;
  const size_t c = size_t(int(fy)) * g.nx + size_t(int(fx));
  int winding = 0;
  for (std::uint32_t k = g.cell_start[c]; k < g.cell_start[c + 1]; ++k) {
    const Eigen::Vector3i& f = triangles[g.tris[k]];
    if (f[0] == f[1] || f[1] == f[2] || f[2] == f[0]) continue;
    const int s0 = EdgeSign(vertices, f[1], f[2], p);  // opposite vertex 0
    const int s1 = EdgeSign(vertices, f[2], f[0], p);
    const int s2 = EdgeSign(vertices, f[0], f[1], p);
    if (s0 == 0 || s0 != s1 || s1 != s2) continue;  // p's column misses the triangle
    // Height of the triangle above p (barycentric interpolation in x-y).
    const Eigen::Vector3d &a = vertices[f[0]], &b = vertices[f[1]], &cc = vertices[f[2]];
    auto area = [&](const Eigen::Vector3d& u, const Eigen::Vector3d& w) {
      return (w.x() - u.x()) * (p.y() - u.y()) - (w.y() - u.y()) * (p.x() - u.x());
    };
    const double w0 = area(b, cc), w1 = area(cc, a), w2 = area(a, b), sum = w0 + w1 + w2;
    const double z = std::abs(sum) > 0.0 ? (w0 * a.z() + w1 * b.z() + w2 * cc.z()) / sum
                                         : std::max({a.z(), b.z(), cc.z()});
    if (z > p.z()) winding += s0;
  }
  return winding != 0;
}

Scene Scene::FromCloud(const Cloud& cloud, const SceneOptions& options) {
  ValidateOptions(options);
  const bool with_normals = cloud.normals.cols() > 0;
  if (with_normals && cloud.normals.cols() != cloud.points.cols()) {
    Fail("cloud.normals must have as many columns as cloud.points (" + std::to_string(cloud.normals.cols()) +
         " vs " + std::to_string(cloud.points.cols()) + ")");
  }
  if (cloud.points.cols() > std::numeric_limits<std::int32_t>::max()) Fail("cloud has too many points");
  auto data = std::make_shared<SceneData>();
  data->is_mesh = false;
  data->plane = options.support_plane;
  data->plane_band_m = options.plane_inlier_distance_m;
  data->has_normals = with_normals;
  std::vector<Eigen::Vector3d> pts, nrm;
  pts.reserve(cloud.points.cols());
  if (with_normals) nrm.reserve(cloud.points.cols());
  long finite = 0;
  for (Eigen::Index i = 0; i < cloud.points.cols(); ++i) {
    const Eigen::Vector3d p = cloud.points.col(i);
    if (!internal::UsablePoint(p)) continue;  // NaN, or beyond any sensor's range
    ++finite;
    if (options.support_plane &&
        options.support_plane->OnOrBelow(p, options.plane_inlier_distance_m)) {
      continue;  // on or below the plane: the half-space stands for it
    }
    pts.push_back(p);
    if (with_normals) {
      Eigen::Vector3d n = cloud.normals.col(i);
      const double len = n.norm();
      if (std::isfinite(len) && len > 1e-12) n /= len;
      else n.setConstant(std::numeric_limits<double>::quiet_NaN());
      nrm.push_back(n);
    }
  }
  if (finite == 0) Fail("cloud has no usable point (finite, within 1e9 m)");
  BuildGrid(pts, nrm, options, data->grid);
  if (options.build_octree && !pts.empty()) {
    auto tree = std::make_shared<octomap::OcTree>(options.octree_resolution_m);
    for (const auto& p : pts) tree->updateNode(octomap::point3d(float(p.x()), float(p.y()), float(p.z())), true, true);
    tree->updateInnerOccupancy();
    data->octree_leaves = long(tree->getNumLeafNodes());
    data->octree = std::make_shared<fcl::OcTreed>(std::shared_ptr<const octomap::OcTree>(tree));
  }
  return Scene(std::move(data));
}

Scene Scene::FromMesh(const Mesh& mesh, const SceneOptions& options) {
  ValidateOptions(options);
  if (mesh.num_vertices() == 0 || mesh.num_triangles() == 0) Fail("mesh must have vertices and triangles");
  if (!mesh.vertices.allFinite()) Fail("mesh.vertices must be finite");
  if (mesh.triangles.minCoeff() < 0 || mesh.triangles.maxCoeff() >= mesh.num_vertices()) {
    Fail("mesh.triangles index a vertex out of range");
  }
  auto data = std::make_shared<SceneData>();
  data->is_mesh = true;
  data->plane = options.support_plane;
  data->plane_band_m = options.plane_inlier_distance_m;
  for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) data->vertices.push_back(mesh.vertices.col(i));
  std::vector<fcl::Triangle> tris;
  for (Eigen::Index t = 0; t < mesh.num_triangles(); ++t) {
    const Eigen::Vector3i f = mesh.triangles.col(t);
    data->triangles.push_back(f);
    tris.emplace_back(f[0], f[1], f[2]);
    const Eigen::Vector3d n = (data->vertices[f[1]] - data->vertices[f[0]]).cross(data->vertices[f[2]] - data->vertices[f[0]]);
    const double len = n.norm();
    data->face_normals.push_back(len > 0.0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero());
  }
  data->bvh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  data->bvh->beginModel(int(tris.size()), int(data->vertices.size()));
  data->bvh->addSubModel(data->vertices, tris);
  data->bvh->endModel();
  data->bvh->computeLocalAABB();
  data->closed = IsClosed(data->triangles);
  if (data->closed) BuildColumns(data->vertices, data->triangles, data->columns);
  return Scene(std::move(data));
}

bool Scene::is_mesh() const { return data_->is_mesh; }
bool Scene::is_closed_mesh() const { return data_->closed; }
bool Scene::ContainsPoint(const Eigen::Vector3d& p_B) const { return data_->ContainsPoint(p_B); }
bool Scene::has_octree() const { return data_->octree != nullptr; }
bool Scene::has_normals() const { return data_->has_normals; }
const std::optional<SupportPlane>& Scene::support_plane() const { return data_->plane; }
double Scene::plane_inlier_distance_m() const { return data_->plane_band_m; }
long Scene::num_object_points() const { return long(data_->grid.points.size()); }
long Scene::num_octree_leaves() const { return data_->octree_leaves; }
double Scene::grid_cell_m() const { return data_->grid.cell; }

}  // namespace graspeval::collision
