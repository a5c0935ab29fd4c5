#include "graspeval/collision/geometry.hpp"

#include "collision/scene_data.hpp"

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace graspeval::collision {

struct GeometryWorkspace::Impl {
  std::vector<std::pair<double, std::uint32_t>> hits;  // (depth along closing, point index)
  std::vector<Eigen::Vector3d> verts_G;
  struct Poly {
    int tri = -1;
    int n = 0;
    std::array<Eigen::Vector3d, 12> v;
  };
  std::vector<Poly> polys[2];
};

GeometryWorkspace::GeometryWorkspace() : impl_(std::make_unique<Impl>()) {}
GeometryWorkspace::~GeometryWorkspace() = default;
// A moved-from workspace may only be assigned to or destroyed.
GeometryWorkspace::GeometryWorkspace(GeometryWorkspace&& o) noexcept : impl_(std::move(o.impl_)) {}
GeometryWorkspace& GeometryWorkspace::operator=(GeometryWorkspace&& o) noexcept {
  std::swap(impl_, o.impl_);
  return *this;
}

std::string_view ToString(GeometryStatus s) {
  switch (s) {
    case GeometryStatus::kOk: return "ok";
    case GeometryStatus::kInCollision: return "in_collision";
    case GeometryStatus::kNoContact: return "no_contact";
    case GeometryStatus::kDegenerateNormals: return "degenerate_normals";
  }
  return "unknown";
}

std::string_view ToString(GripperPart p) {
  switch (p) {
    case GripperPart::kPalm: return "palm";
    case GripperPart::kFingerLeft: return "finger_left";
    case GripperPart::kFingerRight: return "finger_right";
    case GripperPart::kApproach: return "approach";
    case GripperPart::kFingertip: return "fingertip";
    case GripperPart::kFingerLink: return "finger_link";
  }
  return "unknown";
}

std::string_view ToString(Obstacle o) { return o == Obstacle::kPlane ? "plane" : "object"; }

void GeometryOptions::Validate() const {
  auto fail = [](const std::string& m) { throw std::invalid_argument("GeometryOptions." + m); };
  if (!std::isfinite(opening_m)) fail("opening_m must be finite");
  if (!std::isfinite(approach_standoff_m) || approach_standoff_m < 0.0) fail("approach_standoff_m must be finite and >= 0");
  if (!std::isfinite(collision_margin_m) || collision_margin_m < 0.0) fail("collision_margin_m must be finite and >= 0");
  if (!std::isfinite(contact_band_m) || contact_band_m < 0.0) fail("contact_band_m must be finite and >= 0");
  if (!std::isfinite(max_normal_angle_rad) || max_normal_angle_rad <= 0.0 || max_normal_angle_rad > M_PI) {
    fail("max_normal_angle_rad must be in (0, pi]");
  }
}

namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

constexpr double kTouchTolerance = 1e-9;  // metres: "same depth" for the first-touch region of a mesh

bool BoxHitsPlane(const SupportPlane& plane, const OrientedBox& b) {
  const double reach = (b.R.transpose() * plane.normal).cwiseAbs().dot(b.half_extents);
  return plane.normal.dot(b.center) - reach < plane.offset_m;
}

bool FclHitsObject(const SceneData& s, const fcl::CollisionGeometryd& shape, const fcl::Transform3d& X) {
  fcl::CollisionRequestd req;
  req.num_max_contacts = 1;
  req.enable_contact = false;
  fcl::CollisionResultd res;
  if (s.is_mesh) {
    fcl::collide(s.bvh.get(), fcl::Transform3d::Identity(), &shape, X, req, res);
  } else {
    if (!s.octree) throw std::invalid_argument("CollisionBackend::kFcl needs a scene built with an octree");
    fcl::collide(s.octree.get(), fcl::Transform3d::Identity(), &shape, X, req, res);
  }
  return res.isCollision();
}

bool BoxHitsObjectImpl(const SceneData& s, const OrientedBox& b, CollisionBackend backend) {
  if (!s.is_mesh && backend == CollisionBackend::kPointIndex) return AnyPointInBox(s.grid, b);
  if (!s.is_mesh && s.grid.points.empty()) return false;
  const fcl::Boxd box(2.0 * b.half_extents);
  if (FclHitsObject(s, box, FclPose(b.R, b.center))) return true;
  // A box that meets no triangle is either wholly outside or wholly inside a
  // closed mesh; one point (its centre) tells which.
  return s.is_mesh && s.ContainsPoint(b.center);
}

OrientedBox Grown(OrientedBox b, double margin) {
  b.half_extents.array() += margin;
  return b;
}

// The G-aligned box of `b` (given in {G}) extended back along -z by `standoff`.
OrientedBox SweptBack(const OrientedBox& b, double standoff) {
  const Eigen::Vector3d ext = b.R.cwiseAbs() * b.half_extents;
  Eigen::Vector3d lo = b.center - ext, hi = b.center + ext;
  lo.z() -= standoff;
  OrientedBox s;
  s.center = 0.5 * (lo + hi);
  s.half_extents = 0.5 * (hi - lo);
  return s;
}

// GripperBoxes() lists the palm first: its boxes, or the palm mesh's bounding box.
size_t NumPalmBoxes(const ParallelJawGripper& g) { return g.palm_boxes.empty() ? 1 : g.palm_boxes.size(); }

// The opening the gripper approaches with (GeometryOptions::opening_m).
double ApproachOpening(const ParallelJawGripper& g, const GeometryOptions& o) {
  return o.opening_m > 0.0 ? std::min(o.opening_m, g.max_opening_m) : g.max_opening_m;
}

struct PartBox {
  OrientedBox box_G;
  GripperPart part;
  int index;
};

// Checks the part boxes (in {G}) at X_BG and then their approach sweep.
// Returns true if anything collided.
bool CheckBoxes(const SceneData& s, const std::vector<PartBox>& parts, const Eigen::Isometry3d& X_BG,
                const GeometryOptions& o, GraspGeometry& out) {
  auto check = [&](const OrientedBox& b_G, GripperPart part, int index) {
    const OrientedBox b = Grown(b_G, o.collision_margin_m).Transformed(X_BG);
    if (s.plane && BoxHitsPlane(*s.plane, b)) out.collisions.push_back({part, Obstacle::kPlane, index});
    if (o.stop_at_first_collision && !out.collisions.empty()) return true;
    if (BoxHitsObjectImpl(s, b, o.backend)) out.collisions.push_back({part, Obstacle::kObject, index});
    return o.stop_at_first_collision && !out.collisions.empty();
  };
  for (const PartBox& p : parts) {
    if (check(p.box_G, p.part, p.index)) return true;
  }
  if (out.collisions.empty() && o.approach_standoff_m > 0.0) {
    for (const PartBox& p : parts) {
      if (check(SweptBack(p.box_G, o.approach_standoff_m), GripperPart::kApproach, -1)) return true;
    }
  }
  return !out.collisions.empty();
}

std::string DescribeCollisions(const std::vector<CollisionHit>& hits) {
  std::string r;
  for (const CollisionHit& h : hits) {
    if (!r.empty()) r += "; ";
    r += std::string(ToString(h.part));
    if (h.index >= 0) r += "[" + std::to_string(h.index) + "]";
    r += " hits " + std::string(ToString(h.obstacle));
  }
  return r;
}

// Ends the collision stage of either hand model: records its time and, when
// something collided or only collisions were asked for, the final status.
// Returns true when the evaluation is complete.
bool FinishCollisionStage(bool hit, Clock::time_point t0, Clock::time_point t1, const GeometryOptions& options,
                          GraspGeometry& out) {
  out.collision_time_s = Seconds(t0, t1);
  if (hit) {
    out.status = GeometryStatus::kInCollision;
    out.reason = DescribeCollisions(out.collisions);
    return true;
  }
  if (options.collisions_only) {
    out.status = GeometryStatus::kOk;
    return true;
  }
  return false;
}

void CheckPose(const Eigen::Isometry3d& X) {
  if (!X.matrix().allFinite()) throw std::invalid_argument("X_BG must be finite");
  const Eigen::Matrix3d R = X.linear();
  if (!(R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-6) || R.determinant() <= 0.0) {
    throw std::invalid_argument("X_BG must be a rigid transform (its rotation is not orthonormal)");
  }
}

// ---- cloud contacts --------------------------------------------------------

struct FingerResult {
  bool found = false;
  double depth = 0.0;  // y of {G} at the contact
  mechanics::Contact contact;
  bool has_normal = false;
};

// Left finger (side 0) closes along -y from y = w/2 to the TCP plane; the right
// (side 1) along +y from -w/2.
FingerResult CloudFingerContact(const SceneData& s, const ParallelJawGripper& g, const Eigen::Isometry3d& X_BG,
                                double w, int side, const GeometryOptions& o, GeometryWorkspace::Impl& ws) {
  const double sign = side == 0 ? 1.0 : -1.0;
  OrientedBox region;
  region.center = Eigen::Vector3d(0.0, sign * 0.25 * w, g.pad_center_z_m);
  region.half_extents = Eigen::Vector3d(0.5 * g.pad_width_m, 0.25 * w, 0.5 * g.pad_height_m);
  const OrientedBox region_B = region.Transformed(X_BG);
  ws.hits.clear();
  ForEachPointInBox(s.grid, region_B, [&](std::uint32_t idx, const Eigen::Vector3d& q) {
    ws.hits.emplace_back(sign * (q.y() + region.center.y()), idx);  // distance from the TCP plane
    return true;
  });
  FingerResult r;
  if (ws.hits.empty()) return r;
  double best = -std::numeric_limits<double>::infinity();
  for (const auto& h : ws.hits) best = std::max(best, h.first);
  Eigen::Vector3d sum_p = Eigen::Vector3d::Zero(), sum_n = Eigen::Vector3d::Zero();
  int np = 0;
  const Eigen::Matrix3d R_GB = X_BG.linear().transpose();
  for (const auto& h : ws.hits) {
    if (h.first < best - o.contact_band_m) continue;
    sum_p += R_GB * (s.grid.points[h.second] - X_BG.translation());
    ++np;
    if (!s.grid.normals.empty() && s.grid.normals[h.second].allFinite()) sum_n -= s.grid.normals[h.second];
  }
  Eigen::Vector3d p_G = sum_p / np;
  // A patch in two parts (the pad meeting two ridges at the same depth) has
  // its centroid in the gap, off the object: the contact is then the patch
  // point nearest that centroid in the pad plane.
  constexpr double kMaxGapFromPatch = 0.002;
  double nearest_d2 = std::numeric_limits<double>::infinity();
  Eigen::Vector3d nearest = p_G;
  for (const auto& h : ws.hits) {
    if (h.first < best - o.contact_band_m) continue;
    const Eigen::Vector3d q_G = R_GB * (s.grid.points[h.second] - X_BG.translation());
    const double d2 = (q_G.x() - p_G.x()) * (q_G.x() - p_G.x()) + (q_G.z() - p_G.z()) * (q_G.z() - p_G.z());
    if (d2 < nearest_d2) {
      nearest_d2 = d2;
      nearest = q_G;
    }
  }
  if (nearest_d2 > kMaxGapFromPatch * kMaxGapFromPatch) p_G = nearest;
  p_G.y() = sign * best;
  r.found = true;
  r.depth = sign * best;
  r.contact.position = X_BG * p_G;
  if (sum_n.norm() > 1e-12) {
    r.has_normal = true;
    r.contact.inward_normal = sum_n.normalized();
  } else {
    r.contact.inward_normal = -sign * X_BG.linear().col(1);  // placeholder: along the closing direction
  }
  return r;
}

// ---- mesh contacts ---------------------------------------------------------

// Clips polygon (v, n) to a . x <= b in place.
void Clip(std::array<Eigen::Vector3d, 12>& v, int& n, const Eigen::Vector3d& a, double b) {
  if (n == 0) return;
  std::array<Eigen::Vector3d, 12> out;
  int m = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d& p = v[i];
    const Eigen::Vector3d& q = v[(i + 1) % n];
    const double dp = a.dot(p) - b, dq = a.dot(q) - b;
    if (dp <= 0.0 && m < 12) out[m++] = p;
    if ((dp < 0.0 && dq > 0.0) || (dp > 0.0 && dq < 0.0)) {
      if (m < 12) out[m++] = p + (dp / (dp - dq)) * (q - p);
    }
  }
  v = out;
  n = m;
}

