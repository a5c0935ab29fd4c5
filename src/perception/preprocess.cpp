#include "graspeval/perception/preprocess.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <stdexcept>
#include <unordered_map>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "util/point_grid.hpp"

namespace graspeval::perception {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool FinitePoint(const Eigen::Vector3d& p) { return p.allFinite(); }

// Keeps the points where keep[i]; organized clouds keep their layout with NaN holes.
Cloud Select(const Cloud& cloud, const std::vector<char>& keep, bool keep_organized) {
  const bool normals = cloud.has_normals();
  const bool curv = cloud.curvature.size() == cloud.size();
  if (cloud.organized() && keep_organized) {
    Cloud out = cloud;
    for (Eigen::Index i = 0; i < cloud.size(); ++i) {
      if (keep[std::size_t(i)]) continue;
      out.points.col(i).setConstant(kNaN);
      if (normals) out.normals.col(i).setConstant(kNaN);
      if (curv) out.curvature[i] = kNaN;
    }
    return out;
  }
  std::vector<Eigen::Index> idx;
  for (Eigen::Index i = 0; i < cloud.size(); ++i)
    if (keep[std::size_t(i)]) idx.push_back(i);
  return ExtractIndices(cloud, idx);
}

}  // namespace

Cloud ExtractIndices(const Cloud& cloud, const std::vector<Eigen::Index>& indices) {
  Cloud out;
  out.viewpoint = cloud.viewpoint;
  const Eigen::Index m = Eigen::Index(indices.size());
  out.points.resize(3, m);
  const bool normals = cloud.has_normals();
  const bool curv = cloud.curvature.size() == cloud.size();
  if (normals) out.normals.resize(3, m);
  if (curv) out.curvature.resize(m);
  const bool colors = cloud.has_colors();
  if (colors) out.colors.resize(3, m);
  for (Eigen::Index j = 0; j < m; ++j) {
    const Eigen::Index i = indices[std::size_t(j)];
    if (i < 0 || i >= cloud.size()) throw std::invalid_argument("ExtractIndices: index " + std::to_string(i) + " out of range");
    out.points.col(j) = cloud.points.col(i);
    if (normals) out.normals.col(j) = cloud.normals.col(i);
    if (curv) out.curvature[j] = cloud.curvature[i];
    if (colors) out.colors.col(j) = cloud.colors.col(i);
  }
  return out;
}

Cloud CropBox(const Cloud& cloud, const CropBoxOptions& o) {
  if ((o.min_m.array() > o.max_m.array()).any()) throw std::invalid_argument("CropBox: field 'min_m' exceeds 'max_m'");
  std::vector<char> keep(std::size_t(cloud.size()));
  for (Eigen::Index i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d p = cloud.points.col(i);
    keep[std::size_t(i)] = FinitePoint(p) && (p.array() >= o.min_m.array()).all() && (p.array() <= o.max_m.array()).all();
  }
  return Select(cloud, keep, o.keep_organized);
}

Cloud VoxelDownsample(const Cloud& cloud, const VoxelOptions& o) {
  if (!(o.leaf_size_m > 0) || !std::isfinite(o.leaf_size_m)) throw std::invalid_argument("VoxelDownsample: field 'leaf_size_m' must be positive");
  struct Acc {
    Eigen::Vector3d p = Eigen::Vector3d::Zero(), n = Eigen::Vector3d::Zero(),
                    rgb = Eigen::Vector3d::Zero();
    double c = 0;
    int count = 0;
  };
  std::map<std::array<std::int64_t, 3>, Acc> voxels;
  const bool normals = cloud.has_normals();
  const bool curv = cloud.curvature.size() == cloud.size();
  for (Eigen::Index i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d p = cloud.points.col(i);
    if (!FinitePoint(p)) continue;
    const Eigen::Vector3d c = (p / o.leaf_size_m).array().floor();
    if (!(c.array().abs() < 4e18).all()) throw std::invalid_argument("VoxelDownsample: leaf_size_m too small for the cloud's extent");
    Acc& a = voxels[{std::int64_t(c.x()), std::int64_t(c.y()), std::int64_t(c.z())}];
    a.p += p;
    if (normals && cloud.normals.col(i).allFinite()) a.n += cloud.normals.col(i);
    if (curv && std::isfinite(cloud.curvature[i])) a.c += cloud.curvature[i];
    if (cloud.has_colors()) a.rgb += cloud.colors.col(i).cast<double>();
    ++a.count;
  }
  Cloud out;
  out.viewpoint = cloud.viewpoint;
  out.points.resize(3, Eigen::Index(voxels.size()));
  if (normals) { out.normals.resize(3, out.points.cols()); out.curvature.resize(out.points.cols()); }
  if (cloud.has_colors()) out.colors.resize(3, out.points.cols());
  Eigen::Index j = 0;
  for (const auto& [key, a] : voxels) {
    out.points.col(j) = a.p / a.count;
    if (cloud.has_colors())
      out.colors.col(j) = (a.rgb / a.count).array().round().cast<std::uint8_t>().matrix();
    if (normals) {
      const double len = a.n.norm();
      out.normals.col(j) = len > 0 ? Eigen::Vector3d(a.n / len) : Eigen::Vector3d::Constant(kNaN);
      out.curvature[j] = curv ? a.c / a.count : kNaN;
    }
    ++j;
  }
  return out;
}

