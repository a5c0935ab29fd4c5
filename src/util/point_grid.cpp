#include "util/point_grid.hpp"
#include "util/radix_sort.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace graspeval::internal {

namespace {

inline std::uint64_t Hash(std::uint64_t key) { return key * 0x9E3779B97F4A7C15ull; }

}  // namespace

PointGrid::PointGrid(const Eigen::Ref<const Eigen::Matrix3Xd>& points, double cell_m, Lattice lattice,
                     Use use)
    : lattice_(lattice), use_(use) {
  if (!(cell_m > 0) || !std::isfinite(cell_m)) throw std::invalid_argument("PointGrid: cell must be positive");
  std::vector<int> valid;
  valid.reserve(std::size_t(points.cols()));
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    if (!UsablePoint(points.col(i))) continue;
    valid.push_back(int(i));
    lo = lo.cwiseMin(points.col(i));
    hi = hi.cwiseMax(points.col(i));
  }
  if (valid.empty()) { cell_ = cell_m; inv_cell_ = 1.0 / cell_; origin_.setZero(); cell_start_.push_back(0); return; }
  const double max_extent = (hi - lo).maxCoeff();
  cell_ = std::max(cell_m, max_extent / double(1 << 20));
  inv_cell_ = 1.0 / cell_;
  const bool world = lattice_ == Lattice::kWorld;
  for (int a = 0; a < 3; ++a) {
    if (world) {
      base_[a] = std::floor(lo[a] * inv_cell_);
      origin_[a] = base_[a] * cell_;
      dims_[a] = std::int64_t(std::floor(hi[a] * inv_cell_) - base_[a]) + 1;
    } else {
      origin_[a] = lo[a];
      dims_[a] = std::int64_t(std::floor((hi[a] - lo[a]) / cell_)) + 1;
    }
  }
  std::vector<std::uint64_t> keys(valid.size());
  for (std::size_t j = 0; j < valid.size(); ++j) {
    const Eigen::Vector3d p = points.col(valid[j]);
    std::int64_t c[3];
    for (int a = 0; a < 3; ++a) {
      const std::int64_t x = world ? std::int64_t(std::floor(p[a] * inv_cell_) - base_[a]) : std::int64_t((p[a] - lo[a]) / cell_);
      c[a] = std::min<std::int64_t>(dims_[a] - 1, x);
    }
    keys[j] = std::uint64_t(c[0] + dims_[0] * (c[1] + dims_[1] * c[2]));
  }
  RadixSort(&keys, &valid, std::uint64_t(dims_[0] * dims_[1] * dims_[2]));
  const std::size_t n = valid.size();
  ids_ = valid;
  if (use_ == Use::kQueries) {
    x_.resize(n); y_.resize(n); z_.resize(n);
    for (std::size_t j = 0; j < n; ++j) {
      x_[j] = float(points(0, valid[j]) - origin_.x());
      y_[j] = float(points(1, valid[j]) - origin_.y());
      z_[j] = float(points(2, valid[j]) - origin_.z());
    }
  }
  for (std::size_t j = 0; j < n; ++j) {
    if (j == 0 || keys[j] != keys[j - 1]) {
      cell_keys_.push_back(keys[j]);
      cell_start_.push_back(int(j));
    }
  }
  cell_start_.push_back(int(n));
  std::size_t size = 16;
  while (size < 2 * cell_keys_.size()) size *= 2;
  table_.assign(size, -1);
  table_mask_ = size - 1;
  for (std::size_t c = 0; c < cell_keys_.size(); ++c) {
    std::uint64_t h = Hash(cell_keys_[c]) >> 20 & table_mask_;
    while (table_[h] >= 0) h = (h + 1) & table_mask_;
    table_[h] = int(c);
  }
}

