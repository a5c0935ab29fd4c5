// Sparse LDL' with dynamic regularisation, and second-order cone helpers.
#include "socp/internal.hpp"

extern "C" {
#include <ldl.h>
}

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace graspeval::socp::internal {

SocExpansion ComputeSocExpansion(double w0, double r) {
  SocExpansion e;
  if (!(r > 0.0)) return e;  // wbar = e0: the scaling is the identity
  // kappa in (0, 1) splits the rank-two correction between u and v (v's tangential
  // part is sqrt(kappa)); any value in (0, 1) keeps D - v v' positive definite. Near 1,
  // v is almost orthogonal to e0, which measured the most accurate on cones close to
  // their boundary (the DIMACS sched instance).
  constexpr double kKappa = 0.95;
  const double two_w0sq_m1 = 2.0 * w0 * w0 - 1.0;  // = w0^2 + r^2 >= 1
  e.u1 = std::sqrt(2.0 * r * r + kKappa);
  e.u0 = e.u1 * 2.0 * w0 * r / two_w0sq_m1;
  e.v1 = std::sqrt(kKappa);
  e.v0 = 2.0 * w0 * r * (kKappa - 1.0) / (two_w0sq_m1 * std::sqrt(kKappa));
  // d1 = (2 w0^2 - 1) - u0^2 + v0^2 in a cancellation-free form (w0^2 = 1 + r^2):
  // the direct difference loses r^2 * eps, fatal for cones near their boundary.
  const double r2 = r * r, t2 = two_w0sq_m1 * two_w0sq_m1;
  e.d1 = (4.0 * (1.0 - kKappa) * r2 * r2 + (6.0 - 4.0 * kKappa) * r2 + 1.0) / t2 +
         4.0 * (r2 * r2 + r2) * (1.0 - kKappa) * (1.0 - kKappa) / (t2 * kKappa);
  return e;
}

void SparseLdl::Analyze(int n, const std::vector<int>& col_ptr, const std::vector<int>& row_idx) {
  n_ = n;
  ap_ = &col_ptr;
  ai_ = &row_idx;
  lp_.assign(n + 1, 0);
  parent_.assign(n, -1);
  lnz_.assign(n, 0);
  flag_.assign(n, 0);
  pattern_.assign(n, 0);
  d_.assign(n, 0.0);
  dinv_.assign(n, 0.0);
  y_.assign(n, 0.0);
  xy_.assign(n, Pair{0.0, 0.0});
  if (n > 0) {
    ldl_symbolic(n, const_cast<int*>(col_ptr.data()), const_cast<int*>(row_idx.data()), lp_.data(),
                 parent_.data(), lnz_.data(), flag_.data(), nullptr, nullptr);
  }
  const int nnz = lp_[n];
  li_.assign(nnz, 0);
  lx_.assign(nnz, 0.0);
  // The nonzero pattern of every row of L (the reach of column k in the
  // elimination tree, in topological order) and the slot each entry fills:
  // fixed by the sparsity, so computed here once instead of in every Factor().
  row_ptr_.assign(n + 1, 0);
  row_pattern_.assign(nnz, 0);
  row_slot_.assign(nnz, 0);
  std::vector<int> fill(n, 0);
  int out = 0;
  for (int k = 0; k < n; ++k) {
    int top = n;
    flag_[k] = k;
    for (int p = col_ptr[k]; p < col_ptr[k + 1]; ++p) {
      int i = row_idx[p];
      if (i > k) continue;
      int len = 0;
      for (; flag_[i] != k; i = parent_[i]) {
        pattern_[len++] = i;
        flag_[i] = k;
      }
      while (len > 0) pattern_[--top] = pattern_[--len];
    }
    for (; top < n; ++top) {
      const int i = pattern_[top];
      const int slot = lp_[i] + fill[i]++;
      li_[slot] = k;
      row_pattern_[out] = i;
      row_slot_[out] = slot;
      ++out;
    }
    row_ptr_[k + 1] = out;
  }
}

namespace {
// A pivot beyond this has lost all accuracy (the quasi-definite bound is of
// order ||K||^2 / regularisation): the factorisation is reported as failed.
constexpr double kMaxPivot = 1e30;
}  // namespace

int SparseLdl::Factor(const std::vector<double>& values, const std::vector<int8_t>& sign,
                      double eps, double delta) {
  const int* ap = ap_->data();
  const int* ai = ai_->data();
  const int* lp = lp_.data();
  const int* li = li_.data();
  double* lx = lx_.data();
  double* y = y_.data();
  double* d = d_.data();
  double* dinv = dinv_.data();
  int bumped = 0;
  for (int k = 0; k < n_; ++k) {
    // The matrix holds its upper triangle only: every row index is <= k.
    for (int p = ap[k]; p < ap[k + 1]; ++p) y[ai[p]] += values[p];
    double dk = y[k];
    y[k] = 0.0;
    for (int t = row_ptr_[k]; t < row_ptr_[k + 1]; ++t) {
      const int i = row_pattern_[t];
      const int slot = row_slot_[t];
      const double yi = y[i];
      y[i] = 0.0;
      for (int p = lp[i]; p < slot; ++p) y[li[p]] -= lx[p] * yi;
      const double l_ki = yi * dinv[i];
      dk -= l_ki * yi;
      lx[slot] = l_ki;
    }
    if (!(std::abs(dk) <= kMaxPivot)) {
      std::fill(y_.begin(), y_.end(), 0.0);  // clean workspace for the next attempt
      return -1;
    }
    if (sign[k] * dk <= eps) {
      dk = sign[k] * delta;
      ++bumped;
    }
    d[k] = dk;
    dinv[k] = 1.0 / dk;
  }
  return bumped;
}

namespace {

// Solves L D L' v = b in place over v (b on entry): T is double, or a lane
// vector of right-hand sides that every entry of L updates at once. After
// Factor(), column j of L holds lp[j + 1] - lp[j] entries.
template <typename T>
void SolveInPlace(int n, const int* lp, const int* li, const double* lx, const double* dinv, T* v) {
  for (int j = 0; j < n; ++j) {
    const T vj = v[j];
    for (int p = lp[j]; p < lp[j + 1]; ++p) v[li[p]] -= lx[p] * vj;
  }
  for (int j = 0; j < n; ++j) v[j] *= dinv[j];
  for (int j = n - 1; j >= 0; --j) {
    T vj = v[j];
    for (int p = lp[j]; p < lp[j + 1]; ++p) vj -= lx[p] * v[li[p]];
    v[j] = vj;
  }
}

}  // namespace

void SparseLdl::Solve(double* x) const { SolveInPlace(n_, lp_.data(), li_.data(), lx_.data(), dinv_.data(), x); }

void SparseLdl::Solve2(double* x, double* y) const {
  // The two right-hand sides are interleaved, so that every entry of L
  // updates both with one two-lane multiply-subtract.
  Pair* xy = xy_.data();
  for (int j = 0; j < n_; ++j) xy[j] = Pair{x[j], y[j]};
  SolveInPlace(n_, lp_.data(), li_.data(), lx_.data(), dinv_.data(), xy);
  for (int j = 0; j < n_; ++j) {
    x[j] = xy[j][0];
    y[j] = xy[j][1];
  }
}

}  // namespace graspeval::socp::internal