// Area and area centroid of a planar polygon (fan triangulation).
double PolyArea(const std::array<Eigen::Vector3d, 12>& v, int n, Eigen::Vector3d& centroid) {
  double area = 0.0;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int i = 1; i + 1 < n; ++i) {
    const double a = 0.5 * (v[i] - v[0]).cross(v[i + 1] - v[0]).norm();
    area += a;
    c += a * (v[0] + v[i] + v[i + 1]) / 3.0;
  }
  centroid = area > 0.0 ? Eigen::Vector3d(c / area) : Eigen::Vector3d::Zero();
  return area;
}

// The contact of each pad on a mesh: the parts of the triangles within `band`
// of the first touch (along the closing direction) form the patch, as the
// points within the band do on a cloud: a flat pad meeting a flat face at a
// slight tilt first touches a sliver at its rim, while the face it squeezes is
// the patch. Position: the patch's area centroid (on a flat face, on the face;
// with no band, at the first touch's depth); normal: the area-weighted mean of
// the patch's faces.
void MeshFingerContacts(const SceneData& s, const ParallelJawGripper& g, const Eigen::Isometry3d& X_BG, double w,
                        double band, GeometryWorkspace::Impl& ws, FingerResult out[2]) {
  const Eigen::Isometry3d X_GB = X_BG.inverse();
  ws.verts_G.resize(s.vertices.size());
  for (size_t i = 0; i < s.vertices.size(); ++i) ws.verts_G[i] = X_GB * s.vertices[i];
  const double xh = 0.5 * g.pad_width_m, yh = 0.5 * w;
  const double zlo = g.pad_center_z_m - 0.5 * g.pad_height_m, zhi = g.pad_center_z_m + 0.5 * g.pad_height_m;
  const Eigen::Vector3d ex = Eigen::Vector3d::UnitX(), ey = Eigen::Vector3d::UnitY(), ez = Eigen::Vector3d::UnitZ();
  ws.polys[0].clear();
  ws.polys[1].clear();
  double best[2] = {-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (size_t t = 0; t < s.triangles.size(); ++t) {
    const Eigen::Vector3i& f = s.triangles[t];
    const Eigen::Vector3d &a = ws.verts_G[f[0]], &b = ws.verts_G[f[1]], &c = ws.verts_G[f[2]];
    const Eigen::Vector3d lo = a.cwiseMin(b).cwiseMin(c), hi = a.cwiseMax(b).cwiseMax(c);
    if (hi.x() < -xh || lo.x() > xh || hi.z() < zlo || lo.z() > zhi || hi.y() < -yh || lo.y() > yh) continue;
    GeometryWorkspace::Impl::Poly base;
    base.tri = int(t);
    base.n = 3;
    base.v[0] = a;
    base.v[1] = b;
    base.v[2] = c;
    Clip(base.v, base.n, ex, xh);
    Clip(base.v, base.n, -ex, xh);
    Clip(base.v, base.n, ez, zhi);
    Clip(base.v, base.n, -ez, -zlo);
    if (base.n == 0) continue;
    for (int side = 0; side < 2; ++side) {
      const double sign = side == 0 ? 1.0 : -1.0;
      GeometryWorkspace::Impl::Poly p = base;
      Clip(p.v, p.n, -sign * ey, 0.0);  // on the finger's side of the TCP plane
      Clip(p.v, p.n, sign * ey, yh);    // not beyond the open finger
      if (p.n == 0) continue;
      for (int i = 0; i < p.n; ++i) best[side] = std::max(best[side], sign * p.v[i].y());
      ws.polys[side].push_back(p);
    }
  }
  for (int side = 0; side < 2; ++side) {
    FingerResult& r = out[side];
    r = FingerResult{};
    if (ws.polys[side].empty()) continue;
    const double sign = side == 0 ? 1.0 : -1.0;
    double area_sum = 0.0;
    Eigen::Vector3d ac = Eigen::Vector3d::Zero(), an = Eigen::Vector3d::Zero();
    Eigen::Vector3d vsum = Eigen::Vector3d::Zero(), nsum = Eigen::Vector3d::Zero();
    int vcount = 0, nfaces = 0;
    for (GeometryWorkspace::Impl::Poly p : ws.polys[side]) {
      Clip(p.v, p.n, -sign * ey, -(best[side] - band));  // sign*y >= best - band
      if (p.n == 0) continue;
      Eigen::Vector3d c;
      const double area = PolyArea(p.v, p.n, c);
      area_sum += area;
      ac += area * c;
      an += area * s.face_normals[p.tri];
      for (int i = 0; i < p.n; ++i) vsum += p.v[i];
      vcount += p.n;
      nsum += s.face_normals[p.tri];
      ++nfaces;
    }
    if (vcount == 0) continue;
    Eigen::Vector3d p_G = area_sum > 1e-20 ? Eigen::Vector3d(ac / area_sum) : Eigen::Vector3d(vsum / vcount);
    if (band <= kTouchTolerance) p_G.y() = sign * best[side];  // the first-touch region: exactly at the touch
    // Mean outward normal of the touching faces: area-weighted when the
    // first-touch region has area, else (edge or vertex contact) the plain
    // mean. Both are scale-free averages of unit normals, so the test below
    // only fails where the faces' normals cancel. (The first-touch region of a
    // facet slightly tilted to the pad is a sliver of width kTouchTolerance:
    // its area, and an un-normalised area-weighted sum, can be ~1e-15.)
    const double an_len = an.norm();
    Eigen::Vector3d n_out = area_sum > 0.0 && an_len > 1e-6 * area_sum ? Eigen::Vector3d(an / area_sum)
                                                                       : Eigen::Vector3d(nsum / double(nfaces));
    r.found = true;
    r.depth = sign * best[side];
    r.contact.position = X_BG * p_G;
    if (n_out.norm() > 1e-6) {
      r.has_normal = true;
      r.contact.inward_normal = -n_out.normalized();
    } else {
      r.contact.inward_normal = -sign * X_BG.linear().col(1);
    }
  }
}

// ---- fingertips ------------------------------------------------------------

// Smallest t >= 0 with dist(p - t d, segment a..b) <= r, or +inf. `inside` is
// set when the point is already within the capsule at t = 0.
double RayCapsule(const Eigen::Vector3d& p, const Eigen::Vector3d& d, const Eigen::Vector3d& a,
                  const Eigen::Vector3d& u, double len, double r, bool& inside) {
  const Eigen::Vector3d dir = -d;
  const Eigen::Vector3d w = p - a;
  const double s0 = std::clamp(w.dot(u), 0.0, len);
  inside = (w - s0 * u).squaredNorm() <= r * r;
  if (inside) return 0.0;
  double best = std::numeric_limits<double>::infinity();
  auto sphere = [&](const Eigen::Vector3d& cen) {
    const Eigen::Vector3d oc = p - cen;
    const double bb = dir.dot(oc), cc = oc.squaredNorm() - r * r, disc = bb * bb - cc;
    if (disc < 0.0) return;
    const double t = -bb - std::sqrt(disc);
    if (t >= 0.0) best = std::min(best, t);
  };
  sphere(a);
  if (len > 0.0) {
    sphere(a + len * u);
    const Eigen::Vector3d wp = w - w.dot(u) * u, dp = dir - dir.dot(u) * u;
    const double A = dp.squaredNorm(), B = wp.dot(dp), C = wp.squaredNorm() - r * r;
    if (A > 1e-18) {
      const double disc = B * B - A * C;
      if (disc >= 0.0) {
        const double t = (-B - std::sqrt(disc)) / A;
        const double sa = (w + t * dir).dot(u);
        if (t >= 0.0 && sa >= 0.0 && sa <= len) best = std::min(best, t);
      }
    }
  }
  return best;
}

struct TipGeom {
  Eigen::Vector3d c, d, u;  // centre, closing direction, capsule axis (all {B})
  double len = 0.0, r = 0.0, travel = 0.0;
  Eigen::Vector3d a() const { return c - 0.5 * len * u; }
};

TipGeom TipInB(const Fingertip& f, const Eigen::Isometry3d& X_BG) {
  TipGeom t;
  t.c = X_BG * f.position_m;
  t.d = X_BG.linear() * f.closing_direction;
  t.u = X_BG.linear() * (f.shape == FingertipShape::kCapsule ? f.axis : Eigen::Vector3d::UnitZ());
  t.len = f.shape == FingertipShape::kCapsule ? f.length_m : 0.0;
  t.r = f.radius_m;
  t.travel = f.travel_m;
  return t;
}

// A box around the capsule swept from t = 0 to t = sweep along d.
OrientedBox SweptTipBox(const TipGeom& t, double sweep) {
  Eigen::Vector3d e1 = t.d;
  Eigen::Vector3d e2 = (std::abs(e1.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY()).cross(e1).normalized();
  OrientedBox b;
  b.R.col(0) = e1;
  b.R.col(1) = e2;
  b.R.col(2) = e1.cross(e2);
  b.center = t.c + 0.5 * sweep * t.d;
  const double rr = t.r + 0.5 * t.len;
  b.half_extents = Eigen::Vector3d(0.5 * sweep + rr, rr, rr);
  return b;
}

std::unique_ptr<fcl::CollisionGeometryd> TipShape(const TipGeom& t, fcl::Transform3d& X) {
  X = fcl::Transform3d::Identity();
  X.translation() = t.c;
  if (t.len > 0.0) {
    X.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), t.u).toRotationMatrix();
    return std::make_unique<fcl::Capsuled>(t.r, t.len);
  }
  return std::make_unique<fcl::Sphered>(t.r);
}