double PointGrid::SuggestKnnCell(const Eigen::Ref<const Eigen::Matrix3Xd>& points, int k) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  Eigen::Index n = 0;
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    if (!UsablePoint(points.col(i))) continue;
    lo = lo.cwiseMin(points.col(i));
    hi = hi.cwiseMax(points.col(i));
    ++n;
  }
  if (n < 2) return 1.0;
  Eigen::Vector3d e = (hi - lo).cwiseMax(1e-9);
  std::sort(e.data(), e.data() + 3);
  // Surface assumption: the points cover about the area of the two largest extents.
  // About 2k points a cell: the k-th neighbour then lies inside the 3 x 3 x 3 block
  // for nearly every query even where a sensor's density drops, and the search
  // visits only the block cells nearer than the k-th distance.
  const double target = std::max(2.0, 2.0 * k);
  double h = std::sqrt(target * e[1] * e[2] / double(n));
  for (int iter = 0; iter < 2; ++iter) {
    PointGrid g(points, h);
    // Point-weighted occupancy (the cell size a typical point sees): robust to
    // the density range of a sensor scene, near floor versus far wall.
    const double m = g.PointWeightedOccupancy();
    if (m > 0.5 * target && m < 2.0 * target) break;
    // Occupancy grows like h^2 on surfaces.
    h *= std::clamp(std::sqrt(target / m), 0.25, 4.0);
  }
  return h;
}

double PointGrid::PointWeightedOccupancy() const {
  double s = 0;
  for (std::size_t c = 0; c + 1 < cell_start_.size(); ++c) {
    const double m = cell_start_[c + 1] - cell_start_[c];
    s += m * m;
  }
  return ids_.empty() ? 0.0 : s / double(ids_.size());
}

void PointGrid::RequireQueries() const {
  if (use_ != Use::kQueries || lattice_ != Lattice::kBoundingBox)
    throw std::logic_error("PointGrid: neighbour queries need a kBoundingBox grid built for kQueries");
}

std::int64_t PointGrid::Lookup(std::int64_t ix, std::int64_t iy, std::int64_t iz) const {
  if (ix < 0 || iy < 0 || iz < 0 || ix >= dims_[0] || iy >= dims_[1] || iz >= dims_[2] || table_.empty()) return -1;
  const std::uint64_t key = std::uint64_t(ix + dims_[0] * (iy + dims_[1] * iz));
  std::uint64_t h = Hash(key) >> 20 & table_mask_;
  while (true) {
    const int c = table_[h];
    if (c < 0) return -1;
    if (cell_keys_[std::size_t(c)] == key) return c;
    h = (h + 1) & table_mask_;
  }
}

void PointGrid::Gather(std::int64_t ix, std::int64_t iy, std::int64_t iz, int r, std::vector<int>* out) const {
  out->clear();
  const std::int64_t side = 2 * r + 1;
  if (side * side * side > 4 * std::int64_t(cell_keys_.size()) + 64) {
    // Large block: scan the occupied cells instead of the box.
    for (std::size_t c = 0; c < cell_keys_.size(); ++c) {
      const std::int64_t key = std::int64_t(cell_keys_[c]);
      const std::int64_t cx = key % dims_[0], cy = (key / dims_[0]) % dims_[1], cz = key / (dims_[0] * dims_[1]);
      if (std::abs(cx - ix) <= r && std::abs(cy - iy) <= r && std::abs(cz - iz) <= r)
        for (int j = cell_start_[c]; j < cell_start_[c + 1]; ++j) out->push_back(j);
    }
    return;
  }
  for (std::int64_t dz = -r; dz <= r; ++dz)
    for (std::int64_t dy = -r; dy <= r; ++dy)
      for (std::int64_t dx = -r; dx <= r; ++dx) {
        const std::int64_t c = Lookup(ix + dx, iy + dy, iz + dz);
        if (c < 0) continue;
        for (int j = cell_start_[std::size_t(c)]; j < cell_start_[std::size_t(c) + 1]; ++j) out->push_back(j);
      }
}

