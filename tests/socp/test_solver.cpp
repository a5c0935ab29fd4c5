// Known-answer, property and infeasibility tests of graspeval::socp::Solver.
#include <gtest/gtest.h>

#include <Eigen/LU>

#include <cmath>
#include <limits>
#include <random>

#include "graspeval/socp/solver.hpp"
#include "socp/internal.hpp"
#include "socp/socp_grasp_problems.hpp"
#include "socp/socp_test_util.hpp"

namespace graspeval::socp {
namespace {

using test::Check;
using test::MakeKnownProblem;

constexpr double kTol = 1e-7;

void ExpectOptimal(const Problem& pr, const Result& r, double optimum, double rel = 1e-6) {
  ASSERT_EQ(ToString(r.status), "solved") << "iterations " << r.iterations;
  const auto res = Check(pr, r.x, r.y, r.z, r.s);
  EXPECT_LE(res.primal, kTol);
  EXPECT_LE(res.dual, kTol);
  EXPECT_LE(res.cone_s, 1e-9);
  EXPECT_LE(res.cone_z, 1e-9);
  EXPECT_NEAR(r.primal_residual, res.primal, 1e-12 + 1e-6 * res.primal);
  EXPECT_NEAR(r.dual_residual, res.dual, 1e-12 + 1e-6 * res.dual);
  EXPECT_NEAR(r.primal_objective, optimum, rel * (1.0 + std::abs(optimum)));
  EXPECT_NEAR(r.dual_objective, optimum, rel * (1.0 + std::abs(optimum)));
}

TEST(SocExpansion, ReproducesScalingAndKeepsSigns) {
  for (double r : {0.0, 1e-8, 1e-3, 0.3, 1.0, 10.0, 1e3}) {
    const double w0 = std::sqrt(1.0 + r * r);
    const auto e = internal::ComputeSocExpansion(w0, r);
    // Restricted to span{e0, what}: 2 w w' - J = D + u u' - v v'.
    Eigen::Matrix2d target;
    target << 2 * w0 * w0 - 1, 2 * w0 * r, 2 * w0 * r, 2 * r * r + 1;
    Eigen::Vector2d u(e.u0, e.u1), v(e.v0, e.v1);
    Eigen::Matrix2d d = Eigen::Vector2d(e.d1, 1.0).asDiagonal();
    Eigen::Matrix2d got = d + u * u.transpose() - v * v.transpose();
    if (r > 0) {
      EXPECT_LE((got - target).norm(), 1e-9 * target.norm()) << "r=" << r;
    }
    // D - v v' positive definite: the negative group of the expanded KKT.
    Eigen::Matrix2d pd = d - v * v.transpose();
    EXPECT_GT(pd.determinant(), 0.0) << "r=" << r;
    EXPECT_GT(pd(0, 0), 0.0) << "r=" << r;
  }
}

TEST(MaxStepSoc, MatchesBisection) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 200; ++trial) {
    const int q = 1 + trial % 5;
    Eigen::VectorXd x(q), d(q);
    for (int i = 0; i < q; ++i) { x[i] = u(rng); d[i] = 3 * u(rng); }
    x[0] = x.tail(q - 1).norm() + 0.1 + std::abs(u(rng));
    auto inside = [&](double a) {
      Eigen::VectorXd v = x + a * d;
      return v[0] >= v.tail(q - 1).norm();
    };
    const double a = internal::MaxStepSoc(x.data(), d.data(), q);
    if (std::isinf(a)) {
      EXPECT_TRUE(inside(1e6));
      continue;
    }
    EXPECT_TRUE(inside(a * (1 - 1e-9)));
    EXPECT_FALSE(inside(a * (1 + 1e-6) + 1e-12));
  }
}

TEST(Settings, ValidateNamesField) {
  Settings s;
  s.tol_feas = -1;
  try {
    s.Validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("tol_feas"), std::string::npos);
  }
  Settings t;
  t.max_iterations = 0;
  EXPECT_THROW(t.Validate(), std::invalid_argument);
  EXPECT_NO_THROW(Settings{}.Validate());
}

