// Normal estimation: kNN / radius PCA over a hashed grid, integral-image
// gradients for organized clouds, and outward orientation.
#include "graspeval/perception/normals.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <queue>
#include <stdexcept>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "util/point_grid.hpp"
#include "perception/threads.hpp"

namespace graspeval::perception {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

using internal::Threads;

// PCA of the neighbours: smallest-eigenvalue eigenvector and surface variation
// (false when degenerate).
bool Pca(const Eigen::Ref<const Eigen::Matrix3Xd>& points, Eigen::Index query, const int* ids,
         int count, Eigen::Vector3d* normal, double* variation) {
  if (count < 3) return false;
  const Eigen::Vector3d ref =
      points.col(query);  // centring on the query keeps sums well conditioned
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  Eigen::Matrix3d ss = Eigen::Matrix3d::Zero();
  for (int j = 0; j < count; ++j) {
    const Eigen::Vector3d d = points.col(ids[j]) - ref;
    s += d;
    ss.noalias() += d * d.transpose();
  }
  const Eigen::Vector3d mean = s / count;
  const Eigen::Matrix3d cov = ss / count - mean * mean.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(cov);
  const Eigen::Vector3d ev = es.eigenvalues();
  const double sum = ev.sum();
  const Eigen::Vector3d n = es.eigenvectors().col(0);
  if (!(sum > 0) || !n.allFinite() || n.norm() < 0.5) return false;
  *normal = n.normalized();
  *variation = std::max(0.0, ev[0]) / sum;
  return true;
}

void PcaNormal(const Eigen::Ref<const Eigen::Matrix3Xd>& points, Eigen::Index query, const int* ids,
               int count, Eigen::Matrix3Xd* normals, Eigen::VectorXd* curvature) {
  Eigen::Vector3d n;
  double variation = 0.0;
  if (!Pca(points, query, ids, count, &n, &variation)) return;
  normals->col(query) = n;
  (*curvature)[query] = variation;
}

// Scale selection: the PCA of the k nearest of the neighbours given (any
// order) and of all of them; the larger neighbourhood wins where its surface
// variation is no larger (noise dominates there: a wider patch averages it
// out), the smaller one elsewhere (curvature or an edge dominates: a wider
// patch would bend the normal).
struct ScaleScratch {
  std::vector<std::pair<float, int>> by_distance;
  std::vector<int> nearest;
};

void ScaleSelectedNormal(const Eigen::Ref<const Eigen::Matrix3Xd>& points, Eigen::Index query,
                         const int* ids, const float* d2, int count, int k, ScaleScratch* scratch,
                         Eigen::Matrix3Xd* normals, Eigen::VectorXd* curvature) {
  if (count <= k) {
    PcaNormal(points, query, ids, count, normals, curvature);
    return;
  }
  std::vector<std::pair<float, int>>& by_distance = scratch->by_distance;
  by_distance.resize(std::size_t(count));
  for (int j = 0; j < count; ++j) by_distance[std::size_t(j)] = {d2[j], ids[j]};
  std::nth_element(by_distance.begin(), by_distance.begin() + (k - 1), by_distance.end());
  std::vector<int>& near = scratch->nearest;
  near.resize(std::size_t(k));
  for (int j = 0; j < k; ++j) near[std::size_t(j)] = by_distance[std::size_t(j)].second;
  Eigen::Vector3d n_small, n_large;
  double v_small = 0.0, v_large = 0.0;
  const bool small_ok = Pca(points, query, near.data(), k, &n_small, &v_small);
  const bool large_ok = Pca(points, query, ids, count, &n_large, &v_large);
  if (large_ok && (!small_ok || v_large <= v_small)) {
    normals->col(query) = n_large;
    (*curvature)[query] = v_large;
  } else if (small_ok) {
    normals->col(query) = n_small;
    (*curvature)[query] = v_small;
  }
}

struct Bounds {
  Eigen::Vector3d lo, hi;
  bool any = false;
};

Bounds FiniteBounds(const Eigen::Ref<const Eigen::Matrix3Xd>& points) {
  Bounds b;
  b.lo.setConstant(std::numeric_limits<double>::infinity());
  b.hi = -b.lo;
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    if (!::graspeval::internal::UsablePoint(points.col(i))) continue;
    b.lo = b.lo.cwiseMin(points.col(i));
    b.hi = b.hi.cwiseMax(points.col(i));
    b.any = true;
  }
  return b;
}

