// ConeSet of graspeval::socp (see cones.hpp): each operation dispatches to the
// cones in ForEachCone; the arithmetic is in the per-cone operations.
#include "socp/cones.hpp"

#include <cmath>

#include "socp/internal.hpp"

namespace graspeval::socp::internal {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

// ---- The product cone ---------------------------------------------------------

void ConeSet::Build(const Cones& cones) {
  nonneg_ = NonnegativeCone(cones.nonneg);
  socs_.clear();
  socs_.reserve(cones.soc.size());
  int offset = cones.nonneg;
  for (int q : cones.soc) {
    socs_.emplace_back(offset, q);
    offset += q;
  }
  dimension_ = offset;
  degree_ = 0;
  ForEachCone([&](const auto& c) { degree_ += c.degree(); });
  wbar_.setZero(dimension_);
}

bool ConeSet::ComputeScaling(const Eigen::VectorXd& s, const Eigen::VectorXd& z,
                             Eigen::VectorXd& lambda) {
  bool inside = true;
  // Stops at the first cone that left the interior.
  ForEachCone([&](auto& c) {
    if (inside) inside = c.ComputeScaling(s.data(), z.data(), wbar_.data(), lambda.data());
  });
  return inside;
}

void ConeSet::ApplyW(const Eigen::VectorXd& in, Eigen::VectorXd& out, bool inverse) const {
  ForEachCone([&](const auto& c) { c.ApplyW(wbar_.data(), in.data(), out.data(), inverse); });
}

void ConeSet::JordanProduct(const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                            Eigen::VectorXd& out) const {
  ForEachCone([&](const auto& c) { c.JordanProduct(a.data(), b.data(), out.data()); });
}

void ConeSet::JordanDivide(const Eigen::VectorXd& lam, const Eigen::VectorXd& r,
                           Eigen::VectorXd& out) const {
  ForEachCone([&](const auto& c) { c.JordanDivide(lam.data(), r.data(), out.data()); });
}

void ConeSet::BoxCorrection(const Eigen::VectorXd& v, double lo, double hi,
                            Eigen::VectorXd& out) const {
  ForEachCone([&](const auto& c) { c.BoxCorrection(v.data(), lo, hi, out.data()); });
}

double ConeSet::MinEigen(const Eigen::VectorXd& v) const {
  double mn = kInf;
  ForEachCone([&](const auto& c) { mn = std::min(mn, c.MinEigen(v.data())); });
  return mn;
}

void ConeSet::AddIdentity(Eigen::VectorXd& v, double alpha) const {
  ForEachCone([&](const auto& c) { c.AddIdentity(v.data(), alpha); });
}

double ConeSet::MaxStep(const Eigen::VectorXd& v, const Eigen::VectorXd& dv) const {
  double a = kInf;
  ForEachCone([&](const auto& c) { a = std::min(a, c.MaxStep(v.data(), dv.data())); });
  return a;
}

void ConeSet::ShiftIntoInterior(Eigen::VectorXd& v, double margin) const {
  const double mn = MinEigen(v);
  const double scale = std::max(1.0, v.size() == 0 ? 0.0 : v.lpNorm<Eigen::Infinity>());
  if (dimension_ > 0 && !(mn >= margin * scale)) AddIdentity(v, 1.0 - mn);
}

void ConeSet::UniformWithinCones(Eigen::VectorXd& v) const {
  ForEachCone([&](const auto& c) { c.UniformWithin(v.data()); });
}

}  // namespace graspeval::socp::internal