TEST(Setup, RejectsBadProblems) {
  auto k = MakeKnownProblem(4, 1, Cones{2, {3}}, 1);
  Solver solver;
  {
    Problem p = k.problem;
    p.h.resize(3);
    EXPECT_THROW(solver.Setup(p), std::invalid_argument);
  }
  {
    Problem p = k.problem;
    p.c[0] = std::nan("");
    EXPECT_THROW(solver.Setup(p), std::invalid_argument);
  }
  {
    Problem p = k.problem;
    p.cones.soc = {0, 3};
    EXPECT_THROW(solver.Setup(p), std::invalid_argument);
  }
  {
    Problem p = k.problem;
    p.cones.nonneg = 3;
    try {
      solver.Setup(p);
      FAIL();
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("dimension"), std::string::npos);
    }
  }
  {
    Problem p = k.problem;
    p.G.coeffRef(0, 0) = std::numeric_limits<double>::infinity();
    EXPECT_THROW(solver.Setup(p), std::invalid_argument);
  }
}

TEST(ToString, Names) {
  EXPECT_EQ(ToString(Status::kSolved), "solved");
  EXPECT_EQ(ToString(Status::kAlmostPrimalInfeasible), "almost_primal_infeasible");
  EXPECT_EQ(ToString(Status::kInsufficientProgress), "insufficient_progress");
  EXPECT_EQ(ToString(Status::kMaxTime), "max_time");
}

struct Shape {
  int n, p;
  Cones cones;
};

class KnownAnswer : public ::testing::TestWithParam<int> {};

TEST_P(KnownAnswer, RandomConstructedOptimum) {
  const std::vector<Shape> shapes = {
      {5, 2, {3, {3}}},          {10, 3, {4, {3, 4, 2}}},     {20, 5, {10, {5, 5, 1}}},
      {8, 0, {6, {4, 3}}},       {12, 4, {0, {6, 6, 6}}},     {30, 10, {20, {3, 3, 3, 3, 10}}},
      {6, 2, {12, {}}},          {15, 5, {5, {40}}},          {25, 3, {5, {60, 3, 35}}},
  };
  const int idx = GetParam();
  const Shape& sh = shapes[idx % shapes.size()];
  auto k = MakeKnownProblem(sh.n, sh.p, sh.cones, 100 + idx);
  const Result r = Solve(k.problem);
  ExpectOptimal(k.problem, r, k.optimum);
}
INSTANTIATE_TEST_SUITE_P(Shapes, KnownAnswer, ::testing::Range(0, 54));

TEST(KnownAnswer, LargeConeExpansionMatchesDense) {
  auto k = MakeKnownProblem(20, 4, Cones{4, {50, 3}}, 11);
  Settings dense, sparse;
  dense.dense_cone_max_size = 100;
  sparse.dense_cone_max_size = 2;
  const Result a = Solve(k.problem, dense), b = Solve(k.problem, sparse);
  ExpectOptimal(k.problem, a, k.optimum);
  ExpectOptimal(k.problem, b, k.optimum);
  EXPECT_NEAR(a.primal_objective, b.primal_objective, 1e-7 * (1 + std::abs(k.optimum)));
}

// A large cone (sparse expansion) ends close to its boundary, where the expanded
// scaling is ill-conditioned; with its rows scaled by 1e3 the solve must still
// reach the full tolerances on the original data.
TEST(KnownAnswer, LargeScaledConeReachesFullAccuracy) {
  for (unsigned seed = 0; seed < 4; ++seed) {
    auto k = MakeKnownProblem(60, 10, Cones{10, {300}}, 200 + seed);
    Problem p = k.problem;
    Eigen::VectorXd row_scale = Eigen::VectorXd::Ones(p.G.rows());
    row_scale.tail(300).setConstant(1e3);  // one factor per cone keeps it a cone
    p.G = row_scale.asDiagonal() * p.G;
    p.h = p.h.cwiseProduct(row_scale);
    SCOPED_TRACE(seed);
    ExpectOptimal(p, Solve(p), k.optimum);
  }
}