// Organized normals with sliding window sums instead of whole-image integral
// images: each band of rows keeps, per column, the sums over the window's rows
// (count, x, y, z and the six second moments), over the rows below the pixel
// and over the rows above it; a prefix along the row then gives every box in
// O(1). The working set is a few rows, so the pass stays in cache, runs in
// parallel over bands, and the sums stay small (better conditioned than
// whole-image integrals).
class OrganizedKernel {
 public:
  static constexpr int kFull = 0;    // 10 channels: count, x, y, z, xx, xy, xz, yy, yz, zz
  static constexpr int kBelow = 10;  // 4 channels over rows v+1 .. v+r
  static constexpr int kAbove = 14;  // 4 channels over rows v-r .. v-1
  static constexpr int kChannels = 18;

  // Pixels with skip[i] set are left NaN (skip may be null).
  OrganizedKernel(const Cloud& cloud, const NormalOptions& o, const Eigen::Vector3d& ref,
                  const std::optional<Eigen::Vector3d>& flip_towards, const char* skip,
                  NormalResult* res)
      : p_(cloud.points.data()),
        w_(cloud.width),
        h_(cloud.height),
        r_(o.organized_window_px),
        ratio_(o.max_depth_change_ratio),
        ref_(ref),
        flip_(flip_towards),
        skip_(skip),
        res_(res) {
    min_side_ = std::max(1, r_ * (2 * r_ + 1) / 4);
  }

  // Rows [v0, v1); returns the number of pixels given a normal.
  Eigen::Index RunBand(int v0, int v1) const {
    std::vector<double> col(std::size_t(w_) * kChannels, 0.0),
        pre(std::size_t(w_ + 1) * kChannels, 0.0);
    for (int y = std::max(0, v0 - r_); y <= std::min(h_ - 1, v0 + r_); ++y) {
      if (y > v0)
        AddRow<true, true, false>(y, 1.0, &col);
      else if (y < v0)
        AddRow<true, false, true>(y, 1.0, &col);
      else
        AddRow<true, false, false>(y, 1.0, &col);
    }
    Eigen::Index valid = 0;
    for (int v = v0; v < v1; ++v) {
      for (int c = 0; c < kChannels; ++c) pre[std::size_t(c)] = 0.0;
      for (int u = 0; u < w_; ++u) {
        const double* src = &col[std::size_t(u) * kChannels];
        const double* a = &pre[std::size_t(u) * kChannels];
        double* b = &pre[std::size_t(u + 1) * kChannels];
        for (int c = 0; c < kChannels; ++c) b[c] = a[c] + src[c];
      }
      for (int u = 0; u < w_; ++u) valid += Pixel(u, v, pre.data());
      // Slide the windows down one row.
      if (v + 1 >= v1) break;  // the band's last row: no slide needed
      if (v + r_ + 1 < h_) AddRow<true, true, false>(v + r_ + 1, 1.0, &col);
      if (v - r_ >= 0) AddRow<true, false, true>(v - r_, -1.0, &col);
      AddRow<false, true, false>(v + 1, -1.0, &col);  // row v + 1 leaves "below"...
      AddRow<false, false, true>(v, 1.0, &col);       // ...and row v joins "above"
    }
    return valid;
  }

