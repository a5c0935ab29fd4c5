// Grasp metrics: analytic answers, properties, and a cross-check against cvxopt.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <random>
#include <stdexcept>
#include <vector>

#include "graspeval/mechanics/grasp_matrix.hpp"
#include "graspeval/mechanics/metrics.hpp"
#include "random_pose.hpp"
#include "test_util.hpp"

namespace graspeval::mechanics {
namespace {

constexpr double kG = 9.81;

ContactModel Model(ContactModelType type, double mu = 0.5, double gamma = 0.01) {
  ContactModel m;
  m.type = type;
  m.friction_coefficient = mu;
  m.torsional_friction_coefficient_m = gamma;
  return m;
}

// Two contacts at +-half_width on x, pushing inwards.
GraspInput TwoFinger(ContactModel model, double half_width = 0.03) {
  GraspInput g;
  g.model = model;
  g.contacts = {{Eigen::Vector3d(half_width, 0, 0), Eigen::Vector3d(-1, 0, 0)},
                {Eigen::Vector3d(-half_width, 0, 0), Eigen::Vector3d(1, 0, 0)}};
  return g;
}

ExternalWrench Gravity(double mass_kg) { return {"gravity", Eigen::Vector3d(0, 0, -kG * mass_kg), Eigen::Vector3d::Zero()}; }

// Residual of G beta + w for the returned forces, relative to 1 + |w|.
double EquilibriumResidual(const GraspInput& g, const ExternalWrench& w, const RequiredForceResult& r) {
  const SparseMatrix gm = GraspMatrix(g.contacts, g.model.type, g.center);
  const int k = g.model.NumWrenchCoordinates();
  Eigen::VectorXd beta(k * g.contacts.size());
  for (size_t i = 0; i < r.contact_forces.size(); ++i) beta.segment(i * k, k) = r.contact_forces[i];
  Eigen::VectorXd we(6);
  we << w.force_n, w.torque_nm;
  return (gm * beta + we).lpNorm<Eigen::Infinity>() / (1.0 + we.lpNorm<Eigen::Infinity>());
}

// Twelve (or six) frictionless contacts on a 10 cm cube.
GraspInput Cube(bool twelve) {
  GraspInput g;
  g.model = Model(ContactModelType::kFrictionless);
  for (int axis = 0; axis < 3; ++axis) {
    for (double side : {1.0, -1.0}) {
      const Eigen::Vector3d n = -side * Eigen::Vector3d::Unit(axis);
      const Eigen::Vector3d centre = 0.05 * side * Eigen::Vector3d::Unit(axis);
      if (!twelve) {
        g.contacts.push_back({centre, n});
        continue;
      }
      for (int off = 1; off <= 2; ++off) {
        const int other = (axis + off) % 3;
        g.contacts.push_back({centre + 0.02 * side * Eigen::Vector3d::Unit(other), n});
      }
    }
  }
  return g;
}

// ---------------------------------------------------------------------------
// Required force.

TEST(RequiredForce, AntipodalPointContactsHoldOneKilogram) {
  const GraspInput g = TwoFinger(Model(ContactModelType::kPointFriction, 0.5));
  const ExternalWrench w = Gravity(1.0);
  const RequiredForceResult r = EvaluateRequiredForce(g, w);
  ASSERT_EQ(r.status, RequiredForceStatus::kSolved) << socp::ToString(r.solver_status);
  EXPECT_NEAR(r.max_normal_force_n, kG / (2 * 0.5), 1e-6);  // mg / (2 mu)
  EXPECT_NEAR(r.total_normal_force_n, 2 * kG, 1e-5);
  ASSERT_EQ(r.contact_forces.size(), 2u);
  // Contact 0 (n = -x): t = +z carries +mg/2; contact 1 (n = +x): t = -z, so -mg/2.
  EXPECT_NEAR(r.contact_forces[0][0], kG / 2, 1e-5);
  EXPECT_NEAR(r.contact_forces[1][0], -kG / 2, 1e-5);
  EXPECT_NEAR(r.contact_forces[0][2], kG, 1e-5);
  EXPECT_LT(EquilibriumResidual(g, w, r), 1e-7);
  EXPECT_LT(r.wrench_residual, 1e-7);
}

TEST(RequiredForce, EllipticSoftFingerAgainstTwistAboutContactLine) {
  GraspInput g = TwoFinger(Model(ContactModelType::kEllipticSoftFinger, 0.5));
  g.model.ellipse_e_t = g.model.ellipse_e_o = 1.0;
  g.model.ellipse_e_n_m = 0.01;
  const ExternalWrench w{"twist", Eigen::Vector3d(0, 0, -kG), Eigen::Vector3d(0.1, 0, 0)};
  const RequiredForceResult r = EvaluateRequiredForce(g, w);
  ASSERT_EQ(r.status, RequiredForceStatus::kSolved) << socp::ToString(r.solver_status);
  // Each finger: sqrt(4.905^2 + (0.05 / 0.01)^2) <= 0.5 f_n  =>  f_n = 14.0084 (cvxopt: 14.008430).
  EXPECT_NEAR(r.max_normal_force_n, 2.0 * std::hypot(kG / 2, 5.0), 1e-5);
  EXPECT_NEAR(r.max_normal_force_n, 14.008429601, 1e-5);
  EXPECT_LT(EquilibriumResidual(g, w, r), 1e-7);
}

TEST(RequiredForce, DesignExampleSoftFinger) {
  GraspInput g = TwoFinger(Model(ContactModelType::kSoftFinger, 0.5, 0.01));
  g.max_normal_force_n = 100.0;
  const ExternalWrench w{"gravity", Eigen::Vector3d(0, 0, -4.905), Eigen::Vector3d::Zero()};
  const RequiredForceResult r = EvaluateRequiredForce(g, w);
  ASSERT_EQ(r.status, RequiredForceStatus::kSolved);
  EXPECT_NEAR(r.max_normal_force_n, 4.905, 1e-6);
  EXPECT_NEAR(r.total_normal_force_n, 9.81, 1e-5);
  EXPECT_NEAR(r.contact_forces[0][0], 2.4525, 1e-5);
  EXPECT_NEAR(r.contact_forces[1][0], -2.4525, 1e-5);
  EXPECT_NEAR(r.contact_forces[0][3], 0.0, 1e-6);
}

TEST(RequiredForce, InfeasibleWrenches) {
  // Point contacts cannot resist a twist about the line through them.
  const GraspInput pf = TwoFinger(Model(ContactModelType::kPointFriction, 0.5));
  const ExternalWrench twist{"twist", Eigen::Vector3d::Zero(), Eigen::Vector3d(0.1, 0, 0)};
  RequiredForceResult r = EvaluateRequiredForce(pf, twist);
  EXPECT_EQ(r.status, RequiredForceStatus::kInfeasible) << socp::ToString(r.solver_status);
  EXPECT_TRUE(std::isinf(r.max_normal_force_n));
  EXPECT_TRUE(r.contact_forces.empty());
  ASSERT_EQ(r.infeasibility_certificate.size(), 6);
  EXPECT_GT(r.infeasibility_certificate.dot((Eigen::VectorXd(6) << twist.force_n, twist.torque_nm).finished()), 0.0);
  // Frictionless fingers cannot hold a weight across their line.
  const GraspInput frictionless = TwoFinger(Model(ContactModelType::kFrictionless));
  r = EvaluateRequiredForce(frictionless, Gravity(1.0));
  EXPECT_EQ(r.status, RequiredForceStatus::kInfeasible);
  ASSERT_EQ(r.infeasibility_certificate.size(), 6);
  const Eigen::MatrixXd gm(GraspMatrix(frictionless.contacts, frictionless.model.type, frictionless.center));
  EXPECT_LT((gm.transpose() * r.infeasibility_certificate).norm(), 1e-12);  // G'y = 0
  Eigen::VectorXd we(6);
  we << Gravity(1.0).force_n, Gravity(1.0).torque_nm;
  EXPECT_GT(we.dot(r.infeasibility_certificate), 0.0);
  // Pulling the object out along the approach of fingers that only touch one side.
  GraspInput one_side = pf;
  one_side.contacts[1] = {Eigen::Vector3d(0.03, 0.01, 0), Eigen::Vector3d(-1, 0, 0)};
  r = EvaluateRequiredForce(one_side, {"pull", Eigen::Vector3d(-5.0, 0, 0), Eigen::Vector3d::Zero()});
  EXPECT_EQ(r.status, RequiredForceStatus::kInfeasible);
}

TEST(RequiredForce, MaxNormalForceBelowTheNeedIsInfeasible) {
  GraspInput g = TwoFinger(Model(ContactModelType::kPointFriction, 0.5));
  g.max_normal_force_n = 9.7;  // need 9.81
  EXPECT_EQ(EvaluateRequiredForce(g, Gravity(1.0)).status, RequiredForceStatus::kInfeasible);
  g.max_normal_force_n = 9.9;
  const RequiredForceResult r = EvaluateRequiredForce(g, Gravity(1.0));
  ASSERT_EQ(r.status, RequiredForceStatus::kSolved);
  EXPECT_NEAR(r.max_normal_force_n, kG, 1e-6);
}

// Two soft fingers barely in force closure (margin about 5e-5: one contact's
// line of action lies 1 degree outside its friction cone, torsion carries the
// rest), from a sparse scan. Holding 0.5 kg takes more than a kilonewton, and
// the optimum is approached with absolute gaps that grow with the objective for
// several iterations: the solver must not take that for a stall. Reference:
// cvxopt on an independent formulation (forces in {B}, the cones written out),
// 1133.38691 N.
TEST(RequiredForce, MarginalSoftFingerPairNeedsAKilonewton) {
  GraspInput g;
  g.model = Model(ContactModelType::kSoftFinger, 0.5, 0.003);
  g.contacts = {{Eigen::Vector3d(-0.060525998, 0.13680001, 0.035999),
                 Eigen::Vector3d(-0.6551033889349538, -0.2736625740806539, -0.7042360011767995).normalized()},
                {Eigen::Vector3d(-0.093938001, 0.12067, 0.024398999),
                 Eigen::Vector3d(0.9842720734372135, 0.16453789224625978, 0.06430993287795471).normalized()}};
  g.center = Eigen::Vector3d(-0.029080944605541545, 0.10265265228463466, 0.02730195734985393);
  const ExternalWrench w{"gravity", Eigen::Vector3d(0, 0.5 * kG, 0), Eigen::Vector3d::Zero()};
  const RequiredForceResult r = EvaluateRequiredForce(g, w);
  ASSERT_EQ(r.status, RequiredForceStatus::kSolved) << socp::ToString(r.solver_status);
  EXPECT_NEAR(r.max_normal_force_n, 1133.38691, 1133.38691 * 1e-5);
  EXPECT_LT(EquilibriumResidual(g, w, r), 1e-6);
  g.max_normal_force_n = 70.0;  // a gripper's limit: certainly not
  EXPECT_EQ(EvaluateRequiredForce(g, w).status, RequiredForceStatus::kInfeasible);
}

// ---------------------------------------------------------------------------
// Force closure.

TEST(ForceClosure, TwoPointContactsAreNeverForceClosure) {
  const ForceClosureResult r = EvaluateForceClosure(TwoFinger(Model(ContactModelType::kPointFriction, 0.5)));
  EXPECT_EQ(r.rank, 5);
  EXPECT_FALSE(r.value);
  // f_n = 1/2 each; t <= f_n and t <= mu f_n: the margin is still 0.25.
  EXPECT_NEAR(r.margin, 0.25, 1e-6);
}

TEST(ForceClosure, TwoSoftFingersAre) {
  GraspInput g = TwoFinger(Model(ContactModelType::kSoftFinger, 0.5, 0.01));
  g.torque_reference_length_m = 0.05;
  const ForceClosureResult r = EvaluateForceClosure(g);
  EXPECT_EQ(r.rank, 6);
  EXPECT_TRUE(r.value);
  EXPECT_NEAR(r.margin, 0.005, 1e-6);  // gamma f_n - |tau_n| >= t with f_n = 1/2
  GraspInput e = TwoFinger(Model(ContactModelType::kEllipticSoftFinger, 0.5));
  EXPECT_TRUE(EvaluateForceClosure(e).value);
}

TEST(ForceClosure, CubeFaceCentresAreNotButOffsetPairsAre) {
  const ForceClosureResult six = EvaluateForceClosure(Cube(false));
  EXPECT_EQ(six.rank, 3);
  EXPECT_FALSE(six.value);
  const ForceClosureResult twelve = EvaluateForceClosure(Cube(true));
  EXPECT_EQ(twelve.rank, 6);
  EXPECT_TRUE(twelve.value) << twelve.margin;
  EXPECT_GT(twelve.margin, 1e-3);
}

TEST(ForceClosure, NoEquilibriumAtAllGivesMinusInfinity) {
  // Both fingers push along -x: sum f_n = 1 with zero net force is impossible.
  GraspInput g = TwoFinger(Model(ContactModelType::kFrictionless));
  g.contacts[1].inward_normal = Eigen::Vector3d(-1, 0, 0);
  const ForceClosureResult r = EvaluateForceClosure(g);
  EXPECT_FALSE(r.value);
  EXPECT_TRUE(std::isinf(r.margin) && r.margin < 0) << r.margin;
}

// ---------------------------------------------------------------------------
// Antipodal.

TEST(Antipodal, NguyenAngles) {
  GraspInput g = TwoFinger(Model(ContactModelType::kPointFriction, 0.5));  // atan(0.5) = 0.4636
  AntipodalResult r = EvaluateAntipodal(g);
  EXPECT_TRUE(r.value);
  EXPECT_NEAR(r.angles_rad[0], 0.0, 1e-12);
  EXPECT_NEAR(r.angles_rad[1], 0.0, 1e-12);
  g.contacts[0].inward_normal = Eigen::Vector3d(-std::cos(0.45), std::sin(0.45), 0);
  r = EvaluateAntipodal(g);
  EXPECT_TRUE(r.value);
  EXPECT_NEAR(r.angles_rad[0], 0.45, 1e-12);
  g.contacts[1].inward_normal = Eigen::Vector3d(std::cos(0.48), 0, std::sin(0.48));
  r = EvaluateAntipodal(g);
  EXPECT_FALSE(r.value);
  EXPECT_NEAR(r.angles_rad[1], 0.48, 1e-12);
  g.contacts[1].position = g.contacts[0].position;
  r = EvaluateAntipodal(g);
  EXPECT_FALSE(r.value);
  EXPECT_TRUE(std::isnan(r.angles_rad[0]));
  g.contacts.push_back(g.contacts[0]);
  EXPECT_THROW(EvaluateAntipodal(g), std::invalid_argument);
}

// ---------------------------------------------------------------------------
// Epsilon.

TEST(Epsilon, DegenerateSetsGiveZeroWithoutCrashing) {
  EpsilonResult r = EvaluateEpsilon(TwoFinger(Model(ContactModelType::kPointFriction, 0.5)));
  EXPECT_EQ(r.rank, 5);
  EXPECT_EQ(r.value, 0.0);
  r = EvaluateEpsilon(Cube(false));
  EXPECT_EQ(r.rank, 3);
  EXPECT_EQ(r.value, 0.0);
  GraspInput single;
  single.model = Model(ContactModelType::kSoftFinger);
  single.contacts = {{Eigen::Vector3d(0.03, 0, 0), Eigen::Vector3d(-1, 0, 0)}};
  EXPECT_EQ(EvaluateEpsilon(single).value, 0.0);
}

TEST(Epsilon, PositiveForForceClosureGraspsAndBelowEverySupport) {
  std::mt19937 rng(5);
  std::normal_distribution<double> gauss;
  for (const GraspInput& g : {Cube(true), TwoFinger(Model(ContactModelType::kSoftFinger, 0.5, 0.01))}) {
    const EpsilonResult r = EvaluateEpsilon(g);
    EXPECT_EQ(r.rank, 6);
    EXPECT_GT(r.value, 1e-4);
    // The ball of radius epsilon is inside the hull: every support value exceeds it.
    const Eigen::MatrixXd w = PrimitiveWrenches(g);
    for (int i = 0; i < 2000; ++i) {
      Eigen::VectorXd u(6);
      for (int j = 0; j < 6; ++j) u[j] = gauss(rng);
      u.normalize();
      EXPECT_GE((u.transpose() * w).maxCoeff(), r.value - 1e-12);
    }
  }
}

TEST(Epsilon, RefusesHugeHullsInsteadOfRunningForMinutes) {
  GraspInput g;
  g.model = Model(ContactModelType::kSoftFinger, 0.5, 0.01);  // 16 primitives per contact
  for (int i = 0; i < 65; ++i) g.contacts.push_back({Eigen::Vector3d(0.03, 0, 0), Eigen::Vector3d(-1, 0, 0)});
  EXPECT_EQ(NumPrimitiveWrenches(g), 65 * 16);
  EXPECT_THROW(EvaluateEpsilon(g), std::invalid_argument);
  EXPECT_FALSE(MetricSelection::AllThatApply(g).epsilon);  // left out of the defaults
  g.contacts.pop_back();
  EXPECT_TRUE(MetricSelection::AllThatApply(g).epsilon);
  EXPECT_EQ(PrimitiveWrenches(TwoFinger(Model(ContactModelType::kEllipticSoftFinger))).cols(), 2 * 10);
}

TEST(Epsilon, GrowsWithFriction) {
  double previous = 0.0;
  for (double mu : {0.2, 0.4, 0.8}) {
    const double e = EvaluateEpsilon(TwoFinger(Model(ContactModelType::kSoftFinger, mu, 0.01))).value;
    EXPECT_GT(e, previous) << mu;
    previous = e;
  }
}

TEST(Epsilon, TwoFingerSoftIsLimitedByTorsion) {
  // Every primitive wrench has tau_x / rho = +-gamma / rho (the torsion about
  // the contact line; p x f has no x component for contacts on the x-axis), so
  // the hull lies between the planes tau_x / rho = +-gamma / rho and epsilon is
  // at most gamma / rho = 0.2; every other direction has more support
  // (f_x: 1, f_y and f_z: mu = 0.5, tau_y and tau_z: mu |p| / rho = 0.3).
  GraspInput g = TwoFinger(Model(ContactModelType::kSoftFinger, 0.5, 0.01));
  g.torque_reference_length_m = 0.05;
  const EpsilonResult r = EvaluateEpsilon(g);
  EXPECT_NEAR(r.value, 0.01 / 0.05, 1e-9);
  g.model.torsional_friction_coefficient_m = 0.005;
  EXPECT_NEAR(EvaluateEpsilon(g).value, 0.005 / 0.05, 1e-9);
}

// ---------------------------------------------------------------------------
// Properties.


GraspInput Transformed(const GraspInput& g, const Eigen::Isometry3d& x) {
  GraspInput out = g;
  for (Contact& c : out.contacts) {
    c.position = x * c.position;
    c.inward_normal = x.linear() * c.inward_normal;
  }
  out.center = x * g.center;
  return out;
}

ExternalWrench Rotated(const ExternalWrench& w, const Eigen::Isometry3d& x) {
  return {w.name, x.linear() * w.force_n, x.linear() * w.torque_nm};
}

TEST(Properties, MetricsInvariantUnderRigidTransform) {
  std::mt19937 rng(42);
  GraspInput three;
  three.model = Model(ContactModelType::kSoftFinger, 0.6, 0.005);
  three.center = Eigen::Vector3d(0.002, -0.001, 0.003);
  three.contacts = {{Eigen::Vector3d(0.04, 0, 0), Eigen::Vector3d(-1, 0.1, 0)},
                    {Eigen::Vector3d(-0.02, 0.035, 0), Eigen::Vector3d(0.5, -0.85, 0.1)},
                    {Eigen::Vector3d(-0.02, -0.035, 0.01), Eigen::Vector3d(0.5, 0.85, 0)}};
  const ExternalWrench w{"w", Eigen::Vector3d(0.5, -1.0, -4.0), Eigen::Vector3d(0.01, 0.02, -0.01)};
  const RequiredForceResult r0 = EvaluateRequiredForce(three, w);
  const ForceClosureResult f0 = EvaluateForceClosure(three);
  const EpsilonResult e0 = EvaluateEpsilon(Cube(true));
  ASSERT_EQ(r0.status, RequiredForceStatus::kSolved);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::Isometry3d x = test::RandomPose(rng);
    const GraspInput moved = Transformed(three, x);
    const RequiredForceResult r = EvaluateRequiredForce(moved, Rotated(w, x));
    ASSERT_EQ(r.status, RequiredForceStatus::kSolved);
    EXPECT_NEAR(r.max_normal_force_n, r0.max_normal_force_n, 1e-6 * r0.max_normal_force_n);
    EXPECT_LT(EquilibriumResidual(moved, Rotated(w, x), r), 1e-7);
    const ForceClosureResult f = EvaluateForceClosure(moved);
    EXPECT_EQ(f.rank, f0.rank);
    EXPECT_EQ(f.value, f0.value);
    EXPECT_NEAR(f.margin, f0.margin, 1e-7);
    // Frictionless cones have no tangent choice, so epsilon is exactly invariant.
    EXPECT_NEAR(EvaluateEpsilon(Transformed(Cube(true), x)).value, e0.value, 1e-9);
    const GraspInput two = Transformed(TwoFinger(Model(ContactModelType::kPointFriction)), x);
    EXPECT_TRUE(EvaluateAntipodal(two).value);
  }
}

// The same grasp with a linearised pyramid (k edges, unit normal component) is
// an LP: min s, lambda >= 0, sum_j lambda_ij <= s, sum_ij lambda_ij W_ij = -w.
// It is a restriction of the SOC problem, so its value is >= s* and tends to s*.
double PyramidRequiredForce(const GraspInput& g, const ExternalWrench& w, int k) {
  const int nc = static_cast<int>(g.contacts.size());
  const int n = nc * k + 1;
  const double mu = g.model.friction_coefficient;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(6, n);
  for (int i = 0; i < nc; ++i) {
    const Eigen::Matrix3d r = ContactFrame(g.contacts[i].inward_normal);
    for (int j = 0; j < k; ++j) {
      const double th = 2 * M_PI * j / k;
      const Eigen::Vector3d f = r * Eigen::Vector3d(mu * std::cos(th), mu * std::sin(th), 1.0);
      a.col(i * k + j) << f, (g.contacts[i].position - g.center).cross(f);
    }
  }
  Eigen::MatrixXd gm = Eigen::MatrixXd::Zero(nc * k + nc, n);
  for (int i = 0; i < nc * k; ++i) gm(i, i) = -1.0;  // lambda >= 0
  for (int i = 0; i < nc; ++i) {
    gm.row(nc * k + i).segment(i * k, k).setOnes();  // sum lambda <= s
    gm(nc * k + i, n - 1) = -1.0;
  }
  socp::Problem p;
  p.c = Eigen::VectorXd::Zero(n);
  p.c[n - 1] = 1.0;
  p.A = a.sparseView();
  p.b.resize(6);
  p.b << -w.force_n, -w.torque_nm;
  p.G = gm.sparseView();
  p.h = Eigen::VectorXd::Zero(gm.rows());
  p.cones.nonneg = static_cast<int>(gm.rows());
  const socp::Result r = socp::Solve(p);
  EXPECT_EQ(r.status, socp::Status::kSolved) << socp::ToString(r.status);
  return r.x[n - 1];
}

TEST(Properties, LinearisedPyramidConvergesToTheCone) {
  // Two fingers holding m = 0.5 kg with gravity tilted by a = 0.3 rad in the
  // tangent plane. Exact cone: s* = m g / (2 mu). A k-edge pyramid (circumradius
  // mu) reaches only r_k(phi) = mu cos(pi/k) / cos(phi mod (2pi/k) - pi/k) along
  // the needed tangent direction phi, so s_k = m g / (2 r_k) >= s* -> s*.
  const double mu = 0.4, a = 0.3, m = 0.5;
  const GraspInput g = TwoFinger(Model(ContactModelType::kPointFriction, mu));
  const ExternalWrench w{"tilted", m * kG * Eigen::Vector3d(0, std::sin(a), -std::cos(a)),
                         Eigen::Vector3d::Zero()};
  const RequiredForceResult exact = EvaluateRequiredForce(g, w);
  ASSERT_EQ(exact.status, RequiredForceStatus::kSolved);
  EXPECT_NEAR(exact.max_normal_force_n, m * kG / (2 * mu), 1e-6);
  double previous_gap = 1e9;
  for (int k : {4, 8, 16, 64}) {
    const double sector = 2 * M_PI / k;
    const double phi = -a;  // contact 0: t = +z, o = +y, the force it must apply is (0, -sin a, cos a)
    const double r_k = mu * std::cos(M_PI / k) /
                       std::cos(std::fmod(phi + 2 * M_PI, sector) - M_PI / k);
    const double s_k = PyramidRequiredForce(g, w, k);
    EXPECT_NEAR(s_k, m * kG / (2 * r_k), 1e-6 * s_k) << k;
    const double gap = s_k - exact.max_normal_force_n;
    EXPECT_GT(gap, -1e-6) << k;  // an inscribed pyramid never needs less
    EXPECT_LT(gap, previous_gap + 1e-9) << k;
    previous_gap = gap;
  }
  EXPECT_LT(previous_gap, 1e-3 * exact.max_normal_force_n);
  EXPECT_GT(PyramidRequiredForce(g, w, 4) - exact.max_normal_force_n, 0.1);  // the test can tell
}

// Seeded random grasps solved by tests/mechanics/make_required_force_reference.py (cvxopt).
TEST(CrossCheck, RequiredForceAndEpsilonMatchPython) {
  std::ifstream f(test::SourceDir("tests/mechanics/data/required_force_reference.json"));
  ASSERT_TRUE(f.good());
  const nlohmann::json doc = nlohmann::json::parse(f);
  int solved = 0, infeasible = 0, epsilon_positive = 0;
  MetricsWorkspace workspace;
  for (const nlohmann::json& c : doc.at("cases")) {
    GraspInput g;
    g.model.type = ParseContactModelType(c.at("contact_model").get<std::string>());
    g.model.friction_coefficient = c.value("friction_coefficient", 0.0);
    g.model.torsional_friction_coefficient_m = c.value("torsional_friction_coefficient", 0.0);
    if (c.contains("ellipse")) {
      g.model.ellipse_e_t = c["ellipse"].at("e_t");
      g.model.ellipse_e_o = c["ellipse"].at("e_o");
      g.model.ellipse_e_n_m = c["ellipse"].at("e_n");
    }
    const auto vec = [](const nlohmann::json& j) { return Eigen::Vector3d(j.at(0), j.at(1), j.at(2)); };
    g.center = vec(c.at("center"));
    for (const auto& ct : c.at("contacts")) g.contacts.push_back({vec(ct.at("position")), vec(ct.at("inward_normal"))});
    if (c.contains("max_normal_force")) g.max_normal_force_n = c["max_normal_force"].get<double>();
    const ExternalWrench w{"w", vec(c.at("wrench").at("force")), vec(c.at("wrench").at("torque"))};
    const std::string expected = c.at("expected").at("status");
    // Epsilon with primitive wrenches re-derived in Python and scipy's hull.
    const double eps = c["expected"].at("epsilon");
    EXPECT_NEAR(EvaluateEpsilon(g).value, eps, 1e-7 + 1e-6 * eps) << c.dump();
    epsilon_positive += eps > 0.0;
    for (MetricsWorkspace* ws : {static_cast<MetricsWorkspace*>(nullptr), &workspace}) {
      const RequiredForceResult r = EvaluateRequiredForce(g, w, ws);
      if (expected == "solved") {
        ASSERT_EQ(r.status, RequiredForceStatus::kSolved)
            << c.dump() << " solver: " << socp::ToString(r.solver_status);
        const double s = c["expected"].at("max_normal_force");
        EXPECT_NEAR(r.max_normal_force_n, s, 1e-5 * (1.0 + s)) << c.dump();
        EXPECT_LT(EquilibriumResidual(g, w, r), 1e-7);
        solved += ws == nullptr;
      } else {
        EXPECT_EQ(r.status, RequiredForceStatus::kInfeasible)
            << c.dump() << " solver: " << socp::ToString(r.solver_status);
        infeasible += ws == nullptr;
      }
    }
  }
  EXPECT_GE(solved, 10);
  EXPECT_GE(infeasible, 5);
  EXPECT_GE(epsilon_positive, 8);
  EXPECT_GT(workspace.updates(), 0);
}

// ---------------------------------------------------------------------------
// Batch reuse and the combined entry point.

TEST(Workspace, ReuseGivesTheSameAnswersAndSkipsSetups) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> jitter(-0.2, 0.2);
  MetricsWorkspace::Options sparse_reuse;  // the sparse Solver's Update path
  sparse_reuse.dense_max_variables = 0;
  MetricsWorkspace reuse(sparse_reuse);
  MetricsWorkspace fresh(MetricsWorkspace::Options{false, {}});
  const int kGrasps = 10;
  for (int i = 0; i < kGrasps; ++i) {
    GraspInput g = TwoFinger(Model(ContactModelType::kSoftFinger, 0.5, 0.01));
    g.contacts[0].inward_normal += Eigen::Vector3d(0, jitter(rng), jitter(rng));
    g.contacts[1].position.z() += 0.01 * jitter(rng);
    const std::vector<ExternalWrench> w{Gravity(0.5)};
    const GraspScores a = ScoreGrasp(g, w, MetricSelection::AllThatApply(2), &reuse);
    const GraspScores b = ScoreGrasp(g, w, MetricSelection::AllThatApply(2), &fresh);
    ASSERT_EQ(a.required_force[0].status, b.required_force[0].status);
    EXPECT_NEAR(a.required_force[0].max_normal_force_n, b.required_force[0].max_normal_force_n, 1e-6);
    EXPECT_NEAR(a.force_closure->margin, b.force_closure->margin, 1e-7);
    EXPECT_TRUE(a.antipodal.has_value());
  }
  EXPECT_EQ(reuse.setups(), 2);  // one per metric
  EXPECT_EQ(reuse.updates(), 2 * (kGrasps - 1));
  EXPECT_EQ(fresh.setups(), 2 * kGrasps);
}

