// KKT assembly, factorisation and solves of graspeval::socp (see kkt.hpp).
#include "socp/kkt.hpp"

#include <amd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

namespace graspeval::socp::internal {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kFactorAttempts = 4;                  // factorisations tried per iteration
constexpr double kRegularizationRaise = 100.0;      // static regularisation factor per retry
constexpr double kMinRaisedRegularization = 1e-10;  // floor when raising a zero setting
// Predicted refined residual must be this far below the tolerance.
constexpr double kRefineSafety = 1e-2;
}  // namespace

void KktSystem::Analyze(const SparseMatrix& As, const SparseMatrix& Gs, const ConeSet& cones,
                        const Settings& settings) {
  settings_ = settings;
  n_ = static_cast<int>(As.cols());
  p_ = static_cast<int>(As.rows());
  m_ = static_cast<int>(Gs.rows());
  const int n = n_, p = p_, m = m_;
  nonneg_ = cones.nonnegative().size();
  const std::vector<SecondOrderCone>& socs = cones.second_order();

  // Where each cone's scaling goes: a dense block, or the expansion's extra rows.
  soc_slots_.assign(socs.size(), SocSlots{});
  int extra = n + p + m;
  int dense_slots = 0, vec_slots = 0;
  any_expanded_ = false;
  int max_expanded = 0;
  for (size_t ci = 0; ci < socs.size(); ++ci) {
    SocSlots& c = soc_slots_[ci];
    const int q = socs[ci].size();
    c.expanded = q > settings_.dense_cone_max_size;
    if (c.expanded) {
      c.extra = extra;
      extra += 2;
      c.vec_slot = vec_slots;
      vec_slots += 2 * q;
      any_expanded_ = true;
      max_expanded = std::max(max_expanded, q);
    } else {
      c.dense_slot = dense_slots;
      dense_slots += q * (q - 1) / 2;
    }
  }
  kkt_n_ = extra;
  cone_in_.assign(max_expanded, 0.0);
  cone_out_.assign(max_expanded, 0.0);
  const int nk = kkt_n_;

  // Entries of the upper triangle in the original ordering, with their source.
  struct Entry {
    int row, col, id;
  };
  std::vector<Entry> entries;
  const int nnz_a = static_cast<int>(As.nonZeros()), nnz_g = static_cast<int>(Gs.nonZeros());
  entries.reserve(nk + nnz_a + nnz_g + dense_slots + vec_slots);
  // id ranges: [0, nk) diagonal, then A, G, dense, vec.
  const int id_a = nk, id_g = id_a + nnz_a, id_dense = id_g + nnz_g,
            id_vec = id_dense + dense_slots;
  for (int i = 0; i < nk; ++i) entries.push_back({i, i, i});
  for (int j = 0; j < n; ++j) {
    for (int k = As.outerIndexPtr()[j]; k < As.outerIndexPtr()[j + 1]; ++k)
      entries.push_back({j, n + As.innerIndexPtr()[k], id_a + k});
    for (int k = Gs.outerIndexPtr()[j]; k < Gs.outerIndexPtr()[j + 1]; ++k)
      entries.push_back({j, n + p + Gs.innerIndexPtr()[k], id_g + k});
  }
  for (size_t ci = 0; ci < socs.size(); ++ci) {
    const SocSlots& c = soc_slots_[ci];
    const int size = socs[ci].size();
    const int base = n + p + socs[ci].offset();
    if (c.expanded) {
      for (int i = 0; i < size; ++i)
        entries.push_back({base + i, c.extra, id_vec + c.vec_slot + i});
      for (int i = 0; i < size; ++i)
        entries.push_back({base + i, c.extra + 1, id_vec + c.vec_slot + size + i});
    } else {
      int k = 0;
      for (int b = 1; b < size; ++b)
        for (int a = 0; a < b; ++a)
          entries.push_back({base + a, base + b, id_dense + c.dense_slot + k++});
    }
  }

  // AMD on the symmetric pattern.
  {
    std::vector<int> cnt(nk + 1, 0);
    for (const Entry& e : entries) ++cnt[e.col + 1];
    for (int j = 0; j < nk; ++j) cnt[j + 1] += cnt[j];
    std::vector<int> ai(entries.size());
    std::vector<int> pos(cnt.begin(), cnt.end() - 1);
    for (const Entry& e : entries) ai[pos[e.col]++] = e.row;
    perm_.assign(nk, 0);
    if (nk > 0) {
      double control[AMD_CONTROL], info[AMD_INFO];
      amd_defaults(control);
      const int status = amd_order(nk, cnt.data(), ai.data(), perm_.data(), control, info);
      if (status != AMD_OK && status != AMD_OK_BUT_JUMBLED)
        throw std::invalid_argument("socp::Solver::Setup: AMD ordering failed (status " +
                                    std::to_string(status) + ")");
    }
  }
  pinv_.assign(nk, 0);
  for (int k = 0; k < nk; ++k) pinv_[perm_[k]] = k;

  // Permuted upper triangle in CSC; rows sorted within a column.
  std::vector<Entry> pe(entries.size());
  for (size_t k = 0; k < entries.size(); ++k) {
    const int a = pinv_[entries[k].row], b = pinv_[entries[k].col];
    pe[k] = {std::min(a, b), std::max(a, b), entries[k].id};
  }
  std::sort(pe.begin(), pe.end(), [](const Entry& a, const Entry& b) {
    return a.col != b.col ? a.col < b.col : a.row < b.row;
  });
  kp_.assign(nk + 1, 0);
  ki_.resize(pe.size());
  kx_.assign(pe.size(), 0.0);
  slot_diag_.assign(nk, -1);
  slot_a_.assign(nnz_a, -1);
  slot_g_.assign(nnz_g, -1);
  slot_dense_.assign(dense_slots, -1);
  slot_vec_.assign(vec_slots, -1);
  for (size_t k = 0; k < pe.size(); ++k) {
    ++kp_[pe[k].col + 1];
    ki_[k] = pe[k].row;
    const int id = pe[k].id, slot = static_cast<int>(k);
    if (id < id_a)
      slot_diag_[id] = slot;
    else if (id < id_g)
      slot_a_[id - id_a] = slot;
    else if (id < id_dense)
      slot_g_[id - id_g] = slot;
    else if (id < id_vec)
      slot_dense_[id - id_dense] = slot;
    else
      slot_vec_[id - id_vec] = slot;
  }
  for (int j = 0; j < nk; ++j) kp_[j + 1] += kp_[j];

  // Expected pivot signs and static regularisation (permuted order).
  sign_.assign(nk, -1);
  for (int j = 0; j < n; ++j) sign_[pinv_[j]] = 1;
  for (const SocSlots& c : soc_slots_)
    if (c.expanded) sign_[pinv_[c.extra + 1]] = 1;
  // The expansion rows are exact by construction (pivots +-eta^2): no shift there.
  reg_row_.assign(nk, 1);
  for (const SocSlots& c : soc_slots_)
    if (c.expanded) reg_row_[pinv_[c.extra]] = reg_row_[pinv_[c.extra + 1]] = 0;
  reg_.assign(nk, 0.0);
  ResetStaticRegularization();

  ldl_.Analyze(nk, kp_, ki_);

  for (std::vector<double>* v : {&rhs_, &sol_, &rhs_f_, &sol_f_, &rhs2_, &sol2_, &res_, &corr_})
    v->assign(nk, 0.0);
  scaling_ = nullptr;
}

