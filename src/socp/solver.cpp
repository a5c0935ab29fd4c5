// The public API of graspeval::socp: settings, status names and the Solver
// object, whose Impl (solver_impl.hpp) holds the problem data, the cones, the
// KKT system and the iteration state; the iterations are in interior_point.cpp.
#include "graspeval/socp/solver.hpp"

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "socp/solver_impl.hpp"

namespace graspeval::socp {

int Cones::Dimension() const {
  int d = nonneg;
  for (int q : soc) d += q;
  return d;
}

std::string_view ToString(Status status) {
  switch (status) {
    case Status::kSolved: return "solved";
    case Status::kAlmostSolved: return "almost_solved";
    case Status::kPrimalInfeasible: return "primal_infeasible";
    case Status::kAlmostPrimalInfeasible: return "almost_primal_infeasible";
    case Status::kDualInfeasible: return "dual_infeasible";
    case Status::kAlmostDualInfeasible: return "almost_dual_infeasible";
    case Status::kMaxIterations: return "max_iterations";
    case Status::kMaxTime: return "max_time";
    case Status::kNumericalError: return "numerical_error";
    case Status::kInsufficientProgress: return "insufficient_progress";
  }
  return "unknown";
}

void Settings::Validate() const {
  auto fail = [](const char* field, const std::string& what) {
    throw std::invalid_argument(std::string("socp::Settings: ") + field + " " + what);
  };
  auto positive = [&](const char* field, double v) {
    if (!(v > 0.0) || std::isnan(v)) fail(field, "must be > 0, got " + std::to_string(v));
  };
  auto nonneg = [&](const char* field, double v) {
    if (!(v >= 0.0) || !std::isfinite(v)) fail(field, "must be finite and >= 0, got " + std::to_string(v));
  };
  if (max_iterations < 1) fail("max_iterations", "must be >= 1, got " + std::to_string(max_iterations));
  positive("max_time_s", max_time_s);
  positive("tol_gap_abs", tol_gap_abs);
  positive("tol_gap_rel", tol_gap_rel);
  positive("tol_feas", tol_feas);
  positive("tol_infeas", tol_infeas);
  if (!(tol_almost_factor >= 1.0) || !std::isfinite(tol_almost_factor))
    fail("tol_almost_factor", "must be finite and >= 1, got " + std::to_string(tol_almost_factor));
  if (equilibration_iterations < 0)
    fail("equilibration_iterations", "must be >= 0, got " + std::to_string(equilibration_iterations));
  nonneg("static_regularization", static_regularization);
  nonneg("dynamic_regularization_eps", dynamic_regularization_eps);
  positive("dynamic_regularization_delta", dynamic_regularization_delta);
  if (!std::isfinite(dynamic_regularization_delta)) fail("dynamic_regularization_delta", "must be finite");
  if (iterative_refinement_steps < 0)
    fail("iterative_refinement_steps", "must be >= 0, got " + std::to_string(iterative_refinement_steps));
  positive("iterative_refinement_tol", iterative_refinement_tol);
  if (dense_cone_max_size < 1)
    fail("dense_cone_max_size", "must be >= 1, got " + std::to_string(dense_cone_max_size));
}

Solver::Solver(Settings settings) : impl_(std::make_unique<Impl>()) {
  settings.Validate();
  impl_->settings = settings;
}
Solver::~Solver() = default;
Solver::Solver(Solver&&) noexcept = default;
Solver& Solver::operator=(Solver&&) noexcept = default;

const Settings& Solver::settings() const { return impl_->settings; }

void Solver::Setup(const Problem& problem) {
  const auto t0 = Impl::Clock::now();
  Impl& d = *impl_;
  internal::ValidateProblem(problem);
  d.data.Load(problem);
  // Cone layout first (equilibration needs it), then the KKT.
  d.cones.Build(problem.cones);
  d.data.Equilibrate(d.settings, d.cones);
  d.kkt.Analyze(d.data.As, d.data.Gs, d.cones, d.settings);
  d.ResizeState();
  d.is_setup = true;
  d.setup_time_s = std::chrono::duration<double>(Impl::Clock::now() - t0).count();
}

bool Solver::SamePattern(const Problem& problem) const {
  const Impl& d = *impl_;
  return d.is_setup && d.data.SamePattern(problem);
}

void Solver::Update(const Problem& problem) {
  Impl& d = *impl_;
  if (!d.is_setup) throw std::invalid_argument("socp::Solver::Update: Setup() was not called");
  internal::ValidateProblem(problem);
  if (!SamePattern(problem))
    throw std::invalid_argument(
        "socp::Solver::Update: the problem's sizes, cones or sparsity pattern differ from "
        "Setup()'s");
  d.data.UpdateValues(problem);
  d.data.Equilibrate(d.settings, d.cones);
  d.setup_time_s = 0.0;
}

Result Solver::Solve() {
  if (!impl_->is_setup) throw std::invalid_argument("socp::Solver::Solve: Setup() was not called");
  Result r = impl_->Run();
  r.setup_time_s = impl_->setup_time_s;
  return r;
}

Result Solve(const Problem& problem, const Settings& settings) {
  Solver solver(settings);
  solver.Setup(problem);
  return solver.Solve();
}

}  // namespace graspeval::socp
