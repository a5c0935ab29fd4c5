// Robust grasp quality against exact answers on generated scenes.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <vector>

#include "graspeval/collision/gripper.hpp"
#include "graspeval/collision/scene.hpp"
#include "graspeval/mechanics/metrics.hpp"
#include "graspeval/pipeline/evaluator.hpp"
#include "graspeval/pipeline/robust.hpp"
#include "graspeval/pipeline/sampling.hpp"
#include "graspeval/pipeline/scenes.hpp"
#include "pipeline_test_util.hpp"
#include "test_util.hpp"

namespace graspeval::pipeline {
namespace {

using test::MakeEvaluator;
using test::NoNoise;

// A top grasp across the box's narrow side: TCP `depth_m` below the top face,
// `offset_m` from the centre along the box's long (y) edge.
Eigen::Matrix4d TopGrasp(const GeneratedScene& g, double offset_m, double depth_m = 0.015) {
  const Eigen::Vector3d up = g.table_normal_B;
  const Eigen::Vector3d c = g.object_center_B + (g.object_half_extents_m.z() - depth_m) * up +
                            offset_m * g.object_axes_B.col(1);
  return GraspPose(c, g.object_axes_B.col(0), -up);
}

double NormalCdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

class RobustBox : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { scene_ = new GeneratedScene(MakeBoxOnTable()); }
  static void TearDownTestSuite() {
    delete scene_;
    scene_ = nullptr;
  }
  static const GeneratedScene& scene() { return *scene_; }
  /// Ranking of `samples` candidates keeping the `top_k` best.
  static RankOptions Ranking(int samples, int top_k) {
    RankOptions rank;
    rank.sampling.num_samples = samples;
    rank.top_k = top_k;
    return rank;
  }
  static GeneratedScene* scene_;
};
GeneratedScene* RobustBox::scene_ = nullptr;

TEST_F(RobustBox, ZeroSigmasGiveTheNominalVerdicts) {
  const Evaluator ev = MakeEvaluator(scene());
  const GraspResult ok = ev.Evaluate({TopGrasp(scene(), 0.0)}).grasps.at(0);
  ASSERT_EQ(ok.status, GraspStatus::kOk);
  const double f0 = ok.metrics.required_force.at(0).max_normal_force_n;
  // The same grasp with a gripper too weak for it, and a pose above the box.
  const Evaluator weak = MakeEvaluator(scene(), 1, 0.5 * f0);
  const GraspResult cannot = weak.Evaluate({TopGrasp(scene(), 0.0)}).grasps.at(0);
  ASSERT_EQ(cannot.status, GraspStatus::kCannotHold);
  const GraspResult miss = ev.Evaluate({TopGrasp(scene(), 0.0, -0.05)}).grasps.at(0);
  ASSERT_NE(miss.status, GraspStatus::kOk);

  for (const double sigma : {0.0, 1e-9}) {
    RobustOptions o = NoNoise(16);
    o.pose_sigma_m = o.pose_sigma_rad = o.mu_sigma = o.normal_sigma_rad = o.mass_sigma_kg =
        o.com_sigma_m = sigma;
    RobustWorkspace ws;
    const RobustResult r = EvaluateRobust(ev, ok, o, ws);
    EXPECT_EQ(r.samples, 16);
    EXPECT_EQ(r.p_hold, 1.0) << sigma;
    ASSERT_TRUE(ok.metrics.force_closure.has_value());
    EXPECT_EQ(r.p_force_closure, ok.metrics.force_closure->value ? 1.0 : 0.0);
    for (const double q : r.required_force_quantiles_n) EXPECT_NEAR(q, f0, 1e-6 * f0) << sigma;
    EXPECT_NEAR(r.mean_required_force_n, f0, 1e-6 * f0);

    const RobustResult rc = EvaluateRobust(weak, cannot, o, ws);
    EXPECT_EQ(rc.p_hold, 0.0);
    EXPECT_NEAR(rc.required_force_quantiles_n[1], f0, 1e-6 * f0);
    EXPECT_EQ(rc.p_force_closure, cannot.metrics.force_closure->value ? 1.0 : 0.0);

    const RobustResult rm = EvaluateRobust(ev, miss, o, ws);
    EXPECT_EQ(rm.p_hold, 0.0);
    EXPECT_EQ(rm.p_force_closure, 0.0);
    EXPECT_EQ(rm.geometry_failed, 16);
    EXPECT_TRUE(std::isinf(rm.required_force_quantiles_n[0]));
  }
}

// Friction noise alone on two antipodal contacts: the required force falls
// monotonically with mu (the cones, torsion included, only grow), so the grasp
// holds exactly when mu' >= mu_req, the mu at which the required force equals
// the gripper's limit. With the limit set to the required force at mu = 0.45,
// p_hold = P(0.5 + sigma z >= 0.45).
TEST_F(RobustBox, FrictionNoiseMatchesTheGaussianTail) {
  const Evaluator nominal = MakeEvaluator(scene());
  const GraspResult g = nominal.Evaluate({TopGrasp(scene(), 0.0)}).grasps.at(0);
  ASSERT_EQ(g.status, GraspStatus::kOk);
  constexpr double kMuReq = 0.45, kSigma = 0.15;
  mechanics::GraspInput in;
  in.contacts = g.contacts;
  in.model = nominal.options().contact_model;
  const double mu0 = in.model.friction_coefficient;
  in.model.friction_coefficient = kMuReq;
  in.model.torsional_friction_coefficient_m *= kMuReq / mu0;
  in.center = nominal.ObjectCenter(g.contacts[0].position);
  mechanics::ExternalWrench w;
  w.force_n = nominal.options().mass_kg * nominal.gravity_mps2();
  const double limit = mechanics::EvaluateRequiredForce(in, w).max_normal_force_n;
  ASSERT_GT(limit, g.metrics.required_force[0].max_normal_force_n);

  const Evaluator ev = MakeEvaluator(scene(), 1, limit * (1.0 + 1e-9));
  RobustOptions o = NoNoise(4000);
  o.mu_sigma = kSigma;
  RobustWorkspace ws;
  const RobustResult r = EvaluateRobust(ev, g, o, ws);
  const double p = 1.0 - NormalCdf((kMuReq - mu0) / kSigma);
  const double se = std::sqrt(p * (1.0 - p) / o.samples);
  EXPECT_NEAR(r.p_hold, p, 3.0 * se) << "exact " << p;
  EXPECT_EQ(r.geometry_failed, 0);
  // The median mu' is mu0, so the median required force is the nominal one.
  EXPECT_NEAR(r.required_force_quantiles_n[1], g.metrics.required_force[0].max_normal_force_n,
              0.05 * g.metrics.required_force[0].max_normal_force_n);
}

// A grasp whose pads overlap the box's end by little: with common random
// numbers a larger pose sigma scales the same pose errors, so p_hold cannot
// rise by more than sampling noise, and it must fall overall.
TEST_F(RobustBox, HoldProbabilityFallsWithPoseSigma) {
  const Evaluator ev = MakeEvaluator(scene());
  const GraspResult g = ev.Evaluate({TopGrasp(scene(), 0.046)}).grasps.at(0);
  ASSERT_EQ(g.status, GraspStatus::kOk);
  std::vector<double> p;
  for (const double sigma : {0.0, 0.002, 0.004, 0.008, 0.016}) {
    RobustOptions o = NoNoise(400);
    o.pose_sigma_m = sigma;
    o.pose_sigma_rad = 5.0 * sigma;
    RobustWorkspace ws;
    p.push_back(EvaluateRobust(ev, g, o, ws).p_hold);
  }
  EXPECT_EQ(p[0], 1.0);
  for (size_t i = 1; i < p.size(); ++i) EXPECT_LE(p[i], p[i - 1] + 0.01) << "sigma step " << i;
  EXPECT_LT(p.back(), p.front() - 0.2);
}

TEST_F(RobustBox, CentredGraspHoldsMoreOftenThanOffCentre) {
  const Evaluator probe = MakeEvaluator(scene());
  const GraspResult off0 = probe.Evaluate({TopGrasp(scene(), 0.035)}).grasps.at(0);
  ASSERT_EQ(off0.status, GraspStatus::kOk);
  // A gripper just strong enough for the off-centre grasp: its torque about
  // the contact line needs more squeeze than the centred grasp's.
  const Evaluator ev =
      MakeEvaluator(scene(), 1, 1.1 * off0.metrics.required_force[0].max_normal_force_n);
  const RankResult both = ev.Evaluate({TopGrasp(scene(), 0.0), TopGrasp(scene(), 0.035)}, 0, true);
  RobustOptions o;  // the default noise
  o.samples = 300;
  RobustWorkspace ws;
  const GraspResult* centred = nullptr;
  const GraspResult* off = nullptr;
  for (const GraspResult& r : both.grasps) (r.candidate_index == 0 ? centred : off) = &r;
  ASSERT_EQ(centred->status, GraspStatus::kOk);
  ASSERT_EQ(off->status, GraspStatus::kOk);
  const RobustResult rc = EvaluateRobust(ev, *centred, o, ws), ro = EvaluateRobust(ev, *off, o, ws);
  EXPECT_GT(rc.p_hold, ro.p_hold);
  EXPECT_LT(rc.required_force_quantiles_n[1], ro.required_force_quantiles_n[1]);
}

TEST_F(RobustBox, SameResultForOneAndTwoThreads) {
  const RankOptions rank = Ranking(120, 6);
  RobustOptions o;
  o.samples = 24;
  o.normal_sigma_rad = 0.02;
  o.mass_sigma_kg = 0.05;
  const RankResult a = RankRobust(MakeEvaluator(scene(), 1), rank, o, RankBy::kRobust);
  const RankResult b = RankRobust(MakeEvaluator(scene(), 2), rank, o, RankBy::kRobust);
  ASSERT_GT(a.grasps.size(), 1u);
  ASSERT_EQ(a.grasps.size(), b.grasps.size());
  for (size_t i = 0; i < a.grasps.size(); ++i) {
    ASSERT_TRUE(a.grasps[i].metrics.robust && b.grasps[i].metrics.robust);
    const RobustResult &x = *a.grasps[i].metrics.robust, &y = *b.grasps[i].metrics.robust;
    EXPECT_EQ(a.grasps[i].candidate_index, b.grasps[i].candidate_index);
    EXPECT_EQ(x.holding, y.holding);
    EXPECT_EQ(x.force_closure, y.force_closure);
    EXPECT_EQ(x.mean_required_force_n, y.mean_required_force_n);
    EXPECT_EQ(x.required_force_quantiles_n, y.required_force_quantiles_n);
  }
  // And one grasp alone gives what it gave in the batch.
  RobustWorkspace ws;
  const RobustResult alone = EvaluateRobust(MakeEvaluator(scene(), 1), a.grasps.back(), o, ws);
  EXPECT_EQ(alone.holding, a.grasps.back().metrics.robust->holding);
  EXPECT_EQ(alone.required_force_quantiles_n,
            a.grasps.back().metrics.robust->required_force_quantiles_n);
}

TEST_F(RobustBox, RankByRobustOrdersByHoldProbability) {
  const Evaluator ev = MakeEvaluator(scene());
  const RankOptions rank = Ranking(150, 5);
  RobustOptions o;
  o.samples = 32;
  o.pose_sigma_m = 0.01;
  const RankResult all =
      RankRobust(ev, RankOptions{rank.sampling, rank.seed, 0, false}, o, RankBy::kRobust);
  const RankResult top = RankRobust(ev, rank, o, RankBy::kRobust);
  ASSERT_EQ(top.grasps.size(), std::min<size_t>(5, all.grasps.size()));
  double best = 0.0;
  for (const GraspResult& g : all.grasps) best = std::max(best, g.metrics.robust->p_hold);
  EXPECT_EQ(top.grasps[0].metrics.robust->p_hold, best);
  for (size_t i = 1; i < top.grasps.size(); ++i) {
    EXPECT_GE(top.grasps[i - 1].metrics.robust->p_hold, top.grasps[i].metrics.robust->p_hold);
    EXPECT_EQ(top.grasps[i].rank, static_cast<int>(i) + 1);
  }
  // Nominal ranking: the score order, robust estimates for the reported grasps only.
  const RankResult nominal = RankRobust(ev, rank, o, RankBy::kNominal);
  for (size_t i = 1; i < nominal.grasps.size(); ++i)
    EXPECT_GE(nominal.grasps[i - 1].score, nominal.grasps[i].score);
  for (const GraspResult& g : nominal.grasps) EXPECT_TRUE(g.metrics.robust.has_value());
  EXPECT_GT(top.summary.robust_s, 0.0);
}

// Oracle: the two-contact shortcut of the force-closure count never says true
// where the SOCP says false, over contact pairs whose normals lean up to 1.3
// times the friction angle off the contact line in random directions.
TEST(RobustForceClosure, ShortcutAgreesWithTheSocp) {
  mechanics::GraspInput in;
  in.model.type = mechanics::ContactModelType::kSoftFinger;
  in.model.friction_coefficient = 0.5;
  in.model.torsional_friction_coefficient_m = 0.003;
  in.contacts.resize(2);
  std::uint64_t state = 7;
  const auto uniform = [&state] {
    state = DeriveSeed(state, 1);
    return static_cast<double>(state >> 11) * 0x1.0p-53;
  };
  const auto tilt = [&](const Eigen::Vector3d& d, double max_angle) {
    const Eigen::Matrix3d R = mechanics::ContactFrame(d);
    const double a = max_angle * uniform(), phi = 2.0 * M_PI * uniform();
    return Eigen::Vector3d(std::cos(a) * d +
                           std::sin(a) * (std::cos(phi) * R.col(0) + std::sin(phi) * R.col(1)));
  };
  int certain = 0, socp_true = 0;
  const double friction_angle = std::atan(0.5);
  for (int k = 0; k < 600; ++k) {
    const Eigen::Vector3d p0(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5);
    const Eigen::Vector3d d =
        Eigen::Vector3d(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5).normalized();
    const double length = 0.01 + 0.07 * uniform();
    in.contacts[0] = {0.1 * p0, tilt(d, 1.3 * friction_angle)};
    in.contacts[1] = {0.1 * p0 + length * d, tilt(-d, 1.3 * friction_angle)};
    in.center = 0.1 * p0 + 0.5 * length * d +
                0.01 * Eigen::Vector3d(uniform() - 0.5, uniform() - 0.5, uniform());
    const bool shortcut = internal::CertainlyForceClosureForTesting(in);
    const bool value = mechanics::EvaluateForceClosure(in).value;
    certain += shortcut;
    socp_true += value;
    if (shortcut) {
      EXPECT_TRUE(value) << "pair " << k;
    }
  }
  EXPECT_GT(certain, 200);
  EXPECT_GT(socp_true, certain);  // torsion closes some pairs just outside the cones
  in.model.type = mechanics::ContactModelType::kPointFriction;
  EXPECT_FALSE(internal::CertainlyForceClosureForTesting(in));
}

TEST(RobustOptions, ValidateNamesTheBadField) {
  const auto message = [](RobustOptions o) -> std::string {
    try {
      o.Validate();
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(message(RobustOptions{}), "");
  RobustOptions o;
  o.samples = 0;
  EXPECT_NE(message(o).find("samples"), std::string::npos);
  o = {};
  o.pose_sigma_m = -1e-3;
  EXPECT_NE(message(o).find("pose_sigma_m"), std::string::npos);
  o = {};
  o.pose_sigma_rad = std::nan("");
  EXPECT_NE(message(o).find("pose_sigma_rad"), std::string::npos);
  o = {};
  o.mu_sigma = -0.1;
  EXPECT_NE(message(o).find("mu_sigma"), std::string::npos);
  o = {};
  o.com_sigma_m = INFINITY;
  EXPECT_NE(message(o).find("com_sigma_m"), std::string::npos);
  o = {};
  o.mass_sigma_kg = -1.0;
  EXPECT_NE(message(o).find("mass_sigma_kg"), std::string::npos);
  o = {};
  o.normal_sigma_rad = 2.0;
  EXPECT_NE(message(o).find("normal_sigma_rad"), std::string::npos);
}

void ExpectRobustKeys(const nlohmann::json& g, int samples) {
  ASSERT_TRUE(g["metrics"].contains("robust")) << g.dump();
  const nlohmann::json& r = g["metrics"]["robust"];
  for (const char* key : {"p_hold", "p_force_closure", "required_force_quantiles_N", "samples"})
    EXPECT_TRUE(r.contains(key)) << key;
  EXPECT_EQ(r["samples"].get<int>(), samples);
  EXPECT_GE(r["p_hold"].get<double>(), 0.0);
  EXPECT_LE(r["p_hold"].get<double>(), 1.0);
  ASSERT_EQ(r["required_force_quantiles_N"].size(), 3u);
}

TEST(CliRobust, RankAndEvaluateWriteTheRobustMetrics) {
  const std::string ranked = test::TmpPath("robust_rank.json"),
                    scored = test::TmpPath("robust_evaluate.json");
  std::remove(ranked.c_str());
  std::remove(scored.c_str());
  const test::RunResult r = test::RunCli(
      "rank --scene box_on_table --gripper franka_panda --num-samples 150 --top 4 --robust 16 "
      "--pose-sigma-m 0.004 "
      "--pose-sigma-rad 0.04 --mu-sigma 0.05 --com-sigma-m 0.005 --rank-by robust -o " +
      ranked);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(test::ReadFile(ranked));
  ASSERT_GE(j["grasps"].size(), 1u);
  double last = 1.0;
  for (const auto& g : j["grasps"]) {
    ExpectRobustKeys(g, 16);
    EXPECT_LE(g["metrics"]["robust"]["p_hold"].get<double>(), last);  // --rank-by robust
    last = g["metrics"]["robust"]["p_hold"].get<double>();
  }
  EXPECT_EQ(j["summary"]["robust"]["rank_by"], "robust");
  EXPECT_EQ(j["summary"]["robust"]["pose_sigma_m"].get<double>(), 0.004);
  EXPECT_TRUE(j["summary"]["timings_s"].contains("robust"));

  const test::RunResult e =
      test::RunCli("evaluate --scene box_on_table --gripper franka_panda --robust 8 --grasps " +
                   ranked + " -o " + scored);
  ASSERT_EQ(e.exit_code, 0) << e.err;
  const nlohmann::json k = nlohmann::json::parse(test::ReadFile(scored));
  ASSERT_EQ(k["grasps"].size(), j["grasps"].size());
  for (const auto& g : k["grasps"]) ExpectRobustKeys(g, 8);

  // Without --robust: no robust metrics.
  const test::RunResult n = test::RunCli(
      "rank --scene box_on_table --gripper franka_panda --num-samples 60 -o " + ranked);
  ASSERT_EQ(n.exit_code, 0) << n.err;
  const nlohmann::json plain = nlohmann::json::parse(test::ReadFile(ranked));
  ASSERT_GE(plain["grasps"].size(), 1u);
  for (const auto& g : plain["grasps"]) EXPECT_FALSE(g["metrics"].contains("robust"));
}

TEST(CliRobust, BadRobustFlagsExitTwoNamingTheFlag) {
  const std::string out = test::TmpPath("robust_bad.json");
  const std::string base = "rank --scene box_on_table --gripper franka_panda --num-samples 10 ";
  const std::pair<std::string, std::string> cases[] = {
      {"--robust -1", "--robust"},
      {"--robust 8 --pose-sigma-m -0.1", "--pose-sigma-m"},
      {"--robust 8 --pose-sigma-rad nan", "--pose-sigma-rad"},
      {"--robust 8 --mu-sigma -1", "--mu-sigma"},
      {"--robust 8 --com-sigma-m 5", "--com-sigma-m"},
      {"--robust 8 --rank-by best", "--rank-by"},
      {"--rank-by robust", "--rank-by"},
  };
  for (const auto& [args, flag] : cases) {
    std::remove(out.c_str());
    const test::RunResult r = test::RunCli(base + args + " -o " + out);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_EQ(test::LineCount(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(flag), std::string::npos) << args << ": " << r.err;
    EXPECT_FALSE(test::FileExists(out));
  }
  const test::RunResult e = test::RunCli(
      "evaluate --scene box_on_table --gripper franka_panda --grasps /nonexistent.json --robust 4 "
      "--mu-sigma -2 -o " +
      out);
  EXPECT_EQ(e.exit_code, 2);
  EXPECT_NE(e.err.find("--mu-sigma"), std::string::npos) << e.err;
}

}  // namespace
}  // namespace graspeval::pipeline
