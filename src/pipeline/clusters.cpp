#include "pipeline/clusters.hpp"

#include <algorithm>
#include <cstdint>

namespace graspeval::pipeline::internal {

ObjectClusters ClusterObjects(PointsView points, const std::optional<SupportPlane>& plane,
                              double plane_band_m, double tolerance_m) {
  ObjectClusters out;
  Eigen::Matrix3Xd object(3, points.cols());
  out.input_index.reserve(static_cast<size_t>(points.cols()));
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    const Eigen::Vector3d p = points.col(i);
    if (!p.allFinite()) continue;
    if (plane && plane->OnOrBelow(p, plane_band_m)) continue;
    object.col(static_cast<Eigen::Index>(out.input_index.size())) = p;
    out.input_index.push_back(static_cast<int>(i));
  }
  object.conservativeResize(3, static_cast<Eigen::Index>(out.input_index.size()));
  auto grid = std::make_shared<const PointGrid>(object, tolerance_m, PointGrid::Lattice::kWorld, PointGrid::Use::kCells);
  // Connected components of occupied cells (26-neighbourhood), labelled in the
  // order of the cells' coordinates (x, then y, then z): deterministic labels
  // that do not depend on the grid's own cell order.
  using Coords = Eigen::Matrix<std::int64_t, 3, 1>;
  const std::int64_t num_cells = grid->num_cells();
  std::vector<Coords> coords(static_cast<size_t>(num_cells));
  for (std::int64_t c = 0; c < num_cells; ++c) coords[static_cast<size_t>(c)] = grid->CellCoords(c);
  std::vector<std::int64_t> order(static_cast<size_t>(num_cells));
  for (std::int64_t c = 0; c < num_cells; ++c) order[static_cast<size_t>(c)] = c;
  std::sort(order.begin(), order.end(), [&](std::int64_t a, std::int64_t b) {
    const Coords& ca = coords[static_cast<size_t>(a)];
    const Coords& cb = coords[static_cast<size_t>(b)];
    return std::lexicographical_compare(ca.data(), ca.data() + 3, cb.data(), cb.data() + 3);
  });
  std::vector<int> cell_label(static_cast<size_t>(num_cells), -1);
  int num_labels = 0;
  std::vector<std::int64_t> stack;
  for (const std::int64_t start : order) {
    if (cell_label[static_cast<size_t>(start)] >= 0) continue;
    const int label = num_labels++;
    cell_label[static_cast<size_t>(start)] = label;
    stack.assign(1, start);
    while (!stack.empty()) {
      const Coords cell = coords[static_cast<size_t>(stack.back())];
      stack.pop_back();
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            const std::int64_t n = grid->Lookup(cell.x() + dx, cell.y() + dy, cell.z() + dz);
            if (n < 0 || cell_label[static_cast<size_t>(n)] >= 0) continue;
            cell_label[static_cast<size_t>(n)] = label;
            stack.push_back(n);
          }
    }
  }
  std::vector<Eigen::Vector3d> sums(static_cast<size_t>(num_labels), Eigen::Vector3d::Zero());
  out.counts.assign(static_cast<size_t>(num_labels), 0);
  out.cluster_of_point.assign(static_cast<size_t>(object.cols()), -1);
  for (const std::int64_t c : order) {
    const int label = cell_label[static_cast<size_t>(c)];
    const auto [b, e] = grid->CellRange(c);
    for (int s = b; s < e; ++s) {
      const int j = grid->ids()[static_cast<size_t>(s)];
      out.cluster_of_point[static_cast<size_t>(j)] = label;
      sums[static_cast<size_t>(label)] += object.col(j);
      ++out.counts[static_cast<size_t>(label)];
    }
  }
  out.centroids.resize(static_cast<size_t>(num_labels));
  for (int l = 0; l < num_labels; ++l)
    out.centroids[static_cast<size_t>(l)] =
        sums[static_cast<size_t>(l)] / out.counts[static_cast<size_t>(l)];
  out.cluster_of_input.assign(static_cast<size_t>(points.cols()), -1);
  for (size_t j = 0; j < out.input_index.size(); ++j)
    out.cluster_of_input[static_cast<size_t>(out.input_index[j])] = out.cluster_of_point[j];
  out.object_points = std::move(object);
  out.grid = std::move(grid);
  return out;
}

}  // namespace graspeval::pipeline::internal