// The stopping test judges the relative gap on the objective with its constant,
// as the final test does: with a constant that cancels most of an objective of
// about 100, the iterations must go on until the gap is small relative to what
// is left, and end kSolved rather than stop early and come back kAlmostSolved.
TEST(KnownAnswer, ObjectiveConstantEntersTheGapTest) {
  for (unsigned seed = 0; seed < 8; ++seed) {
    auto k = MakeKnownProblem(12, 3, Cones{4, {3, 4}}, 300 + seed);
    const double f = 100.0 / std::max(1.0, std::abs(k.optimum));
    Problem p = k.problem;
    p.c *= f;
    const double optimum = k.optimum * f;
    for (const double fraction : {0.05, 0.02, -0.03}) {
      const double target = fraction * std::abs(optimum);
      p.objective_constant = target - optimum;
      SCOPED_TRACE(testing::Message() << "seed " << seed << " objective " << target);
      const Result r = Solve(p);
      ASSERT_EQ(r.status, Status::kSolved);
      EXPECT_NEAR(r.primal_objective, target, 1e-6 * std::abs(optimum));
      EXPECT_LE(r.primal_residual, 1e-8);
      EXPECT_LE(r.dual_residual, 1e-8);
    }
  }
}

TEST(KnownAnswer, WithoutEquilibration) {
  auto k = MakeKnownProblem(10, 3, Cones{4, {3, 4}}, 12);
  Settings s;
  s.equilibrate = false;
  ExpectOptimal(k.problem, Solve(k.problem, s), k.optimum);
}

TEST(KnownAnswer, DuplicatedEqualityRows) {
  auto k = MakeKnownProblem(10, 3, Cones{4, {3, 4}}, 13);
  Problem p = k.problem;
  // Append copies of the equality rows: A has rank 3 but 6 rows.
  SparseMatrix a2(6, 10);
  std::vector<Eigen::Triplet<double>> t;
  for (int j = 0; j < 10; ++j)
    for (SparseMatrix::InnerIterator e(p.A, j); e; ++e) {
      t.emplace_back(e.row(), j, e.value());
      t.emplace_back(e.row() + 3, j, e.value());
    }
  a2.setFromTriplets(t.begin(), t.end());
  p.A = a2;
  Eigen::VectorXd b2(6);
  b2 << p.b, p.b;
  p.b = b2;
  ExpectOptimal(p, Solve(p), k.optimum);
}

TEST(KnownAnswer, BadlyScaledRows) {
  auto k = MakeKnownProblem(12, 4, Cones{6, {3, 4}}, 14);
  Problem p = k.problem;
  // Scale equality rows and nonneg rows by 1e-6 / 1e6 (cone rows as blocks).
  for (int j = 0; j < p.A.outerSize(); ++j)
    for (SparseMatrix::InnerIterator e(p.A, j); e; ++e) e.valueRef() *= e.row() % 2 ? 1e6 : 1e-6;
  for (int i = 0; i < p.b.size(); ++i) p.b[i] *= i % 2 ? 1e6 : 1e-6;
  for (int j = 0; j < p.G.outerSize(); ++j)
    for (SparseMatrix::InnerIterator e(p.G, j); e; ++e)
      if (e.row() < 6) e.valueRef() *= e.row() % 2 ? 1e-6 : 1e6;
  for (int i = 0; i < 6; ++i) p.h[i] *= i % 2 ? 1e-6 : 1e6;
  const Result r = Solve(p);
  // The optimum is unchanged (rows scaled, not the objective).
  ASSERT_TRUE(r.status == Status::kSolved || r.status == Status::kAlmostSolved) << ToString(r.status);
  const auto res = Check(p, r.x, r.y, r.z, r.s);
  if (r.status == Status::kSolved) {
    EXPECT_LE(res.primal, 1e-8);
    EXPECT_LE(res.dual, 1e-8);
  }
  EXPECT_NEAR(r.primal_objective, k.optimum, 1e-5 * (1 + std::abs(k.optimum)));
}