void PointGrid::ExactKnn(const Eigen::Vector3f& q, int k, int ring, std::vector<std::pair<float, int>>* out) const {
  const std::int64_t ix = std::int64_t(std::floor(q.x() / cell_));
  const std::int64_t iy = std::int64_t(std::floor(q.y() / cell_));
  const std::int64_t iz = std::int64_t(std::floor(q.z() / cell_));
  std::vector<int> cand;
  const int n = int(ids_.size());
  const int kk = std::min(k, n);
  for (int r = ring;; ++r) {
    Gather(ix, iy, iz, r, &cand);
    out->clear();
    for (int j : cand) {
      const float dx = x_[std::size_t(j)] - q.x(), dy = y_[std::size_t(j)] - q.y(), dz = z_[std::size_t(j)] - q.z();
      out->emplace_back(dx * dx + dy * dy + dz * dz, j);
    }
    const bool all = int(cand.size()) == n;
    if (int(out->size()) >= kk) {
      std::nth_element(out->begin(), out->begin() + (kk - 1), out->end());
      const float kth = (*out)[std::size_t(kk - 1)].first;
      // Points outside the block are farther than the distance to the block's faces.
      float bound = std::numeric_limits<float>::infinity();
      const float qc[3] = {q.x(), q.y(), q.z()};
      const std::int64_t ic[3] = {ix, iy, iz};
      for (int a = 0; a < 3; ++a) {
        const float lo = float((ic[a] - r) * cell_), hi = float((ic[a] + r + 1) * cell_);
        bound = std::min({bound, qc[a] - lo, hi - qc[a]});
      }
      if (all || kth <= bound * bound) {
        out->resize(std::size_t(kk));
        std::sort(out->begin(), out->end());
        return;
      }
    }
    if (all) { std::sort(out->begin(), out->end()); return; }
  }
}

void PointGrid::Knn(const Eigen::Vector3f& q_world, int k, std::vector<int>* ids, std::vector<float>* d2) const {
  RequireQueries();
  ids->clear();
  d2->clear();
  if (ids_.empty() || k <= 0) return;
  const Eigen::Vector3f q = q_world - origin_.cast<float>();
  std::vector<std::pair<float, int>> out;
  ExactKnn(q, k, 1, &out);
  for (const auto& [d, j] : out) { ids->push_back(ids_[std::size_t(j)]); d2->push_back(d); }
}

namespace {

// Max-heap of (squared distance, sorted index) holding the k best so far.
class BoundedMaxHeap {
 public:
  explicit BoundedMaxHeap(int k) : k_(k) { items_.reserve(std::size_t(k)); }
  void Clear() { items_.clear(); }
  bool Full() const { return int(items_.size()) == k_; }
  float Top() const { return items_.front().first; }
  int size() const { return int(items_.size()); }
  const std::pair<float, int>& operator[](int i) const { return items_[std::size_t(i)]; }
  void Offer(float d2, int j) {
    if (!Full()) {
      items_.emplace_back(d2, j);
      std::push_heap(items_.begin(), items_.end());
    } else if (std::make_pair(d2, j) < items_.front()) {
      ReplaceTop(d2, j);
    }
  }

 private:
  void ReplaceTop(float d2, int j) {
    const std::pair<float, int> item(d2, j);
    const int n = int(items_.size());
    int i = 0;
    while (true) {
      int child = 2 * i + 1;
      if (child >= n) break;
      if (child + 1 < n && items_[std::size_t(child)] < items_[std::size_t(child + 1)]) ++child;
      if (!(item < items_[std::size_t(child)])) break;
      items_[std::size_t(i)] = items_[std::size_t(child)];
      i = child;
    }
    items_[std::size_t(i)] = item;
  }
  int k_;
  std::vector<std::pair<float, int>> items_;
};

}  // namespace

