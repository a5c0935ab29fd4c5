// Normals, neighbour search, orientation, sampling and preprocessing on
// synthetic data with known answers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include <Eigen/Geometry>

#include "graspeval/perception/perception.hpp"
#include "util/point_grid.hpp"
#include "perception/shapes.hpp"

namespace graspeval::perception {
namespace {

using test::AngleErrorsDeg;
using test::Median;

TEST(PointGrid, KnnMatchesBruteForce) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  Eigen::Matrix3Xd pts(3, 3000);
  for (int i = 0; i < 3000; ++i) {
    // A dense blob, a sparse spread and a few far outliers stress the cell choice.
    const double s = i < 2000 ? 0.1 : (i < 2990 ? 1.0 : 30.0);
    pts.col(i) << s * u(rng), s * u(rng), s * u(rng);
  }
  pts.col(5).setConstant(std::nan(""));
  const ::graspeval::internal::PointGrid grid(pts, ::graspeval::internal::PointGrid::SuggestKnnCell(pts, 12));
  int checked = 0;
  grid.ForEachKnn(12, 2, [&](Eigen::Index q, const int* ids, const float* d2, int count, int) {
    if (q % 7 != 0) return;
    ASSERT_EQ(count, 12);
    std::vector<std::pair<double, int>> all;
    for (int j = 0; j < 3000; ++j)
      if (j != 5) all.push_back({(pts.col(j) - pts.col(q)).squaredNorm(), j});
    std::sort(all.begin(), all.end());
    std::vector<float> got(d2, d2 + count);
    std::sort(got.begin(), got.end());
    for (int j = 0; j < count; ++j) EXPECT_NEAR(got[std::size_t(j)], all[std::size_t(j)].first, 1e-6 + 1e-4 * all[std::size_t(j)].first) << q;
    EXPECT_NE(std::find(ids, ids + count, int(q)), ids + count);
#pragma omp critical
    ++checked;
  });
  EXPECT_GT(checked, 400);
}

TEST(PointGrid, RadiusMatchesBruteForce) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(0, 0.2);
  Eigen::Matrix3Xd pts(3, 2000);
  for (int i = 0; i < 2000; ++i) pts.col(i) << u(rng), u(rng), u(rng);
  const ::graspeval::internal::PointGrid grid(pts, 0.02);
  grid.ForEachRadius(0.02, 1, [&](Eigen::Index q, const int* ids, const float*, int count, int) {
    if (q % 11 != 0) return;
    std::set<int> got(ids, ids + count), want;
    for (int j = 0; j < 2000; ++j)
      if ((pts.col(j) - pts.col(q)).squaredNorm() <= 0.02 * 0.02 * (1 - 1e-5)) want.insert(j);
    for (int j : want) EXPECT_TRUE(got.count(j)) << q << " misses " << j;
  });
}

TEST(Normals, CleanSphereMedianUnderOneDegree) {
  const auto s = test::Sphere(4000, 0.05, Eigen::Vector3d(0.02, -0.01, 0.6), 0.0);
  Cloud c = s.cloud;
  c.viewpoint = Eigen::Vector3d(0.02, -0.01, 0.6);  // its own centre: auto must choose outward
  const NormalResult r = EstimateNormals(c);
  EXPECT_EQ(r.method, NormalMethod::kKnn);
  EXPECT_EQ(r.orientation, NormalOrientation::kOutward);
  EXPECT_EQ(r.num_valid, 4000);
  EXPECT_LT(Median(AngleErrorsDeg(r.normals, s.true_normals)), 1.0);
  // 100% outward.
  for (Eigen::Index i = 0; i < c.size(); ++i) ASSERT_GT(r.normals.col(i).dot(s.true_normals.col(i)), 0.0) << i;
  // Curvature of a sphere sampled at neighbourhood radius a: small but positive.
  EXPECT_GT(Median(std::vector<double>(r.curvature.data(), r.curvature.data() + r.curvature.size())), 1e-5);
}

