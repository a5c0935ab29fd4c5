// Solver::Impl: graspeval::socp's interior-point method, assembled from the
// problem data, the cones, the KKT system and the iteration state. Setup and
// the public API are in solver.cpp, the iterations in interior_point.cpp.
#pragma once

#include <chrono>

#include "graspeval/socp/solver.hpp"
#include "socp/cones.hpp"
#include "socp/iterates.hpp"
#include "socp/kkt.hpp"
#include "socp/problem_data.hpp"

namespace graspeval::socp {

struct Solver::Impl {
  using Clock = std::chrono::steady_clock;

  Settings settings;
  bool is_setup = false;
  double setup_time_s = 0.0;

  internal::ProblemData data;
  internal::ConeSet cones;
  internal::KktSystem kkt;

  // Iteration state (scaled space).
  internal::Iterates it;
  // Best iterate seen (by the largest relative residual/gap), returned when the
  // iterations end without converging.
  internal::Iterates best;
  internal::Residuals res;
  Eigen::VectorXd lambda;    // the scaled point W z = W^{-1} s
  internal::Direction step;  // the current search direction
  // Solution (x, y, z) of the fixed system K d = [-c; b; h]; its s is not used.
  internal::PrimalDual fixed;
  internal::Direction corr;  // the centrality corrector's trial direction
  internal::Workspace work;

  // What one iteration carries from the predictor to the corrector.
  struct StepTerms {
    double mu = 0.0;          // (s'z + tau kappa) / (degree + 1)
    double sigma = 0.0;       // centring parameter, from the affine step
    double rt = 0.0;          // the tau row's residual -c'x - b'y - h'z - kappa
    double denom = 0.0;       // of dtau in terms of the fixed system's solution
    double dkappa_rhs = 0.0;  // the combined step's kappa complementarity row
  };
  // Progress over the iterations of one solve.
  struct Progress {
    int iter = 0;
    double best_merit = internal::Residuals::kInf;  // best relative merit (stall test)
    int stall = 0;
    double best_score = internal::Residuals::kInf;
    double merit = internal::Residuals::kInf;  // of the current iterate
    // The exact Newton prediction of lin_res after the last step (-1: none).
    double predicted_res = -1.0;
    bool refine_on = false;
  };
  enum class Outcome { kRunning, kSolved, kPinf, kDinf, kMaxIt, kMaxTime, kNumerical, kStall };
  Progress progress;

  /// Sizes the iteration state for the problem held in data.
  void ResizeState();
  Result Run();

  // The steps of Run().
  bool InitialPoint();
  Outcome Iterate(Clock::time_point t0);
  void MeasureResiduals();
  Outcome CheckTermination(Clock::time_point t0);
  bool ScaleAndFactor();
  void Predictor(StepTerms& t);
  void Combined(StepTerms& t, bool refine);
  double CentralityCorrector(const StepTerms& t, double alpha);
  void TakeStep(double alpha, double sigma);
  void Finish(Outcome outcome, Result& result);

  // Helpers of the steps.
  // dtau from the tau row: (rhs + c'dx + b'dy + h'dz) / denom.
  double TauStep(double rhs, const internal::Direction& d, double denom) const;
  // d += dtau * fixed (x, y, z).
  void AddFixed(double dtau, internal::Direction& d) const;
  // The step to the boundary of K for (s, z) and of R+ for tau, kappa.
  double StepLength(const internal::Direction& d) const;
  double LimitTauKappa(double alpha, double dtau, double dkappa) const;
  void Unscale(double f, Result& r) const;
  void FinalResiduals(Result& r);
};

}  // namespace graspeval::socp
