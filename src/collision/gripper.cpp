#include "graspeval/collision/gripper.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace graspeval::collision {
namespace {

[[noreturn]] void Fail(const std::string& what) { throw std::invalid_argument(what); }

void CheckPositive(double v, const std::string& field) {
  if (!std::isfinite(v) || v <= 0.0) Fail(field + " must be finite and > 0 (got " + std::to_string(v) + ")");
}

void CheckFinite(const Eigen::Vector3d& v, const std::string& field) {
  if (!v.allFinite()) Fail(field + " must be finite");
}

// The field is named "<prefix><list>[<index>]"; the name is built only for the
// message (Validate runs on every geometry evaluation).
void CheckBox(const OrientedBox& b, const std::string& prefix, const char* list, size_t index) {
  const auto field = [&] { return prefix + list + "[" + std::to_string(index) + "]"; };
  if (!b.center.allFinite()) Fail(field() + ".center must be finite");
  if (!b.R.allFinite() || !(b.R.transpose() * b.R).isApprox(Eigen::Matrix3d::Identity(), 1e-6) ||
      b.R.determinant() <= 0.0) {
    Fail(field() + ".R must be a rotation matrix");
  }
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(b.half_extents[a]) || b.half_extents[a] <= 0.0) {
      Fail(field() + ".half_extents must be finite and > 0");
    }
  }
}

void CheckUnit(const Eigen::Vector3d& v, const std::string& field) {
  CheckFinite(v, field);
  if (std::abs(v.norm() - 1.0) > 1e-6) Fail(field + " must be a unit vector");
}

template <typename T>
using PresetMap = std::map<std::string, T, std::less<>>;

template <typename T>
std::vector<std::string> NamesOf(const PresetMap<T>& presets) {
  std::vector<std::string> names;
  for (const auto& kv : presets) names.push_back(kv.first);
  return names;
}

// The preset `name` of `presets`; an unknown name lists the known ones.
template <typename T>
const T& FindPreset(const PresetMap<T>& presets, std::string_view name, const char* kind) {
  auto it = presets.find(name);
  if (it == presets.end()) {
    std::string known;
    for (const std::string& n : NamesOf(presets)) known += (known.empty() ? "" : ", ") + n;
    Fail("unknown " + std::string(kind) + " preset '" + std::string(name) + "' (known: " + known + ")");
  }
  return it->second;
}

Eigen::Matrix3d RotX(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix(); }

OrientedBox MakeBox(const Eigen::Vector3d& center, const Eigen::Vector3d& size,
                    const Eigen::Matrix3d& R = Eigen::Matrix3d::Identity()) {
  OrientedBox b;
  b.center = center;
  b.R = R;
  b.half_extents = 0.5 * size;
  return b;
}

// Axis-aligned box from min/max corners.
OrientedBox BoxFromCorners(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  return MakeBox(0.5 * (lo + hi), hi - lo);
}