TEST(Normals, NoisySphereMedianUnderSixDegrees) {
  const auto s = test::Sphere(3000, 0.05, Eigen::Vector3d(0, 0, 0), 0.001);
  const NormalResult r = EstimateNormals(s.cloud);  // no viewpoint: origin = centre -> outward
  EXPECT_EQ(r.orientation, NormalOrientation::kOutward);
  EXPECT_LT(Median(AngleErrorsDeg(r.normals, s.true_normals)), 6.0);
  int outward = 0;
  for (Eigen::Index i = 0; i < s.cloud.size(); ++i) outward += r.normals.col(i).dot(s.true_normals.col(i)) > 0;
  EXPECT_GT(outward, 0.99 * s.cloud.size());
}

// Scale selection: the wider neighbourhood where noise dominates, the k
// nearest where curvature or an edge does (the benchmark's 20,000-point sphere).
TEST(Normals, ScaleSelectionHalvesTheNoiseErrorAndKeepsCleanSurfaces) {
  NormalOptions plain, selected;
  selected.scale_selection = true;
  const auto noisy = test::Sphere(20000, 0.05, Eigen::Vector3d::Zero(), 0.001);   // outward normals
  const double noisy_plain = Median(AngleErrorsDeg(EstimateNormals(noisy.cloud, plain).normals, noisy.true_normals));
  const double noisy_selected =
      Median(AngleErrorsDeg(EstimateNormals(noisy.cloud, selected).normals, noisy.true_normals));
  EXPECT_GT(noisy_plain, 6.0);
  EXPECT_LT(noisy_selected, 4.0);
  const auto clean = test::Sphere(20000, 0.05, Eigen::Vector3d::Zero(), 0.0);
  const double clean_plain = Median(AngleErrorsDeg(EstimateNormals(clean.cloud, plain).normals, clean.true_normals));
  const double clean_selected =
      Median(AngleErrorsDeg(EstimateNormals(clean.cloud, selected).normals, clean.true_normals));
  EXPECT_LE(clean_selected, clean_plain + 1e-6);
  // A box's faces near its edges keep the k nearest: no wider blur there.
  Cloud box;
  Eigen::Matrix3Xd truth(3, 6 * 40 * 40);
  box.points.resize(3, truth.cols());
  Eigen::Index i = 0;
  for (int axis = 0; axis < 3; ++axis)
    for (double sign : {-1.0, 1.0})
      for (int a = 0; a < 40; ++a)
        for (int b = 0; b < 40; ++b, ++i) {
          Eigen::Vector3d p;
          p[axis] = sign * 0.03;
          p[(axis + 1) % 3] = -0.03 + 0.06 * (a + 0.5) / 40;
          p[(axis + 2) % 3] = -0.03 + 0.06 * (b + 0.5) / 40;
          box.points.col(i) = p;   // centred on the origin: outward normals
          truth.col(i) = Eigen::Vector3d::Unit(axis) * sign;
        }
  const double box_plain = Median(AngleErrorsDeg(EstimateNormals(box, plain).normals, truth));
  const double box_selected = Median(AngleErrorsDeg(EstimateNormals(box, selected).normals, truth));
  EXPECT_LE(box_selected, box_plain + 1e-6);
  selected.scale_selection_factor = 1;
  EXPECT_THROW(EstimateNormals(clean.cloud, selected), std::invalid_argument);
}

TEST(Normals, RadiusMethodOnSphere) {
  const auto s = test::Sphere(4000, 0.05, Eigen::Vector3d::Zero(), 0.0);
  NormalOptions o;
  o.method = NormalMethod::kRadius;
  o.radius_m = 0.008;
  const NormalResult r = EstimateNormals(s.cloud, o);
  EXPECT_EQ(r.num_valid, 4000);
  EXPECT_LT(Median(AngleErrorsDeg(r.normals, s.true_normals)), 1.0);
}

TEST(Normals, CylinderSideMedianUnderOneDegree) {
  const auto s = test::Cylinder(60, 90, 0.03, 0.12, Eigen::Vector3d(0.1, 0, 0.5));
  NormalOptions o;
  o.orientation = NormalOrientation::kOutward;
  const NormalResult r = EstimateNormals(s.cloud, o);
  std::vector<int> interior;  // away from the open rims
  for (Eigen::Index i = 0; i < s.cloud.size(); ++i)
    if (std::abs(s.cloud.points(2, i) - 0.5) < 0.04) interior.push_back(int(i));
  EXPECT_LT(Median(AngleErrorsDeg(r.normals, s.true_normals, false, interior)), 1.0);
  for (int i : interior) ASSERT_GT(r.normals.col(i).dot(s.true_normals.col(i)), 0.0) << i;
}