void KktSystem::WriteStaticValues(const SparseMatrix& As, const SparseMatrix& Gs) {
  for (int k = 0; k < static_cast<int>(slot_a_.size()); ++k) kx_[slot_a_[k]] = As.valuePtr()[k];
  for (int k = 0; k < static_cast<int>(slot_g_.size()); ++k) kx_[slot_g_[k]] = Gs.valuePtr()[k];
  for (int j = 0; j < n_ + p_; ++j) kx_[slot_diag_[j]] = reg_[pinv_[j]];
}

void KktSystem::WriteScalingValues(const ConeSet& cones, bool identity) {
  scaling_ = &cones;
  const Eigen::VectorXd& wbar = cones.wbar();
  const int zb = n_ + p_;
  for (int i = 0; i < nonneg_; ++i) {
    const double w2 = identity ? 1.0 : wbar[i] * wbar[i];
    kx_[slot_diag_[zb + i]] = -w2 + reg_[pinv_[zb + i]];
  }
  const std::vector<SecondOrderCone>& socs = cones.second_order();
  for (size_t ci = 0; ci < socs.size(); ++ci) {
    const SocSlots& c = soc_slots_[ci];
    const int size = socs[ci].size();
    const double eta = socs[ci].eta();
    const double e2 = identity ? 1.0 : eta * eta;
    const double* w = wbar.data() + socs[ci].offset();
    const int base = zb + socs[ci].offset();
    if (!c.expanded) {
      // -W'W = -eta^2 (2 w w' - J).
      for (int a = 0; a < size; ++a) {
        const double jaa = a == 0 ? 1.0 : -1.0;
        const double v = identity ? 1.0 : e2 * (2.0 * w[a] * w[a] - jaa);
        kx_[slot_diag_[base + a]] = -v + reg_[pinv_[base + a]];
      }
      int k = c.dense_slot;
      for (int b = 1; b < size; ++b)
        for (int a = 0; a < b; ++a)
          kx_[slot_dense_[k++]] = identity ? 0.0 : -e2 * 2.0 * w[a] * w[b];
    } else {
      double r = 0.0;
      if (!identity) {
        for (int i = 1; i < size; ++i) r += w[i] * w[i];
        r = std::sqrt(r);
      }
      const SocExpansion ex = identity ? SocExpansion{} : ComputeSocExpansion(w[0], r);
      const double inv_r = r > 0.0 ? 1.0 / r : 0.0;
      kx_[slot_diag_[base]] = -e2 * ex.d1 + reg_[pinv_[base]];
      for (int i = 1; i < size; ++i) kx_[slot_diag_[base + i]] = -e2 + reg_[pinv_[base + i]];
      kx_[slot_vec_[c.vec_slot]] = e2 * ex.v0;
      kx_[slot_vec_[c.vec_slot + size]] = e2 * ex.u0;
      for (int i = 1; i < size; ++i) {
        const double what = w[i] * inv_r;
        kx_[slot_vec_[c.vec_slot + i]] = e2 * ex.v1 * what;
        kx_[slot_vec_[c.vec_slot + size + i]] = e2 * ex.u1 * what;
      }
      kx_[slot_diag_[c.extra]] = -e2 + reg_[pinv_[c.extra]];
      kx_[slot_diag_[c.extra + 1]] = e2 + reg_[pinv_[c.extra + 1]];
    }
  }
}

