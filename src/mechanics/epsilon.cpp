// Ferrari-Canny epsilon: convex hull of the primitive wrenches with Qhull's
// reentrant C library.
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

#include "graspeval/mechanics/grasp_matrix.hpp"
#include "graspeval/mechanics/metrics.hpp"

namespace graspeval::mechanics {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Minimum facet distance of the origin, or 0 if the origin is not strictly
// inside; NaN when Qhull fails with these options.
double HullOriginDistance(const Eigen::MatrixXd& wrenches, const char* options) {
  const int dim = static_cast<int>(wrenches.rows());
  const int num_points = static_cast<int>(wrenches.cols());
  // Column-major 6 x m is exactly Qhull's point-after-point layout.
  std::vector<coordT> points(wrenches.data(), wrenches.data() + wrenches.size());
  std::string flags = std::string("qhull ") + options;

  FILE* err = std::fopen("/dev/null", "w");  // the library never prints
  qhT qh_storage;
  qhT* qh = &qh_storage;
  QHULL_LIB_CHECK
  qh_zero(qh, err);
  const int exitcode = qh_new_qhull(qh, dim, num_points, points.data(), False, flags.data(),
                                    nullptr, err);
  double distance = std::numeric_limits<double>::quiet_NaN();
  if (exitcode == 0) {
    distance = std::numeric_limits<double>::infinity();
    facetT* facet;
    FORALLfacets {
      // Outward unit normal; inside points satisfy normal . x + offset < 0.
      distance = std::min(distance, -facet->offset);
    }
    if (!(distance > 0.0)) distance = 0.0;
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong = 0, totlong = 0;
  qh_memfreeshort(qh, &curlong, &totlong);
  if (err) std::fclose(err);
  return distance;
}

}  // namespace

long NumPrimitiveWrenches(const GraspInput& grasp) {
  const ContactModel& m = grasp.model;
  const long k = grasp.friction_cone_edges;
  long per_contact = 1;
  switch (m.type) {
    case ContactModelType::kFrictionless: per_contact = 1; break;
    case ContactModelType::kPointFriction: per_contact = k; break;
    case ContactModelType::kSoftFinger:
      per_contact = m.torsional_friction_coefficient_m > 0.0 ? 2 * k : k;
      break;
    case ContactModelType::kEllipticSoftFinger: per_contact = k + 2; break;
  }
  return per_contact * static_cast<long>(grasp.contacts.size());
}

Eigen::MatrixXd PrimitiveWrenches(const GraspInput& grasp) {
  grasp.Validate();
  if (NumPrimitiveWrenches(grasp) > kMaxEpsilonPrimitiveWrenches) {
    // Refused before any allocation: the 6-D hull would run for minutes.
    throw std::invalid_argument("epsilon: " + std::to_string(NumPrimitiveWrenches(grasp)) +
                                " primitive wrenches (contacts x cone edges) exceed the limit of " +
                                std::to_string(kMaxEpsilonPrimitiveWrenches) +
                                "; lower 'friction_cone_edges' or leave 'epsilon' out of 'metrics'");
  }
  const ContactModel& m = grasp.model;
  const int k = grasp.friction_cone_edges;
  const double mu = m.TangentialFriction();
  // Primitive contact wrenches in {C_i}: (f_t, f_o, f_n, tau_n), f_n = 1.
  std::vector<Eigen::Vector4d> local;
  if (m.type == ContactModelType::kFrictionless) {
    local.emplace_back(0.0, 0.0, 1.0, 0.0);
  } else {
    const double et = m.type == ContactModelType::kEllipticSoftFinger ? m.ellipse_e_t : 1.0;
    const double eo = m.type == ContactModelType::kEllipticSoftFinger ? m.ellipse_e_o : 1.0;
    for (int j = 0; j < k; ++j) {
      const double th = 2.0 * kPi * j / k;
      const Eigen::Vector4d edge(mu * et * std::cos(th), mu * eo * std::sin(th), 1.0, 0.0);
      if (m.type == ContactModelType::kSoftFinger && m.torsional_friction_coefficient_m > 0.0) {
        for (double sign : {1.0, -1.0}) {
          Eigen::Vector4d e = edge;
          e[3] = sign * m.torsional_friction_coefficient_m;
          local.push_back(e);
        }
      } else {
        local.push_back(edge);
      }
    }
    if (m.type == ContactModelType::kEllipticSoftFinger) {
      local.emplace_back(0.0, 0.0, 1.0, mu * m.ellipse_e_n_m);
      local.emplace_back(0.0, 0.0, 1.0, -mu * m.ellipse_e_n_m);
    }
  }
  const long total = static_cast<long>(local.size()) * static_cast<long>(grasp.contacts.size());
  if (total != NumPrimitiveWrenches(grasp)) throw std::logic_error("PrimitiveWrenches: count mismatch");
  const double inv_rho = 1.0 / grasp.TorqueReferenceLength();
  Eigen::MatrixXd w(6, total);
  int col = 0;
  for (const Contact& c : grasp.contacts) {
    const Eigen::Matrix3d r = ContactFrame(c.inward_normal);
    const Eigen::Vector3d p = c.position - grasp.center;
    for (const Eigen::Vector4d& l : local) {
      const Eigen::Vector3d f = r * l.head<3>();
      w.col(col).head<3>() = f;
      w.col(col).tail<3>() = (p.cross(f) + l[3] * r.col(2)) * inv_rho;
      ++col;
    }
  }
  return w;
}

EpsilonResult EvaluateEpsilon(const GraspInput& grasp) {
  const Eigen::MatrixXd w = PrimitiveWrenches(grasp);
  EpsilonResult out;
  out.rank = NumericalRank(w, kRankRelativeTolerance);
  // A flat set (rank < 6) or fewer than 7 points has no 6-D interior: epsilon 0,
  // and Qhull is never asked to hull it.
  if (out.rank < 6 || w.cols() < 7) return out;
  // Joggled input (QJ) gives simplicial facets without merging and is about
  // twice as fast as the default merged hull in 6-D, with facet offsets equal
  // to ~1e-10 (the joggle is relative ~1e-11); fall back to merging on failure.
  // Only the facet hyperplanes are needed, so no triangulation (Qt).
  double d = HullOriginDistance(w, "QJ");
  if (std::isnan(d)) d = HullOriginDistance(w, "");
  out.value = std::isnan(d) ? 0.0 : d;
  return out;
}

}  // namespace graspeval::mechanics
