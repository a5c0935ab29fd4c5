#include "graspeval/mechanics/contact.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace graspeval::mechanics {
namespace {

void CheckCoefficient(double value, const char* field, bool strictly_positive) {
  if (!std::isfinite(value) || value < 0.0 || (strictly_positive && value == 0.0)) {
    throw std::invalid_argument(std::string("ContactModel: field '") + field + "' must be " +
                                (strictly_positive ? "> 0" : ">= 0") + " and finite, got " +
                                std::to_string(value));
  }
}

}  // namespace

std::string_view ToString(ContactModelType type) {
  switch (type) {
    case ContactModelType::kFrictionless: return "frictionless";
    case ContactModelType::kPointFriction: return "point_friction";
    case ContactModelType::kSoftFinger: return "soft_finger";
    case ContactModelType::kEllipticSoftFinger: return "elliptic_soft_finger";
  }
  return "unknown";
}

ContactModelType ParseContactModelType(std::string_view name) {
  for (ContactModelType t : {ContactModelType::kFrictionless, ContactModelType::kPointFriction,
                             ContactModelType::kSoftFinger, ContactModelType::kEllipticSoftFinger}) {
    if (name == ToString(t)) return t;
  }
  throw std::invalid_argument("unknown contact model '" + std::string(name) +
                              "' (expected frictionless, point_friction, soft_finger or "
                              "elliptic_soft_finger)");
}

int NumWrenchCoordinates(ContactModelType type) {
  switch (type) {
    case ContactModelType::kFrictionless: return 1;
    case ContactModelType::kPointFriction: return 3;
    case ContactModelType::kSoftFinger:
    case ContactModelType::kEllipticSoftFinger: return 4;
  }
  throw std::invalid_argument("NumWrenchCoordinates: invalid ContactModelType");
}

void ContactModel::Validate() const {
  switch (type) {
    case ContactModelType::kFrictionless:
      return;
    case ContactModelType::kPointFriction:
      CheckCoefficient(friction_coefficient, "friction_coefficient", false);
      return;
    case ContactModelType::kSoftFinger:
      CheckCoefficient(friction_coefficient, "friction_coefficient", false);
      CheckCoefficient(torsional_friction_coefficient_m, "torsional_friction_coefficient", false);
      return;
    case ContactModelType::kEllipticSoftFinger:
      CheckCoefficient(friction_coefficient, "friction_coefficient", false);
      CheckCoefficient(ellipse_e_t, "ellipse.e_t", true);
      CheckCoefficient(ellipse_e_o, "ellipse.e_o", true);
      CheckCoefficient(ellipse_e_n_m, "ellipse.e_n", true);
      return;
  }
  throw std::invalid_argument("ContactModel: field 'type' is not a valid ContactModelType");
}

int ContactModel::NumWrenchCoordinates() const { return mechanics::NumWrenchCoordinates(type); }

double ContactModel::TangentialFriction() const {
  return type == ContactModelType::kFrictionless ? 0.0 : friction_coefficient;
}

Eigen::Matrix3d ContactFrame(const Eigen::Vector3d& inward_normal) {
  const double norm = inward_normal.norm();
  if (!std::isfinite(norm) || norm == 0.0) {
    throw std::invalid_argument("ContactFrame: inward normal must be finite and non-zero");
  }
  const Eigen::Vector3d n = inward_normal / norm;
  int axis = 0;
  for (int i = 1; i < 3; ++i) {
    if (std::abs(n[i]) < std::abs(n[axis])) axis = i;  // strict: ties keep the first
  }
  const Eigen::Vector3d t = Eigen::Vector3d::Unit(axis).cross(n).normalized();
  const Eigen::Vector3d o = n.cross(t);
  Eigen::Matrix3d r;
  r.col(0) = t;
  r.col(1) = o;
  r.col(2) = n;
  return r;
}

Eigen::Matrix3d Hat(const Eigen::Vector3d& v) {
  Eigen::Matrix3d h;
  h << 0.0, -v.z(), v.y(),
       v.z(), 0.0, -v.x(),
       -v.y(), v.x(), 0.0;
  return h;
}

}  // namespace graspeval::mechanics