void PointGrid::ForEachKnn(int k, int num_threads, const Visitor& visit) const {
  RequireQueries();
  const std::int64_t num_cells = std::int64_t(cell_keys_.size());
  const int n = int(ids_.size());
  const int kk = std::min(k, n);
  if (kk <= 0) return;
#pragma omp parallel num_threads(num_threads)
  {
    int thread = 0;
#ifdef _OPENMP
    thread = omp_get_thread_num();
#endif
    // The occupied cells of the 3 x 3 x 3 block around the query's cell. Per
    // query they are visited nearest box first and skipped once their box is
    // farther than the current k-th neighbour; a query whose k-th distance
    // reaches past the block (sparse regions) falls back to a ring search.
    struct Block {
      int begin, end;
      int off[3];
    };
    std::vector<Block> block;
    block.reserve(27);
    float box_d2[27];
    int order[27];
    BoundedMaxHeap heap(kk);
    std::vector<std::pair<float, int>> fallback;
    std::vector<int> nb_ids(static_cast<std::size_t>(kk));
    std::vector<float> nb_d2(static_cast<std::size_t>(kk));
    const float h = float(cell_);
    const float slack = 1e-5f * h;  // float rounding of the cell faces
    std::vector<float> within_d2;  // candidate buffers, sized to the block's points
    std::vector<int> within_j;
    std::vector<float> cell_d2;
    std::vector<std::pair<float, int>> sel;
    float guess_d2 = 0;  // squared k-th distance expected for the next query
#pragma omp for schedule(dynamic, 32)
    for (std::int64_t c = 0; c < num_cells; ++c) {
      const std::int64_t key = std::int64_t(cell_keys_[std::size_t(c)]);
      const std::int64_t ix = key % dims_[0], iy = (key / dims_[0]) % dims_[1], iz = key / (dims_[0] * dims_[1]);
      const float lo[3] = {float(double(ix) * cell_), float(double(iy) * cell_), float(double(iz) * cell_)};
      block.clear();
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const std::int64_t nc = Lookup(ix + dx, iy + dy, iz + dz);
            if (nc >= 0) block.push_back({cell_start_[std::size_t(nc)], cell_start_[std::size_t(nc) + 1], {dx, dy, dz}});
          }
      const int nb = int(block.size());
      // Reset per cell: a cell's neighbour lists (and their order) then do not
      // depend on which thread ran which cells before, so results are the same
      // for any thread count. About 2k points a cell put the k-th neighbour near 0.4 h.
      guess_d2 = 0.2f * h * h;
      std::size_t block_points = 0;
      for (const Block& bl : block) block_points += std::size_t(bl.end - bl.begin);
      if (within_d2.size() < block_points) { within_d2.resize(block_points); within_j.resize(block_points); }
      std::size_t largest_cell = 0;
      for (const Block& bl : block) largest_cell = std::max(largest_cell, std::size_t(bl.end - bl.begin));
      if (cell_d2.size() < largest_cell) cell_d2.resize(largest_cell);
      for (int s = cell_start_[std::size_t(c)]; s < cell_start_[std::size_t(c) + 1]; ++s) {
        const float q[3] = {x_[std::size_t(s)], y_[std::size_t(s)], z_[std::size_t(s)]};
        float below[3], above[3];  // distances to the own cell's lower and upper faces
        for (int a = 0; a < 3; ++a) {
          below[a] = std::max(0.0f, q[a] - lo[a] - slack);
          above[a] = std::max(0.0f, lo[a] + h - q[a] - slack);
        }
        for (int b = 0; b < nb; ++b) {
          float d2 = 0;
          for (int a = 0; a < 3; ++a) {
            const int o = block[std::size_t(b)].off[a];
            const float d = o < 0 ? below[a] : (o > 0 ? above[a] : 0.0f);
            d2 += d * d;
          }
          box_d2[b] = d2;
        }
        // Fast path: every block point within a guessed radius (the previous
        // query's k-th distance, widened) is collected and the k nearest
        // selected; exact when at least k fall inside and the radius stays
        // inside the block. Neighbouring queries have similar radii, so one
        // pass usually suffices. Otherwise: the bounded heap and ring search.
        const float face = std::min({below[0], below[1], below[2], above[0], above[1], above[2]});
        const float reach1 = h + face;
        bool fast = false;
        // At most 64 doublings: the radius always grows past reach1 well before.
        float t2 = std::max(guess_d2, std::numeric_limits<float>::min());
        for (int doubling = 0; doubling < 64 && t2 <= reach1 * reach1; ++doubling, t2 *= 2.0f) {
          // Branch-free compaction: every point is written, the count advances when inside.
          int m = 0;
          float* wd = within_d2.data();
          int* wj = within_j.data();
          for (int b = 0; b < nb; ++b) {
            if (box_d2[b] > t2) continue;
            // Distances first (a loop the compiler vectorises), then the compaction.
            const int j0 = block[std::size_t(b)].begin, len = block[std::size_t(b)].end - j0;
            const float* px = x_.data() + j0;
            const float* py = y_.data() + j0;
            const float* pz = z_.data() + j0;
            float* dist = cell_d2.data();
            for (int i = 0; i < len; ++i) {
              const float dx = px[i] - q[0], dy = py[i] - q[1], dz = pz[i] - q[2];
              dist[i] = dx * dx + dy * dy + dz * dz;
            }
            for (int i = 0; i < len; ++i) {
              wd[m] = dist[i];
              wj[m] = j0 + i;
              m += dist[i] <= t2 ? 1 : 0;
            }
          }
          if (m < kk) continue;
          // Drop the m - k farthest: a few passes when the guess was close, else a selection.
          if (m - kk <= 4) {
            while (m > kk) {
              int far = 0;
              for (int i = 1; i < m; ++i) far = wd[i] > wd[far] ? i : far;
              --m;
              wd[far] = wd[m];
              wj[far] = wj[m];
            }
          } else {
            sel.resize(std::size_t(m));
            for (int i = 0; i < m; ++i) sel[std::size_t(i)] = {wd[i], wj[i]};
            std::nth_element(sel.begin(), sel.begin() + (kk - 1), sel.end());
            for (int i = 0; i < kk; ++i) { wd[i] = sel[std::size_t(i)].first; wj[i] = sel[std::size_t(i)].second; }
          }
          float kth = 0;
          for (int j = 0; j < kk; ++j) {
            nb_ids[std::size_t(j)] = ids_[std::size_t(wj[j])];
            nb_d2[std::size_t(j)] = wd[j];
            kth = std::max(kth, wd[j]);
          }
          guess_d2 = std::max(1e-30f, kth * 1.15f);
          fast = true;
          break;
        }
        if (fast) {
          visit(ids_[std::size_t(s)], nb_ids.data(), nb_d2.data(), kk, thread);
          continue;
        }
        for (int b = 0; b < nb; ++b) {  // insertion sort by box distance
          int i = b;
          while (i > 0 && box_d2[order[i - 1]] > box_d2[b]) { order[i] = order[i - 1]; --i; }
          order[i] = b;
        }
        heap.Clear();
        for (int t = 0; t < nb; ++t) {
          const int b = order[t];
          if (heap.Full() && box_d2[b] > heap.Top()) break;
          for (int j = block[std::size_t(b)].begin; j < block[std::size_t(b)].end; ++j) {
            const float dx = x_[std::size_t(j)] - q[0], dy = y_[std::size_t(j)] - q[1], dz = z_[std::size_t(j)] - q[2];
            const float d2 = dx * dx + dy * dy + dz * dz;
            if (!heap.Full() || d2 < heap.Top()) heap.Offer(d2, j);
          }
        }
        // Points outside the ring-r block are at least r h + the nearest face distance away;
        // widen ring by ring, looking up only the shell cells whose box is near enough.
        bool done = false;
        for (int ring = 1;; ++ring) {
          const float reach = float(ring) * h + face;
          if (heap.Full() && heap.Top() <= reach * reach) { done = true; break; }
          const int next = ring + 1;
          const std::int64_t side = 2 * next + 1;
          if (side * side * side > 4 * num_cells + 64) break;  // very sparse: the exhaustive search below
          bool covers_all = true;
          const std::int64_t ic[3] = {ix, iy, iz};
          for (int a = 0; a < 3; ++a) covers_all = covers_all && ic[a] - next <= 0 && ic[a] + next >= dims_[a] - 1;
          for (int dz = -next; dz <= next; ++dz)
            for (int dy = -next; dy <= next; ++dy)
              for (int dx = -next; dx <= next; dx += (std::abs(dz) == next || std::abs(dy) == next) ? 1 : 2 * next) {
                const int off[3] = {dx, dy, dz};
                float d2 = 0;
                for (int a = 0; a < 3; ++a) {
                  const float d = off[a] < 0 ? below[a] + float(-off[a] - 1) * h
                                             : (off[a] > 0 ? above[a] + float(off[a] - 1) * h : 0.0f);
                  d2 += d * d;
                }
                if (heap.Full() && d2 > heap.Top()) continue;
                const std::int64_t nc = Lookup(ix + dx, iy + dy, iz + dz);
                if (nc < 0) continue;
                for (int j = cell_start_[std::size_t(nc)]; j < cell_start_[std::size_t(nc) + 1]; ++j) {
                  const float ex = x_[std::size_t(j)] - q[0], ey = y_[std::size_t(j)] - q[1], ez = z_[std::size_t(j)] - q[2];
                  const float e2 = ex * ex + ey * ey + ez * ez;
                  if (!heap.Full() || e2 < heap.Top()) heap.Offer(e2, j);
                }
              }
          if (covers_all) { done = heap.Full(); break; }
        }
        if (done) {
          guess_d2 = std::max(1e-30f, heap.Top() * 1.15f);
          for (int j = 0; j < kk; ++j) {
            nb_ids[std::size_t(j)] = ids_[std::size_t(heap[j].second)];
            nb_d2[std::size_t(j)] = heap[j].first;
          }
        } else {
          ExactKnn(Eigen::Vector3f(q[0], q[1], q[2]), kk, 2, &fallback);
          for (int j = 0; j < kk; ++j) {
            nb_ids[std::size_t(j)] = ids_[std::size_t(fallback[std::size_t(j)].second)];
            nb_d2[std::size_t(j)] = fallback[std::size_t(j)].first;
          }
        }
        visit(ids_[std::size_t(s)], nb_ids.data(), nb_d2.data(), kk, thread);
      }
    }
  }
}

