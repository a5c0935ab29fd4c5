// Grasp-sized required-force SOCPs, shared by the solver tests (iteration
// budgets), graspeval_bench and the optional ECOS comparison
// graspeval_bench_ecos, so that all of them use identical problems.
//
// Required force: min s s.t. G beta = -w, f_n,i <= s, friction cones.
//   soft finger: beta_i = (f_t, f_o, f_n, tau_n), (mu f_n, f_t, f_o) in Q3 and
//                gamma f_n -+ tau_n >= 0 (2 nonneg rows);
//   point contact: beta_i = (f_t, f_o, f_n), (mu f_n, f_t, f_o) in Q3.
// mu = 0.5, gamma = 0.01 m; contacts on a sphere of radius 3 cm, inward normals.
#pragma once

#include <Eigen/Geometry>

#include <cmath>
#include <random>
#include <vector>

#include "graspeval/socp/solver.hpp"

namespace graspeval::socp::test {

inline Eigen::Matrix3d Hat(const Eigen::Vector3d& p) {
  Eigen::Matrix3d h;
  h << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
  return h;
}

// Contact frame [t o n] with n the inward normal.
inline Eigen::Matrix3d ContactFrame(const Eigen::Vector3d& n) {
  int axis = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(n[i]) < std::abs(n[axis])) axis = i;
  const Eigen::Vector3d t = Eigen::Vector3d::Unit(axis).cross(n).normalized();
  Eigen::Matrix3d r;
  r.col(0) = t;
  r.col(1) = n.cross(t);
  r.col(2) = n;
  return r;
}

// Contacts on a sphere of radius 3 cm around the centre, inward normals.
inline std::vector<Eigen::Vector3d> ContactPoints(int count) {
  std::vector<Eigen::Vector3d> pts;
  const double radius = 0.03;
  if (count == 2) {
    pts = {Eigen::Vector3d(radius, 0, 0), Eigen::Vector3d(-radius, 0, 0)};
    return pts;
  }
  const double golden = std::acos(-1.0) * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < count; ++i) {
    const double z = 1.0 - (i + 0.5) * 2.0 / count;
    const double r = std::sqrt(1.0 - z * z);
    pts.emplace_back(radius * r * std::cos(golden * i), radius * r * std::sin(golden * i),
                     radius * z);
  }
  return pts;
}

// The default wrench: gravity on 0.5 kg, slightly tilted, plus a small torque.
inline Eigen::Matrix<double, 6, 1> DefaultWrench() {
  Eigen::Matrix<double, 6, 1> w;
  w << 0.3, -0.2, -4.905, 0.01, 0.02, -0.005;  // [f (N); tau (N m)]
  return w;
}

// rotation turns the contact layout about the centre; wrench is [f; tau].
inline Problem RequiredForceProblem(int contacts, bool soft,
                                    const Eigen::Matrix3d& rotation = Eigen::Matrix3d::Identity(),
                                    const Eigen::Matrix<double, 6, 1>& wrench = DefaultWrench()) {
  const double mu = 0.5, gamma = 0.01;
  const int k = soft ? 4 : 3;
  const int n = k * contacts + 1;
  std::vector<Eigen::Vector3d> pts = ContactPoints(contacts);
  for (Eigen::Vector3d& q : pts) q = rotation * q;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(6, n);
  const int nonneg = contacts * (soft ? 3 : 1);
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(nonneg + 3 * contacts, n);
  for (int i = 0; i < contacts; ++i) {
    const Eigen::Matrix3d r = ContactFrame(-pts[i].normalized());
    a.block(0, k * i, 3, 3) = r;
    a.block(3, k * i, 3, 3) = Hat(pts[i]) * r;
    if (soft) a.block(3, k * i + 3, 3, 1) = r.col(2);
    const int fn = k * i + 2;
    g(i, fn) = 1.0;  // s - f_n >= 0
    g(i, n - 1) = -1.0;
    if (soft) {
      g(contacts + 2 * i, fn) = -gamma;  // gamma f_n - tau_n >= 0
      g(contacts + 2 * i, k * i + 3) = 1.0;
      g(contacts + 2 * i + 1, fn) = -gamma;  // gamma f_n + tau_n >= 0
      g(contacts + 2 * i + 1, k * i + 3) = -1.0;
    }
    const int row = nonneg + 3 * i;
    g(row, fn) = -mu;
    g(row + 1, k * i) = -1.0;
    g(row + 2, k * i + 1) = -1.0;
  }
  Problem p;
  p.c = Eigen::VectorXd::Zero(n);
  p.c[n - 1] = 1.0;
  p.A = a.sparseView();
  p.G = g.sparseView();
  p.b = -wrench;
  p.h = Eigen::VectorXd::Zero(g.rows());
  p.cones.nonneg = nonneg;
  p.cones.soc.assign(contacts, 3);
  return p;
}

/// count problems of one size: the layout turned by random rotations, and a
/// random wrench (gravity on 0.5 kg in a random direction, torque of about
/// 0.01 N m); fixed seed.
inline std::vector<Problem> RequiredForceFamily(int contacts, bool soft, int count,
                                                unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> nd;
  std::vector<Problem> out;
  for (int i = 0; i < count; ++i) {
    Eigen::Quaterniond q(nd(rng), nd(rng), nd(rng), nd(rng));
    q.normalize();
    Eigen::Vector3d g(nd(rng), nd(rng), nd(rng));
    g.normalize();
    Eigen::Matrix<double, 6, 1> w;
    w.head<3>() = 4.905 * g;
    w.tail<3>() = 0.01 * Eigen::Vector3d(nd(rng), nd(rng), nd(rng));
    out.push_back(RequiredForceProblem(contacts, soft, q.toRotationMatrix(), w));
  }
  return out;
}

}  // namespace graspeval::socp::test