 private:
  // col[u][group] += sign * moments of pixel (u, y) for the groups selected: the
  // full window (10 channels), below and above (4 each).
  template <bool kAddFull, bool kAddBelow, bool kAddAbove>
  void AddRow(int y, double sign, std::vector<double>* col) const {
    const double* row = p_ + std::size_t(y) * std::size_t(w_) * 3;
    double* dst = col->data();
    const double rx = ref_.x(), ry = ref_.y(), rz = ref_.z();
    for (int u = 0; u < w_; ++u, row += 3, dst += kChannels) {
      const double x = row[0], yy = row[1], z = row[2];
      if (!(std::isfinite(x) && std::isfinite(yy) && std::isfinite(z))) continue;
      const double a = x - rx, b = yy - ry, c = z - rz;
      const double sa = sign * a, sb = sign * b, sc = sign * c;
      if (kAddFull) {
        dst[kFull] += sign;
        dst[kFull + 1] += sa;
        dst[kFull + 2] += sb;
        dst[kFull + 3] += sc;
        dst[kFull + 4] += sa * a;
        dst[kFull + 5] += sa * b;
        dst[kFull + 6] += sa * c;
        dst[kFull + 7] += sb * b;
        dst[kFull + 8] += sb * c;
        dst[kFull + 9] += sc * c;
      }
      if (kAddBelow) {
        dst[kBelow] += sign;
        dst[kBelow + 1] += sa;
        dst[kBelow + 2] += sb;
        dst[kBelow + 3] += sc;
      }
      if (kAddAbove) {
        dst[kAbove] += sign;
        dst[kAbove + 1] += sa;
        dst[kAbove + 2] += sb;
        dst[kAbove + 3] += sc;
      }
    }
  }

  // Writes the normal and curvature of pixel (u, v) (NaN when none); returns 1 when given.
  inline __attribute__((always_inline)) int Pixel(int u, int v, const double* pre) const {
    const std::size_t i = std::size_t(v) * std::size_t(w_) + std::size_t(u);
    double* n_out = res_->normals.data() + 3 * i;
    double& curv_out = res_->curvature.data()[i];
    n_out[0] = n_out[1] = n_out[2] = curv_out = kNaN;
    if (skip_ && skip_[i]) return 0;
    const Eigen::Vector3d p(p_[3 * i], p_[3 * i + 1], p_[3 * i + 2]);
    if (!::graspeval::internal::UsablePoint(p)) return 0;
    const Eigen::Vector3d pr = p - ref_;
    const double depth = std::abs(p.z()) > 0 ? std::abs(p.z()) : p.norm();
    const double tol = ratio_ * depth;
    const int lo = std::max(0, u - r_), hi = std::min(w_ - 1, u + r_);
    const double* p_lo = pre + std::size_t(lo) * kChannels;
    const double* p_hi = pre + std::size_t(hi + 1) * kChannels;
    const double* p_u = pre + std::size_t(u) * kChannels;
    const double* p_u1 = pre + std::size_t(u + 1) * kChannels;
    double s[4][4];  // right, left, below, above: count, x, y, z
    for (int c = 0; c < 4; ++c) {
      s[0][c] = p_hi[kFull + c] - p_u1[kFull + c];
      s[1][c] = p_u[kFull + c] - p_lo[kFull + c];
      s[2][c] = p_hi[kBelow + c] - p_lo[kBelow + c];
      s[3][c] = p_hi[kAbove + c] - p_lo[kAbove + c];
    }
    // Divisions are the cost here, so every test and direction is scaled by the
    // (positive) counts instead: mean_b - pr ~ s_b - c_b pr, and
    // mean_0 - mean_1 ~ c_1 s_0 - c_0 s_1.
    const double prc[3] = {pr.x(), pr.y(), pr.z()};
    bool ok[4];
    for (int b = 0; b < 4; ++b)
      ok[b] = s[b][0] >= min_side_ - 0.5 && std::abs(s[b][3] - prc[2] * s[b][0]) <= tol * s[b][0];
    double tu[3], tv[3];
    if (!Tangent(s[0], s[1], ok[0], ok[1], prc, tu) || !Tangent(s[2], s[3], ok[2], ok[3], prc, tv))
      return 0;
    Eigen::Vector3d n(tu[1] * tv[2] - tu[2] * tv[1], tu[2] * tv[0] - tu[0] * tv[2],
                      tu[0] * tv[1] - tu[1] * tv[0]);
    const double len2 = n.squaredNorm();
    if (!(len2 > 0) || !std::isfinite(len2)) return 0;
    n *= 1.0 / std::sqrt(len2);
    if (flip_ && n.dot(*flip_ - p) < 0) n = -n;
    double all[10];
    for (int c = 0; c < 10; ++c) all[c] = p_hi[kFull + c] - p_lo[kFull + c];
    // Surface variation n' C n / tr C with C = S2 / c - s s' / c^2, times c^2 above and below.
    const double cnt = all[0];
    const Eigen::Vector3d sum(all[1], all[2], all[3]);
    Eigen::Matrix3d s2;
    s2 << all[4], all[5], all[6], all[5], all[7], all[8], all[6], all[8], all[9];
    const double ns = n.dot(sum);
    const double num = cnt * n.dot(s2 * n) - ns * ns;
    const double den = cnt * s2.trace() - sum.squaredNorm();
    n_out[0] = n.x();
    n_out[1] = n.y();
    n_out[2] = n.z();
    curv_out = den > 0 ? std::clamp(num / den, 0.0, 1.0 / 3.0) : 0.0;
    return 1;
  }