void PointGrid::ForEachRadius(double radius_m, int num_threads, const Visitor& visit) const {
  RequireQueries();
  const std::int64_t num_cells = std::int64_t(cell_keys_.size());
  const int ring = int(std::ceil(radius_m / cell_ - 1e-9));
  const float r2 = float(radius_m * radius_m);
#pragma omp parallel num_threads(num_threads)
  {
    int thread = 0;
#ifdef _OPENMP
    thread = omp_get_thread_num();
#endif
    std::vector<int> cand, nb_ids;
    std::vector<float> nb_d2;
#pragma omp for schedule(dynamic, 16)
    for (std::int64_t c = 0; c < num_cells; ++c) {
      const std::int64_t key = std::int64_t(cell_keys_[std::size_t(c)]);
      const std::int64_t ix = key % dims_[0], iy = (key / dims_[0]) % dims_[1], iz = key / (dims_[0] * dims_[1]);
      Gather(ix, iy, iz, std::max(1, ring), &cand);
      for (int s = cell_start_[std::size_t(c)]; s < cell_start_[std::size_t(c) + 1]; ++s) {
        const float qx = x_[std::size_t(s)], qy = y_[std::size_t(s)], qz = z_[std::size_t(s)];
        nb_ids.clear();
        nb_d2.clear();
        for (int j : cand) {
          const float dx = x_[std::size_t(j)] - qx, dy = y_[std::size_t(j)] - qy, dz = z_[std::size_t(j)] - qz;
          const float d = dx * dx + dy * dy + dz * dz;
          if (d <= r2) { nb_ids.push_back(ids_[std::size_t(j)]); nb_d2.push_back(d); }
        }
        visit(ids_[std::size_t(s)], nb_ids.data(), nb_d2.data(), int(nb_ids.size()), thread);
      }
    }
  }
}

}  // namespace graspeval::internal
