// Validation, storage and equilibration of graspeval::socp's problem data
// (see problem_data.hpp).
#include "socp/problem_data.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace graspeval::socp::internal {

namespace {

constexpr double kMinScale = 1e-4;  // bounds of the accumulated equilibration
constexpr double kMaxScale = 1e4;

bool AllFinite(const Eigen::VectorXd& v) { return v.size() == 0 || v.allFinite(); }

bool AllFinite(const SparseMatrix& m) {
  if (!m.isCompressed()) {  // values of an uncompressed matrix are not contiguous
    for (int j = 0; j < m.outerSize(); ++j)
      for (SparseMatrix::InnerIterator e(m, j); e; ++e)
        if (!std::isfinite(e.value())) return false;
    return true;
  }
  for (int k = 0; k < m.nonZeros(); ++k)
    if (!std::isfinite(m.valuePtr()[k])) return false;
  return true;
}

SparseMatrix Compressed(const SparseMatrix& m) {
  SparseMatrix out = m;
  out.makeCompressed();
  return out;
}

}  // namespace

void ValidateProblem(const Problem& prob) {
  auto fail = [](const std::string& what) {
    throw std::invalid_argument("socp::Problem: " + what);
  };
  const long nn = prob.c.size();
  if (prob.A.cols() != nn && !(prob.A.rows() == 0 && prob.A.cols() == 0))
    fail("A has " + std::to_string(prob.A.cols()) + " columns, c has " + std::to_string(nn) +
         " entries");
  if (prob.G.cols() != nn && !(prob.G.rows() == 0 && prob.G.cols() == 0))
    fail("G has " + std::to_string(prob.G.cols()) + " columns, c has " + std::to_string(nn) +
         " entries");
  if (prob.A.rows() != prob.b.size())
    fail("A has " + std::to_string(prob.A.rows()) + " rows, b has " +
         std::to_string(prob.b.size()) + " entries");
  if (prob.G.rows() != prob.h.size())
    fail("G has " + std::to_string(prob.G.rows()) + " rows, h has " +
         std::to_string(prob.h.size()) + " entries");
  if (prob.cones.nonneg < 0)
    fail("cones.nonneg is negative (" + std::to_string(prob.cones.nonneg) + ")");
  for (size_t i = 0; i < prob.cones.soc.size(); ++i)
    if (prob.cones.soc[i] < 1)
      fail("cones.soc[" + std::to_string(i) + "] has size " + std::to_string(prob.cones.soc[i]) +
           " (< 1)");
  if (prob.cones.Dimension() != prob.G.rows())
    fail("cones have dimension " + std::to_string(prob.cones.Dimension()) + ", G has " +
         std::to_string(prob.G.rows()) + " rows");
  if (!AllFinite(prob.c)) fail("c has a NaN or Inf entry");
  if (!AllFinite(prob.b)) fail("b has a NaN or Inf entry");
  if (!AllFinite(prob.h)) fail("h has a NaN or Inf entry");
  if (!AllFinite(prob.A)) fail("A has a NaN or Inf entry");
  if (!AllFinite(prob.G)) fail("G has a NaN or Inf entry");
  if (!std::isfinite(prob.objective_constant)) fail("objective_constant is NaN or Inf");
}

void ProblemData::Load(const Problem& problem) {
  orig = problem;
  n = static_cast<int>(problem.c.size());
  p = static_cast<int>(problem.b.size());
  m = static_cast<int>(problem.h.size());
  if (orig.A.rows() == 0 && orig.A.cols() == 0) orig.A.resize(0, n);
  if (orig.G.rows() == 0 && orig.G.cols() == 0) orig.G.resize(0, n);
  orig.A = Compressed(orig.A);
  orig.G = Compressed(orig.G);
  ComputeNorms();
  // The scaled copies take the new pattern; Equilibrate() overwrites values.
  As = orig.A;
  Gs = orig.G;
}

void ProblemData::ComputeNorms() {
  norm_b = InfNorm(orig.b);
  norm_h = InfNorm(orig.h);
  norm_c = InfNorm(orig.c);
}

bool ProblemData::SamePattern(const Problem& problem) const {
  if (problem.c.size() != n || problem.b.size() != p || problem.h.size() != m) return false;
  if (problem.cones.nonneg != orig.cones.nonneg || problem.cones.soc != orig.cones.soc)
    return false;
  // Both compressed: same sizes and index arrays.
  auto same_compressed = [](const SparseMatrix& a, const SparseMatrix& stored) {
    return a.rows() == stored.rows() && a.cols() == stored.cols() &&
           a.nonZeros() == stored.nonZeros() &&
           std::equal(a.outerIndexPtr(), a.outerIndexPtr() + a.cols() + 1,
                      stored.outerIndexPtr()) &&
           std::equal(a.innerIndexPtr(), a.innerIndexPtr() + a.nonZeros(), stored.innerIndexPtr());
  };
  // `stored` is compressed; `a` is compared in place when it is compressed too.
  auto same = [this, &same_compressed](const SparseMatrix& a, const SparseMatrix& stored) {
    if (a.rows() == 0 && a.cols() == 0) return stored.rows() == 0 && stored.cols() == n;
    return a.isCompressed() ? same_compressed(a, stored) : same_compressed(Compressed(a), stored);
  };
  return same(problem.A, orig.A) && same(problem.G, orig.G);
}