TEST(KnownAnswer, FreeVariablesAndNoEqualities) {
  // min t s.t. ||x - a|| <= t : free x, optimum 0 at x = a.
  Problem p;
  const int d = 3;
  p.c = Eigen::VectorXd::Zero(d + 1);
  p.c[d] = 1.0;
  p.A.resize(0, d + 1);
  p.b.resize(0);
  std::vector<Eigen::Triplet<double>> t;
  t.emplace_back(0, d, -1.0);
  for (int i = 0; i < d; ++i) t.emplace_back(1 + i, i, -1.0);
  p.G.resize(d + 1, d + 1);
  p.G.setFromTriplets(t.begin(), t.end());
  p.h = Eigen::VectorXd::Zero(d + 1);
  p.h.tail(d) << -1.0, 2.0, 0.5;
  p.cones.soc = {d + 1};
  const Result r = Solve(p);
  ASSERT_EQ(r.status, Status::kSolved);
  EXPECT_NEAR(r.primal_objective, 0.0, 1e-7);
  EXPECT_NEAR(r.x[0], 1.0, 1e-4);
  EXPECT_NEAR(r.x[1], -2.0, 1e-4);
  const auto res = Check(p, r.x, r.y, r.z, r.s);
  EXPECT_LE(res.primal, kTol);
  EXPECT_LE(res.dual, kTol);
}

TEST(KnownAnswer, PureLp) {
  // min -x1 - 2 x2 s.t. x1 + x2 <= 4, x1 + 3 x2 <= 6, x >= 0: optimum -5 at (3, 1).
  Problem p;
  p.c = Eigen::Vector2d(-1, -2);
  p.A.resize(0, 2);
  p.b.resize(0);
  Eigen::MatrixXd g(4, 2);
  g << 1, 1, 1, 3, -1, 0, 0, -1;
  p.G = g.sparseView();
  p.h = Eigen::Vector4d(4, 6, 0, 0);
  p.cones.nonneg = 4;
  const Result r = Solve(p);
  ExpectOptimal(p, r, -5.0, 1e-8);
  EXPECT_NEAR(r.x[0], 3.0, 1e-6);
  EXPECT_NEAR(r.x[1], 1.0, 1e-6);
}

TEST(KnownAnswer, SizeOneAndTwoCones) {
  // Q1 is t >= 0, Q2 is t >= |u|. min x0 + x1 s.t. x0 >= |x1 - 1| (Q2), x0 - 2 >= 0 (Q1)... optimum:
  // x0 = 2 (from Q1), x1 as small as possible with |x1 - 1| <= 2: x1 = -1 -> 1.
  Problem p;
  p.c = Eigen::Vector2d(1, 1);
  p.A.resize(0, 2);
  p.b.resize(0);
  Eigen::MatrixXd g(3, 2);
  g << -1, 0,  // Q1 row: x0 - 2 >= 0  -> h - G x = -2 + x0
      -1, 0,   // Q2 t: x0
      0, -1;   // Q2 u: x1 - 1
  p.G = g.sparseView();
  p.h = Eigen::Vector3d(-2, 0, -1);
  p.cones.soc = {1, 2};
  const Result r = Solve(p);
  ExpectOptimal(p, r, 1.0, 1e-8);
}

TEST(KnownAnswer, EmptyProblems) {
  {
    // Nothing but a constant.
    Problem p;
    p.objective_constant = 3.5;
    const Result r = Solve(p);
    EXPECT_EQ(r.status, Status::kSolved);
    EXPECT_DOUBLE_EQ(r.primal_objective, 3.5);
  }
  {
    // Free variables, zero cost, no constraints.
    Problem p;
    p.c = Eigen::VectorXd::Zero(3);
    const Result r = Solve(p);
    EXPECT_EQ(r.status, Status::kSolved);
    EXPECT_NEAR(r.primal_objective, 0.0, 1e-12);
  }
  {
    // Free variables with a cost: unbounded.
    Problem p;
    p.c = Eigen::Vector2d(1.0, -2.0);
    const Result r = Solve(p);
    EXPECT_EQ(r.status, Status::kDualInfeasible);
    EXPECT_LT(p.c.dot(r.x), 0.0);
  }
}