  // Direction from box a's mean to box b's (both usable), or from the pixel to the one usable,
  // scaled by counts.
  static bool Tangent(const double* sa, const double* sb, bool ok_a, bool ok_b, const double* pr,
                      double* t) {
    if (ok_a && ok_b) {
      for (int c = 0; c < 3; ++c) t[c] = sb[0] * sa[c + 1] - sa[0] * sb[c + 1];
    } else if (ok_a) {
      for (int c = 0; c < 3; ++c) t[c] = sa[c + 1] - sa[0] * pr[c];
    } else if (ok_b) {
      for (int c = 0; c < 3; ++c) t[c] = sb[0] * pr[c] - sb[c + 1];
    } else {
      return false;
    }
    return true;
  }

  const double* p_;
  int w_, h_, r_, min_side_ = 1;
  double ratio_;
  Eigen::Vector3d ref_;
  std::optional<Eigen::Vector3d> flip_;
  const char* skip_;
  NormalResult* res_;
};

// Fills res->normals / curvature (already sized, any contents) for every pixel and
// res->num_valid; flips towards *flip_towards in the same pass when given.
void OrganizedNormals(const Cloud& cloud, const NormalOptions& o,
                      const std::optional<Eigen::Vector3d>& flip_towards, const char* skip,
                      NormalResult* res) {
  const int h = cloud.height;
  Eigen::Vector3d ref = Eigen::Vector3d::Zero();
  for (Eigen::Index i = 0; i < cloud.size(); ++i)
    if (::graspeval::internal::UsablePoint(cloud.points.col(i))) {
      ref = cloud.points.col(i);
      break;
    }
  const OrganizedKernel kernel(cloud, o, ref, flip_towards, skip, res);
  const int threads = Threads(o.num_threads);
  // A few bands per thread balance a loaded machine; each band re-reads 2 r + 1 rows.
  const int bands = std::max(
      1, std::min(h / std::max(1, 2 * o.organized_window_px + 1), threads == 1 ? 1 : 4 * threads));
  Eigen::Index valid = 0;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads) reduction(+ : valid)
  for (int b = 0; b < bands; ++b) {
    const int v0 = int(std::int64_t(h) * b / bands), v1 = int(std::int64_t(h) * (b + 1) / bands);
    valid += kernel.RunBand(v0, v1);
  }
  res->num_valid = valid;
}

// Depth of a point for the organized tests: z in a camera frame, else the range.
inline double Depth(const Eigen::Vector3d& p) {
  return std::abs(p.z()) > 0 ? std::abs(p.z()) : p.norm();
}