void ProblemData::UpdateValues(const Problem& problem) {
  // Copy the values into the stored pattern.
  auto copy_values = [](const SparseMatrix& src, SparseMatrix& dst) {
    if (src.isCompressed()) {
      std::copy(src.valuePtr(), src.valuePtr() + src.nonZeros(), dst.valuePtr());
      return;
    }
    const SparseMatrix c = Compressed(src);
    std::copy(c.valuePtr(), c.valuePtr() + c.nonZeros(), dst.valuePtr());
  };
  copy_values(problem.A, orig.A);
  copy_values(problem.G, orig.G);
  orig.c = problem.c;
  orig.b = problem.b;
  orig.h = problem.h;
  orig.objective_constant = problem.objective_constant;
  ComputeNorms();
}

void ProblemData::Equilibrate(const Settings& settings, const ConeSet& cones) {
  dcol.setOnes(n);
  ea.setOnes(p);
  eg.setOnes(m);
  // As and Gs have orig's pattern (Load() copies it): copy the values only.
  std::copy(orig.A.valuePtr(), orig.A.valuePtr() + orig.A.nonZeros(), As.valuePtr());
  std::copy(orig.G.valuePtr(), orig.G.valuePtr() + orig.G.nonZeros(), Gs.valuePtr());
  if (settings.equilibrate) {
    Eigen::VectorXd& col_max = eq_col_max_;
    Eigen::VectorXd& row_a = eq_row_a_;
    Eigen::VectorXd& row_g = eq_row_g_;
    col_max.resize(n);
    row_a.resize(p);
    row_g.resize(m);
    eq_fc_.resize(n);
    eq_fa_.resize(p);
    eq_fg_.resize(m);
    for (int it = 0; it < settings.equilibration_iterations; ++it) {
      col_max.setZero();
      row_a.setZero();
      row_g.setZero();
      for (int j = 0; j < n; ++j) {
        for (SparseMatrix::InnerIterator e(As, j); e; ++e) {
          const double v = std::abs(e.value());
          col_max[j] = std::max(col_max[j], v);
          row_a[e.row()] = std::max(row_a[e.row()], v);
        }
        for (SparseMatrix::InnerIterator e(Gs, j); e; ++e) {
          const double v = std::abs(e.value());
          col_max[j] = std::max(col_max[j], v);
          row_g[e.row()] = std::max(row_g[e.row()], v);
        }
      }
      // One factor per second-order cone keeps the cone invariant.
      cones.UniformWithinCones(row_g);
      auto factor = [](double v) {
        if (v <= 0.0) return 1.0;
        return std::clamp(1.0 / std::sqrt(v), 1e-4, 1e4);
      };
      // The accumulated scaling stays within [kMinScale, kMaxScale].
      auto limit = [](double f, double total) {
        return std::clamp(f * total, kMinScale, kMaxScale) / total;
      };
      Eigen::VectorXd& fc = eq_fc_;
      Eigen::VectorXd& fa = eq_fa_;
      Eigen::VectorXd& fg = eq_fg_;
      for (int j = 0; j < n; ++j) fc[j] = limit(factor(col_max[j]), dcol[j]);
      for (int i = 0; i < p; ++i) fa[i] = limit(factor(row_a[i]), ea[i]);
      for (int i = 0; i < m; ++i) fg[i] = limit(factor(row_g[i]), eg[i]);
      for (int j = 0; j < n; ++j) {
        for (SparseMatrix::InnerIterator e(As, j); e; ++e) e.valueRef() *= fa[e.row()] * fc[j];
        for (SparseMatrix::InnerIterator e(Gs, j); e; ++e) e.valueRef() *= fg[e.row()] * fc[j];
      }
      dcol.array() *= fc.array();
      ea.array() *= fa.array();
      eg.array() *= fg.array();
    }
  }
  cs = orig.c.cwiseProduct(dcol);
  bs = orig.b.cwiseProduct(ea);
  hs = orig.h.cwiseProduct(eg);
  inv_dcol = dcol.cwiseInverse();
  inv_ea = ea.cwiseInverse();
  inv_eg = eg.cwiseInverse();
}

}  // namespace graspeval::socp::internal
