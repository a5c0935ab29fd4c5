// SparseLdl: factor and solves against a dense reference on random
// quasi-definite matrices, and the dynamic regularisation of a zero pivot.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <random>
#include <vector>

#include "socp/internal.hpp"

namespace {

using graspeval::socp::internal::SparseLdl;

struct UpperCsc {
  std::vector<int> col_ptr, row_idx;
  std::vector<double> values;
};

// Upper triangle of m in CSC (entries with |m_ij| > 0).
UpperCsc ToUpperCsc(const Eigen::MatrixXd& m) {
  UpperCsc u;
  u.col_ptr.push_back(0);
  for (int j = 0; j < m.cols(); ++j) {
    for (int i = 0; i <= j; ++i)
      if (m(i, j) != 0.0) {
        u.row_idx.push_back(i);
        u.values.push_back(m(i, j));
      }
    u.col_ptr.push_back(static_cast<int>(u.row_idx.size()));
  }
  return u;
}

// [[P, B'], [B, -N]] with P, N positive definite and sparse B: quasi-definite,
// so LDL' exists in any symmetric order with d > 0 on the first np pivots.
Eigen::MatrixXd RandomQuasiDefinite(int np, int nn, double density, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), coin(0.0, 1.0);
  const int n = np + nn;
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const bool same = (i < np) == (j < np);
      if (coin(rng) < (same ? 0.3 * density : density)) m(i, j) = m(j, i) = u(rng);
    }
  // Diagonal dominance keeps each block definite.
  for (int i = 0; i < n; ++i) {
    double off = 0.0;
    for (int j = 0; j < n; ++j)
      if (j != i && (i < np) == (j < np)) off += std::abs(m(i, j));
    m(i, i) = (i < np ? 1.0 : -1.0) * (off + 0.5 + coin(rng));
  }
  return m;
}

TEST(SparseLdl, SolvesMatchDenseReference) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const int np = 5 + trial, nn = 3 + trial / 2;
    const Eigen::MatrixXd m = RandomQuasiDefinite(np, nn, 0.25, rng);
    const int n = np + nn;
    const UpperCsc u = ToUpperCsc(m);
    std::vector<int8_t> sign(n, 1);
    for (int i = np; i < n; ++i) sign[i] = -1;
    SparseLdl ldl;
    ldl.Analyze(n, u.col_ptr, u.row_idx);
    ASSERT_EQ(ldl.Factor(u.values, sign, 1e-13, 1e-7), 0) << "trial " << trial;

    std::normal_distribution<double> nd;
    Eigen::VectorXd b1(n), b2(n);
    for (int i = 0; i < n; ++i) {
      b1[i] = nd(rng);
      b2[i] = nd(rng);
    }
    const Eigen::VectorXd ref1 = m.partialPivLu().solve(b1), ref2 = m.partialPivLu().solve(b2);
    Eigen::VectorXd x1 = b1, x2 = b2, s1 = b1;
    ldl.Solve2(x1.data(), x2.data());
    ldl.Solve(s1.data());
    const double scale = 1.0 + ref1.lpNorm<Eigen::Infinity>() + ref2.lpNorm<Eigen::Infinity>();
    EXPECT_LT((x1 - ref1).lpNorm<Eigen::Infinity>(), 1e-10 * scale) << "trial " << trial;
    EXPECT_LT((x2 - ref2).lpNorm<Eigen::Infinity>(), 1e-10 * scale) << "trial " << trial;
    // Solve2's first right-hand side is Solve's, bit for bit or to rounding.
    EXPECT_LT((x1 - s1).lpNorm<Eigen::Infinity>(), 1e-13 * scale) << "trial " << trial;
  }
}

TEST(SparseLdl, ZeroPivotIsBumpedToDelta) {
  // [[0, 1], [1, -1]]: the first pivot is 0 where +1 is expected.
  Eigen::MatrixXd m(2, 2);
  m << 0.0, 1.0, 1.0, -1.0;
  // ToUpperCsc would drop the zero: the pattern keeps it on the diagonal.
  const UpperCsc u{{0, 1, 3}, {0, 0, 1}, {0.0, 1.0, -1.0}};
  SparseLdl ldl;
  ldl.Analyze(2, u.col_ptr, u.row_idx);
  const std::vector<int8_t> sign = {1, -1};
  const double delta = 1e-6;
  EXPECT_EQ(ldl.Factor(u.values, sign, 1e-13, delta), 1);
  // With d0 = delta the second pivot is -1 - 1 / delta: x solves the bumped matrix.
  Eigen::MatrixXd bumped = m;
  bumped(0, 0) = delta;
  Eigen::VectorXd b(2), x(2);
  b << 1.0, 2.0;
  x = b;
  ldl.Solve(x.data());
  const Eigen::VectorXd ref = bumped.partialPivLu().solve(b);
  EXPECT_LT((x - ref).lpNorm<Eigen::Infinity>(), 1e-9 * (1.0 + ref.lpNorm<Eigen::Infinity>()));
}

TEST(SparseLdl, NonFinitePivotFails) {
  const UpperCsc u{{0, 1, 3}, {0, 0, 1}, {1e-300, 1e200, -1.0}};
  SparseLdl ldl;
  ldl.Analyze(2, u.col_ptr, u.row_idx);
  EXPECT_EQ(ldl.Factor(u.values, {1, -1}, 0.0, 1e-7), -1);
}

}  // namespace