TEST(Normals, SingleViewPointsTowardsViewpoint) {
  // Front half of a sphere seen from the origin: every normal faces the sensor.
  auto s = test::Sphere(4000, 0.05, Eigen::Vector3d(0, 0, 0.5), 0.0);
  std::vector<Eigen::Index> front;
  for (Eigen::Index i = 0; i < s.cloud.size(); ++i)
    if (s.true_normals(2, i) < -0.2) front.push_back(i);
  Cloud c = ExtractIndices(s.cloud, front);
  const NormalResult r = EstimateNormals(c);
  EXPECT_EQ(r.orientation, NormalOrientation::kViewpoint);
  for (Eigen::Index i = 0; i < c.size(); ++i) {
    ASSERT_GE(r.normals.col(i).dot(-c.points.col(i)), 0.0);
    EXPECT_GT(r.normals.col(i).dot(s.true_normals.col(front[std::size_t(i)])), 0.99);
  }
}

using test::RenderScene;

TEST(Normals, OrganizedMatchesAnalyticAndKeepsLayout) {
  Eigen::Matrix3Xd truth;
  Cloud c = RenderScene(160, 120, &truth);
  c.points.col(5).setConstant(std::nan(""));  // a hole
  const NormalResult r = EstimateNormals(c);
  EXPECT_EQ(r.method, NormalMethod::kOrganized);
  EXPECT_EQ(r.normals.cols(), c.size());
  EXPECT_FALSE(r.normals.col(5).allFinite());
  EXPECT_GT(r.num_valid, 0.85 * c.size());
  std::vector<int> valid;
  for (Eigen::Index i = 0; i < c.size(); ++i)
    if (r.normals.col(i).allFinite()) valid.push_back(int(i));
  EXPECT_LT(Median(AngleErrorsDeg(r.normals, truth, false, valid)), 2.0);
  for (int i : valid) ASSERT_GE(r.normals.col(i).dot(-c.points.col(i)), 0.0);
  // kNN on the same organized cloud agrees.
  NormalOptions o;
  o.method = NormalMethod::kKnn;
  const NormalResult k = EstimateNormals(c, o);
  EXPECT_LT(Median(AngleErrorsDeg(k.normals, truth, false, valid)), 2.0);
}

// Exact k = 30 neighbours on a surface whose density changes 100-fold (a dense
// patch inside a sparse sheet, plus a few isolated points): the radius guess,
// the heap fallback and the ring search all run. Same sets for 1 and 2 threads.
TEST(PointGrid, Knn30OnVaryingDensitySurfaceMatchesBruteForce) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < 60; ++i)
    for (int j = 0; j < 60; ++j) p.emplace_back(0.1 + 0.001 * i, 0.1 + 0.001 * j, 0.5 + 0.0002 * u(rng));
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 30; ++j) {
      const Eigen::Vector3d q(0.01 * i, 0.01 * j, 0.5 + 0.002 * u(rng));
      if (q.x() < 0.1 || q.x() > 0.16 || q.y() < 0.1 || q.y() > 0.16) p.push_back(q);
    }
  for (int i = 0; i < 5; ++i) p.emplace_back(1.0 + i, -0.5, 0.5 * i);
  Eigen::Matrix3Xd pts(3, Eigen::Index(p.size()));
  for (std::size_t i = 0; i < p.size(); ++i) pts.col(Eigen::Index(i)) = p[i];
  const int n = int(pts.cols());
  const ::graspeval::internal::PointGrid grid(pts, ::graspeval::internal::PointGrid::SuggestKnnCell(pts, 30));
  std::vector<std::vector<int>> sets[2];
  for (int t = 0; t < 2; ++t) {
    sets[t].assign(std::size_t(n), {});
    grid.ForEachKnn(30, t + 1, [&](Eigen::Index q, const int* ids, const float*, int count, int) {
      sets[t][std::size_t(q)].assign(ids, ids + count);
      std::sort(sets[t][std::size_t(q)].begin(), sets[t][std::size_t(q)].end());
    });
  }
  int checked = 0;
  for (int q = 0; q < n; ++q) {
    ASSERT_EQ(sets[0][std::size_t(q)].size(), 30u) << q;
    EXPECT_EQ(sets[0][std::size_t(q)], sets[1][std::size_t(q)]) << q;
    if (q % 15 != 0 && q < n - 5) continue;
    std::vector<std::pair<double, int>> all;
    for (int j = 0; j < n; ++j) all.push_back({(pts.col(j) - pts.col(q)).squaredNorm(), j});
    std::nth_element(all.begin(), all.begin() + 29, all.end());
    const double kth = all[29].first;
    // Every returned point is within the true k-th distance (float rounding aside).
    for (int j : sets[0][std::size_t(q)])
      EXPECT_LE((pts.col(j) - pts.col(q)).squaredNorm(), kth * (1 + 1e-4) + 1e-12) << q << " " << j;
    ++checked;
  }
  EXPECT_GT(checked, 280);
}