// Pixels whose (2 r + 1)^2 window holds an invalid pixel or a depth jump
// (adjacent pixels whose depths differ by more than ratio of their depth):
// there the window sums would mix surfaces, so OrganizedEdgeNormals() takes over.
std::vector<char> EdgeNearMask(const Cloud& cloud, int r, double ratio) {
  const int w = cloud.width, h = cloud.height;
  const Eigen::Matrix3Xd& P = cloud.points;
  auto depth = [&](int u, int v) {
    const Eigen::Vector3d p = P.col(Eigen::Index(v) * w + u);
    return ::graspeval::internal::UsablePoint(p) ? Depth(p) : kNaN;
  };
  // Summed-area table of the jump flags, (w + 1) x (h + 1).
  std::vector<int> sat(std::size_t(w + 1) * std::size_t(h + 1), 0);
  for (int v = 0; v < h; ++v) {
    int row = 0;
    for (int u = 0; u < w; ++u) {
      const double d = depth(u, v);
      bool jump = !std::isfinite(d);
      if (!jump && u + 1 < w) {
        const double dr = depth(u + 1, v);
        jump = !std::isfinite(dr) || std::abs(dr - d) > ratio * d;
      }
      if (!jump && v + 1 < h) {
        const double db = depth(u, v + 1);
        jump = !std::isfinite(db) || std::abs(db - d) > ratio * d;
      }
      row += jump;
      sat[std::size_t(v + 1) * std::size_t(w + 1) + std::size_t(u + 1)] =
          sat[std::size_t(v) * std::size_t(w + 1) + std::size_t(u + 1)] + row;
    }
  }
  std::vector<char> mask(std::size_t(w) * std::size_t(h), 0);
  for (int v = 0; v < h; ++v) {
    const int v0 = std::max(0, v - r), v1 = std::min(h, v + r + 1);
    for (int u = 0; u < w; ++u) {
      const int u0 = std::max(0, u - r), u1 = std::min(w, u + r + 1);
      const int count = sat[std::size_t(v1) * std::size_t(w + 1) + std::size_t(u1)] -
                        sat[std::size_t(v0) * std::size_t(w + 1) + std::size_t(u1)] -
                        sat[std::size_t(v1) * std::size_t(w + 1) + std::size_t(u0)] +
                        sat[std::size_t(v0) * std::size_t(w + 1) + std::size_t(u0)];
      mask[std::size_t(v) * std::size_t(w) + std::size_t(u)] = count > 0;
    }
  }
  return mask;
}

// Pixels per radian of an organized pinhole cloud: the median over horizontal
// neighbour pairs of 1 / |x2/z2 - x1/z1| (0 when none is found).
double EstimateFocalPx(const Cloud& cloud) {
  const int w = cloud.width, h = cloud.height;
  std::vector<double> f;
  for (int v = 0; v < h; v += std::max(1, h / 64))
    for (int u = 0; u + 1 < w; ++u) {
      const Eigen::Vector3d a = cloud.points.col(Eigen::Index(v) * w + u),
                            b = cloud.points.col(Eigen::Index(v) * w + u + 1);
      if (!::graspeval::internal::UsablePoint(a) || !::graspeval::internal::UsablePoint(b) || !(a.z() > 0) || !(b.z() > 0))
        continue;
      const double dx = std::abs(b.x() / b.z() - a.x() / a.z());
      if (dx > 0) f.push_back(1.0 / dx);
    }
  if (f.empty()) return 0.0;
  std::nth_element(f.begin(), f.begin() + f.size() / 2, f.end());
  return f[f.size() / 2];
}