TEST(Infeasible, PrimalFromCertificate) {
  // Build a certificate first: z* in K, y* with A'y + G'z = 0 and b'y + h'z < 0.
  std::mt19937 rng(21);
  auto k = MakeKnownProblem(8, 3, Cones{4, {3, 4}}, 22);
  Problem p = k.problem;
  // Make the constraints x >= 0 (rows 0..3 of G are nonneg) contradictory:
  // add a nonneg row 1'x... simpler: replace two nonneg rows by x0 <= -1 and x0 >= 1.
  std::vector<Eigen::Triplet<double>> t;
  for (int j = 0; j < p.G.outerSize(); ++j)
    for (SparseMatrix::InnerIterator e(p.G, j); e; ++e)
      if (e.row() >= 2) t.emplace_back(e.row(), j, e.value());
  t.emplace_back(0, 0, 1.0);   // h0 - x0 >= 0, h0 = -1  -> x0 <= -1
  t.emplace_back(1, 0, -1.0);  // h1 + x0 >= 0, h1 = -1  -> x0 >= 1
  p.G.setZero();
  p.G.setFromTriplets(t.begin(), t.end());
  p.h[0] = -1.0;
  p.h[1] = -1.0;
  const Result r = Solve(p);
  ASSERT_EQ(r.status, Status::kPrimalInfeasible);
  // Certificate: A'y + G'z = 0, b'y + h'z = -1, z in K.
  Eigen::VectorXd atz = p.A.transpose() * r.y + p.G.transpose() * r.z;
  EXPECT_LE(atz.lpNorm<Eigen::Infinity>(), 1e-7);
  EXPECT_NEAR(p.b.dot(r.y) + p.h.dot(r.z), -1.0, 1e-9);
  const auto res = Check(p, Eigen::VectorXd::Zero(8), r.y, r.z, r.z);
  EXPECT_LE(res.cone_z, 1e-9);
  EXPECT_LE(r.dual_residual, 1e-7);
}

TEST(Infeasible, DualInfeasibleUnbounded) {
  const Problem p = test::UnboundedRayProblem();
  const Result r = Solve(p);
  ASSERT_EQ(r.status, Status::kDualInfeasible);
  EXPECT_NEAR(p.c.dot(r.x), -1.0, 1e-9);
  EXPECT_LE((p.A * r.x).lpNorm<Eigen::Infinity>(), 1e-7);
  const Eigen::VectorXd mgx = -(p.G * r.x);
  const auto res = Check(p, r.x, Eigen::VectorXd::Zero(1), mgx, mgx);
  EXPECT_LE(res.cone_s, 1e-7);
}

TEST(Update, ReusesPatternAndMatchesFreshSolve) {
  auto k1 = MakeKnownProblem(15, 4, Cones{5, {4, 3}}, 31);
  auto k2 = k1;
  // Same pattern, new values: perturb every value, rebuild the known answer.
  std::mt19937 rng(32);
  std::uniform_real_distribution<double> u(0.5, 1.5);
  for (int j = 0; j < k2.problem.A.nonZeros(); ++j) k2.problem.A.valuePtr()[j] *= u(rng);
  for (int j = 0; j < k2.problem.G.nonZeros(); ++j) k2.problem.G.valuePtr()[j] *= u(rng);
  k2.problem.b = k2.problem.A * k2.x;
  k2.problem.h = k2.problem.G * k2.x + k2.s;
  k2.problem.c = -(k2.problem.A.transpose() * k2.y) - k2.problem.G.transpose() * k2.z;
  k2.optimum = k2.problem.c.dot(k2.x);
  Solver solver;
  solver.Setup(k1.problem);
  ExpectOptimal(k1.problem, solver.Solve(), k1.optimum);
  ASSERT_TRUE(solver.SamePattern(k2.problem));
  solver.Update(k2.problem);
  const Result r2 = solver.Solve();
  EXPECT_EQ(r2.setup_time_s, 0.0);
  ExpectOptimal(k2.problem, r2, k2.optimum);
  // A different pattern is refused.
  auto k3 = MakeKnownProblem(15, 4, Cones{5, {4, 3}}, 33);
  EXPECT_FALSE(solver.SamePattern(k3.problem) && k3.problem.G.nonZeros() != k1.problem.G.nonZeros());
  Problem bad = k1.problem;
  bad.cones.soc = {3, 4};
  EXPECT_FALSE(solver.SamePattern(bad));
  EXPECT_THROW(solver.Update(bad), std::invalid_argument);
}