// The organized kernel against a direct evaluation of its definition (window
// sums by explicit loops), with holes and depth edges, on several row bands.
TEST(Normals, OrganizedEqualsDirectWindowSums) {
  Eigen::Matrix3Xd truth;
  Cloud c = RenderScene(160, 120, &truth);
  std::mt19937 rng(9);
  std::uniform_int_distribution<int> pick(0, int(c.size()) - 1);
  for (int i = 0; i < 400; ++i) c.points.col(pick(rng)).setConstant(std::nan(""));
  NormalOptions o;
  o.method = NormalMethod::kOrganized;
  o.organized_edge_normals = false;  // the window sums alone (edge pixels are another test's)
  o.num_threads = 3;  // several bands
  const NormalResult r = EstimateNormals(c, o);
  const int w = c.width, h = c.height, rad = o.organized_window_px;
  const int min_side = std::max(1, rad * (2 * rad + 1) / 4);
  auto box = [&](int u0, int v0, int u1, int v1, double* s) {  // count, x, y, z and second moments
    for (int k = 0; k < 10; ++k) s[k] = 0;
    for (int v = std::max(0, v0); v <= std::min(h - 1, v1); ++v)
      for (int u = std::max(0, u0); u <= std::min(w - 1, u1); ++u) {
        const Eigen::Vector3d p = c.points.col(Eigen::Index(v) * w + u);
        if (!p.allFinite()) continue;
        s[0] += 1; s[1] += p.x(); s[2] += p.y(); s[3] += p.z();
        s[4] += p.x() * p.x(); s[5] += p.x() * p.y(); s[6] += p.x() * p.z();
        s[7] += p.y() * p.y(); s[8] += p.y() * p.z(); s[9] += p.z() * p.z();
      }
  };
  int compared = 0;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      if ((u + v) % 5 != 0) continue;  // every row and column, a fifth of the pixels
      const Eigen::Index i = Eigen::Index(v) * w + u;
      const Eigen::Vector3d p = c.points.col(i);
      bool want = p.allFinite();
      Eigen::Vector3d n = Eigen::Vector3d::Constant(std::nan(""));
      double curvature = std::nan("");
      if (want) {
        double s[4][10];
        box(u + 1, v - rad, u + rad, v + rad, s[0]);
        box(u - rad, v - rad, u - 1, v + rad, s[1]);
        box(u - rad, v + 1, u + rad, v + rad, s[2]);
        box(u - rad, v - rad, u + rad, v - 1, s[3]);
        Eigen::Vector3d mean[4];
        bool ok[4];
        for (int b = 0; b < 4; ++b) {
          ok[b] = s[b][0] >= min_side;
          if (ok[b]) mean[b] = Eigen::Vector3d(s[b][1], s[b][2], s[b][3]) / s[b][0];
          ok[b] = ok[b] && std::abs(mean[b].z() - p.z()) <= o.max_depth_change_ratio * std::abs(p.z());
        }
        Eigen::Vector3d tu, tv;
        if (ok[0] && ok[1]) tu = mean[0] - mean[1];
        else if (ok[0]) tu = mean[0] - p;
        else if (ok[1]) tu = p - mean[1];
        else want = false;
        if (ok[2] && ok[3]) tv = mean[2] - mean[3];
        else if (ok[2]) tv = mean[2] - p;
        else if (ok[3]) tv = p - mean[3];
        else want = false;
        if (want) {
          n = tu.cross(tv).normalized();
          if (n.dot(-p) < 0) n = -n;
          double all[10];
          box(u - rad, v - rad, u + rad, v + rad, all);
          const Eigen::Vector3d m = Eigen::Vector3d(all[1], all[2], all[3]) / all[0];
          Eigen::Matrix3d cov;
          cov << all[4], all[5], all[6], all[5], all[7], all[8], all[6], all[8], all[9];
          cov = cov / all[0] - m * m.transpose();
          curvature = std::clamp(n.dot(cov * n) / cov.trace(), 0.0, 1.0 / 3.0);
        }
      }
      ASSERT_EQ(r.normals.col(i).allFinite(), want) << u << "," << v;
      if (!want) continue;
      EXPECT_LT((r.normals.col(i) - n).norm(), 1e-7) << u << "," << v;
      EXPECT_NEAR(r.curvature[i], curvature, 1e-4) << u << "," << v;
      ++compared;
    }
  EXPECT_GT(compared, int(0.8 * c.size() / 5));
  Eigen::Index finite_normals = 0;
  for (Eigen::Index i = 0; i < c.size(); ++i) finite_normals += r.normals.col(i).allFinite();
  EXPECT_EQ(r.num_valid, finite_normals);
  // One band and many bands agree.
  o.num_threads = 1;
  const NormalResult one = EstimateNormals(c, o);
  EXPECT_EQ(one.num_valid, r.num_valid);
  for (Eigen::Index i = 0; i < c.size(); ++i) {
    if (one.normals.col(i).allFinite()) {
      ASSERT_LT((one.normals.col(i) - r.normals.col(i)).norm(), 1e-9) << i;
    }
  }
}

