// The cones of graspeval::socp: the nonnegative orthant and second-order cones
// behind one small interface, and ConeSet, the product cone K that the solver
// sees. Every cone offers the same operations on its block of an m-vector
// (Nesterov-Todd scaling, W and W^{-1}, the Jordan product and its inverse,
// the centrality box, the identity, the step to the boundary), so that the loop
// over the cones of K lives in ConeSet::ForEachCone alone.
//
// Vectors are passed as the base pointers of full m-vectors; each cone works on
// rows [offset(), offset() + size()). The scaling point wbar is held by the
// ConeSet in one contiguous m-vector (the KKT assembly reads it as such); a
// second-order cone keeps its scalars (eta and 1 / (1 + wbar_0)) itself.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "graspeval/socp/solver.hpp"
#include "socp/internal.hpp"

namespace graspeval::socp::internal {

// The correction that moves e into [lo, hi], downwards by at most hi: the
// centrality box's rule for one eigenvalue of a complementarity product.
inline double BoxMove(double e, double lo, double hi) {
  return std::max(std::clamp(e, lo, hi) - e, -hi);
}

// o = W v (or W^{-1} v) for one second-order cone with normalised scaling point
// w and scale eta; o and v must not alias. inv_1pw0 = 1 / (1 + w[0]), computed
// once per scaling.
inline void ApplyWSoc(const double* w, double eta, double inv_1pw0, int size, const double* v,
                      double* o, bool inverse);

/// R+^l: the l nonnegative rows, which come first in K. One object for all of
/// them, so that their loops stay as tight as a plain elementwise loop.
class NonnegativeCone {
 public:
  NonnegativeCone() = default;
  explicit NonnegativeCone(int size) : size_(size) {}
  int offset() const { return 0; }
  int size() const { return size_; }
  int degree() const { return size_; }

  /// lambda = sqrt(s z), w = sqrt(s / z); false when s or z left the interior.
  bool ComputeScaling(const double* s, const double* z, double* w, double* lambda);
  void ApplyW(const double* w, const double* v, double* o, bool inverse) const;
  void JordanProduct(const double* a, const double* b, double* o) const;
  void JordanDivide(const double* lam, const double* r, double* o) const;
  void BoxCorrection(const double* v, double lo, double hi, double* o) const;
  double MinEigen(const double* v) const;
  void AddIdentity(double* v, double alpha) const;
  double MaxStep(const double* v, const double* dv) const;
  /// Equilibration factors need no coupling between nonnegative rows.
  void UniformWithin(double* /*v*/) const {}

 private:
  int size_ = 0;
};

/// Q^q = {(t, u) : ||u|| <= t}, t first. Holds its NT scaling scalars.
class SecondOrderCone {
 public:
  SecondOrderCone(int offset, int size) : offset_(offset), size_(size) {}
  int offset() const { return offset_; }
  int size() const { return size_; }
  int degree() const { return 1; }

  /// NT scaling point wbar (w'Jw = 1), eta and lambda = W z; false when s or z
  /// left the interior.
  bool ComputeScaling(const double* s, const double* z, double* w, double* lambda);
  void ApplyW(const double* w, const double* v, double* o, bool inverse) const {
    ApplyWSoc(w + offset_, eta_, inv_1pw0_, size_, v + offset_, o + offset_, inverse);
  }
  /// o = u o v, the Jordan product of the cone's algebra.
  void JordanProduct(const double* a, const double* b, double* o) const;
  /// o = lam \ r, the inverse of the Jordan product with lam (lam inside Q).
  void JordanDivide(const double* lam, const double* r, double* o) const;
  /// o = (the two eigenvalues of v moved into [lo, hi], each by at most hi
  /// downwards) - v, on the eigenvectors of v.
  void BoxCorrection(const double* v, double lo, double hi, double* o) const;
  double MinEigen(const double* v) const;
  void AddIdentity(double* v, double alpha) const { v[offset_] += alpha; }
  double MaxStep(const double* v, const double* dv) const;
  /// Sets every row of the cone to their maximum: one equilibration factor per
  /// cone keeps the cone invariant.
  void UniformWithin(double* v) const;