// A workspace keeps one SOCP per (metric, model type, contact count, bounded)
// and overwrites its numbers; shapes, models and coefficients alternate here
// so that every kept problem is revisited after others, its cone rows are
// rebuilt when mu or gamma change, and rank-deficient grasps (the SVD path)
// are mixed in. Fresh builds through a non-reusing workspace are the oracle.
TEST(Workspace, KeptProblemsGiveTheAnswersOfFreshBuilds) {
  std::mt19937 rng(20240611);
  std::normal_distribution<double> gauss;
  std::uniform_int_distribution<int> pick(0, 1);
  const ContactModelType types[] = {ContactModelType::kPointFriction, ContactModelType::kSoftFinger,
                                    ContactModelType::kEllipticSoftFinger,
                                    ContactModelType::kFrictionless};
  MetricsWorkspace::Options sparse_reuse;  // the sparse Solver's Update path
  sparse_reuse.dense_max_variables = 0;
  MetricsWorkspace reuse(sparse_reuse);
  MetricsWorkspace fresh(MetricsWorkspace::Options{false, {}});
  const int kGrasps = 48;
  int solved = 0, range_infeasible = 0, rank_deficient = 0;
  for (int g = 0; g < kGrasps; ++g) {
    GraspInput in;
    in.model.type = types[(g / 2) % 4];
    in.model.friction_coefficient = pick(rng) ? 0.3 : 0.6;
    in.model.torsional_friction_coefficient_m = pick(rng) ? 0.005 : 0.01;
    const int nc = in.model.type == ContactModelType::kFrictionless ? 6 + 2 * (g % 2) : 2 + g % 3;
    if (g % 5 == 0) in.max_normal_force_n = 40.0;
    in.center = Eigen::Vector3d(0.01 * gauss(rng), 0.01 * gauss(rng), 0.0);
    for (int i = 0; i < nc; ++i) {
      const double angle = 2.0 * M_PI * i / nc + 0.2 * gauss(rng);
      const Eigen::Vector3d d = Eigen::Vector3d(std::cos(angle), std::sin(angle), 0.3 * gauss(rng)).normalized();
      Eigen::Vector3d n = -d + 0.15 * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
      // Exactly antipodal pairs every few grasps: rank 5 for point contacts.
      if (nc == 2 && g % 3 == 0) n = i == 0 ? -d : d;
      in.contacts.push_back({0.04 * d, n.normalized()});
    }
    if (nc == 2 && g % 3 == 0) in.contacts[1].position = -in.contacts[0].position;
    const std::vector<ExternalWrench> wrenches{
        Gravity(0.3 + 0.2 * pick(rng)),
        {"twist", Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)),
         0.05 * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng))}};
    SCOPED_TRACE("grasp " + std::to_string(g) + " " + std::string(ToString(in.model.type)) + " x" +
                 std::to_string(nc));
    const MetricSelection metrics{true, true, false, false};
    const GraspScores a = ScoreGrasp(in, wrenches, metrics, &reuse);
    const GraspScores b = ScoreGrasp(in, wrenches, metrics, &fresh);
    const GraspScores c = ScoreGrasp(in, wrenches, metrics, nullptr);

    // The rank certificate agrees with the SVD of the torque-scaled G.
    const int svd_rank = NumericalRank(
        Eigen::MatrixXd(GraspMatrix(in.contacts, in.model.type, in.center, in.TorqueReferenceLength())),
        kRankRelativeTolerance);
    EXPECT_EQ(a.force_closure->rank, svd_rank);
    EXPECT_EQ(b.force_closure->rank, svd_rank);
    rank_deficient += svd_rank < 6;
    for (const GraspScores* other : {&b, &c}) {
      EXPECT_EQ(a.force_closure->solver_status, other->force_closure->solver_status);
      EXPECT_EQ(a.force_closure->value, other->force_closure->value);
      if (std::isfinite(other->force_closure->margin)) {
        EXPECT_NEAR(a.force_closure->margin, other->force_closure->margin, 1e-9);
      } else {
        EXPECT_EQ(a.force_closure->margin, other->force_closure->margin);
      }
      ASSERT_EQ(a.required_force.size(), wrenches.size());
      for (size_t w = 0; w < wrenches.size(); ++w) {
        const RequiredForceResult& ra = a.required_force[w];
        const RequiredForceResult& rb = other->required_force[w];
        ASSERT_EQ(ra.status, rb.status) << wrenches[w].name;
        EXPECT_EQ(ra.solver_status, rb.solver_status);
        EXPECT_EQ(ra.name, wrenches[w].name);
        if (ra.status == RequiredForceStatus::kInfeasible) {
          EXPECT_EQ(ra.max_normal_force_n, std::numeric_limits<double>::infinity());
          ASSERT_EQ(ra.infeasibility_certificate.size(), rb.infeasibility_certificate.size());
          EXPECT_LE((ra.infeasibility_certificate - rb.infeasibility_certificate).lpNorm<Eigen::Infinity>(), 1e-9);
          continue;
        }
        if (ra.status != RequiredForceStatus::kSolved) continue;
        EXPECT_NEAR(ra.max_normal_force_n, rb.max_normal_force_n, 1e-9);
        EXPECT_NEAR(ra.total_normal_force_n, rb.total_normal_force_n, 1e-9);
        EXPECT_NEAR(ra.wrench_residual, rb.wrench_residual, 1e-12);
        ASSERT_EQ(ra.contact_forces.size(), rb.contact_forces.size());
        for (size_t i = 0; i < ra.contact_forces.size(); ++i) {
          EXPECT_LE((ra.contact_forces[i] - rb.contact_forces[i]).lpNorm<Eigen::Infinity>(), 1e-9);
        }
        EXPECT_LE(EquilibriumResidual(in, wrenches[w], ra), 1e-6);
      }
    }
    for (const RequiredForceResult& r : a.required_force) {
      solved += r.status == RequiredForceStatus::kSolved;
      range_infeasible += r.status == RequiredForceStatus::kInfeasible &&
                          r.solver_status == socp::Status::kPrimalInfeasible &&
                          r.infeasibility_certificate.size() == 6 && svd_rank < 6;
    }
  }
  // The mix reached every path: solved, infeasible outside the range, rank deficient,
  // and the kept problems were updated rather than set up again.
  EXPECT_GT(solved, kGrasps / 2);
  EXPECT_GT(range_infeasible, 0);
  EXPECT_GT(rank_deficient, 0);
  EXPECT_GT(reuse.updates(), reuse.setups());
  EXPECT_EQ(fresh.updates(), 0);
}

