#include "graspeval/pipeline/scenes.hpp"

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

namespace graspeval::pipeline {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A hit along a ray: distance and the outward normal there (world frame).
struct Hit {
  double t = kInf;
  Eigen::Vector3d normal_W = Eigen::Vector3d::Zero();
  bool on_object = false;
};

// The object, in world coordinates, that a ray can hit.
struct ObjectShape {
  enum class Kind { kBox, kCylinder } kind = Kind::kBox;
  Eigen::Matrix3d R_WO = Eigen::Matrix3d::Identity();   // object axes
  Eigen::Vector3d p_WO = Eigen::Vector3d::Zero();       // object centre
  Eigen::Vector3d half = Eigen::Vector3d::Zero();       // box half extents; cylinder (r, r, h/2)
};

void IntersectBox(const ObjectShape& s, const Eigen::Vector3d& o_W, const Eigen::Vector3d& d_W, Hit* hit) {
  const Eigen::Vector3d o = s.R_WO.transpose() * (o_W - s.p_WO);
  const Eigen::Vector3d d = s.R_WO.transpose() * d_W;
  double t_near = -kInf, t_far = kInf;
  int axis = -1;
  double sign = 0.0;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d[i]) < 1e-15) {
      if (std::abs(o[i]) > s.half[i]) return;
      continue;
    }
    double t0 = (-s.half[i] - o[i]) / d[i];
    double t1 = (s.half[i] - o[i]) / d[i];
    double entry_sign = -1.0;   // entering through the -half face
    if (t0 > t1) {
      std::swap(t0, t1);
      entry_sign = 1.0;
    }
    if (t0 > t_near) {
      t_near = t0;
      axis = i;
      sign = entry_sign;
    }
    t_far = std::min(t_far, t1);
  }
  if (axis < 0 || t_near > t_far || t_near <= 0.0 || t_near >= hit->t) return;
  Eigen::Vector3d n_O = Eigen::Vector3d::Zero();
  n_O[axis] = sign;
  hit->t = t_near;
  hit->normal_W = s.R_WO * n_O;
  hit->on_object = true;
}

void IntersectCylinder(const ObjectShape& s, const Eigen::Vector3d& o_W, const Eigen::Vector3d& d_W, Hit* hit) {
  const Eigen::Vector3d o = s.R_WO.transpose() * (o_W - s.p_WO);
  const Eigen::Vector3d d = s.R_WO.transpose() * d_W;
  const double r = s.half.x(), hz = s.half.z();
  // Side: (o + t d)_xy on the circle of radius r.
  const double a = d.x() * d.x() + d.y() * d.y();
  if (a > 1e-15) {
    const double b = 2.0 * (o.x() * d.x() + o.y() * d.y());
    const double c = o.x() * o.x() + o.y() * o.y() - r * r;
    const double disc = b * b - 4.0 * a * c;
    if (disc >= 0.0) {
      const double t = (-b - std::sqrt(disc)) / (2.0 * a);
      const Eigen::Vector3d p = o + t * d;
      if (t > 0.0 && t < hit->t && std::abs(p.z()) <= hz) {
        hit->t = t;
        hit->normal_W = s.R_WO * Eigen::Vector3d(p.x(), p.y(), 0.0).normalized();
        hit->on_object = true;
      }
    }
  }
  // Caps.
  if (std::abs(d.z()) > 1e-15) {
    for (double zc : {hz, -hz}) {
      const double t = (zc - o.z()) / d.z();
      const Eigen::Vector3d p = o + t * d;
      if (t > 0.0 && t < hit->t && p.x() * p.x() + p.y() * p.y() <= r * r) {
        hit->t = t;
        hit->normal_W = s.R_WO * Eigen::Vector3d(0.0, 0.0, zc > 0 ? 1.0 : -1.0);
        hit->on_object = true;
      }
    }
  }
}

Eigen::Isometry3d CameraPose_WC(const SceneCamera& cam) {
  const Eigen::Vector3d forward = cam.target_W - cam.eye_W;
  if (forward.norm() < 1e-9) throw std::invalid_argument("SceneCamera: eye_W and target_W coincide");
  const Eigen::Vector3d z = forward.normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-9) x = Eigen::Vector3d::UnitX();   // looking straight down or up
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  X_WC.linear().col(0) = x;
  X_WC.linear().col(1) = y;
  X_WC.linear().col(2) = z;
  X_WC.translation() = cam.eye_W;
  return X_WC;
}