// The finger's link boxes swept from full opening to `travel` along the
// closing direction, each as the box grown along its own axes to hold the
// sweep (exact when the direction is along a box axis, conservative
// otherwise). Returns 1 when one meets the object, -1 the plane, 0 neither.
int LinkSweepHits(const SceneData& s, const Fingertip& f, const Eigen::Isometry3d& X_BG, double travel,
                  const GeometryOptions& o) {
  for (const OrientedBox& l : f.link_boxes) {
    OrientedBox b = l;
    b.center += f.position_m + 0.5 * travel * f.closing_direction;
    b.half_extents += 0.5 * travel * (l.R.transpose() * f.closing_direction).cwiseAbs();
    const OrientedBox bB = Grown(b, o.collision_margin_m).Transformed(X_BG);
    if (s.plane && BoxHitsPlane(*s.plane, bB)) return -1;
    if (BoxHitsObjectImpl(s, bB, o.backend)) return 1;
  }
  return 0;
}

double PlaneReach(const SupportPlane& pl, const TipGeom& t) { return t.r + 0.5 * t.len * std::abs(pl.normal.dot(t.u)); }

}  // namespace

bool BoxHitsObject(const Scene& scene, const OrientedBox& box, CollisionBackend backend, GeometryWorkspace&) {
  return BoxHitsObjectImpl(scene.data(), box, backend);
}