// Franka Emika hand, from franka_description's franka_hand.xacro: the palm is
// the bounding boxes of two slabs of the collision mesh hand.stl (extent
// 0.063 x 0.204 x 0.092 m); the fingers are the xacro's collision boxes.
// Hand frame -> {G}: the TCP is at z = 0.1034 m of the hand frame, the finger
// joints at z = 0.0584 m, each finger travels 0..0.04 m along +-y. The xacro's
// rubber tip has its inner face 0.02 mm inside the joint position; that offset
// is ignored (inner face at exactly +-opening/2).
ParallelJawGripper MakeFrankaPanda() {
  constexpr double kTcpZ = 0.1034;
  constexpr double kJointZ = 0.0584;
  constexpr double kTipZ = 0.04525;  // rubber tip centre in the finger link
  ParallelJawGripper g;
  g.name = "franka_panda";
  g.max_opening_m = 0.08;
  g.min_opening_m = 0.0;
  g.pad_width_m = 0.0175;
  g.pad_height_m = 0.0185;
  g.pad_center_z_m = kJointZ + kTipZ - kTcpZ;  // 0.00025
  g.finger_thickness_m = 0.0152;
  g.finger_length_m = 0.0185;
  // Finger link (x, y, z) -> left finger frame {F}: (x, y, z - kTipZ).
  g.finger_extra_boxes = {
      MakeBox({0, 0.0185, 0.011 - kTipZ}, {0.022, 0.015, 0.020}),                  // screw mount
      MakeBox({0, 0.0068, 0.0022 - kTipZ}, {0.022, 0.0088, 0.0038}),               // carriage sledge
      MakeBox({0, 0.0159, 0.02835 - kTipZ}, {0.0175, 0.007, 0.0235}, RotX(M_PI / 6)),  // diagonal
  };
  g.palm_boxes = {
      BoxFromCorners({-0.0316, -0.1040, -0.0259 - kTcpZ}, {0.0316, 0.1004, 0.0209 - kTcpZ}),
      BoxFromCorners({-0.0218, -0.1003, 0.0209 - kTcpZ}, {0.0218, 0.1004, 0.0660 - kTcpZ}),
  };
  return g;
}

// Robotiq 2F-85. The stroke (0.085 m) is the published one. The remaining
// sizes are APPROXIMATIONS of the published drawings: fingertip pad about
// 22 mm wide (x) and 38 mm long (z), finger about 12 mm thick (y) and 60 mm
// long back from the tip; the chassis (including the linkage envelope) as one
// box of about 0.075 (x) x 0.146 (y) x 0.090 (z) m ending 60 mm behind the TCP.
ParallelJawGripper MakeRobotiq2f85() {
  ParallelJawGripper g;
  g.name = "robotiq_2f85";
  g.palm_boxes = {BoxFromCorners({-0.0375, -0.073, -0.150}, {0.0375, 0.073, -0.060})};
  g.max_opening_m = 0.085;
  g.min_opening_m = 0.0;
  g.pad_width_m = 0.022;
  g.pad_height_m = 0.038;
  g.pad_center_z_m = 0.0;
  g.finger_thickness_m = 0.012;
  g.finger_length_m = 0.060;
  return g;
}

const PresetMap<ParallelJawGripper>& Presets() {
  static const auto* presets = new PresetMap<ParallelJawGripper>{
      {"franka_panda", MakeFrankaPanda()},
      {"robotiq_2f85", MakeRobotiq2f85()},
  };
  return *presets;
}

}  // namespace

OrientedBox OrientedBox::Transformed(const Eigen::Isometry3d& X) const {
  OrientedBox b;
  b.center = X * center;
  b.R = X.linear() * R;
  b.half_extents = half_extents;
  return b;
}

void ParallelJawGripper::Validate() const {
  CheckPositive(max_opening_m, "max_opening_m");
  if (!std::isfinite(min_opening_m) || min_opening_m < 0.0 || min_opening_m >= max_opening_m) {
    Fail("min_opening_m must be in [0, max_opening_m) (got " + std::to_string(min_opening_m) + ")");
  }
  CheckPositive(pad_width_m, "pad_width_m");
  CheckPositive(pad_height_m, "pad_height_m");
  if (!std::isfinite(pad_center_z_m)) Fail("pad_center_z_m must be finite");
  CheckPositive(finger_thickness_m, "finger_thickness_m");
  CheckPositive(finger_length_m, "finger_length_m");
  if (finger_length_m < pad_height_m) Fail("finger_length_m must be >= pad_height_m");
  for (size_t i = 0; i < finger_extra_boxes.size(); ++i) {
    CheckBox(finger_extra_boxes[i], {}, "finger_extra_boxes", i);
  }
  for (size_t i = 0; i < palm_boxes.size(); ++i) CheckBox(palm_boxes[i], {}, "palm_boxes", i);
  if (palm_mesh) {
    const Mesh& m = *palm_mesh;
    if (m.num_vertices() == 0 || m.num_triangles() == 0) Fail("palm_mesh must have vertices and triangles");
    if (!m.vertices.allFinite()) Fail("palm_mesh.vertices must be finite");
    if (m.triangles.minCoeff() < 0 || m.triangles.maxCoeff() >= m.num_vertices()) {
      Fail("palm_mesh.triangles index a vertex out of range");
    }
  }
  if (palm_boxes.empty() && !palm_mesh) Fail("palm_boxes: the palm needs at least one box or a palm_mesh");
}