TEST(Normals, KnnIdenticalForAnyThreadCount) {
  const auto s = test::Sphere(6000, 0.05, Eigen::Vector3d(0, 0, 0.6), 0.001);
  NormalOptions o;
  o.method = NormalMethod::kKnn;
  o.orientation = NormalOrientation::kViewpoint;
  o.num_threads = 1;
  const NormalResult one = EstimateNormals(s.cloud, o);
  for (int t : {2, 3}) {
    o.num_threads = t;
    const NormalResult r = EstimateNormals(s.cloud, o);
    EXPECT_EQ(r.num_valid, one.num_valid);
    EXPECT_TRUE(r.normals.cwiseEqual(one.normals).all()) << t << " threads";
    EXPECT_TRUE(r.curvature.cwiseEqual(one.curvature).all()) << t << " threads";
  }
}

TEST(Normals, RejectsBadOptions) {
  Cloud c = test::Sphere(100, 0.05, Eigen::Vector3d::Zero(), 0).cloud;
  NormalOptions o;
  o.k = 2;
  EXPECT_THROW(EstimateNormals(c, o), std::invalid_argument);
  o = NormalOptions{};
  o.method = NormalMethod::kOrganized;
  EXPECT_THROW(EstimateNormals(c, o), std::invalid_argument);
  o = NormalOptions{};
  o.radius_m = -1;
  EXPECT_THROW(EstimateNormals(c, o), std::invalid_argument);
}