bool GripperScreenClear(const Scene& scene, const ParallelJawGripper& gripper, const Eigen::Isometry3d& X_BG,
                        const GeometryOptions& options) {
  options.Validate();
  CheckPose(X_BG);
  const SceneData& s = scene.data();
  const double w = ApproachOpening(gripper, options);
  const std::vector<OrientedBox> boxes = GripperBoxes(gripper, Eigen::Isometry3d::Identity(), w);
  const size_t n_palm = NumPalmBoxes(gripper);
  // Every box against the plane (a few products each), then the object
  // against the palm box nearest the fingers only (largest centre z; ties: the
  // first): it is the one an object between the fingers meets first, and a
  // point query over a palm-sized box is the costly test.
  size_t nearest = 0;
  for (size_t i = 0; i < boxes.size(); ++i) {
    const OrientedBox b = Grown(boxes[i], options.collision_margin_m).Transformed(X_BG);
    if (s.plane && BoxHitsPlane(*s.plane, b)) return false;
    if (i < n_palm && boxes[i].center.z() > boxes[nearest].center.z()) nearest = i;
  }
  return !BoxHitsObjectImpl(s, Grown(boxes[nearest], options.collision_margin_m).Transformed(X_BG), options.backend);
}

double FclBoxDistance(const Scene& scene, const OrientedBox& b) {
  const SceneData& s = scene.data();
  const fcl::Boxd box(2.0 * b.half_extents);
  fcl::DistanceRequestd req;
  fcl::DistanceResultd res;
  if (s.is_mesh) {
    fcl::distance(s.bvh.get(), fcl::Transform3d::Identity(), &box, FclPose(b.R, b.center), req, res);
  } else {
    if (!s.octree) throw std::invalid_argument("FclBoxDistance needs a scene built with an octree");
    fcl::distance(s.octree.get(), fcl::Transform3d::Identity(), &box, FclPose(b.R, b.center), req, res);
  }
  return res.min_distance;
}