std::vector<OrientedBox> GripperBoxes(const ParallelJawGripper& gripper, const Eigen::Isometry3d& X_BG,
                                      double opening_m) {
  const double w = std::clamp(std::isfinite(opening_m) ? opening_m : gripper.max_opening_m, 0.0,
                              gripper.max_opening_m);
  std::vector<OrientedBox> out;
  out.reserve(std::max<size_t>(gripper.palm_boxes.size(), 1) + 2 * (1 + gripper.finger_extra_boxes.size()));
  for (const OrientedBox& b : gripper.palm_boxes) out.push_back(b.Transformed(X_BG));
  if (gripper.palm_boxes.empty() && gripper.palm_mesh) {
    const Eigen::Vector3d lo = gripper.palm_mesh->vertices.rowwise().minCoeff();
    const Eigen::Vector3d hi = gripper.palm_mesh->vertices.rowwise().maxCoeff();
    out.push_back(BoxFromCorners(lo, hi.cwiseMax(lo + Eigen::Vector3d::Constant(1e-9))).Transformed(X_BG));
  }
  const double tip_z = gripper.pad_center_z_m + 0.5 * gripper.pad_height_m;
  const Eigen::Matrix3d M = Eigen::Vector3d(1, -1, 1).asDiagonal();
  for (int side = 0; side < 2; ++side) {
    const double s = side == 0 ? 1.0 : -1.0;
    out.push_back(MakeBox({0.0, s * (0.5 * w + 0.5 * gripper.finger_thickness_m),
                           tip_z - 0.5 * gripper.finger_length_m},
                          {gripper.pad_width_m, gripper.finger_thickness_m, gripper.finger_length_m})
                      .Transformed(X_BG));
    const Eigen::Vector3d origin(0.0, s * 0.5 * w, gripper.pad_center_z_m);
    for (const OrientedBox& e : gripper.finger_extra_boxes) {
      OrientedBox b = e;
      if (side == 0) {
        b.center = origin + e.center;
      } else {
        b.center = origin + M * e.center;
        b.R = M * e.R * M;
      }
      out.push_back(b.Transformed(X_BG));
    }
  }
  return out;
}

const ParallelJawGripper& GripperPreset(std::string_view name) { return FindPreset(Presets(), name, "gripper"); }

std::vector<std::string> PresetNames() { return NamesOf(Presets()); }

void MultiFingerHand::Validate() const {
  if (fingertips.size() < 2) Fail("fingertips must hold at least 2 fingertips");
  for (size_t i = 0; i < fingertips.size(); ++i) {
    const Fingertip& f = fingertips[i];
    const std::string p = "fingertips[" + std::to_string(i) + "].";
    CheckFinite(f.position_m, p + "position_m");
    CheckUnit(f.closing_direction, p + "closing_direction");
    CheckPositive(f.travel_m, p + "travel_m");
    CheckPositive(f.radius_m, p + "radius_m");
    if (!std::isfinite(f.length_m) || f.length_m < 0.0) Fail(p + "length_m must be finite and >= 0");
    if (f.shape == FingertipShape::kCapsule) CheckUnit(f.axis, p + "axis");
    for (size_t j = 0; j < f.link_boxes.size(); ++j) CheckBox(f.link_boxes[j], p, "link_boxes", j);
  }
  for (size_t i = 0; i < palm_boxes.size(); ++i) CheckBox(palm_boxes[i], {}, "palm_boxes", i);
}