  double eta() const { return eta_; }
  double inv_1pw0() const { return inv_1pw0_; }

 private:
  int offset_ = 0;
  int size_ = 0;
  double eta_ = 1.0;
  double inv_1pw0_ = 0.5;  // 1 / (1 + wbar_0), for applying W
};

/// K = R+^l x Q^q1 x ... x Q^qN. Operations take full m-vectors.
class ConeSet {
 public:
  void Build(const Cones& cones);
  int dimension() const { return dimension_; }
  /// l + N: the barrier parameter's degree.
  int degree() const { return degree_; }
  const NonnegativeCone& nonnegative() const { return nonneg_; }
  const std::vector<SecondOrderCone>& second_order() const { return socs_; }

  /// The one loop over the cones: the nonnegative rows, then each
  /// second-order cone in order. f is called with each cone.
  template <typename F>
  void ForEachCone(F&& f) const {
    f(nonneg_);
    for (const SecondOrderCone& c : socs_) f(c);
  }
  template <typename F>
  void ForEachCone(F&& f) {
    f(nonneg_);
    for (SecondOrderCone& c : socs_) f(c);
  }

  /// NT scaling of (s, z) into wbar() and lambda = W z = W^{-1} s; false when
  /// either left the interior.
  bool ComputeScaling(const Eigen::VectorXd& s, const Eigen::VectorXd& z, Eigen::VectorXd& lambda);
  const Eigen::VectorXd& wbar() const { return wbar_; }
  /// out = W in (or W^{-1} in); in and out must not alias.
  void ApplyW(const Eigen::VectorXd& in, Eigen::VectorXd& out, bool inverse) const;
  // The operations below take any Eigen vectors of dimension() entries
  // (VectorXd in Solver, fixed-size vectors in DenseSolver's kernels); inline,
  // so that a fixed-size caller pays no call per cone set.
  template <typename A, typename B, typename O>
  void JordanProduct(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b,
                     Eigen::MatrixBase<O>& out) const {
    ForEachCone([&](const auto& c) { c.JordanProduct(a.derived().data(), b.derived().data(), out.derived().data()); });
  }
  template <typename L, typename R, typename O>
  void JordanDivide(const Eigen::MatrixBase<L>& lam, const Eigen::MatrixBase<R>& r,
                    Eigen::MatrixBase<O>& out) const {
    ForEachCone([&](const auto& c) { c.JordanDivide(lam.derived().data(), r.derived().data(), out.derived().data()); });
  }
  /// out = (the eigenvalues of v, per cone, moved into [lo, hi], each by at
  /// most hi downwards) - v.
  void BoxCorrection(const Eigen::VectorXd& v, double lo, double hi, Eigen::VectorXd& out) const;
  template <typename V>
  double MinEigen(const Eigen::MatrixBase<V>& v) const {
    double mn = std::numeric_limits<double>::infinity();
    ForEachCone([&](const auto& c) { mn = std::min(mn, c.MinEigen(v.derived().data())); });
    return mn;
  }
  /// v += alpha e, e the identity of K.
  template <typename V>
  void AddIdentity(Eigen::MatrixBase<V>& v, double alpha) const {
    ForEachCone([&](const auto& c) { c.AddIdentity(v.derived().data(), alpha); });
  }
  /// Max step alpha >= 0 keeping v + alpha dv in K (v inside); +inf if none.
  template <typename V, typename D>
  double MaxStep(const Eigen::MatrixBase<V>& v, const Eigen::MatrixBase<D>& dv) const {
    double a = std::numeric_limits<double>::infinity();
    ForEachCone([&](const auto& c) { a = std::min(a, c.MaxStep(v.derived().data(), dv.derived().data())); });
    return a;
  }
  /// Moves v into the interior of K (v += (1 - min eigenvalue) e) unless it is
  /// inside by a relative margin: a point barely inside would start with an
  /// extremely ill-conditioned scaling.
  template <typename V>
  void ShiftIntoInterior(Eigen::MatrixBase<V>& v, double margin) const {
    const double mn = MinEigen(v);
    const double scale = std::max(1.0, v.size() == 0 ? 0.0 : v.template lpNorm<Eigen::Infinity>());
    if (dimension_ > 0 && !(mn >= margin * scale)) AddIdentity(v, 1.0 - mn);
  }
  /// Replaces the entries of each second-order cone by their maximum.
  void UniformWithinCones(Eigen::VectorXd& v) const;

