// Internal: the spatial index of the libraries. A hashed uniform grid over 3-D
// points (sorted by cell, open-addressed cell table) for exact k-nearest and
// fixed-radius neighbour queries, processed cell by cell (the 27-cell
// candidate block is gathered once per occupied cell, not once per query),
// and for cell look-ups (the object clusters, the nearest object point).
// Points that fail UsablePoint are left out.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "util/usable_point.hpp"

namespace graspeval::internal {

class PointGrid {
 public:
  /// Where cell boundaries lie. kBoundingBox: at the indexed points' minimum
  /// corner plus multiples of the cell edge (the neighbour queries' layout).
  /// kWorld: at multiples of the cell edge in the points' own frame, so that
  /// the cells of a point set do not move with its extent (the clusters).
  enum class Lattice { kBoundingBox, kWorld };

  /// What the grid is for. kQueries: the neighbour queries (ForEachKnn,
  /// ForEachRadius, Knn) and the cell look-ups; it keeps a single-precision
  /// copy of the points for them. kCells: the cell look-ups only (no copy).
  enum class Use { kQueries, kCells };

  /// Indexes the usable columns of `points`. `cell_m` > 0 is the cell edge;
  /// it is enlarged when the bounding box would need more than 2^21 cells a side.
  /// The neighbour queries need kBoundingBox and kQueries (std::logic_error
  /// otherwise).
  PointGrid(const Eigen::Ref<const Eigen::Matrix3Xd>& points, double cell_m,
            Lattice lattice = Lattice::kBoundingBox, Use use = Use::kQueries);

  /// A cell edge suited to k-nearest queries on surface-like data (about 2 k
  /// points a cell, point-weighted), found from the bounding box and up to two
  /// occupancy measurements.
  static double SuggestKnnCell(const Eigen::Ref<const Eigen::Matrix3Xd>& points, int k);

  /// Neighbour callback: query (input index), neighbour input indices and
  /// squared distances (in no particular order), count.
  using Visitor = std::function<void(Eigen::Index query, const int* ids, const float* d2, int count, int thread)>;

  /// Exact k nearest neighbours (the point itself included) of every indexed
  /// point; fewer than k when the cloud has fewer points. Parallel over cells
  /// (points sorted by cell, so each thread works on a compact region). Per
  /// query: the 3 x 3 x 3 block's cells nearest box first, points within a
  /// guessed radius (the previous query's k-th distance) selected; a bounded
  /// heap and ring search where that guess or the block falls short.
  void ForEachKnn(int k, int num_threads, const Visitor& visit) const;

  /// All indexed points within radius_m of every indexed point (itself included).
  void ForEachRadius(double radius_m, int num_threads, const Visitor& visit) const;

  /// k nearest indexed points of an arbitrary query position, ascending.
  void Knn(const Eigen::Vector3f& q, int k, std::vector<int>* ids, std::vector<float>* d2) const;

  /// Mean, over the indexed points, of the number of points in their cell.
  double PointWeightedOccupancy() const;

  // ---- Cell look-ups (either lattice). Cell coordinates count cells from the
  // grid's first one; points outside the indexed box get coordinates outside
  // [0, dims) and empty cells.

  /// The cell coordinates of a position (int64: any finite position).
  Eigen::Matrix<std::int64_t, 3, 1> CellOf(const Eigen::Vector3d& p) const {
    Eigen::Matrix<std::int64_t, 3, 1> c;
    for (int a = 0; a < 3; ++a) {
      const double x = lattice_ == Lattice::kWorld ? std::floor(p[a] * inv_cell_) - base_[a]
                                                   : std::floor((p[a] - origin_[a]) / cell_);
      c[a] = x < -1e15 ? std::int64_t(-1e15) : x > 1e15 ? std::int64_t(1e15) : std::int64_t(x);
    }
    return c;
  }
  /// Calls f(input index) for every indexed point in the 27 cells around `c`.
  template <typename F>
  void ForEachNear(const Eigen::Matrix<std::int64_t, 3, 1>& c, F&& f) const {
    ForEachNearCell(c, [&](std::int64_t cell) {
      const auto [b, e] = CellRange(cell);
      for (int k = b; k < e; ++k) f(ids_[std::size_t(k)]);
      return true;
    });
  }
  /// Calls f(cell index) for every occupied cell among the 27 around `c`, in
  /// ForEachNear's order; f returns false to stop. False when it was stopped.
  template <typename F>
  bool ForEachNearCell(const Eigen::Matrix<std::int64_t, 3, 1>& c, F&& f) const {
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const std::int64_t cell = Lookup(c.x() + dx, c.y() + dy, c.z() + dz);
          if (cell >= 0 && !f(cell)) return false;
        }
    return true;
  }
  /// Occupied cell `c` (0 <= c < num_cells(), in ascending linear key: z, then
  /// y, then x slowest to fastest): its coordinates and its points.
  Eigen::Matrix<std::int64_t, 3, 1> CellCoords(std::int64_t c) const {
    const std::int64_t key = std::int64_t(cell_keys_[std::size_t(c)]);
    return {key % dims_[0], (key / dims_[0]) % dims_[1], key / (dims_[0] * dims_[1])};
  }
  /// Linear key of occupied cell `c`: ix + dims_x (iy + dims_y iz).
  std::uint64_t CellKey(std::int64_t c) const { return cell_keys_[std::size_t(c)]; }
  std::pair<int, int> CellRange(std::int64_t c) const {
    return {cell_start_[std::size_t(c)], cell_start_[std::size_t(c) + 1]};
  }
  /// Input index of each indexed point, sorted by cell (ascending input index
  /// within a cell).
  const std::vector<int>& ids() const { return ids_; }
  /// Cell index (into CellCoords / CellRange) of cell coordinates, or -1.
  std::int64_t Lookup(std::int64_t ix, std::int64_t iy, std::int64_t iz) const;

  double cell() const { return cell_; }
  /// Cells a side (the indexed box; 1 x 1 x 1 when nothing is indexed).
  Eigen::Matrix<std::int64_t, 3, 1> dims() const { return {dims_[0], dims_[1], dims_[2]}; }
  Eigen::Index num_indexed() const { return Eigen::Index(ids_.size()); }
  Eigen::Index num_cells() const { return Eigen::Index(cell_keys_.size()); }

 private:
  void RequireQueries() const;
  void Gather(std::int64_t ix, std::int64_t iy, std::int64_t iz, int r, std::vector<int>* sorted_ids) const;
  void ExactKnn(const Eigen::Vector3f& q, int k, int start_ring, std::vector<std::pair<float, int>>* out) const;

  double cell_ = 0;
  double inv_cell_ = 0;   // kWorld: 1 / cell_
  Lattice lattice_ = Lattice::kBoundingBox;
  Use use_ = Use::kQueries;
  double base_[3] = {0, 0, 0};  // kWorld: the first cell's coordinates, floor(min / cell)
  Eigen::Vector3d origin_;  // the first cell's minimum corner
  std::int64_t dims_[3] = {1, 1, 1};
  std::vector<float> x_, y_, z_;          // indexed points, sorted by cell
  std::vector<int> ids_;                  // input index of each sorted point
  std::vector<std::uint64_t> cell_keys_;  // occupied cells, ascending
  std::vector<int> cell_start_;           // size cells + 1
  std::vector<int> table_;                // open addressing: cell index or -1
  std::uint64_t table_mask_ = 0;
};

}  // namespace graspeval::internal