MultiFingerHand CircularHand(int num_fingers, double circle_radius_m, double tip_radius_m,
                             double palm_offset_m) {
  if (num_fingers < 3 || num_fingers > 4) Fail("num_fingers must be 3 or 4");
  CheckPositive(circle_radius_m, "circle_radius_m");
  CheckPositive(tip_radius_m, "tip_radius_m");
  CheckPositive(palm_offset_m, "palm_offset_m");
  MultiFingerHand hand;
  hand.name = std::to_string(num_fingers) + "_finger_circular";
  for (int i = 0; i < num_fingers; ++i) {
    const double a = 2.0 * M_PI * i / num_fingers;
    Fingertip f;
    f.shape = FingertipShape::kSphere;
    f.position_m = circle_radius_m * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
    f.closing_direction = -f.position_m.normalized();
    f.travel_m = circle_radius_m;
    f.radius_m = tip_radius_m;
    hand.fingertips.push_back(f);
  }
  const double half = circle_radius_m + tip_radius_m;
  hand.palm_boxes = {BoxFromCorners({-half, -half, -palm_offset_m - 0.03}, {half, half, -palm_offset_m})};
  return hand;
}

}  // namespace graspeval::collision

namespace graspeval::collision {
namespace {

// The tip's bounding box (in {G}) with its centre at `center`.
OrientedBox TipBox(const Fingertip& f, const Eigen::Vector3d& center) {
  OrientedBox b;
  b.center = center;
  b.half_extents.setConstant(f.radius_m);
  if (f.shape == FingertipShape::kCapsule && f.length_m > 0.0) {
    const Eigen::Vector3d a = f.axis.normalized();
    const Eigen::Vector3d e = (std::abs(a.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY());
    const Eigen::Vector3d u = a.cross(e).normalized();
    b.R.col(0) = a;
    b.R.col(1) = u;
    b.R.col(2) = a.cross(u);
    b.half_extents.x() += 0.5 * f.length_m;
  }
  return b;
}

// Robotiq 3-Finger Adaptive Robot Gripper. Published (Robotiq 3-Finger
// Adaptive Robot Gripper instruction manual, specifications): 155 mm maximum
// opening between fingers A and B/C; fingers B and C are turned by the scissor
// axis between the basic, wide, pinch and scissor modes. APPROXIMATIONS (read
// off the outline drawings, not measured): each distal phalanx as a capsule of
// radius 11 mm with an 18 mm segment across the finger (40 mm wide pad),
// fingertip centres at 88.5 mm from the centre plane (pad surface at the 155 mm
// opening), 77.5 mm of travel (the pads meet the centre), B and C 90 mm apart
// in basic mode, 120 degrees apart in wide mode; proximal and medial
// phalanges as one straight 34 x 20 x 89 mm link per finger, set back 6 mm
// behind the pad surface, from the fingertip to the palm face 100 mm behind
// the fingertip plane; the palm as a 180 x 200 x 90 mm box. The real fingers
// curl (under-actuated); here they translate. The pinch and scissor modes are
// not modelled.
MultiFingerHand MakeRobotiq3Finger(Robotiq3FingerMode mode) {
  constexpr double kTipRadius = 0.011;
  constexpr double kTipLength = 0.018;
  constexpr double kTipCentre = 0.0775 + kTipRadius;   // pad surface at half the 155 mm opening
  constexpr double kTravel = 0.0775;
  constexpr double kPalmFace = -0.100;
  constexpr double kLinkSetBack = 0.006;
  constexpr double kLinkThickness = 0.020;
  constexpr double kLinkWidth = 0.034;
  MultiFingerHand h;
  h.name = mode == Robotiq3FingerMode::kBasic ? "robotiq_3f_basic" : "robotiq_3f_wide";
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> tips;  // (centre, closing direction)
  if (mode == Robotiq3FingerMode::kBasic) {
    tips = {{{0.0, kTipCentre, 0.0}, -Eigen::Vector3d::UnitY()},
            {{0.045, -kTipCentre, 0.0}, Eigen::Vector3d::UnitY()},
            {{-0.045, -kTipCentre, 0.0}, Eigen::Vector3d::UnitY()}};
  } else {
    for (const double deg : {90.0, -30.0, 210.0}) {
      const double a = deg * M_PI / 180.0;
      const Eigen::Vector3d c = kTipCentre * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
      tips.emplace_back(c, -c.normalized());
    }
  }
  const double link_top = -kTipRadius, link_len = link_top - kPalmFace;
  for (const auto& [c, d] : tips) {
    Fingertip f;
    f.shape = FingertipShape::kCapsule;
    f.position_m = c;
    f.closing_direction = d;
    f.axis = Eigen::Vector3d::UnitZ().cross(d).normalized();
    f.length_m = kTipLength;
    f.radius_m = kTipRadius;
    f.travel_m = kTravel;
    OrientedBox link;
    link.R.col(0) = f.axis;
    link.R.col(1) = d;
    link.R.col(2) = f.axis.cross(d);
    // Inner face kLinkSetBack behind the pad surface (which is kTipRadius ahead of the centre).
    const double inner = kTipRadius - kLinkSetBack;
    link.center = (inner - 0.5 * kLinkThickness) * d + Eigen::Vector3d(0.0, 0.0, link_top - 0.5 * link_len);
    link.half_extents = 0.5 * Eigen::Vector3d(kLinkWidth, kLinkThickness, link_len);
    f.link_boxes = {link};
    h.fingertips.push_back(f);
  }
  h.palm_boxes = {BoxFromCorners({-0.09, -0.10, kPalmFace - 0.09}, {0.09, 0.10, kPalmFace})};
  return h;
}

const PresetMap<MultiFingerHand>& HandPresets() {
  static const auto* presets = new PresetMap<MultiFingerHand>{
      {"robotiq_3f_basic", MakeRobotiq3Finger(Robotiq3FingerMode::kBasic)},
      {"robotiq_3f_wide", MakeRobotiq3Finger(Robotiq3FingerMode::kWide)},
      {"circular_3finger", [] {
         MultiFingerHand h = CircularHand(3, 0.06, 0.008);
         h.name = "circular_3finger";
         return h;
       }()},
  };
  return *presets;
}

}  // namespace

std::vector<OrientedBox> HandBoxes(const MultiFingerHand& hand, const Eigen::Isometry3d& X_BG,
                                   const std::vector<double>& travel_m) {
  std::vector<OrientedBox> out;
  for (const OrientedBox& b : hand.palm_boxes) out.push_back(b.Transformed(X_BG));
  const bool closed = travel_m.size() == hand.fingertips.size();
  for (size_t i = 0; i < hand.fingertips.size(); ++i) {
    const Fingertip& f = hand.fingertips[i];
    const double t = closed && std::isfinite(travel_m[i]) ? std::clamp(travel_m[i], 0.0, f.travel_m) : 0.0;
    const Eigen::Vector3d c = f.position_m + t * f.closing_direction;
    out.push_back(TipBox(f, c).Transformed(X_BG));
    for (const OrientedBox& l : f.link_boxes) {
      OrientedBox b = l;
      b.center += c;
      out.push_back(b.Transformed(X_BG));
    }
  }
  return out;
}

MultiFingerHand Robotiq3FingerHand(Robotiq3FingerMode mode) { return MakeRobotiq3Finger(mode); }

const MultiFingerHand& HandPreset(std::string_view name) { return FindPreset(HandPresets(), name, "hand"); }

std::vector<std::string> HandPresetNames() { return NamesOf(HandPresets()); }

}  // namespace graspeval::collision
