// Residuals of graspeval::socp's homogeneous embedding and the measures the
// termination tests read (see iterates.hpp).
#include "socp/iterates.hpp"

#include <algorithm>
#include <cmath>

namespace graspeval::socp::internal {

void Residuals::Measure(const ProblemData& d, const Iterates& it) {
  const double tau = it.tau;
  // rx = A'y + G'z + c tau
  rx = d.cs * tau;
  // ry = -A x + b tau, rz = -G x + h tau - s; one pass over each matrix.
  ry = d.bs * tau;
  rz = d.hs * tau - it.s;
  ResidualPass(d.As, it.x.data(), it.y.data(), ry.data(), rx.data());
  ResidualPass(d.Gs, it.x.data(), it.z.data(), rz.data(), rx.data());

  const int n = d.n, p = d.p, m = d.m;
  double ry_n = 0.0, rz_n = 0.0, rx_n = 0.0;
  for (int i = 0; i < p; ++i) ry_n = std::max(ry_n, std::abs(ry[i] * d.inv_ea[i]));
  for (int i = 0; i < m; ++i) rz_n = std::max(rz_n, std::abs(rz[i] * d.inv_eg[i]));
  for (int j = 0; j < n; ++j) rx_n = std::max(rx_n, std::abs(rx[j] * d.inv_dcol[j]));
  lin_res = std::max({ry_n / (1.0 + d.norm_b), rz_n / (1.0 + d.norm_h), rx_n / (1.0 + d.norm_c)});
  pres = std::max(ry_n / (1.0 + d.norm_b), rz_n / (1.0 + d.norm_h)) / tau;
  dres = rx_n / (1.0 + d.norm_c) / tau;
  cx = d.cs.dot(it.x);
  by = d.bs.dot(it.y);
  hz = d.hs.dot(it.z);
  sz = it.s.dot(it.z);
  // With the constant, as the final test judges the relative gap.
  pobj = cx / tau + d.orig.objective_constant;
  dobj = (-by - hz) / tau + d.orig.objective_constant;
  gap = sz / (tau * tau);
  // Certificates: normalised so that b'y + h'z = -1 (resp. c'x = -1).
  pinf = kInf;
  dinf = kInf;
  if (by + hz < 0.0) {
    double r = 0.0;
    for (int j = 0; j < n; ++j) r = std::max(r, std::abs((rx[j] - d.cs[j] * tau) * d.inv_dcol[j]));
    pinf = r / -(by + hz);
  }
  if (cx < 0.0) {
    double r = 0.0;
    for (int i = 0; i < p; ++i) r = std::max(r, std::abs((d.bs[i] * tau - ry[i]) * d.inv_ea[i]));
    for (int i = 0; i < m; ++i) r = std::max(r, std::abs((d.hs[i] * tau - rz[i]) * d.inv_eg[i]));
    dinf = r / -cx;
  }
}

bool Residuals::Converged(const Settings& st, double factor) const {
  const double tf = st.tol_feas * factor, ta = st.tol_gap_abs * factor,
               tr = st.tol_gap_rel * factor;
  if (!(pres <= tf && dres <= tf)) return false;
  const double mn = std::min(std::abs(pobj), std::abs(dobj));
  const bool gap_ok = gap <= ta || (mn > 0.0 && gap / mn <= tr);
  const bool obj_ok = std::abs(pobj - dobj) <= ta + tr * std::max(std::abs(pobj), std::abs(dobj));
  return gap_ok && obj_ok;
}

double Residuals::OptimalityScore() const {
  const double mn = std::max(1.0, std::min(std::abs(pobj), std::abs(dobj)));
  const double g = std::max(gap, std::abs(pobj - dobj)) / mn;
  const double sc = std::max({pres, dres, g});
  return std::isfinite(sc) ? sc : kInf;
}

}  // namespace graspeval::socp::internal