TEST(Update, UncompressedInputAndRepeatedSetup) {
  auto k1 = MakeKnownProblem(15, 4, Cones{5, {4, 3}}, 34);
  Solver solver;
  solver.Setup(k1.problem);
  ExpectOptimal(k1.problem, solver.Solve(), k1.optimum);
  // The same problem handed over uncompressed (values not contiguous).
  Problem loose = k1.problem;
  loose.A.uncompress();
  loose.G.uncompress();
  ASSERT_FALSE(loose.G.isCompressed());
  ASSERT_TRUE(solver.SamePattern(loose));
  solver.Update(loose);
  ExpectOptimal(k1.problem, solver.Solve(), k1.optimum);
  // A NaN in an uncompressed matrix is still found.
  Problem nan = loose;
  nan.G.coeffRef(nan.G.rows() - 1, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(solver.Update(nan), std::invalid_argument);
  // Setup() again with the same sizes and number of entries but columns in
  // another order: a new pattern, solved as from scratch.
  Eigen::VectorXi perm(15);
  for (int j = 0; j < 15; ++j) perm[j] = (j * 7) % 15;
  const Eigen::PermutationMatrix<Eigen::Dynamic> P(perm);
  Problem moved = k1.problem;
  moved.A = SparseMatrix(k1.problem.A * P);
  moved.G = SparseMatrix(k1.problem.G * P);
  moved.c = P.transpose() * k1.problem.c;
  ASSERT_EQ(moved.G.nonZeros(), k1.problem.G.nonZeros());
  ASSERT_FALSE(solver.SamePattern(moved));
  solver.Setup(moved);
  const Result r = solver.Solve();
  ExpectOptimal(moved, r, k1.optimum);
}

TEST(Status, MaxIterationsIsReported) {
  auto k = MakeKnownProblem(30, 10, Cones{20, {3, 3, 3, 3, 10}}, 41);
  Settings s;
  s.max_iterations = 2;
  const Result r = Solve(k.problem, s);
  EXPECT_EQ(r.status, Status::kMaxIterations);
  EXPECT_EQ(r.iterations, 2);
}

}  // namespace
}  // namespace graspeval::socp