GeneratedScene Render(const ObjectShape& shape, const SceneOptions& options) {
  if (options.views.empty()) throw std::invalid_argument("SceneOptions.views: at least one camera is required");
  if (!(options.table_half_size_m > 0.0)) throw std::invalid_argument("SceneOptions.table_half_size_m must be > 0");
  if (!(options.depth_noise_m >= 0.0)) throw std::invalid_argument("SceneOptions.depth_noise_m must be >= 0");
  for (const SceneCamera& cam : options.views) {
    if (cam.width_px <= 0 || cam.height_px <= 0 || cam.width_px > 4096 || cam.height_px > 4096)
      throw std::invalid_argument("SceneCamera: width_px and height_px must be in [1, 4096]");
    if (!(cam.focal_px > 0.0)) throw std::invalid_argument("SceneCamera.focal_px must be > 0");
  }
  if (options.organized && options.views.size() != 1)
    throw std::invalid_argument("SceneOptions.organized needs exactly one view");
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::mt19937_64 rng(options.seed);
  std::normal_distribution<double> noise(0.0, 1.0);

  const Eigen::Isometry3d X_WB = CameraPose_WC(options.views[0]);
  const Eigen::Isometry3d X_BW = X_WB.inverse();
  std::vector<Eigen::Vector3d> pts, nrm;
  std::vector<bool> on_object;
  for (const SceneCamera& cam : options.views) {
    const Eigen::Isometry3d X_WC = CameraPose_WC(cam);
    const double cx = 0.5 * (cam.width_px - 1), cy = 0.5 * (cam.height_px - 1);
    for (int v = 0; v < cam.height_px; ++v) {
      for (int u = 0; u < cam.width_px; ++u) {
        const Eigen::Vector3d d_C((u - cx) / cam.focal_px, (v - cy) / cam.focal_px, 1.0);
        const Eigen::Vector3d d_W = X_WC.linear() * d_C.normalized();
        const Eigen::Vector3d o_W = X_WC.translation();
        Hit hit;
        // Table top (z = 0, seen from above only).
        if (d_W.z() < -1e-12) {
          const double t = -o_W.z() / d_W.z();
          const Eigen::Vector3d p = o_W + t * d_W;
          if (t > 0.0 && std::abs(p.x()) <= options.table_half_size_m && std::abs(p.y()) <= options.table_half_size_m) {
            hit.t = t;
            hit.normal_W = Eigen::Vector3d::UnitZ();
          }
        }
        if (shape.kind == ObjectShape::Kind::kBox) IntersectBox(shape, o_W, d_W, &hit);
        else IntersectCylinder(shape, o_W, d_W, &hit);
        if (!std::isfinite(hit.t)) {
          if (options.organized) {
            pts.push_back(Eigen::Vector3d::Constant(kNaN));
            nrm.push_back(Eigen::Vector3d::Constant(kNaN));
            on_object.push_back(false);
          }
          continue;
        }
        double t = hit.t;
        if (options.depth_noise_m > 0.0) t += options.depth_noise_m * noise(rng);
        const Eigen::Vector3d p_W = o_W + t * d_W;
        pts.push_back(X_BW * p_W);
        nrm.push_back(X_BW.linear() * hit.normal_W);
        on_object.push_back(hit.on_object);
      }
    }
  }
  GeneratedScene scene;
  scene.cloud.points.resize(3, static_cast<Eigen::Index>(pts.size()));
  scene.cloud.normals.resize(3, static_cast<Eigen::Index>(pts.size()));
  for (size_t i = 0; i < pts.size(); ++i) {
    scene.cloud.points.col(static_cast<Eigen::Index>(i)) = pts[i];
    scene.cloud.normals.col(static_cast<Eigen::Index>(i)) = nrm[i];
  }
  scene.cloud.viewpoint = Eigen::Vector3d::Zero();
  if (options.organized) {
    scene.cloud.width = options.views[0].width_px;
    scene.cloud.height = options.views[0].height_px;
  }
  scene.X_BW = X_BW;
  scene.table_normal_B = X_BW.linear() * Eigen::Vector3d::UnitZ();
  scene.table_offset_m = scene.table_normal_B.dot(X_BW.translation());
  scene.object_center_B = X_BW * shape.p_WO;
  scene.object_axes_B = X_BW.linear() * shape.R_WO;
  scene.object_half_extents_m = shape.half;
  scene.on_object = std::move(on_object);
  return scene;
}

}  // namespace

SceneOptions BoxOnTableOptions::DefaultViews() {
  SceneOptions options;
  SceneCamera left, right;
  left.eye_W = Eigen::Vector3d(-0.3, -0.4, 0.4);
  right.eye_W = Eigen::Vector3d(0.3, -0.4, 0.4);
  left.target_W = right.target_W = Eigen::Vector3d(0.0, 0.0, 0.06);
  options.views = {left, right};
  return options;
}

GeneratedScene MakeBoxOnTable(const BoxOnTableOptions& options) {
  if (!(options.half_extents_m.minCoeff() > 0.0))
    throw std::invalid_argument("BoxOnTableOptions.half_extents_m: every half extent must be > 0");
  ObjectShape shape;
  shape.kind = ObjectShape::Kind::kBox;
  shape.R_WO = Eigen::AngleAxisd(options.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  shape.p_WO = Eigen::Vector3d(0.0, 0.0, options.half_extents_m.z());
  shape.half = options.half_extents_m;
  return Render(shape, options.scene);
}

GeneratedScene MakeCylinderOnTable(const CylinderOnTableOptions& options) {
  if (!(options.radius_m > 0.0)) throw std::invalid_argument("CylinderOnTableOptions.radius_m must be > 0");
  if (!(options.height_m > 0.0)) throw std::invalid_argument("CylinderOnTableOptions.height_m must be > 0");
  ObjectShape shape;
  shape.kind = ObjectShape::Kind::kCylinder;
  shape.p_WO = Eigen::Vector3d(0.0, 0.0, 0.5 * options.height_m);
  shape.half = Eigen::Vector3d(options.radius_m, options.radius_m, 0.5 * options.height_m);
  return Render(shape, options.scene);
}

std::vector<std::string> NamedScenes() { return {"box_on_table", "cylinder_on_table"}; }

GeneratedScene MakeNamedScene(const std::string& name) {
  if (name == "box_on_table") return MakeBoxOnTable();
  if (name == "cylinder_on_table") return MakeCylinderOnTable();
  throw std::invalid_argument("unknown scene '" + name + "' (known: box_on_table, cylinder_on_table)");
}

}  // namespace graspeval::pipeline
