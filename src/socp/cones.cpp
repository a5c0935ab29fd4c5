// ConeSet of graspeval::socp (see cones.hpp): each operation dispatches to the
// cones in ForEachCone; the arithmetic is in the per-cone operations.
#include "socp/cones.hpp"

#include <cmath>

#include "socp/internal.hpp"

namespace graspeval::socp::internal {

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

void ConeSet::BoxCorrection(const Eigen::VectorXd& v, double lo, double hi,
                            Eigen::VectorXd& out) const {
  ForEachCone([&](const auto& c) { c.BoxCorrection(v.data(), lo, hi, out.data()); });
}

void ConeSet::UniformWithinCones(Eigen::VectorXd& v) const {
  ForEachCone([&](const auto& c) { c.UniformWithin(v.data()); });
}

}  // namespace graspeval::socp::internal