namespace graspeval::socp {
namespace {

// Lobo, Vandenberghe, Boyd, Lebret (1998), "Applications of second-order cone
// programming", grasping force example, with the data of its AMPL model
// (Vanderbei's grasp.mod): 5 contacts on the paraboloid z = x^2 + y^2 at
// p_j = (0.3 + cos(2 pi j / 5), sin(2 pi j / 5)), unit normals v_j along
// (-2 x, -2 y, 1), mu = 0.3, external force (0, 0, -1), no external torque.
// min t s.t. v_j'f_j <= t, ||(I - v_j v_j') f_j|| <= mu v_j'f_j,
// sum f_j = (0, 0, 1), sum p_j x f_j = 0. Optimum 0.4910889644.
Problem LoboGraspProblem() {
  const int nc = 5;
  const double mu = 0.3, pi = std::acos(-1.0);
  const int n = 3 * nc + 1;
  Problem pr;
  pr.c = Eigen::VectorXd::Zero(n);
  pr.c[n - 1] = 1.0;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(6, n);
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(nc + 4 * nc, n);
  for (int k = 0; k < nc; ++k) {
    const double j = k + 1;
    const Eigen::Vector3d p(0.3 + std::cos(2 * pi * j / nc), std::sin(2 * pi * j / nc), 0.0);
    const Eigen::Vector3d pp(p.x(), p.y(), p.x() * p.x() + p.y() * p.y());
    const Eigen::Vector3d v = Eigen::Vector3d(-2 * pp.x(), -2 * pp.y(), 1.0).normalized();
    Eigen::Matrix3d hat;
    hat << 0, -pp.z(), pp.y(), pp.z(), 0, -pp.x(), -pp.y(), pp.x(), 0;
    a.block(0, 3 * k, 3, 3) = Eigen::Matrix3d::Identity();
    a.block(3, 3 * k, 3, 3) = hat;
    g.block(k, 3 * k, 1, 3) = v.transpose();
    g(k, n - 1) = -1.0;
    const int r = nc + 4 * k;
    g.block(r, 3 * k, 1, 3) = -mu * v.transpose();
    g.block(r + 1, 3 * k, 3, 3) = -(Eigen::Matrix3d::Identity() - v * v.transpose());
  }
  pr.A = a.sparseView();
  pr.b = Eigen::VectorXd::Zero(6);
  pr.b[2] = 1.0;
  pr.G = g.sparseView();
  pr.h = Eigen::VectorXd::Zero(g.rows());
  pr.cones.nonneg = nc;
  pr.cones.soc.assign(nc, 4);
  return pr;
}

TEST(KnownAnswer, LoboGraspExample) {
  const Problem pr = LoboGraspProblem();
  const Result r = Solve(pr);
  ExpectOptimal(pr, r, 0.4910889644, 1e-8);
  EXPECT_NEAR(r.x[15], 0.4910889644, 1e-8);
}

// Solves the first kFamily problems of the required-force family of soft
// fingers (socp_grasp_problems.hpp: contacts on a 3 cm sphere, turned by random
// rotations, random wrenches, |tau_n| <= 0.01 m f_n, fixed seed; the
// benchmarks' family), each to 1e-8 on the original data, and returns the mean
// iteration count.
double FamilyMeanIterations(int contacts) {
  constexpr int kFamily = 60;
  const std::vector<Problem> family = test::RequiredForceFamily(contacts, /*soft=*/true, kFamily);
  int total = 0;
  for (int i = 0; i < kFamily; ++i) {
    const Problem& pr = family[i];
    const Result r = Solve(pr);
    EXPECT_EQ(r.status, Status::kSolved) << "problem " << i;
    const auto res = Check(pr, r.x, r.y, r.z, r.s);
    EXPECT_LE(res.primal, 1e-8) << "problem " << i;
    EXPECT_LE(res.dual, 1e-8) << "problem " << i;
    EXPECT_LE(std::abs(r.primal_objective - r.dual_objective), 1e-7 * (1.0 + std::abs(r.primal_objective)));
    total += r.iterations;
  }
  return static_cast<double>(total) / kFamily;
}

// Iteration budgets that the centrality and terminal-step rules make. They
// are upper bounds: a change that needs more iterations fails here.
// Four fingers: holding the second-order term of the combined step in the
// centrality box cut the mean over these 60 problems from 10.53 to 9.52; the
// budget, 10.0, leaves half an iteration either way.
TEST(Convergence, ThinSoftFingerFamilyWithinIterationBudget) {
  EXPECT_LE(FamilyMeanIterations(4), 10.0);
}

// Pinches (two antipodal soft fingers): the deep-terminal step (0.9999 of the
// way once sigma < 1e-8) ends 7 of these 60 solves an iteration earlier, mean
// 5.20 -> 5.08.
TEST(Convergence, PinchFamilyWithinIterationBudget) {
  EXPECT_LE(FamilyMeanIterations(2), 5.15);
}

}  // namespace
}  // namespace graspeval::socp

namespace graspeval::socp {
namespace {

TEST(Infeasible, ConeAgainstHalfspace) {
  const Problem p = test::ConeAgainstHalfspaceProblem();
  const Result r = Solve(p);
  ASSERT_EQ(r.status, Status::kPrimalInfeasible);
  EXPECT_NEAR(p.h.dot(r.z), -1.0, 1e-9);
  EXPECT_LE((p.G.transpose() * r.z).lpNorm<Eigen::Infinity>(), 1e-8);
  EXPECT_GE(r.z[0], -1e-12);
  EXPECT_LE(r.z.segment(2, 2).norm(), r.z[1] + 1e-9);
}

TEST(Status, MaxTimeIsReported) {
  auto k = test::MakeKnownProblem(30, 10, Cones{20, {3, 3, 3, 3, 10}}, 42);
  Settings s;
  s.max_time_s = 1e-12;
  const Result r = Solve(k.problem, s);
  EXPECT_EQ(r.status, Status::kMaxTime);
}

}  // namespace
}  // namespace graspeval::socp
