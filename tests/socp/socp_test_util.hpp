// Problem generators for the SOCP tests: known optima by construction.
#pragma once

#include <random>
#include <vector>

#include "graspeval/socp/solver.hpp"

namespace graspeval::socp::test {

struct KnownProblem {
  Problem problem;
  Eigen::VectorXd x, y, z, s;
  double optimum = 0.0;
};

/// Random sparse matrix with the given density (at least one entry per column).
inline SparseMatrix RandomSparse(int rows, int cols, double density, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), p(0.0, 1.0);
  std::uniform_int_distribution<int> pick(0, std::max(rows - 1, 0));
  std::vector<Eigen::Triplet<double>> t;
  for (int j = 0; j < cols; ++j) {
    if (rows == 0) break;
    const int forced = pick(rng);
    for (int i = 0; i < rows; ++i)
      if (i == forced || p(rng) < density) t.emplace_back(i, j, u(rng));
  }
  SparseMatrix m(rows, cols);
  m.setFromTriplets(t.begin(), t.end());
  m.makeCompressed();
  return m;
}

/// Complementary s*, z* in K, then b = A x*, h = G x* + s*, c = -A'y* - G'z*:
/// the optimum is c'x*.
inline KnownProblem MakeKnownProblem(int n, int p, const Cones& cones, unsigned seed, double density = 0.3) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), pos(0.1, 2.0), coin(0.0, 1.0);
  KnownProblem k;
  const int m = cones.Dimension();
  k.problem.cones = cones;
  k.problem.A = RandomSparse(p, n, density, rng);
  // G gets an identity-like block so the cone rows bound x.
  SparseMatrix g = RandomSparse(m, n, density, rng);
  k.problem.G = g;
  k.x = Eigen::VectorXd::NullaryExpr(n, [&] { return u(rng); });
  k.y = Eigen::VectorXd::NullaryExpr(p, [&] { return u(rng); });
  k.s = Eigen::VectorXd::Zero(m);
  k.z = Eigen::VectorXd::Zero(m);
  for (int i = 0; i < cones.nonneg; ++i) {
    if (coin(rng) < 0.5) k.s[i] = pos(rng); else k.z[i] = pos(rng);
  }
  int off = cones.nonneg;
  for (int q : cones.soc) {
    const double c = coin(rng);
    if (q == 1) {
      if (c < 0.5) k.s[off] = pos(rng); else k.z[off] = pos(rng);
    } else if (c < 0.5) {
      // Both on the boundary, opposite directions.
      Eigen::VectorXd d = Eigen::VectorXd::NullaryExpr(q - 1, [&] { return u(rng); });
      d.normalize();
      const double a = pos(rng), b = pos(rng);
      k.s[off] = a;
      k.z[off] = b;
      k.s.segment(off + 1, q - 1) = a * d;
      k.z.segment(off + 1, q - 1) = -b * d;
    } else {
      // One strictly inside, the other zero.
      Eigen::VectorXd d = Eigen::VectorXd::NullaryExpr(q - 1, [&] { return u(rng); });
      d *= 0.5 / std::max(d.norm(), 1e-3) * coin(rng);
      Eigen::VectorXd v(q);
      v[0] = pos(rng);
      v.tail(q - 1) = v[0] * d;
      if (c < 0.75) k.s.segment(off, q) = v; else k.z.segment(off, q) = v;
    }
    off += q;
  }
  k.problem.b = k.problem.A * k.x;
  k.problem.h = k.problem.G * k.x + k.s;
  k.problem.c = -(k.problem.A.transpose() * k.y) - k.problem.G.transpose() * k.z;
  k.optimum = k.problem.c.dot(k.x);
  return k;
}

/// Residuals of (x, s) and (y, z) on `problem`, recomputed here independently.
struct Residuals {
  double primal = 0, dual = 0, cone_s = 0, cone_z = 0;
};
inline Residuals Check(const Problem& pr, const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                       const Eigen::VectorXd& z, const Eigen::VectorXd& s) {
  Residuals r;
  auto inf = [](const Eigen::VectorXd& v) { return v.size() ? v.lpNorm<Eigen::Infinity>() : 0.0; };
  const double rp1 = pr.A.rows() ? inf(pr.A * x - pr.b) / (1 + inf(pr.b)) : 0.0;
  const double rp2 = pr.G.rows() ? inf(pr.G * x + s - pr.h) / (1 + inf(pr.h)) : 0.0;
  r.primal = std::max(rp1, rp2);
  Eigen::VectorXd d = pr.c;
  if (pr.A.rows()) d += pr.A.transpose() * y;
  if (pr.G.rows()) d += pr.G.transpose() * z;
  r.dual = inf(d) / (1 + inf(pr.c));
  // Cone violation (negative min eigenvalue).
  auto viol = [&](const Eigen::VectorXd& v) {
    double worst = 0;
    for (int i = 0; i < pr.cones.nonneg; ++i) worst = std::max(worst, -v[i]);
    int off = pr.cones.nonneg;
    for (int q : pr.cones.soc) {
      worst = std::max(worst, v.segment(off + 1, q - 1).norm() - v[off]);
      off += q;
    }
    return worst;
  };
  r.cone_s = viol(s);
  r.cone_z = viol(z);
  return r;
}

/// min -x0 - x1 s.t. x0 = x1, x0, x1 >= 0, (x2, x0) in Q2: unbounded along
/// x0 = x1 = t (dual infeasible).
inline Problem UnboundedRayProblem() {
  Problem p;
  p.c = Eigen::Vector3d(-1, -1, 0);
  Eigen::MatrixXd a(1, 3);
  a << 1, -1, 0;
  p.A = a.sparseView();
  p.b = Eigen::VectorXd::Zero(1);
  Eigen::MatrixXd g(4, 3);
  g << -1, 0, 0, 0, -1, 0,  // x0, x1 >= 0
      0, 0, -1, -1, 0, 0;   // Q2: (x2, x0)
  p.G = g.sparseView();
  p.h = Eigen::Vector4d(0, 0, 0, 0);
  p.cones.nonneg = 2;
  p.cones.soc = {2};
  return p;
}

/// ||(x0, x1)|| <= 1 and x0 >= 2: primal infeasible, the certificate through the cone.
inline Problem ConeAgainstHalfspaceProblem() {
  Problem p;
  p.c = Eigen::Vector2d(1.0, 1.0);
  Eigen::MatrixXd g(4, 2);
  g << -1, 0,  // nonneg row: h - G x = -2 + x0 >= 0
      0, 0,    // Q3 t: 1
      -1, 0,   // Q3: x0
      0, -1;   // Q3: x1
  p.G = g.sparseView();
  p.h = Eigen::Vector4d(-2, 1, 0, 0);
  p.cones.nonneg = 1;
  p.cones.soc = {3};
  return p;
}

}  // namespace graspeval::socp::test