// Corrupt values a few points carry (1e30 m, 3e38 m): treated like NaN points
// (NaN normals), the rest unaffected. Single-precision squared distances
// between such points overflow; the neighbour search used to spin on them.
TEST(Normals, AbsurdlyFarPointsAreLeftOutLikeNaN) {
  const auto s = test::Sphere(2000, 0.05, Eigen::Vector3d::Zero(), 0.0);
  Cloud c = s.cloud;
  const Eigen::Index n = c.size();
  const double far[] = {1e30, -3e38, 6e36, 2e9, -1e12, 1e20};
  c.points.conservativeResize(3, n + 12);
  for (int i = 0; i < 12; ++i) c.points.col(n + i) << far[i % 6], 0.01 * i, far[(i + 2) % 6];
  for (const NormalMethod method : {NormalMethod::kKnn, NormalMethod::kRadius}) {
    NormalOptions o;
    o.method = method;
    o.k = 10;
    o.radius_m = 0.008;
    const NormalResult r = EstimateNormals(c, o);
    EXPECT_EQ(r.num_valid, n);
    for (int i = 0; i < 12; ++i) EXPECT_FALSE(r.normals.col(n + i).allFinite()) << i;
    EXPECT_LT(Median(AngleErrorsDeg(r.normals.leftCols(n), s.true_normals)), 1.5);
  }
  // Nor do they move the choice of orientation: a single view with one corrupt
  // point still faces the sensor (its bounds would otherwise contain the sensor).
  auto front = test::Sphere(4000, 0.05, Eigen::Vector3d(0, 0, 0.5), 0.0);
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < front.cloud.size(); ++i)
    if (front.true_normals(2, i) < -0.2) keep.push_back(i);
  Cloud view = ExtractIndices(front.cloud, keep);
  view.points.conservativeResize(3, view.size() + 1);
  view.points.col(view.size() - 1) << 1e30, -1e30, -1e30;
  const NormalResult r = EstimateNormals(view);
  EXPECT_EQ(r.orientation, NormalOrientation::kViewpoint);
  for (Eigen::Index i = 0; i + 1 < view.size(); ++i) ASSERT_GE(r.normals.col(i).dot(-view.points.col(i)), 0.0) << i;
}

TEST(Normals, TinyAndEmptyClouds) {
  Cloud empty;
  EXPECT_EQ(EstimateNormals(empty).num_valid, 0);
  Cloud two;
  two.points = Eigen::Matrix3Xd::Random(3, 2);
  const NormalResult r = EstimateNormals(two);
  EXPECT_EQ(r.num_valid, 0);
  EXPECT_FALSE(r.normals.allFinite());
}

Mesh UnitCube() {
  Mesh m;
  m.vertices.resize(3, 8);
  for (int i = 0; i < 8; ++i) m.vertices.col(i) << (i & 1), (i >> 1) & 1, (i >> 2) & 1;
  m.triangles.resize(3, 12);
  // Counter-clockwise seen from outside.
  m.triangles << 0, 0, 4, 4, 0, 0, 2, 2, 0, 0, 1, 1,
                 2, 3, 5, 7, 1, 5, 7, 6, 4, 6, 3, 7,
                 3, 1, 7, 6, 5, 4, 3, 7, 6, 2, 7, 5;
  return m;
}

TEST(Sampling, AreaWeightedAndSeeded) {
  const Mesh cube = UnitCube();
  MeshSamplingOptions o;
  o.num_points = 60000;
  o.seed = 11;
  const Cloud c = SampleMeshSurface(cube, o);
  ASSERT_EQ(c.size(), 60000);
  int face_counts[6] = {0};
  const Eigen::Vector3d centre(0.5, 0.5, 0.5);
  for (Eigen::Index i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d p = c.points.col(i), n = c.normals.col(i);
    ASSERT_TRUE((p.array() >= -1e-12).all() && (p.array() <= 1 + 1e-12).all());
    ASSERT_GT(n.dot(p - centre), 0.0) << "normal not outward";
    int axis;
    n.cwiseAbs().maxCoeff(&axis);
    ASSERT_NEAR(std::abs(p[axis] - 0.5), 0.5, 1e-9) << "point not on the face of its normal";
    ++face_counts[2 * axis + (n[axis] > 0)];
  }
  // Binomial(60000, 1/6): sd ~ 91; 5 sd bounds.
  for (int f = 0; f < 6; ++f) EXPECT_NEAR(face_counts[f], 10000, 460) << f;
  const Cloud again = SampleMeshSurface(cube, o);
  EXPECT_EQ((again.points - c.points).cwiseAbs().maxCoeff(), 0.0);
  o.seed = 12;
  EXPECT_GT((SampleMeshSurface(cube, o).points - c.points).cwiseAbs().maxCoeff(), 0.1);
}