// The pixels the window kernel left without a normal (near depth edges and
// invalid pixels): PCA of the window pixels within a 3-D radius of the pixel,
// 2 r pixel pitches at its depth (so a surface tilted up to 60 degrees keeps
// its whole window, and a background more than that behind stays out). These
// include the silhouettes of objects, where the grasps across a bottle or a
// can make contact. Returns the number of pixels given a normal.
Eigen::Index OrganizedEdgeNormals(const Cloud& cloud, const NormalOptions& o,
                                  const std::optional<Eigen::Vector3d>& flip_towards,
                                  NormalResult* res) {
  const int w = cloud.width, h = cloud.height, r = o.organized_window_px;
  const int threads = Threads(o.num_threads);
  const int min_count = std::max(4, (2 * r + 1) * (r + 1) / 4);
  const double focal = EstimateFocalPx(cloud);
  Eigen::Index added = 0;
#pragma omp parallel for schedule(dynamic, 8) num_threads(threads) reduction(+ : added)
  for (int v = 0; v < h; ++v) {
    std::vector<int> ids;
    for (int u = 0; u < w; ++u) {
      const Eigen::Index i = Eigen::Index(v) * w + u;
      if (!std::isnan(res->normals(0, i))) continue;
      const Eigen::Vector3d p = cloud.points.col(i);
      if (!::graspeval::internal::UsablePoint(p)) continue;
      const double depth = Depth(p);
      // Without a pinhole estimate (not a camera-frame cloud), the depth tolerance.
      const double radius = focal > 0 ? 2.0 * r * depth / focal : o.max_depth_change_ratio * depth;
      const double r2 = radius * radius;
      ids.clear();
      for (int y = std::max(0, v - r); y <= std::min(h - 1, v + r); ++y)
        for (int x = std::max(0, u - r); x <= std::min(w - 1, u + r); ++x) {
          const Eigen::Index j = Eigen::Index(y) * w + x;
          const Eigen::Vector3d q = cloud.points.col(j);
          if (::graspeval::internal::UsablePoint(q) && (q - p).squaredNorm() <= r2) ids.push_back(int(j));
        }
      if (int(ids.size()) < min_count) continue;
      PcaNormal(cloud.points, i, ids.data(), int(ids.size()), &res->normals, &res->curvature);
      if (std::isnan(res->normals(0, i))) continue;
      if (flip_towards && res->normals.col(i).dot(*flip_towards - p) < 0)
        res->normals.col(i) *= -1.0;
      ++added;
    }
  }
  return added;
}

}  // namespace

void NormalOptions::Validate() const {
  auto bad = [](const char* field, const std::string& what) {
    throw std::invalid_argument(std::string("NormalOptions: field '") + field + "': " + what);
  };
  if (k < 3) bad("k", "must be >= 3");
  if (scale_selection_factor < 2 || scale_selection_factor > 16)
    bad("scale_selection_factor", "must be in [2, 16]");
  if (!(radius_m > 0) || !std::isfinite(radius_m)) bad("radius_m", "must be positive");
  if (viewpoint && !viewpoint->allFinite()) bad("viewpoint", "must be finite");
  if (organized_window_px < 1 || organized_window_px > 100)
    bad("organized_window_px", "must be in [1, 100]");
  if (!(max_depth_change_ratio > 0)) bad("max_depth_change_ratio", "must be positive");
  if (orientation_graph_k < 2) bad("orientation_graph_k", "must be >= 2");
  if (num_threads < 0) bad("num_threads", "must be >= 0");
}

