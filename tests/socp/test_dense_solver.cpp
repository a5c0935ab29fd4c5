// DenseSolver against known answers, against the sparse Solver on grasp
// problems, and on infeasible, unbounded and rank-deficient problems; every
// verdict is checked by residuals recomputed here on the original data.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "graspeval/socp/dense_solver.hpp"
#include "graspeval/socp/solver.hpp"
#include "socp/socp_grasp_problems.hpp"
#include "socp/socp_test_util.hpp"

namespace graspeval::socp {
namespace {

using test::Check;
using test::MakeKnownProblem;

Result SolveDense(const Problem& p, const Settings& s = {}) {
  DenseSolver solver(s);
  solver.Setup(p);
  return solver.Solve();
}

void ExpectOptimal(const Problem& p, const Result& r, double optimum) {
  ASSERT_EQ(ToString(r.status), "solved") << "iterations " << r.iterations;
  const auto res = Check(p, r.x, r.y, r.z, r.s);
  EXPECT_LE(res.primal, 1e-8);
  EXPECT_LE(res.dual, 1e-8);
  EXPECT_LE(res.cone_s, 1e-9);
  EXPECT_LE(res.cone_z, 1e-9);
  EXPECT_NEAR(r.primal_residual, res.primal, 1e-12 + 1e-6 * res.primal);
  EXPECT_NEAR(r.dual_residual, res.dual, 1e-12 + 1e-6 * res.dual);
  EXPECT_NEAR(r.primal_objective, optimum, 1e-6 * (1.0 + std::abs(optimum)));
  EXPECT_NEAR(r.dual_objective, optimum, 1e-6 * (1.0 + std::abs(optimum)));
}

TEST(DenseSolver, KnownAnswersWithAndWithoutEqualities) {
  const Cones shapes[] = {Cones{6, {}}, Cones{4, {3, 3}}, Cones{3, {4, 2, 5}}, Cones{0, {3, 3, 3}}};
  int case_index = 0;
  for (const Cones& cones : shapes)
    for (int p : {0, 2, 5}) {
      const auto k = MakeKnownProblem(10, p, cones, 100 + case_index++);
      SCOPED_TRACE(case_index);
      ExpectOptimal(k.problem, SolveDense(k.problem), k.optimum);
    }
}

TEST(DenseSolver, MatchesSparseSolverOnGraspProblems) {
  for (int contacts : {2, 3, 4})
    for (bool soft : {false, true}) {
      const auto family = test::RequiredForceFamily(contacts, soft, 40, 11);
      DenseSolver dense;
      dense.Setup(family[0]);
      for (size_t i = 0; i < family.size(); ++i) {
        SCOPED_TRACE(testing::Message() << contacts << " contacts, soft " << soft << ", #" << i);
        dense.Update(family[i]);
        const Result d = dense.Solve();
        const Result s = Solve(family[i]);
        // Two point contacts cannot resist a torque about their line.
        ASSERT_EQ(ToString(s.status), contacts == 2 && !soft ? "primal_infeasible" : "solved");
        ASSERT_EQ(ToString(d.status), ToString(s.status));
        if (d.status == Status::kPrimalInfeasible) {
          const Problem& p = family[i];
          const Eigen::VectorXd cert = p.A.transpose() * d.y + p.G.transpose() * d.z;
          EXPECT_LE(cert.lpNorm<Eigen::Infinity>(), 1e-8);
          EXPECT_NEAR(p.b.dot(d.y) + p.h.dot(d.z), -1.0, 1e-9);
          continue;
        }
        const auto res = Check(family[i], d.x, d.y, d.z, d.s);
        EXPECT_LE(res.primal, 1e-8);
        EXPECT_LE(res.dual, 1e-8);
        EXPECT_LE(res.cone_s, 1e-9);
        EXPECT_NEAR(d.primal_objective, s.primal_objective,
                    1e-6 * (1.0 + std::abs(s.primal_objective)));
        EXPECT_LE(d.iterations, 25);
      }
    }
}

TEST(DenseSolver, RankDeficientEqualities) {
  // The rows of A twice (rank p, 2p rows), b consistent.
  const auto k = MakeKnownProblem(9, 3, Cones{3, {3, 3}}, 7);
  Problem p = k.problem;
  Eigen::MatrixXd a(p.A);
  Eigen::MatrixXd a2(6, 9);
  a2 << a, 2.0 * a;
  p.A = a2.sparseView();
  Eigen::VectorXd b2(6);
  b2 << p.b, 2.0 * p.b;
  p.b = b2;
  ExpectOptimal(p, SolveDense(p), k.optimum);
}

TEST(DenseSolver, InconsistentEqualitiesGiveACertificate) {
  const auto k = MakeKnownProblem(9, 2, Cones{3, {3, 3}}, 8);
  Problem p = k.problem;
  Eigen::MatrixXd a(p.A);
  Eigen::MatrixXd a2(3, 9);
  a2 << a, a.row(0) + a.row(1);
  p.A = a2.sparseView();
  Eigen::VectorXd b2(3);
  b2 << p.b, p.b[0] + p.b[1] + 1.0;  // contradicts the first two rows
  p.b = b2;
  const Result r = SolveDense(p);
  ASSERT_EQ(r.status, Status::kPrimalInfeasible);
  EXPECT_LE((p.A.transpose() * r.y).lpNorm<Eigen::Infinity>(), 1e-9);
  EXPECT_NEAR(p.b.dot(r.y), -1.0, 1e-9);
}

TEST(DenseSolver, ConeAgainstHalfspaceIsPrimalInfeasible) {
  const Problem p = test::ConeAgainstHalfspaceProblem();
  const Result r = SolveDense(p);
  ASSERT_EQ(r.status, Status::kPrimalInfeasible);
  EXPECT_NEAR(p.h.dot(r.z), -1.0, 1e-9);
  EXPECT_LE((p.G.transpose() * r.z).lpNorm<Eigen::Infinity>(), 1e-8);
  const auto res = Check(p, Eigen::VectorXd::Zero(2), Eigen::VectorXd(), r.z, r.z);
  EXPECT_LE(res.cone_z, 1e-9);
}

TEST(DenseSolver, InfeasibleGraspIsPrimalInfeasibleAsForTheSparseSolver) {
  // Two frictionless-like contacts (mu tiny) on one side cannot lift the
  // weight: both solvers must prove infeasibility.
  Problem p = test::RequiredForceProblem(2, false);
  Eigen::MatrixXd g(p.G);
  for (int i = 0; i < g.rows(); ++i)
    for (int j = 0; j < g.cols(); ++j)
      if (g(i, j) == -0.5) g(i, j) = -1e-3;
  p.G = g.sparseView();
  const Result s = Solve(p);
  const Result d = SolveDense(p);
  EXPECT_EQ(ToString(s.status), "primal_infeasible");
  ASSERT_EQ(ToString(d.status), "primal_infeasible");
  const Eigen::VectorXd cert = p.A.transpose() * d.y + p.G.transpose() * d.z;
  EXPECT_LE(cert.lpNorm<Eigen::Infinity>(), 1e-8);
  EXPECT_NEAR(p.b.dot(d.y) + p.h.dot(d.z), -1.0, 1e-9);
  const auto res = Check(p, Eigen::VectorXd::Zero(p.c.size()), d.y, d.z, d.z);
  EXPECT_LE(res.cone_z, 1e-9);
}

TEST(DenseSolver, UnboundedIsDualInfeasible) {
  const Problem p = test::UnboundedRayProblem();
  const Result r = SolveDense(p);
  ASSERT_EQ(r.status, Status::kDualInfeasible);
  EXPECT_NEAR(p.c.dot(r.x), -1.0, 1e-9);
  EXPECT_LE((p.A * r.x).lpNorm<Eigen::Infinity>(), 1e-9);
  const Eigen::VectorXd mgx = -(p.G * r.x);
  const auto res = Check(p, r.x, Eigen::VectorXd::Zero(1), mgx, mgx);
  EXPECT_LE(res.cone_s, 1e-7);
}

TEST(DenseSolver, UpdateMatchesAFreshSetup) {
  const auto family = test::RequiredForceFamily(2, true, 5, 3);
  DenseSolver kept;
  kept.Setup(family[0]);
  for (const Problem& p : family) {
    ASSERT_TRUE(kept.SameShape(p));
    kept.Update(p);
    const Result a = kept.Solve();
    const Result b = SolveDense(p);
    EXPECT_EQ(a.status, b.status);
    EXPECT_EQ(a.iterations, b.iterations);
    EXPECT_DOUBLE_EQ(a.primal_objective, b.primal_objective);
  }
}

TEST(DenseSolver, RejectsBadAndLargeProblems) {
  DenseSolver s;
  Problem p = test::RequiredForceProblem(2, true);
  Problem bad = p;
  bad.h[0] = std::nan("");
  EXPECT_THROW(s.Setup(bad), std::invalid_argument);
  s.Setup(p);
  Problem other = test::RequiredForceProblem(3, true);
  EXPECT_FALSE(s.SameShape(other));
  EXPECT_THROW(s.Update(other), std::invalid_argument);
  const auto big = MakeKnownProblem(DenseSolver::kMaxVariables + 1, 0, Cones{70, {}}, 5);
  EXPECT_FALSE(DenseSolver::Suits(big.problem));
  EXPECT_THROW(s.Setup(big.problem), std::invalid_argument);
}

TEST(DenseSolver, IterationLimitIsReported) {
  const auto k = MakeKnownProblem(10, 3, Cones{4, {3, 3}}, 9);
  Settings st;
  st.max_iterations = 2;
  const Result r = SolveDense(k.problem, st);
  EXPECT_EQ(r.status, Status::kMaxIterations);
  EXPECT_EQ(r.iterations, 2);
}

}  // namespace
}  // namespace graspeval::socp
