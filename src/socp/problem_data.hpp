// The problem data of graspeval::socp: the original problem, its Ruiz
// equilibration and the scaled copies the iterations work on, plus the sparse
// products the solver needs without allocating.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "graspeval/socp/solver.hpp"
#include "socp/cones.hpp"

namespace graspeval::socp::internal {

inline double InfNorm(const Eigen::VectorXd& v) {
  return v.size() == 0 ? 0.0 : v.lpNorm<Eigen::Infinity>();
}

// y += alpha * M x (CSC), no allocation.
inline void AddMatVec(const SparseMatrix& m, const double* x, double alpha, double* y) {
  const int* outer = m.outerIndexPtr();
  const int* inner = m.innerIndexPtr();
  const double* val = m.valuePtr();
  for (int j = 0; j < m.outerSize(); ++j) {
    const double xj = alpha * x[j];
    if (xj == 0.0) continue;
    for (int p = outer[j]; p < outer[j + 1]; ++p) y[inner[p]] += val[p] * xj;
  }
}

// y += alpha * M' x (CSC), no allocation.
inline void AddMatTVec(const SparseMatrix& m, const double* x, double alpha, double* y) {
  const int* outer = m.outerIndexPtr();
  const int* inner = m.innerIndexPtr();
  const double* val = m.valuePtr();
  for (int j = 0; j < m.outerSize(); ++j) {
    double acc = 0.0;
    for (int p = outer[j]; p < outer[j + 1]; ++p) acc += val[p] * x[inner[p]];
    y[j] += alpha * acc;
  }
}

// One pass over M (CSC): ax -= M x and aty += M' yz, no allocation.
inline void ResidualPass(const SparseMatrix& m, const double* x, const double* yz, double* ax,
                         double* aty) {
  const int* outer = m.outerIndexPtr();
  const int* inner = m.innerIndexPtr();
  const double* val = m.valuePtr();
  for (int j = 0; j < m.outerSize(); ++j) {
    const double xj = x[j];
    double acc = 0.0;
    for (int p = outer[j]; p < outer[j + 1]; ++p) {
      const int i = inner[p];
      ax[i] -= val[p] * xj;
      acc += val[p] * yz[i];
    }
    aty[j] += acc;
  }
}

/// Throws std::invalid_argument on dimension mismatch, NaN/Inf, bad cone sizes.
void ValidateProblem(const Problem& problem);

/// The original problem (compressed matrices, empty A or G sized 0 x n) and its
/// equilibrated copy: xs = x ./ dcol, ys = y ./ ea, zs = z ./ eg, so that
/// As = diag(ea) A diag(dcol), Gs = diag(eg) G diag(dcol), cs = dcol .* c,
/// bs = ea .* b, hs = eg .* h.
struct ProblemData {
  Problem orig;
  int n = 0, p = 0, m = 0;
  double norm_b = 0, norm_h = 0, norm_c = 0;  // of the original data

  Eigen::VectorXd dcol, ea, eg;
  Eigen::VectorXd inv_dcol, inv_ea, inv_eg;  // reciprocals, for the residual measures
  SparseMatrix As, Gs;
  Eigen::VectorXd cs, bs, hs;

  /// Takes a validated problem with a new pattern (the scaled copies take it too).
  void Load(const Problem& problem);
  /// True when `problem` has the stored sizes, cones and patterns.
  bool SamePattern(const Problem& problem) const;
  /// Copies the numbers of a validated problem with the stored pattern.
  void UpdateValues(const Problem& problem);
  /// Ruiz equilibration of [A; G] (when settings.equilibrate) into the scaled
  /// copies, one factor per second-order cone.
  void Equilibrate(const Settings& settings, const ConeSet& cones);

 private:
  void ComputeNorms();
  // Equilibration work vectors (kept so that Update() does not allocate them).
  Eigen::VectorXd eq_col_max_, eq_row_a_, eq_row_g_, eq_fc_, eq_fa_, eq_fg_;
};

}  // namespace graspeval::socp::internal
