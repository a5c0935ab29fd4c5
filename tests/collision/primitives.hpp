// Primitive objects with exact answers for the collision tests: boxes and
// cylinders as triangle meshes and as sampled clouds with analytic normals.
#pragma once

#include "graspeval/cloud.hpp"
#include "graspeval/collision/gripper.hpp"
#include "graspeval/mesh.hpp"
#include "random_pose.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <random>
#include <vector>

namespace graspeval::collision::test {

using ::graspeval::test::RandomPose;

/// A simple gripper with round numbers: 0.08 m stroke, 0.01 m min opening,
/// pads 0.02 x 0.02 m centred on the TCP, fingers 0.01 thick and 0.08 long
/// (tip at z = 0.01), palm box x +-0.02, y +-0.06, z in [-0.09, -0.07].
inline ParallelJawGripper TestGripper() {
  ParallelJawGripper g;
  g.name = "test";
  g.max_opening_m = 0.08;
  g.min_opening_m = 0.01;
  g.pad_width_m = g.pad_height_m = 0.02;
  g.pad_center_z_m = 0.0;
  g.finger_thickness_m = 0.01;
  g.finger_length_m = 0.08;
  OrientedBox palm;
  palm.center = Eigen::Vector3d(0, 0, -0.08);
  palm.half_extents = Eigen::Vector3d(0.02, 0.06, 0.01);
  g.palm_boxes = {palm};
  return g;
}

/// `g` with every length multiplied by `s` > 0 (openings, pads, fingers, boxes).
inline ParallelJawGripper ScaledGripper(ParallelJawGripper g, double s) {
  for (double* v : {&g.max_opening_m, &g.min_opening_m, &g.pad_width_m, &g.pad_height_m, &g.pad_center_z_m,
                    &g.finger_thickness_m, &g.finger_length_m})
    *v *= s;
  for (auto* boxes : {&g.finger_extra_boxes, &g.palm_boxes})
    for (OrientedBox& b : *boxes) {
      b.center *= s;
      b.half_extents *= s;
    }
  return g;
}

inline Mesh BoxMesh(const Eigen::Vector3d& half, const Eigen::Isometry3d& X) {
  Mesh m;
  m.vertices.resize(3, 8);
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d s((i & 1) ? 1 : -1, (i & 2) ? 1 : -1, (i & 4) ? 1 : -1);
    m.vertices.col(i) = X * Eigen::Vector3d(s.cwiseProduct(half));
  }
  // Counter-clockwise seen from outside.
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  m.triangles.resize(3, 12);
  for (int t = 0; t < 12; ++t) m.triangles.col(t) = Eigen::Vector3i(f[t][0], f[t][1], f[t][2]);
  return m;
}

/// Cylinder of radius r along `axis` (0 = x, 2 = z) from -half_len to half_len,
/// n segments; vertex k at angle 2 pi k / n from the first of the other two axes.
inline Mesh CylinderMesh(double r, double half_len, int n, int axis, const Eigen::Isometry3d& X) {
  const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
  Mesh m;
  m.vertices.resize(3, 2 * n + 2);
  for (int k = 0; k < n; ++k) {
    const double th = 2.0 * M_PI * k / n;
    for (int e = 0; e < 2; ++e) {
      Eigen::Vector3d p = Eigen::Vector3d::Zero();
      p[axis] = e == 0 ? -half_len : half_len;
      p[a1] = r * std::cos(th);
      p[a2] = r * std::sin(th);
      m.vertices.col(2 * k + e) = X * p;
    }
  }
  Eigen::Vector3d c0 = Eigen::Vector3d::Zero(), c1 = Eigen::Vector3d::Zero();
  c0[axis] = -half_len;
  c1[axis] = half_len;
  m.vertices.col(2 * n) = X * c0;
  m.vertices.col(2 * n + 1) = X * c1;
  std::vector<Eigen::Vector3i> tris;
  for (int k = 0; k < n; ++k) {
    const int kn = (k + 1) % n;
    const int b0 = 2 * k, t0 = 2 * k + 1, b1 = 2 * kn, t1 = 2 * kn + 1;
    // (a1, a2, axis) is right-handed, so increasing angle is CCW about +axis.
    tris.emplace_back(b0, b1, t1);
    tris.emplace_back(b0, t1, t0);
    tris.emplace_back(2 * n, b1, b0);
    tris.emplace_back(2 * n + 1, t0, t1);
  }
  m.triangles.resize(3, Eigen::Index(tris.size()));
  for (size_t i = 0; i < tris.size(); ++i) m.triangles.col(Eigen::Index(i)) = tris[i];
  return m;
}

inline void Append(Cloud& c, const std::vector<Eigen::Vector3d>& p, const std::vector<Eigen::Vector3d>& n) {
  const Eigen::Index old = c.points.cols();
  c.points.conservativeResize(3, old + Eigen::Index(p.size()));
  c.normals.conservativeResize(3, old + Eigen::Index(n.size()));
  for (size_t i = 0; i < p.size(); ++i) {
    c.points.col(old + Eigen::Index(i)) = p[i];
    c.normals.col(old + Eigen::Index(i)) = n[i];
  }
}

/// Points on the surface of the box on a grid of about `spacing` (edges
/// included, points symmetric about each face centre), outward normals.
inline Cloud BoxCloud(const Eigen::Vector3d& half, double spacing, const Eigen::Isometry3d& X) {
  std::vector<Eigen::Vector3d> pts, nrm;
  for (int axis = 0; axis < 3; ++axis) {
    const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    const int n1 = int(std::ceil(2 * half[a1] / spacing)), n2 = int(std::ceil(2 * half[a2] / spacing));
    for (int s = -1; s <= 1; s += 2) {
      for (int i = 0; i <= n1; ++i) {
        for (int j = 0; j <= n2; ++j) {
          Eigen::Vector3d p;
          p[axis] = s * half[axis];
          p[a1] = -half[a1] + 2 * half[a1] * i / n1;
          p[a2] = -half[a2] + 2 * half[a2] * j / n2;
          Eigen::Vector3d n = Eigen::Vector3d::Zero();
          n[axis] = s;
          pts.push_back(X * p);
          nrm.push_back(X.linear() * n);
        }
      }
    }
  }
  Cloud c;
  Append(c, pts, nrm);
  return c;
}

/// Side surface of a cylinder (axis 0 = x or 2 = z), angular samples n (angle
/// 0 on the first of the other axes), axial spacing, outward normals.
inline Cloud CylinderCloud(double r, double half_len, int n, double spacing, int axis, const Eigen::Isometry3d& X) {
  const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
  std::vector<Eigen::Vector3d> pts, nrm;
  const int nl = int(std::ceil(2 * half_len / spacing));
  for (int k = 0; k < n; ++k) {
    const double th = 2.0 * M_PI * k / n;
    for (int i = 0; i <= nl; ++i) {
      Eigen::Vector3d p = Eigen::Vector3d::Zero(), nn = Eigen::Vector3d::Zero();
      p[axis] = -half_len + 2 * half_len * i / nl;
      p[a1] = r * std::cos(th);
      p[a2] = r * std::sin(th);
      nn[a1] = std::cos(th);
      nn[a2] = std::sin(th);
      pts.push_back(X * p);
      nrm.push_back(X.linear() * nn);
    }
  }
  Cloud c;
  Append(c, pts, nrm);
  return c;
}

inline Eigen::Isometry3d Translation(double x, double y, double z) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}


}  // namespace graspeval::collision::test