NormalOrientation OrientNormals(const PointsView& points, Eigen::Matrix3Xd* normals,
                                NormalOrientation mode, const Eigen::Vector3d& viewpoint,
                                int graph_k) {
  if (normals->cols() != points.cols())
    throw std::invalid_argument("OrientNormals: normals and points differ in size");
  const Eigen::Index n = points.cols();
  auto valid = [&](Eigen::Index i) {
    return ::graspeval::internal::UsablePoint(points.col(i)) && normals->col(i).allFinite();
  };
  if (mode == NormalOrientation::kNone) return mode;
  if (mode == NormalOrientation::kAuto) {
    const Bounds b = FiniteBounds(points);
    const bool inside = b.any && (viewpoint.array() >= b.lo.array()).all() &&
                        (viewpoint.array() <= b.hi.array()).all();
    mode = inside ? NormalOrientation::kOutward : NormalOrientation::kViewpoint;
  }
  if (mode == NormalOrientation::kViewpoint) {
    for (Eigen::Index i = 0; i < n; ++i)
      if (valid(i) && normals->col(i).dot(viewpoint - points.col(i)) < 0) normals->col(i) *= -1.0;
    return mode;
  }
  // kOutward: Hoppe-style propagation over the kNN graph.
  Eigen::Matrix3Xd pts = points;
  for (Eigen::Index i = 0; i < n; ++i)
    if (!valid(i)) pts.col(i).setConstant(kNaN);
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Index num_valid = 0;
  for (Eigen::Index i = 0; i < n; ++i)
    if (valid(i)) {
      centroid += pts.col(i);
      ++num_valid;
    }
  if (num_valid == 0) return mode;
  centroid /= double(num_valid);
  const int k = std::max(2, graph_k) + 1;
  const ::graspeval::internal::PointGrid grid(pts, ::graspeval::internal::PointGrid::SuggestKnnCell(pts, k));
  std::vector<std::vector<int>> adj(static_cast<std::size_t>(n));
  std::vector<std::vector<int>> knn(static_cast<std::size_t>(n));
  grid.ForEachKnn(k, 1, [&](Eigen::Index q, const int* ids, const float*, int count, int) {
    knn[std::size_t(q)].assign(ids, ids + count);
  });
  for (Eigen::Index i = 0; i < n; ++i)
    for (int j : knn[std::size_t(i)])
      if (j != int(i)) {
        adj[std::size_t(i)].push_back(j);
        adj[std::size_t(j)].push_back(int(i));
      }
  std::vector<int> component(std::size_t(n), -1);
  std::vector<std::vector<int>> members;
  for (Eigen::Index s = 0; s < n; ++s) {
    if (!valid(s) || component[std::size_t(s)] >= 0) continue;
    const int id = int(members.size());
    members.emplace_back();
    std::vector<int> stack = {int(s)};
    component[std::size_t(s)] = id;
    while (!stack.empty()) {
      const int u = stack.back();
      stack.pop_back();
      members.back().push_back(u);
      for (int v : adj[std::size_t(u)])
        if (component[std::size_t(v)] < 0) {
          component[std::size_t(v)] = id;
          stack.push_back(v);
        }
    }
  }
  std::vector<char> done(std::size_t(n), 0);
  using Item = std::pair<double, std::pair<int, int>>;  // weight, (node, parent)
  for (const auto& comp : members) {
    int seed = comp[0];
    double best = -1;
    for (int i : comp) {
      const double d = (pts.col(i) - centroid).squaredNorm();
      if (d > best) {
        best = d;
        seed = i;
      }
    }
    if (normals->col(seed).dot(pts.col(seed) - centroid) < 0) normals->col(seed) *= -1.0;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
    heap.push({0.0, {seed, -1}});
    while (!heap.empty()) {
      const auto [wgt, np] = heap.top();
      heap.pop();
      const auto [u, parent] = np;
      if (done[std::size_t(u)]) continue;
      done[std::size_t(u)] = 1;
      if (parent >= 0 && normals->col(u).dot(normals->col(parent)) < 0) normals->col(u) *= -1.0;
      for (int v : adj[std::size_t(u)]) {
        if (done[std::size_t(v)]) continue;
        heap.push({1.0 - std::abs(normals->col(u).dot(normals->col(v))), {v, u}});
      }
    }
  }
  // Sharp edges (a can's rim, a box's edges) leave the sign across them to
  // chance. Split the propagated field into smooth regions (neighbours within
  // 45 degrees) and let each region vote: most of a region of a closed or
  // convex-ish surface points away from the centroid.
  std::vector<int> parent(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) parent[std::size_t(i)] = int(i);
  auto find = [&](int x) {
    while (parent[std::size_t(x)] != x)
      x = parent[std::size_t(x)] = parent[std::size_t(parent[std::size_t(x)])];
    return x;
  };
  const double kSmoothCos = std::cos(M_PI / 4);
  for (Eigen::Index u = 0; u < n; ++u) {
    if (!valid(u)) continue;
    for (int v : adj[std::size_t(u)])
      if (normals->col(u).dot(normals->col(v)) > kSmoothCos) {
        const int a = find(int(u)), b = find(v);
        if (a != b) parent[std::size_t(std::max(a, b))] = std::min(a, b);
      }
  }
  std::vector<double> vote(static_cast<std::size_t>(n), 0.0);
  for (Eigen::Index i = 0; i < n; ++i)
    if (valid(i))
      vote[std::size_t(find(int(i)))] += normals->col(i).dot(pts.col(i) - centroid) >= 0 ? 1 : -1;
  for (Eigen::Index i = 0; i < n; ++i)
    if (valid(i) && vote[std::size_t(find(int(i)))] < 0) normals->col(i) *= -1.0;
  return mode;
}