bool KktSystem::Factor() {
  // On failure (pivot growth from cancellation), raise the static regularisation
  // and factor again; iterative refinement against the unregularised matrix
  // recovers the accuracy. The raised level is kept for the rest of the solve.
  for (int attempt = 0; attempt < kFactorAttempts; ++attempt) {
    const int bumped = ldl_.Factor(kx_, sign_, settings_.dynamic_regularization_eps,
                                   settings_.dynamic_regularization_delta);
    if (settings_.verbose && bumped != 0)
      std::fprintf(stderr, "    ldl: %d pivots bumped\n", bumped);
    if (bumped >= 0) return true;
    ScaleStaticRegularization(kRegularizationRaise);
  }
  return false;
}

void KktSystem::ScaleStaticRegularization(double factor) {
  const double level = std::max(reg_level_ * factor, kMinRaisedRegularization);
  for (int k = 0; k < kkt_n_; ++k) {
    if (!reg_row_[k]) continue;
    const double v = sign_[k] * level;
    kx_[slot_diag_[perm_[k]]] += v - reg_[k];
    reg_[k] = v;
  }
  reg_level_ = level;
  if (settings_.verbose) std::fprintf(stderr, "    static regularisation raised to %g\n", level);
}

void KktSystem::ResetStaticRegularization() {
  reg_level_ = settings_.static_regularization;
  for (int k = 0; k < kkt_n_; ++k) reg_[k] = reg_row_[k] ? sign_[k] * reg_level_ : 0.0;
}

void KktSystem::LoadRhs(const Eigen::VectorXd& bx, const Eigen::VectorXd& by,
                        const Eigen::VectorXd& bz, double* rhs) const {
  for (int j = 0; j < n_; ++j) rhs[pinv_[j]] = bx[j];
  for (int j = 0; j < p_; ++j) rhs[pinv_[n_ + j]] = by[j];
  for (int j = 0; j < m_; ++j) rhs[pinv_[n_ + p_ + j]] = bz[j];
  for (int j = n_ + p_ + m_; j < kkt_n_; ++j) rhs[pinv_[j]] = 0.0;
}