Cloud RemoveStatisticalOutliers(const Cloud& cloud, const OutlierOptions& o) {
  if (o.k < 1) throw std::invalid_argument("RemoveStatisticalOutliers: field 'k' must be >= 1");
  if (!(o.std_ratio >= 0)) throw std::invalid_argument("RemoveStatisticalOutliers: field 'std_ratio' must be >= 0");
  const Eigen::Index n = cloud.size();
  std::vector<double> mean_dist(std::size_t(n), kNaN);
  const ::graspeval::internal::PointGrid grid(cloud.points, ::graspeval::internal::PointGrid::SuggestKnnCell(cloud.points, o.k + 1));
  grid.ForEachKnn(o.k + 1, 0, [&](Eigen::Index q, const int*, const float* d2, int count, int) {
    double s = 0;
    for (int j = 0; j < count; ++j) s += std::sqrt(double(d2[j]));  // the point itself adds 0
    mean_dist[std::size_t(q)] = count > 1 ? s / (count - 1) : 0.0;
  });
  double sum = 0, sum2 = 0;
  Eigen::Index m = 0;
  for (double d : mean_dist)
    if (std::isfinite(d)) { sum += d; sum2 += d * d; ++m; }
  const double mu = m ? sum / m : 0, sd = m > 1 ? std::sqrt(std::max(0.0, (sum2 - m * mu * mu) / (m - 1))) : 0;
  const double limit = mu + o.std_ratio * sd;
  std::vector<char> keep(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) keep[std::size_t(i)] = std::isfinite(mean_dist[std::size_t(i)]) && mean_dist[std::size_t(i)] <= limit;
  return Select(cloud, keep, o.keep_organized);
}