NormalResult EstimateNormals(const Cloud& cloud, const NormalOptions& options) {
  options.Validate();
  const Eigen::Index n = cloud.size();
  NormalResult res;
  NormalMethod method = options.method;
  if (method == NormalMethod::kAuto)
    method = cloud.organized() && cloud.height > 1 ? NormalMethod::kOrganized : NormalMethod::kKnn;
  if (method == NormalMethod::kOrganized && !cloud.organized())
    throw std::invalid_argument(
        "EstimateNormals: method organized needs an organized cloud (width x height == size)");
  res.method = method;
  const int threads = Threads(options.num_threads);
  const Eigen::Vector3d vp =
      options.viewpoint ? *options.viewpoint : cloud.viewpoint.value_or(Eigen::Vector3d::Zero());
  NormalOrientation mode = options.orientation;
  if (method == NormalMethod::kOrganized) {
    if (mode == NormalOrientation::kAuto) mode = NormalOrientation::kViewpoint;
    res.normals.resize(3, n);  // every column is written by the kernel
    res.curvature.resize(n);
    const bool flip = mode == NormalOrientation::kViewpoint;
    const std::optional<Eigen::Vector3d> flip_towards =
        flip ? std::optional<Eigen::Vector3d>(vp) : std::nullopt;
    std::vector<char> skip;
    if (options.organized_edge_normals)
      skip = EdgeNearMask(cloud, options.organized_window_px, options.max_depth_change_ratio);
    OrganizedNormals(cloud, options, flip_towards, skip.empty() ? nullptr : skip.data(), &res);
    if (options.organized_edge_normals)
      res.num_valid += OrganizedEdgeNormals(cloud, options, flip_towards, &res);
    if (flip) {
      res.orientation = mode;
      return res;
    }
    res.orientation =
        OrientNormals(cloud.points, &res.normals, mode, vp, options.orientation_graph_k);
    return res;  // OrientNormals only flips signs: NaN columns and num_valid stand
  }
  res.normals = Eigen::Matrix3Xd::Constant(3, n, kNaN);
  res.curvature = Eigen::VectorXd::Constant(n, kNaN);
  if (n > 0) {
    const bool knn = method == NormalMethod::kKnn;
    const int k =
        knn && options.scale_selection ? options.scale_selection_factor * options.k : options.k;
    const double cell =
        knn ? ::graspeval::internal::PointGrid::SuggestKnnCell(cloud.points, k) : options.radius_m;
    const ::graspeval::internal::PointGrid grid(cloud.points, cell);
    std::vector<ScaleScratch> scratch(std::size_t(std::max(1, threads)));
    const auto visit = [&](Eigen::Index q, const int* ids, const float* d2, int count, int thread) {
      if (knn && options.scale_selection)
        ScaleSelectedNormal(cloud.points, q, ids, d2, count, options.k,
                            &scratch[std::size_t(thread)], &res.normals, &res.curvature);
      else
        PcaNormal(cloud.points, q, ids, count, &res.normals, &res.curvature);
    };
    if (knn)
      grid.ForEachKnn(k, threads, visit);
    else
      grid.ForEachRadius(options.radius_m, threads, visit);
  }
  res.orientation =
      OrientNormals(cloud.points, &res.normals, mode, vp, options.orientation_graph_k);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (res.normals.col(i).allFinite())
      ++res.num_valid;
    else {
      res.normals.col(i).setConstant(kNaN);
      res.curvature[i] = kNaN;
    }
  }
  return res;
}

Cloud WithNormals(const Cloud& cloud, const NormalOptions& options) {
  NormalResult r = EstimateNormals(cloud, options);
  Cloud out = cloud;
  out.normals = std::move(r.normals);
  out.curvature = std::move(r.curvature);
  return out;
}

}  // namespace graspeval::perception