void KktSystem::UnloadSolution(const double* sol, Eigen::VectorXd& ox, Eigen::VectorXd& oy,
                               Eigen::VectorXd& oz) const {
  for (int j = 0; j < n_; ++j) ox[j] = sol[pinv_[j]];
  for (int j = 0; j < p_; ++j) oy[j] = sol[pinv_[n_ + j]];
  for (int j = 0; j < m_; ++j) oz[j] = sol[pinv_[n_ + p_ + j]];
}

void KktSystem::Refine(const double* rhs, double* sol) {
  // Iterative refinement against the matrix without static regularisation;
  // a correction that does not reduce the residual is taken back.
  const int nk = kkt_n_;
  double* res = res_.data();
  double* corr = corr_.data();
  double rhs_norm = 0.0;
  for (int k = 0; k < nk; ++k) rhs_norm = std::max(rhs_norm, std::abs(rhs[k]));
  double prev = kInf, last_norm = -1.0;
  int steps_done = 0;
  const int max_steps = settings_.iterative_refinement_steps;
  const double tol = settings_.iterative_refinement_tol;
  for (int step = 0; step <= max_steps; ++step) {
    for (int k = 0; k < nk; ++k) res[k] = rhs[k] + reg_[k] * sol[k];
    for (int j = 0; j < nk; ++j) {
      const double sj = sol[j];
      double acc = 0.0;
      for (int q = kp_[j]; q < kp_[j + 1]; ++q) {
        const int i = ki_[q];
        const double v = kx_[q];
        res[i] -= v * sj;
        if (i != j) acc += v * sol[i];
      }
      res[j] -= acc;
    }
    if (any_expanded_) ExactConeResidual(sol, res);
    double norm = 0.0;
    for (int k = 0; k < nk; ++k) norm = std::max(norm, std::abs(res[k]));
    last_norm = norm;
    if (norm >= prev) {
      for (int k = 0; k < nk; ++k) sol[k] -= corr[k];
      last_norm = prev;
      break;
    }
    if (!(norm > tol * (1.0 + rhs_norm))) break;
    if (step == max_steps) break;
    prev = norm;
    std::copy(res, res + nk, corr);
    ++steps_done;
    ldl_.Solve(corr);
    double corr_norm = 0.0, sol_norm = 0.0;
    for (int k = 0; k < nk; ++k) {
      sol[k] += corr[k];
      corr_norm = std::max(corr_norm, std::abs(corr[k]));
      sol_norm = std::max(sol_norm, std::abs(sol[k]));
    }
    // Refinement contracts the residual by about |corr| / |sol| per step (the
    // relative error of the regularised solve): when that predicts a residual
    // far below the tolerance, the next residual evaluation is skipped.
    if (norm * corr_norm <= kRefineSafety * tol * (1.0 + rhs_norm) * sol_norm) {
      last_norm = norm * corr_norm / std::max(sol_norm, 1e-300);
      break;
    }
  }
  if (settings_.verbose)
    std::fprintf(stderr, "    kkt: |rhs| %.2e refined residual %.2e steps %d\n", rhs_norm,
                 last_norm, steps_done);
}

void KktSystem::ExactConeResidual(const double* sol, double* res) {
  const int zb = n_ + p_;
  const std::vector<SecondOrderCone>& socs = scaling_->second_order();
  const double* wbar = scaling_->wbar().data();
  for (size_t ci = 0; ci < socs.size(); ++ci) {
    const SocSlots& c = soc_slots_[ci];
    if (!c.expanded) continue;
    const SecondOrderCone& cone = socs[ci];
    const int size = cone.size();
    const int base = zb + cone.offset();
    const double tv = sol[pinv_[c.extra]], tu = sol[pinv_[c.extra + 1]];
    for (int i = 0; i < size; ++i) {
      const int k = pinv_[base + i];
      const double zi = sol[k];
      cone_in_[i] = zi;
      // Take back the expanded terms (the static shift stays removed).
      res[k] += (kx_[slot_diag_[base + i]] - reg_[k]) * zi + kx_[slot_vec_[c.vec_slot + i]] * tv +
                kx_[slot_vec_[c.vec_slot + size + i]] * tu;
    }
    const double* w = wbar + cone.offset();
    ApplyWSoc(w, cone.eta(), cone.inv_1pw0(), size, cone_in_.data(), cone_out_.data(), false);
    ApplyWSoc(w, cone.eta(), cone.inv_1pw0(), size, cone_out_.data(), cone_in_.data(), false);
    for (int i = 0; i < size; ++i) res[pinv_[base + i]] += cone_in_[i];  // row: G x - W'W z
    res[pinv_[c.extra]] = 0.0;
    res[pinv_[c.extra + 1]] = 0.0;
  }
}