 private:
  NonnegativeCone nonneg_;
  std::vector<SecondOrderCone> socs_;
  int dimension_ = 0;
  int degree_ = 0;
  Eigen::VectorXd wbar_;
};

// ---- Per-cone operations --------------------------------------------------
// Inline: ConeSet calls them once per cone, and for the many small friction
// cones of a grasp the call would cost as much as the work.

inline void ApplyWSoc(const double* w, double eta, double inv_1pw0, int size, const double* v,
                      double* o, bool inverse) {
  if (size == 3 && !inverse) {  // friction cones: the common case, unrolled
    const double dot = w[1] * v[1] + w[2] * v[2];
    const double f = v[0] + dot * inv_1pw0;
    o[0] = eta * (w[0] * v[0] + dot);
    o[1] = eta * (v[1] + f * w[1]);
    o[2] = eta * (v[2] + f * w[2]);
    return;
  }
  double dot = 0.0;
  for (int i = 1; i < size; ++i) dot += w[i] * v[i];
  const double sgn = inverse ? -1.0 : 1.0;
  const double sc = inverse ? 1.0 / eta : eta;
  const double o0 = w[0] * v[0] + sgn * dot;
  const double f = sgn * v[0] + dot * inv_1pw0;
  o[0] = sc * o0;
  for (int i = 1; i < size; ++i) o[i] = sc * (v[i] + f * w[i]);
}

// ---- Nonnegative orthant ----------------------------------------------------

inline bool NonnegativeCone::ComputeScaling(const double* s, const double* z, double* w,
                                            double* lambda) {
  for (int i = 0; i < size_; ++i) {
    if (!(s[i] > 0.0) || !(z[i] > 0.0)) return false;
    lambda[i] = std::sqrt(s[i] * z[i]);
    w[i] = s[i] / lambda[i];  // sqrt(s / z)
  }
  return true;
}

inline void NonnegativeCone::ApplyW(const double* w, const double* v, double* o,
                                    bool inverse) const {
  if (inverse) {
    for (int i = 0; i < size_; ++i) o[i] = v[i] / w[i];
  } else {
    for (int i = 0; i < size_; ++i) o[i] = v[i] * w[i];
  }
}

inline void NonnegativeCone::JordanProduct(const double* a, const double* b, double* o) const {
  for (int i = 0; i < size_; ++i) o[i] = a[i] * b[i];
}

inline void NonnegativeCone::JordanDivide(const double* lam, const double* r, double* o) const {
  for (int i = 0; i < size_; ++i) o[i] = r[i] / lam[i];
}

inline void NonnegativeCone::BoxCorrection(const double* v, double lo, double hi, double* o) const {
  for (int i = 0; i < size_; ++i) o[i] = BoxMove(v[i], lo, hi);
}

inline double NonnegativeCone::MinEigen(const double* v) const {
  double mn = std::numeric_limits<double>::infinity();
  for (int i = 0; i < size_; ++i) mn = std::min(mn, v[i]);
  return mn;
}

inline void NonnegativeCone::AddIdentity(double* v, double alpha) const {
  for (int i = 0; i < size_; ++i) v[i] += alpha;
}

inline double NonnegativeCone::MaxStep(const double* v, const double* dv) const {
  double a = std::numeric_limits<double>::infinity();
  for (int i = 0; i < size_; ++i)
    if (dv[i] < 0.0) a = std::min(a, -v[i] / dv[i]);
  return a;
}

// ---- Second-order cone ------------------------------------------------------

inline bool SecondOrderCone::ComputeScaling(const double* s, const double* z, double* w,
                                            double* lambda) {
  const double* sv = s + offset_;
  const double* zv = z + offset_;
  double s1 = 0.0, z1n = 0.0;
  for (int i = 1; i < size_; ++i) {
    s1 += sv[i] * sv[i];
    z1n += zv[i] * zv[i];
  }
  s1 = std::sqrt(s1);
  z1n = std::sqrt(z1n);
  const double sres = (sv[0] - s1) * (sv[0] + s1);
  const double zres = (zv[0] - z1n) * (zv[0] + z1n);
  if (!(sres > 0.0) || !(zres > 0.0) || !(sv[0] > 0.0) || !(zv[0] > 0.0)) return false;
  const double sn = std::sqrt(sres), zn = std::sqrt(zres);
  const double inv_sn = 1.0 / sn, inv_zn = 1.0 / zn;
  double dot = 0.0;  // sbar' zbar
  for (int i = 0; i < size_; ++i) dot += sv[i] * zv[i];
  dot *= inv_sn * inv_zn;
  const double inv_2gamma = 0.5 / std::sqrt(0.5 * (1.0 + dot));
  double* wc = w + offset_;
  double w1sq = 0.0;
  for (int i = 1; i < size_; ++i) {
    wc[i] = (sv[i] * inv_sn - zv[i] * inv_zn) * inv_2gamma;
    w1sq += wc[i] * wc[i];
  }
  wc[0] = std::sqrt(1.0 + w1sq);  // keeps w'Jw = 1 exactly
  inv_1pw0_ = 1.0 / (1.0 + wc[0]);
  eta_ = std::sqrt(sn * inv_zn);
  ApplyW(w, z, lambda, false);  // lambda = W z
  return true;
}

inline void SecondOrderCone::JordanProduct(const double* a, const double* b, double* o) const {
  const double* u = a + offset_;
  const double* v = b + offset_;
  double* out = o + offset_;
  double dot = 0.0;
  for (int i = 0; i < size_; ++i) dot += u[i] * v[i];
  const double u0 = u[0], v0 = v[0];
  for (int i = 1; i < size_; ++i) out[i] = u0 * v[i] + v0 * u[i];
  out[0] = dot;
}

inline void SecondOrderCone::JordanDivide(const double* lam, const double* r, double* o) const {
  const double* l = lam + offset_;
  const double* v = r + offset_;
  double* out = o + offset_;
  double l1sq = 0.0, l1v1 = 0.0;
  for (int i = 1; i < size_; ++i) {
    l1sq += l[i] * l[i];
    l1v1 += l[i] * v[i];
  }
  const double det = (l[0] - std::sqrt(l1sq)) * (l[0] + std::sqrt(l1sq));
  const double o0 = (l[0] * v[0] - l1v1) / det;
  for (int i = 1; i < size_; ++i) out[i] = (v[i] - o0 * l[i]) / l[0];
  out[0] = o0;
}

inline void SecondOrderCone::BoxCorrection(const double* v, double lo, double hi, double* o) const {
  const double* pv = v + offset_;
  double* t = o + offset_;
  double nr = 0.0;
  for (int i = 1; i < size_; ++i) nr += pv[i] * pv[i];
  nr = std::sqrt(nr);
  const double t1 = BoxMove(pv[0] + nr, lo, hi), t2 = BoxMove(pv[0] - nr, lo, hi);
  t[0] = 0.5 * (t1 + t2);
  // Equal eigenvalues (nr = 0) get equal corrections: no vector part.
  const double f = nr > 0.0 ? 0.5 * (t1 - t2) / nr : 0.0;
  for (int i = 1; i < size_; ++i) t[i] = f * pv[i];
}

inline double SecondOrderCone::MinEigen(const double* v) const {
  double nrm = 0.0;
  for (int i = 1; i < size_; ++i) nrm += v[offset_ + i] * v[offset_ + i];
  return v[offset_] - std::sqrt(nrm);
}

inline double SecondOrderCone::MaxStep(const double* v, const double* dv) const {
  return MaxStepSoc(v + offset_, dv + offset_, size_);
}

inline void SecondOrderCone::UniformWithin(double* v) const {
  double mx = 0.0;
  for (int i = 0; i < size_; ++i) mx = std::max(mx, v[offset_ + i]);
  for (int i = 0; i < size_; ++i) v[offset_ + i] = mx;
}

}  // namespace graspeval::socp::internal