// Two-contact grasps of every model through the dense solver (the default)
// agree with the sparse solver within the solvers' tolerance: the same
// verdicts, the same required force and force-closure margin to 1e-6 relative.
TEST(Workspace, DenseSolverGivesTheSparseSolversVerdicts) {
  std::mt19937 rng(20261218);
  std::normal_distribution<double> gauss;
  const ContactModelType types[] = {ContactModelType::kPointFriction, ContactModelType::kSoftFinger,
                                    ContactModelType::kEllipticSoftFinger};
  MetricsWorkspace dense;  // the default: two-contact SOCPs to DenseSolver
  MetricsWorkspace::Options sparse_options;
  sparse_options.dense_max_variables = 0;
  MetricsWorkspace sparse(sparse_options);
  int solved = 0, infeasible = 0, force_closure = 0;
  for (int g = 0; g < 90; ++g) {
    GraspInput in;
    in.model.type = types[g % 3];
    in.model.friction_coefficient = 0.2 + 0.1 * (g % 5);
    in.model.torsional_friction_coefficient_m = 0.005;
    in.center = Eigen::Vector3d(0.01 * gauss(rng), 0.01 * gauss(rng), 0.01 * gauss(rng));
    const Eigen::Vector3d d = Eigen::Vector3d(1.0, 0.2 * gauss(rng), 0.2 * gauss(rng)).normalized();
    for (int i = 0; i < 2; ++i) {
      const Eigen::Vector3d side = i == 0 ? d : Eigen::Vector3d(-d);
      const Eigen::Vector3d n = -side + 0.25 * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
      in.contacts.push_back({0.03 * side, n.normalized()});
    }
    const ExternalWrench w = Gravity(0.2 + 0.05 * (g % 7));
    SCOPED_TRACE("grasp " + std::to_string(g) + " " + std::string(ToString(in.model.type)));
    const ForceClosureResult fa = EvaluateForceClosure(in, &dense);
    const ForceClosureResult fb = EvaluateForceClosure(in, &sparse);
    EXPECT_EQ(fa.value, fb.value);
    EXPECT_EQ(fa.rank, fb.rank);
    if (std::isfinite(fb.margin)) {
      EXPECT_NEAR(fa.margin, fb.margin, 1e-6 * (1.0 + std::abs(fb.margin)));
    } else {
      EXPECT_EQ(std::isnan(fa.margin), std::isnan(fb.margin));
    }
    force_closure += fa.value;
    const RequiredForceResult a = EvaluateRequiredForce(in, w, &dense);
    const RequiredForceResult b = EvaluateRequiredForce(in, w, &sparse);
    ASSERT_EQ(a.status, b.status);
    if (a.status == RequiredForceStatus::kInfeasible) {
      ++infeasible;
      continue;
    }
    ASSERT_EQ(a.status, RequiredForceStatus::kSolved);
    ++solved;
    EXPECT_NEAR(a.max_normal_force_n, b.max_normal_force_n, 1e-6 * (1.0 + b.max_normal_force_n));
    EXPECT_LE(a.wrench_residual, 1e-6);
    EXPECT_LE(EquilibriumResidual(in, w, a), 1e-6);
  }
  EXPECT_GT(solved, 20);
  EXPECT_GT(infeasible, 5);
  EXPECT_GT(force_closure, 10);
  EXPECT_LT(force_closure, 85);
  EXPECT_GT(dense.dense_solves(), solved);  // the infeasible ones the SOCP proved too
  EXPECT_LE(dense.dense_fallbacks(), dense.dense_solves() / 20);
  EXPECT_EQ(sparse.dense_solves(), 0);
}

TEST(ScoreGrasp, RejectsBadInputNamingTheField) {
  GraspInput g = TwoFinger(Model(ContactModelType::kPointFriction));
  g.contacts[1].inward_normal.setZero();
  try {
    ScoreGrasp(g, {}, MetricSelection{});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("contacts[1].inward_normal"), std::string::npos) << e.what();
  }
  g = TwoFinger(Model(ContactModelType::kPointFriction));
  g.contacts.push_back(g.contacts[0]);
  EXPECT_THROW(ScoreGrasp(g, {}, MetricSelection{}), std::invalid_argument);  // antipodal on 3
  EXPECT_NO_THROW(ScoreGrasp(g, {}, MetricSelection::AllThatApply(3)));
  g.friction_cone_edges = 2;
  EXPECT_THROW(g.Validate(), std::invalid_argument);
  g.friction_cone_edges = 8;
  g.max_normal_force_n = -1.0;
  EXPECT_THROW(g.Validate(), std::invalid_argument);
  g.contacts.clear();
  EXPECT_THROW(g.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace graspeval::mechanics