PlaneResult DetectDominantPlane(const Cloud& cloud, const PlaneOptions& o, const std::optional<Eigen::Vector3d>& viewpoint) {
  if (!(o.distance_threshold_m > 0)) throw std::invalid_argument("DetectDominantPlane: field 'distance_threshold_m' must be positive");
  if (o.max_iterations < 1) throw std::invalid_argument("DetectDominantPlane: field 'max_iterations' must be >= 1");
  std::vector<Eigen::Index> finite;
  for (Eigen::Index i = 0; i < cloud.size(); ++i)
    if (FinitePoint(cloud.points.col(i))) finite.push_back(i);
  PlaneResult res;
  if (finite.size() < 3) return res;
  std::mt19937_64 rng(o.seed);
  // Score hypotheses on a fixed subsample for speed; the final inliers use every point.
  std::vector<Eigen::Index> sample = finite;
  constexpr std::size_t kScoreSample = 20000;
  if (sample.size() > kScoreSample) {
    // The first kScoreSample of a Fisher-Yates shuffle: a uniform subsample.
    for (std::size_t i = 0; i < kScoreSample; ++i)
      std::swap(sample[i], sample[i + std::size_t(rng() % (sample.size() - i))]);
    sample.resize(kScoreSample);
  }
  const auto pick = [&]() { return finite[std::size_t(rng() % finite.size())]; };
  Eigen::Vector3d best_n = Eigen::Vector3d::UnitZ();
  double best_d = 0;
  std::size_t best_count = 0;
  // Adaptive stop (Fischler and Bolles): after enough hypotheses that one of
  // them, drawn from the best plane's inliers alone, was found with
  // probability 1 - 1e-4, the rest would rarely do better.
  long needed = o.max_iterations;
  for (int it = 0; it < o.max_iterations && it < needed; ++it) {
    const Eigen::Vector3d a = cloud.points.col(pick()), b = cloud.points.col(pick()), c = cloud.points.col(pick());
    Eigen::Vector3d nrm = (b - a).cross(c - a);
    const double len = nrm.norm();
    if (!(len > 1e-12)) continue;
    nrm /= len;
    const double d = -nrm.dot(a);
    std::size_t count = 0;
    for (Eigen::Index i : sample) count += std::abs(nrm.dot(cloud.points.col(i)) + d) <= o.distance_threshold_m;
    if (count > best_count) {
      best_count = count; best_n = nrm; best_d = d;
      const double w = double(count) / double(sample.size());
      const double miss = 1.0 - w * w * w;
      if (miss <= 0.0) needed = 0;
      else if (miss < 1.0) needed = std::min<long>(o.max_iterations, long(std::ceil(std::log(1e-4) / std::log(miss))));
    }
  }
  if (best_count == 0) return res;
  auto collect = [&](const Eigen::Vector3d& nrm, double d) {
    std::vector<Eigen::Index> in;
    for (Eigen::Index i : finite)
      if (std::abs(nrm.dot(cloud.points.col(i)) + d) <= o.distance_threshold_m) in.push_back(i);
    return in;
  };
  res.inliers = collect(best_n, best_d);
  if (o.refine && res.inliers.size() >= 3) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (Eigen::Index i : res.inliers) mean += cloud.points.col(i);
    mean /= double(res.inliers.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (Eigen::Index i : res.inliers) { const Eigen::Vector3d d = cloud.points.col(i) - mean; cov += d * d.transpose(); }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    best_n = es.eigenvectors().col(0).normalized();
    best_d = -best_n.dot(mean);
    res.inliers = collect(best_n, best_d);
  }
  const Eigen::Vector3d vp = viewpoint ? *viewpoint : cloud.viewpoint.value_or(Eigen::Vector3d::Zero());
  if (best_n.dot(vp) + best_d < 0) { best_n = -best_n; best_d = -best_d; }
  res.found = true;
  res.normal = best_n;
  res.offset_m = best_d;
  return res;
}

Cloud RemovePlane(const Cloud& cloud, const PlaneResult& plane, bool keep_organized, bool remove_below) {
  std::vector<char> keep(std::size_t(cloud.size()), 1);
  for (Eigen::Index i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d p = cloud.points.col(i);
    if (!FinitePoint(p)) { keep[std::size_t(i)] = 0; continue; }
    if (remove_below && plane.found && plane.normal.dot(p) + plane.offset_m < 0) keep[std::size_t(i)] = 0;
  }
  for (Eigen::Index i : plane.inliers)
    if (i >= 0 && i < cloud.size()) keep[std::size_t(i)] = 0;
  return Select(cloud, keep, keep_organized);
}

std::vector<std::vector<Eigen::Index>> EuclideanClusters(const Cloud& cloud, const ClusterOptions& o) {
  if (!(o.tolerance_m > 0)) throw std::invalid_argument("EuclideanClusters: field 'tolerance_m' must be positive");
  if (o.min_points < 1) throw std::invalid_argument("EuclideanClusters: field 'min_points' must be >= 1");
  const Eigen::Index n = cloud.size();
  // Union-find over the tolerance graph.
  std::vector<int> parent(static_cast<std::size_t>(n));
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[std::size_t(x)] != x) { parent[std::size_t(x)] = parent[std::size_t(parent[std::size_t(x)])]; x = parent[std::size_t(x)]; }
    return x;
  };
  const ::graspeval::internal::PointGrid grid(cloud.points, o.tolerance_m);
  grid.ForEachRadius(o.tolerance_m, 1, [&](Eigen::Index q, const int* ids, const float*, int count, int) {
    for (int j = 0; j < count; ++j) {
      const int a = find(int(q)), b = find(ids[j]);
      if (a != b) parent[std::size_t(std::max(a, b))] = std::min(a, b);
    }
  });
  std::unordered_map<int, std::vector<Eigen::Index>> groups;
  for (Eigen::Index i = 0; i < n; ++i)
    if (FinitePoint(cloud.points.col(i))) groups[find(int(i))].push_back(i);
  std::vector<std::vector<Eigen::Index>> out;
  for (auto& [root, members] : groups)
    if (int(members.size()) >= o.min_points && int(members.size()) <= o.max_points) out.push_back(std::move(members));
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.size() != b.size() ? a.size() > b.size() : a[0] < b[0]; });
  return out;
}

}  // namespace graspeval::perception