void KktSystem::Solve(const Eigen::VectorXd& bx, const Eigen::VectorXd& by,
                      const Eigen::VectorXd& bz, Eigen::VectorXd& ox, Eigen::VectorXd& oy,
                      Eigen::VectorXd& oz, bool refine) {
  double* rhs = rhs_.data();
  double* sol = sol_.data();
  LoadRhs(bx, by, bz, rhs);
  std::copy(rhs, rhs + kkt_n_, sol);
  ldl_.Solve(sol);
  if (refine) Refine(rhs, sol);
  UnloadSolution(sol, ox, oy, oz);
}

void KktSystem::SolvePair(const Eigen::VectorXd& bx1, const Eigen::VectorXd& by1,
                          const Eigen::VectorXd& bz1, Eigen::VectorXd& ox1, Eigen::VectorXd& oy1,
                          Eigen::VectorXd& oz1, bool refine1, const Eigen::VectorXd& bx2,
                          const Eigen::VectorXd& by2, const Eigen::VectorXd& bz2,
                          Eigen::VectorXd& ox2, Eigen::VectorXd& oy2, Eigen::VectorXd& oz2,
                          bool refine2) {
  LoadRhs(bx1, by1, bz1, rhs_f_.data());
  LoadRhs(bx2, by2, bz2, rhs2_.data());
  SolveLoadedPair();
  if (refine1) Refine(rhs_f_.data(), sol_f_.data());
  if (refine2) Refine(rhs2_.data(), sol2_.data());
  UnloadSolution(sol_f_.data(), ox1, oy1, oz1);
  UnloadSolution(sol2_.data(), ox2, oy2, oz2);
}

void KktSystem::LoadFixedRhs(const Eigen::VectorXd& bx, const Eigen::VectorXd& by,
                             const Eigen::VectorXd& bz) {
  LoadRhs(bx, by, bz, rhs_f_.data());
}

void KktSystem::SolveFixedAndSecond(Eigen::VectorXd& ox1, Eigen::VectorXd& oy1,
                                    Eigen::VectorXd& oz1, const Eigen::VectorXd& bx2,
                                    const Eigen::VectorXd& by2, const Eigen::VectorXd& bz2,
                                    Eigen::VectorXd& ox2, Eigen::VectorXd& oy2,
                                    Eigen::VectorXd& oz2) {
  LoadRhs(bx2, by2, bz2, rhs2_.data());
  SolveLoadedPair();
  UnloadSolution(sol_f_.data(), ox1, oy1, oz1);
  UnloadSolution(sol2_.data(), ox2, oy2, oz2);
}

void KktSystem::SolveLoadedPair() {
  std::copy(rhs_f_.begin(), rhs_f_.end(), sol_f_.begin());
  std::copy(rhs2_.begin(), rhs2_.end(), sol2_.begin());
  ldl_.Solve2(sol_f_.data(), sol2_.data());
}

void KktSystem::RefineCombination(double dtau, Eigen::VectorXd& ox, Eigen::VectorXd& oy,
                                  Eigen::VectorXd& oz) {
  const double* r0 = rhs_.data();
  const double* r1 = rhs_f_.data();
  const double* d0 = sol_.data();
  const double* d1 = sol_f_.data();
  double* rt_all = rhs2_.data();
  double* dt_all = sol2_.data();
  for (int k = 0; k < kkt_n_; ++k) {
    rt_all[k] = r0[k] + dtau * r1[k];
    dt_all[k] = d0[k] + dtau * d1[k];
  }
  Refine(rt_all, dt_all);
  UnloadSolution(dt_all, ox, oy, oz);
}

}  // namespace graspeval::socp::internal