GraspGeometry EvaluateGeometry(const Scene& scene, const ParallelJawGripper& gripper, const Eigen::Isometry3d& X_BG,
                               const GeometryOptions& options, GeometryWorkspace& workspace) {
  options.Validate();
  gripper.Validate();
  CheckPose(X_BG);
  const SceneData& s = scene.data();
  GeometryWorkspace::Impl& ws = *workspace.impl_;
  GraspGeometry out;
  const double w = ApproachOpening(gripper, options);

  const auto t0 = Clock::now();
  std::vector<PartBox> parts;
  {
    const std::vector<OrientedBox> boxes = GripperBoxes(gripper, Eigen::Isometry3d::Identity(), w);
    parts.reserve(boxes.size());
    const size_t n_palm = NumPalmBoxes(gripper);
    const size_t n_finger = 1 + gripper.finger_extra_boxes.size();
    for (size_t i = 0; i < boxes.size(); ++i) {
      const GripperPart part = i < n_palm ? GripperPart::kPalm
                               : i < n_palm + n_finger ? GripperPart::kFingerLeft
                                                       : GripperPart::kFingerRight;
      parts.push_back({boxes[i], part, -1});
    }
  }
  const bool hit = CheckBoxes(s, parts, X_BG, options, out);
  const auto t1 = Clock::now();
  if (FinishCollisionStage(hit, t0, t1, options, out)) return out;

  FingerResult fr[2];
  if (s.is_mesh) {
    MeshFingerContacts(s, gripper, X_BG, w, std::max(options.contact_band_m, kTouchTolerance), ws, fr);
  } else {
    for (int side = 0; side < 2; ++side) fr[side] = CloudFingerContact(s, gripper, X_BG, w, side, options, ws);
  }
  out.contact_time_s = Seconds(t1, Clock::now());
  const char* names[2] = {"finger_left", "finger_right"};
  for (int side = 0; side < 2; ++side) {
    if (!fr[side].found) {
      out.status = GeometryStatus::kNoContact;
      out.reason = std::string(names[side]) + " meets no object within its stroke";
      return out;
    }
  }
  out.contacts = {fr[0].contact, fr[1].contact};
  out.width_m = fr[0].depth - fr[1].depth;
  if (out.width_m < gripper.min_opening_m) {
    out.status = GeometryStatus::kNoContact;
    out.reason = "width " + std::to_string(out.width_m) + " m is below min_opening_m";
    return out;
  }
  // The closed fingers must not end up in the support plane.
  if (s.plane) {
    const std::vector<OrientedBox> closed = GripperBoxes(gripper, Eigen::Isometry3d::Identity(), out.width_m);
    const size_t n_palm = NumPalmBoxes(gripper);
    for (size_t i = n_palm; i < closed.size(); ++i) {
      // Shift each finger so its pad lies at its contact depth.
      OrientedBox b = closed[i];
      const bool left = i < n_palm + 1 + gripper.finger_extra_boxes.size();
      b.center.y() += (left ? fr[0].depth : fr[1].depth) - (left ? 0.5 : -0.5) * out.width_m;
      if (BoxHitsPlane(*s.plane, Grown(b, options.collision_margin_m).Transformed(X_BG))) {
        out.collisions.push_back({left ? GripperPart::kFingerLeft : GripperPart::kFingerRight, Obstacle::kPlane, -1});
        out.status = GeometryStatus::kInCollision;
        out.reason = DescribeCollisions(out.collisions) + " when closed";
        return out;
      }
    }
  }
  const double cos_max = std::cos(options.max_normal_angle_rad);
  for (int side = 0; side < 2; ++side) {
    const Eigen::Vector3d closing = (side == 0 ? -1.0 : 1.0) * X_BG.linear().col(1);
    if (!fr[side].has_normal) {
      out.status = GeometryStatus::kDegenerateNormals;
      out.reason = std::string(names[side]) + ": no surface normal at the contact";
      return out;
    }
    if (fr[side].contact.inward_normal.dot(closing) < cos_max) {
      out.status = GeometryStatus::kDegenerateNormals;
      out.reason = std::string(names[side]) + ": contact normal is " +
                   std::to_string(std::acos(std::clamp(fr[side].contact.inward_normal.dot(closing), -1.0, 1.0))) +
                   " rad from the closing direction";
      return out;
    }
  }
  out.status = GeometryStatus::kOk;
  return out;
}

