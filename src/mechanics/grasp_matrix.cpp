#include "graspeval/mechanics/grasp_matrix.hpp"

#include <Eigen/SVD>

#include <cmath>
#include <stdexcept>
#include <string>

namespace graspeval::mechanics {

Eigen::MatrixXd WrenchBasis(ContactModelType type) {
  const int k = NumWrenchCoordinates(type);
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(6, k);
  if (type == ContactModelType::kFrictionless) {
    b(2, 0) = 1.0;
    return b;
  }
  b.topLeftCorner(3, 3).setIdentity();
  if (k == 4) b(5, 3) = 1.0;
  return b;
}

Eigen::MatrixXd ContactGraspMatrix(const Contact& contact, ContactModelType type,
                                   const Eigen::Vector3d& center) {
  if (!contact.position.allFinite() || !center.allFinite()) {
    throw std::invalid_argument("ContactGraspMatrix: position and center must be finite");
  }
  const Eigen::Matrix3d r = ContactFrame(contact.inward_normal);
  Eigen::Matrix<double, 6, 6> ad = Eigen::Matrix<double, 6, 6>::Zero();
  ad.topLeftCorner<3, 3>() = r;
  ad.bottomLeftCorner<3, 3>() = Hat(contact.position - center) * r;
  ad.bottomRightCorner<3, 3>() = r;
  return ad * WrenchBasis(type);
}

SparseMatrix GraspMatrix(const std::vector<Contact>& contacts, ContactModelType type,
                         const Eigen::Vector3d& center,
                         std::optional<double> torque_reference_length_m) {
  if (contacts.empty()) throw std::invalid_argument("GraspMatrix: no contacts");
  double torque_scale = 1.0;
  if (torque_reference_length_m) {
    if (!std::isfinite(*torque_reference_length_m) || *torque_reference_length_m <= 0.0) {
      throw std::invalid_argument("GraspMatrix: torque_reference_length must be > 0 and finite");
    }
    torque_scale = 1.0 / *torque_reference_length_m;
  }
  const int k = NumWrenchCoordinates(type);
  const int nc = static_cast<int>(contacts.size());
  SparseMatrix g(6, k * nc);
  g.reserve(Eigen::VectorXi::Constant(k * nc, 6));
  for (int i = 0; i < nc; ++i) {
    Eigen::MatrixXd gi;
    try {
      gi = ContactGraspMatrix(contacts[i], type, center);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("GraspMatrix: contacts[" + std::to_string(i) + "]: " + e.what());
    }
    gi.bottomRows(3) *= torque_scale;
    for (int col = 0; col < k; ++col) {
      for (int row = 0; row < 6; ++row) g.insert(row, i * k + col) = gi(row, col);
    }
  }
  g.makeCompressed();
  return g;
}

int NumericalRank(const Eigen::MatrixXd& matrix, double relative_tolerance) {
  if (matrix.size() == 0) return 0;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(matrix);
  const Eigen::VectorXd& sv = svd.singularValues();
  if (sv.size() == 0 || sv[0] <= 0.0) return 0;
  int rank = 0;
  for (int i = 0; i < sv.size(); ++i) rank += sv[i] > relative_tolerance * sv[0];
  return rank;
}

}  // namespace graspeval::mechanics