TEST(Sampling, WeightsTrianglesByArea) {
  Mesh m;  // two triangles, areas 1 and 3
  m.vertices.resize(3, 6);
  m.vertices << 0, 1, 0, 10, 13, 10,
                0, 0, 2, 0, 0, 2,
                0, 0, 0, 0, 0, 0;
  m.triangles.resize(3, 2);
  m.triangles << 0, 3, 1, 4, 2, 5;
  MeshSamplingOptions o;
  o.num_points = 40000;
  const Cloud c = SampleMeshSurface(m, o);
  int big = 0;
  for (Eigen::Index i = 0; i < c.size(); ++i) big += c.points(0, i) >= 10;
  EXPECT_NEAR(big, 30000, 5 * std::sqrt(40000 * 0.75 * 0.25));
  Mesh degenerate = m;
  degenerate.vertices.row(1).setZero();
  EXPECT_THROW(SampleMeshSurface(degenerate, o), std::invalid_argument);
}

TEST(Preprocess, CropKeepsOrganizationAndVoxelReduces) {
  Eigen::Matrix3Xd truth;
  const Cloud c = RenderScene(80, 60, &truth);
  CropBoxOptions co;
  co.max_m = Eigen::Vector3d(1, 1, 0.9);
  const Cloud cropped = CropBox(c, co);
  EXPECT_TRUE(cropped.organized());
  EXPECT_EQ(cropped.size(), c.size());
  int kept = 0;
  for (Eigen::Index i = 0; i < c.size(); ++i) {
    const bool in = c.points(2, i) <= 0.9;
    EXPECT_EQ(cropped.points.col(i).allFinite(), in);
    kept += in;
  }
  co.keep_organized = false;
  EXPECT_EQ(CropBox(c, co).size(), kept);
  const Cloud v = VoxelDownsample(c, VoxelOptions{0.02});
  EXPECT_FALSE(v.organized());
  EXPECT_LT(v.size(), c.size() / 4);
  EXPECT_GT(v.size(), 20);
}

TEST(Preprocess, PlaneFoundAndOrientedTowardsViewpoint) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  std::normal_distribution<double> noise(0, 0.002);
  Cloud c;
  c.points.resize(3, 6000);
  for (int i = 0; i < 4000; ++i) c.points.col(i) << u(rng), 0.3 + noise(rng), 1.0 + u(rng);  // floor y = 0.3
  for (int i = 4000; i < 6000; ++i) c.points.col(i) << 0.1 * u(rng), 0.3 - 0.1 - 0.2 * u(rng), 1.0 + 0.1 * u(rng);  // a box
  const PlaneResult p = DetectDominantPlane(c);
  ASSERT_TRUE(p.found);
  EXPECT_GT(p.normal.dot(Eigen::Vector3d(0, -1, 0)), 0.999);  // towards the origin (camera)
  EXPECT_NEAR(p.offset_m, 0.3, 0.005);
  EXPECT_GE(p.inliers.size(), 3950u);
  EXPECT_LE(p.inliers.size(), 4200u);
  const Cloud rest = RemovePlane(c, p, false);
  EXPECT_LE(rest.size(), 2050);
  const auto clusters = EuclideanClusters(rest, ClusterOptions{0.02, 100});
  ASSERT_GE(clusters.size(), 1u);
  EXPECT_GT(clusters[0].size(), 1800u);
}

TEST(Preprocess, StatisticalOutliersRemoved) {
  auto s = test::Sphere(2000, 0.05, Eigen::Vector3d::Zero(), 0);
  Cloud c = s.cloud;
  c.points.conservativeResize(3, 2010);
  for (int i = 2000; i < 2010; ++i) c.points.col(i) = Eigen::Vector3d::Constant(0.3 + 0.05 * (i - 2000));
  const Cloud f = RemoveStatisticalOutliers(c, OutlierOptions{});
  EXPECT_LE(f.size(), 2000);
  EXPECT_GT(f.size(), 1900);
  EXPECT_LT(f.points.cwiseAbs().maxCoeff(), 0.051);
}

}  // namespace
}  // namespace graspeval::perception