GraspGeometry EvaluateGeometry(const Scene& scene, const MultiFingerHand& hand, const Eigen::Isometry3d& X_BG,
                               const GeometryOptions& options, GeometryWorkspace& workspace) {
  options.Validate();
  hand.Validate();
  CheckPose(X_BG);
  const SceneData& s = scene.data();
  GeometryWorkspace::Impl& ws = *workspace.impl_;
  GraspGeometry out;
  const auto t0 = Clock::now();
  std::vector<PartBox> parts;
  for (const OrientedBox& b : hand.palm_boxes) parts.push_back({b, GripperPart::kPalm, -1});
  for (size_t i = 0; i < hand.fingertips.size(); ++i) {
    for (OrientedBox b : hand.fingertips[i].link_boxes) {
      b.center += hand.fingertips[i].position_m;
      parts.push_back({b, GripperPart::kFingerLink, int(i)});
    }
  }
  // Fingertips at full opening: exact shape tests below; their boxes only for the approach sweep.
  std::vector<TipGeom> tips;
  for (size_t i = 0; i < hand.fingertips.size(); ++i) tips.push_back(TipInB(hand.fingertips[i], X_BG));
  bool hit = CheckBoxes(s, parts, X_BG, options, out);
  for (size_t i = 0; i < tips.size() && !(hit && options.stop_at_first_collision); ++i) {
    TipGeom t = tips[i];
    t.r += options.collision_margin_m;
    if (s.plane && s.plane->normal.dot(t.c) - PlaneReach(*s.plane, t) < s.plane->offset_m) {
      out.collisions.push_back({GripperPart::kFingertip, Obstacle::kPlane, int(i)});
      hit = true;
      continue;
    }
    bool tip_hit = false;
    if (s.is_mesh || options.backend == CollisionBackend::kFcl) {
      fcl::Transform3d X;
      auto shape = TipShape(t, X);
      tip_hit = FclHitsObject(s, *shape, X) || (s.is_mesh && s.ContainsPoint(t.c));
    } else {
      ForEachPointInBox(s.grid, SweptTipBox(t, 0.0), [&](std::uint32_t idx, const Eigen::Vector3d&) {
        bool inside = false;
        RayCapsule(s.grid.points[idx], t.d, t.a(), t.u, t.len, t.r, inside);
        tip_hit = inside;
        return !inside;
      });
    }
    if (tip_hit) {
      out.collisions.push_back({GripperPart::kFingertip, Obstacle::kObject, int(i)});
      hit = true;
    }
  }
  if (!hit && options.approach_standoff_m > 0.0) {
    for (size_t i = 0; i < hand.fingertips.size() && !hit; ++i) {
      const Fingertip& f = hand.fingertips[i];
      const double rr = f.radius_m + (f.shape == FingertipShape::kCapsule ? 0.5 * f.length_m : 0.0);
      OrientedBox b;
      b.center = f.position_m;
      b.half_extents.setConstant(rr);
      b = Grown(SweptBack(b, options.approach_standoff_m), options.collision_margin_m);
      // The sweep ends where the tip starts; shorten it by the tip so that the
      // exact start test above is not redone conservatively.
      b.half_extents.z() -= 0.5 * rr;
      b.center.z() -= 0.5 * rr;
      const OrientedBox bB = b.Transformed(X_BG);
      if (s.plane && BoxHitsPlane(*s.plane, bB)) out.collisions.push_back({GripperPart::kApproach, Obstacle::kPlane, int(i)});
      else if (BoxHitsObjectImpl(s, bB, options.backend)) out.collisions.push_back({GripperPart::kApproach, Obstacle::kObject, int(i)});
      hit = !out.collisions.empty();
    }
  }
  const auto t1 = Clock::now();
  for (const CollisionHit& h : out.collisions) {
    if (h.part == GripperPart::kFingertip || h.part == GripperPart::kFingerLink) {
      out.finger = h.index;
      break;
    }
  }
  if (FinishCollisionStage(hit, t0, t1, options, out)) return out;
  const double cos_max = std::cos(options.max_normal_angle_rad);
  GeometryStatus pending = GeometryStatus::kOk;
  int pending_finger = -1;
  std::string pending_reason;
  for (size_t i = 0; i < tips.size(); ++i) {
    const TipGeom& t = tips[i];
    const std::string name = "fingertip[" + std::to_string(i) + "]";
    double t_hit = std::numeric_limits<double>::infinity();
    mechanics::Contact c;
    bool has_normal = false;
    if (!s.is_mesh) {
      ws.hits.clear();
      ForEachPointInBox(s.grid, SweptTipBox(t, t.travel), [&](std::uint32_t idx, const Eigen::Vector3d&) {
        bool inside = false;
        const double th = RayCapsule(s.grid.points[idx], t.d, t.a(), t.u, t.len, t.r, inside);
        if (th <= t.travel) ws.hits.emplace_back(th, idx);
        return true;
      });
      for (const auto& h : ws.hits) t_hit = std::min(t_hit, h.first);
      if (!ws.hits.empty()) {
        Eigen::Vector3d sp = Eigen::Vector3d::Zero(), sn = Eigen::Vector3d::Zero();
        int np = 0;
        for (const auto& h : ws.hits) {
          if (h.first > t_hit + options.contact_band_m) continue;
          sp += s.grid.points[h.second];
          ++np;
          if (!s.grid.normals.empty() && s.grid.normals[h.second].allFinite()) sn -= s.grid.normals[h.second];
        }
        c.position = sp / np;
        has_normal = sn.norm() > 1e-12;
        c.inward_normal = has_normal ? Eigen::Vector3d(sn.normalized()) : t.d;
      }
    } else {
      // Conservative advancement: the tip translates at unit speed, so the
      // distance can shrink by at most the step.
      fcl::Transform3d X;
      auto shape = TipShape(t, X);
      fcl::DistanceRequestd req(true);
      req.gjk_solver_type = fcl::GST_INDEP;
      // Sphere-triangle distances are analytic. FCL's GJK capsule distances
      // err by a few micrometres and its nearest points are unreliable near
      // touching, so a capsule advances by them only while more than 1 mm
      // away; then by the spheres of radius radius_m along its segment (17:
      // the capsule bulges at most 0.02 mm between them for the presets), the
      // smallest distance, whose nearest point is the contact (the most
      // central sphere on a tie, e.g. a capsule lying flat on a face).
      constexpr int kSpheres = 17;
      constexpr double kFar = 1e-3;
      const fcl::Sphered ball(t.r);
      double tt = 0.0;
      for (int it = 0; it < 500 && tt <= t.travel; ++it) {
        fcl::DistanceResultd res;
        fcl::Transform3d Xt = X;
        Xt.translation() = t.c + tt * t.d;
        fcl::distance(s.bvh.get(), fcl::Transform3d::Identity(), shape.get(), Xt, req, res);
        double dist = res.min_distance;
        Eigen::Vector3d nearest = res.nearest_points[0];
        int tri = res.b1;
        if (t.len > 0.0) {
          if (dist > kFar) {
            tt += dist - 0.1 * kFar;
            continue;
          }
          double best_off = 0.0;
          dist = std::numeric_limits<double>::infinity();
          for (int q = 0; q < kSpheres; ++q) {
            const double off = (double(q) / (kSpheres - 1) - 0.5) * t.len;
            fcl::Transform3d Xs = fcl::Transform3d::Identity();
            Xs.translation() = t.c + tt * t.d + off * t.u;
            fcl::DistanceResultd rs;
            fcl::distance(s.bvh.get(), fcl::Transform3d::Identity(), &ball, Xs, req, rs);
            if (rs.min_distance < dist - 1e-12 || (rs.min_distance < dist + 1e-12 && std::abs(off) < std::abs(best_off))) {
              dist = std::min(dist, rs.min_distance);
              best_off = off;
              nearest = rs.nearest_points[0];
              tri = rs.b1;
            }
          }
        }
        if (dist < 1e-7) {
          t_hit = tt + std::max(dist, 0.0);
          c.position = nearest;
          if (tri >= 0 && size_t(tri) < s.face_normals.size() && s.face_normals[tri].norm() > 0.5) {
            c.inward_normal = -s.face_normals[tri];
            has_normal = true;
          }
          break;
        }
        // Stop just short of touching, so that the last query still has
        // separated shapes and hence valid nearest points.
        tt += dist - 5e-8;
      }
      if (t_hit > t.travel) t_hit = std::numeric_limits<double>::infinity();
    }
    if (!std::isfinite(t_hit)) {
      out.status = GeometryStatus::kNoContact;
      out.reason = name + " meets no object within its travel";
      out.finger = int(i);
      out.contacts.clear();
      out.travel_m.clear();
      return out;
    }
    if (const int hit_link = LinkSweepHits(s, hand.fingertips[i], X_BG, t_hit, options); hit_link != 0) {
      out.status = GeometryStatus::kInCollision;
      out.collisions.push_back({GripperPart::kFingerLink, hit_link > 0 ? Obstacle::kObject : Obstacle::kPlane, int(i)});
      out.reason = name + " link hits the " + (hit_link > 0 ? std::string("object") : std::string("plane")) +
                   " while closing";
      out.finger = int(i);
      out.contacts.clear();
      out.travel_m.clear();
      return out;
    }
    if (s.plane) {
      const double nd = s.plane->normal.dot(t.d);
      if (nd < 0.0) {
        const double t_plane = (s.plane->normal.dot(t.c) - PlaneReach(*s.plane, t) - s.plane->offset_m) / -nd;
        if (t_plane < t_hit) {
          out.status = GeometryStatus::kInCollision;
          out.collisions.push_back({GripperPart::kFingertip, Obstacle::kPlane, int(i)});
          out.reason = name + " reaches the support plane before the object";
          out.finger = int(i);
          out.contacts.clear();
          out.travel_m.clear();
          return out;
        }
      }
    }
    out.contacts.push_back(c);
    out.travel_m.push_back(t_hit);
    if (pending == GeometryStatus::kOk) {
      pending_finger = int(i);
      if (!has_normal) {
        pending = GeometryStatus::kDegenerateNormals;
        pending_reason = name + ": no surface normal at the contact";
      } else if (c.inward_normal.dot(t.d) < cos_max) {
        pending = GeometryStatus::kDegenerateNormals;
        pending_reason = name + ": contact normal faces away from the closing direction";
      }
    }
  }
  out.contact_time_s = Seconds(t1, Clock::now());
  out.status = pending;
  out.reason = pending_reason;
  out.finger = pending == GeometryStatus::kOk ? -1 : pending_finger;
  return out;
}

}  // namespace graspeval::collision
