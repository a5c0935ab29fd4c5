// Internal: a hashed uniform grid over 3-D points for exact k-nearest and
// fixed-radius neighbour queries, processed cell by cell (the 27-cell
// candidate block is gathered once per occupied cell, not once per query).
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Core>

namespace graspeval::perception::internal {

/// Coordinates beyond this many metres are treated like non-finite ones by the
/// grid and the normal estimation: no sensor or model produces them (a corrupt
/// file does), and squared distances between such points would overflow the
/// grid's single-precision arithmetic.
inline constexpr double kMaxCoordinateM = 1e9;

/// Finite and within kMaxCoordinateM on every axis.
inline bool UsablePoint(const Eigen::Vector3d& p) {
  return std::abs(p.x()) <= kMaxCoordinateM && std::abs(p.y()) <= kMaxCoordinateM &&
         std::abs(p.z()) <= kMaxCoordinateM;
}

class PointGrid {
 public:
  /// Indexes the finite columns of `points`. `cell_m` > 0 is the cell edge;
  /// it is enlarged when the bounding box would need more than 2^21 cells a side.
  PointGrid(const Eigen::Ref<const Eigen::Matrix3Xd>& points, double cell_m);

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

  double cell() const { return cell_; }
  Eigen::Index num_indexed() const { return Eigen::Index(ids_.size()); }
  Eigen::Index num_cells() const { return Eigen::Index(cell_keys_.size()); }

 private:
  std::int64_t Lookup(std::int64_t ix, std::int64_t iy, std::int64_t iz) const;  // cell index or -1
  void Gather(std::int64_t ix, std::int64_t iy, std::int64_t iz, int r, std::vector<int>* sorted_ids) const;
  void ExactKnn(const Eigen::Vector3f& q, int k, int start_ring, std::vector<std::pair<float, int>>* out) const;

  double cell_ = 0;
  Eigen::Vector3d origin_;
  std::int64_t dims_[3] = {1, 1, 1};
  std::vector<float> x_, y_, z_;          // indexed points, sorted by cell
  std::vector<int> ids_;                  // input index of each sorted point
  std::vector<std::uint64_t> cell_keys_;  // occupied cells, ascending
  std::vector<int> cell_start_;           // size cells + 1
  std::vector<int> table_;                // open addressing: cell index or -1
  std::uint64_t table_mask_ = 0;
};

}  // namespace graspeval::perception::internal
