#include "graspeval/pipeline/pictures.hpp"

#include "graspeval/pipeline/prepare.hpp"
#include "perception/file_util.hpp"
#include "perception/image_io.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <limits>
#include <stdexcept>

namespace graspeval::pipeline {
namespace {

using collision::OrientedBox;

std::array<Eigen::Vector3d, 8> BoxCorners(const OrientedBox& box) {
  std::array<Eigen::Vector3d, 8> c;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d s((i & 1) ? 1.0 : -1.0, (i & 2) ? 1.0 : -1.0, (i & 4) ? 1.0 : -1.0);
    c[static_cast<size_t>(i)] = box.center + box.R * box.half_extents.cwiseProduct(s);
  }
  return c;
}

// Corner pairs of the 12 edges and the 12 outward-facing triangles (corner
// index bits: 1 = +x, 2 = +y, 4 = +z).
constexpr int kEdges[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3},
                               {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
constexpr int kTriangles[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6},   // -z, +z
                                   {0, 1, 4}, {1, 5, 4}, {2, 6, 3}, {3, 6, 7},   // -y, +y
                                   {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};  // -x, +x

std::pair<double, double> Percentiles(std::vector<double> v, double lo, double hi) {
  if (v.empty()) return {0.0, 1.0};
  std::sort(v.begin(), v.end());
  auto at = [&](double q) { return v[static_cast<size_t>(q * static_cast<double>(v.size() - 1))]; };
  return {at(lo), at(hi)};
}


}  // namespace

Eigen::Vector3i ScoreColor(double score) {
  const double s = std::clamp(std::isfinite(score) ? score : 0.0, 0.0, 1.0);
  // red (1,0,0) -> yellow (1,1,0) -> green (0,0.8,0)
  const double r = s < 0.5 ? 1.0 : 1.0 - (s - 0.5) * 2.0;
  const double g = s < 0.5 ? s * 2.0 : 1.0 - (s - 0.5) * 0.4;
  return Eigen::Vector3i(static_cast<int>(std::lround(255 * r)), static_cast<int>(std::lround(255 * g)), 0);
}

void CheckObserved(PointsView points, const std::vector<std::uint8_t>* observed) {
  if (observed && observed->size() != static_cast<size_t>(points.cols()))
    throw std::invalid_argument("pictures: " + std::to_string(observed->size()) + " observed flags for " +
                                std::to_string(points.cols()) + " points");
}

void WriteGraspsPly(const std::string& path, PointsView points, const std::vector<DrawnGrasp>& grasps,
                    const std::vector<std::uint8_t>* observed) {
  CheckObserved(points, observed);
  std::vector<Eigen::Index> finite;
  std::vector<double> depths;
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    if (points.col(i).allFinite()) {
      finite.push_back(i);
      depths.push_back(points(2, i));
    }
  }
  const auto [z_lo, z_hi] = Percentiles(depths, 0.02, 0.98);
  size_t num_boxes = 0;
  for (const DrawnGrasp& g : grasps) num_boxes += g.boxes.size();
  std::ostringstream f(std::ios::binary);
  {
    f << "ply\nformat binary_little_endian 1.0\ncomment graspeval: cloud and gripper boxes coloured by score\n"
      << "element vertex " << finite.size() + 8 * num_boxes << "\n"
      << "property float x\nproperty float y\nproperty float z\n"
      << "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      << "element face " << 12 * num_boxes << "\nproperty list uchar int vertex_indices\nend_header\n";
    auto vertex = [&f](const Eigen::Vector3d& p, const Eigen::Vector3i& rgb) {
      const float xyz[3] = {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())};
      const std::uint8_t c[3] = {static_cast<std::uint8_t>(rgb[0]), static_cast<std::uint8_t>(rgb[1]),
                                 static_cast<std::uint8_t>(rgb[2])};
      f.write(reinterpret_cast<const char*>(xyz), sizeof(xyz));
      f.write(reinterpret_cast<const char*>(c), sizeof(c));
    };
    const double span = std::max(z_hi - z_lo, 1e-6);
    for (Eigen::Index i : finite) {
      const double t = std::clamp((points(2, i) - z_lo) / span, 0.0, 1.0);
      const int v = static_cast<int>(220 - 140 * t);
      if (observed && !(*observed)[static_cast<size_t>(i)])
        vertex(points.col(i), Eigen::Vector3i(v * 2 / 5, v * 7 / 10, std::min(255, v + 30)));
      else
        vertex(points.col(i), Eigen::Vector3i(v, v, v));
    }
    for (const DrawnGrasp& g : grasps) {
      const Eigen::Vector3i rgb = ScoreColor(g.score);
      for (const OrientedBox& b : g.boxes)
        for (const Eigen::Vector3d& c : BoxCorners(b)) vertex(c, rgb);
    }
    std::int32_t base = static_cast<std::int32_t>(finite.size());
    for (size_t b = 0; b < num_boxes; ++b, base += 8) {
      for (const auto& tri : kTriangles) {
        const std::uint8_t three = 3;
        const std::int32_t idx[3] = {base + tri[0], base + tri[1], base + tri[2]};
        f.write(reinterpret_cast<const char*>(&three), 1);
        f.write(reinterpret_cast<const char*>(idx), sizeof(idx));
      }
    }
  }
  perception::internal::WriteFileAtomically(path, f.str());
}

void RenderOptions::Validate() const {
  if (width_px < 16 || width_px > 4096) throw std::invalid_argument("RenderOptions.width_px must be in [16, 4096]");
  if (height_px < 16 || height_px > 4096) throw std::invalid_argument("RenderOptions.height_px must be in [16, 4096]");
  if (point_size_px < 0 || point_size_px > 8) throw std::invalid_argument("RenderOptions.point_size_px must be in [0, 8]");
  if (line_width_px < 1 || line_width_px > 8) throw std::invalid_argument("RenderOptions.line_width_px must be in [1, 8]");
}

void WriteGraspsPng(const std::string& path, PointsView points, const std::vector<DrawnGrasp>& grasps,
                    const RenderOptions& options, const std::vector<std::uint8_t>* observed) {
  Cloud cloud;
  cloud.points = points;
  WriteGraspsPng(path, cloud, grasps, options, observed);
}

namespace {

// A z-buffered RGB canvas with the camera's projection.
struct Canvas {
  int W = 0, H = 0;
  cv::Mat image;            // BGR
  std::vector<float> zbuf;  // camera z of the nearest cloud point or gripper face
  float& Z(int u, int v) { return zbuf[static_cast<size_t>(v) * W + u]; }
};

// Rasterises a camera-frame triangle (all corners in front of the camera),
// depth interpolated in 1/z; pixels in front of the z-buffer are blended with
// `fill` at `alpha` (the cloud behind a gripper shows through), hidden ones
// faintly. The z-buffer is left as it is.
template <typename Project>
void FillTriangle(Canvas* cv_, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                  const Eigen::Vector3d& c, const cv::Vec3b& fill, double alpha,
                  const Project& project) {
  const Eigen::Vector2d pa = project(a), pb = project(b), pc = project(c);
  const double area = (pb - pa).x() * (pc - pa).y() - (pb - pa).y() * (pc - pa).x();
  if (!std::isfinite(area) || std::abs(area) < 1e-9) return;
  const int u0 = std::max(0, static_cast<int>(std::floor(std::min({pa.x(), pb.x(), pc.x()}))));
  const int u1 =
      std::min(cv_->W - 1, static_cast<int>(std::ceil(std::max({pa.x(), pb.x(), pc.x()}))));
  const int v0 = std::max(0, static_cast<int>(std::floor(std::min({pa.y(), pb.y(), pc.y()}))));
  const int v1 =
      std::min(cv_->H - 1, static_cast<int>(std::ceil(std::max({pa.y(), pb.y(), pc.y()}))));
  for (int v = v0; v <= v1; ++v)
    for (int u = u0; u <= u1; ++u) {
      const Eigen::Vector2d p(u + 0.5, v + 0.5);
      const double w0 = ((pb - p).x() * (pc - p).y() - (pb - p).y() * (pc - p).x()) / area;
      const double w1 = ((pc - p).x() * (pa - p).y() - (pc - p).y() * (pa - p).x()) / area;
      const double w2 = 1.0 - w0 - w1;
      if (w0 < 0 || w1 < 0 || w2 < 0) continue;
      const double z = 1.0 / (w0 / a.z() + w1 / b.z() + w2 / c.z());
      cv::Vec3b& px = cv_->image.at<cv::Vec3b>(v, u);
      // Behind the cloud: a faint trace, so a hidden gripper still shows where it is.
      const double w = z <= cv_->Z(u, v) + 0.002 ? alpha : 0.2;
      for (int k = 0; k < 3; ++k)
        px[k] = static_cast<uchar>(std::lround((1.0 - w) * px[k] + w * fill[k]));
    }
}

}  // namespace

void WriteGraspsPng(const std::string& path, const Cloud& cloud,
                    const std::vector<DrawnGrasp>& grasps, const RenderOptions& options,
                    const std::vector<std::uint8_t>* observed) {
  options.Validate();
  const PointsView points = cloud.points;
  CheckObserved(points, observed);
  const bool colored = cloud.has_colors();
  const bool with_normals = cloud.has_normals();
  const int W = options.width_px, H = options.height_px;
  std::vector<Eigen::Index> pts;  // finite points
  pts.reserve(static_cast<size_t>(points.cols()));
  bool any_inferred = false;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (Eigen::Index i = 0; i < points.cols(); ++i)
    if (points.col(i).allFinite()) {
      pts.push_back(i);
      any_inferred = any_inferred || (observed && !(*observed)[static_cast<size_t>(i)]);
      lo = lo.cwiseMin(points.col(i));
      hi = hi.cwiseMax(points.col(i));
    }
  auto inferred = [&](Eigen::Index i) { return observed && !(*observed)[static_cast<size_t>(i)]; };

  // The camera: the sensor's view (the cloud's viewpoint, axes of {B}) when it
  // sees the points from outside, else one on -z of them.
  Eigen::Isometry3d X_BC = Eigen::Isometry3d::Identity();
  if (options.X_BCamera) {
    X_BC = *options.X_BCamera;
  } else if (!pts.empty()) {
    const Eigen::Vector3d vp = cloud.viewpoint.value_or(Eigen::Vector3d::Zero());
    bool in_front = true;
    for (const Eigen::Index i : pts) in_front = in_front && points(2, i) - vp.z() > 0.05;
    if (in_front) {
      X_BC.translation() = vp;
    } else {
      Eigen::Vector3d blo = lo, bhi = hi;
      for (const auto& g : grasps)   // keep the grippers in front of the camera too
        for (const auto& box : g.boxes)
          for (const auto& c : BoxCorners(box)) {
            blo = blo.cwiseMin(c);
            bhi = bhi.cwiseMax(c);
          }
      const Eigen::Vector3d center = 0.5 * (blo + bhi);
      const double radius = std::max(0.5 * (bhi - blo).norm(), 1e-3);
      X_BC.translation() = center - Eigen::Vector3d(0, 0, 2.5 * radius);
    }
  }
  const Eigen::Isometry3d X_CB = X_BC.inverse();
  const Eigen::Vector3d camera_B = X_BC.translation();
  constexpr double kNear = 1e-3;

  // Framing: the best grasp's object, i.e. the drawn grippers on the object of
  // the best-ranked one and the points near them (the whole cloud when no
  // gripper is drawn), so that the object and its grasps fill the picture.
  const DrawnGrasp* best = nullptr;
  for (const auto& g : grasps)
    if (!best || (g.rank > 0 && (best->rank == 0 || g.rank < best->rank))) best = &g;
  std::vector<Eigen::Vector3d> frame, tcps;
  for (const auto& g : grasps) {
    if (best && g.object != best->object && &g != best) continue;
    for (const auto& box : g.boxes) {
      for (const auto& c : BoxCorners(box)) {
        const Eigen::Vector3d q = X_CB * c;
        if (q.z() > kNear) frame.push_back(q);
      }
      tcps.push_back(X_CB * box.center);
    }
  }
  std::vector<Eigen::Vector3d> cam(pts.size());
  std::vector<double> zs;
  for (size_t k = 0; k < pts.size(); ++k) {
    cam[k] = X_CB * points.col(pts[k]);
    if (cam[k].z() > kNear) zs.push_back(cam[k].z());
  }
  for (const auto& q : cam) {
    if (q.z() <= kNear) continue;
    if (tcps.empty()) {
      frame.push_back(q);
      continue;
    }
    for (const auto& t : tcps)
      if ((q - t).squaredNorm() < 0.15 * 0.15) {
        frame.push_back(q);
        break;
      }
  }
  std::vector<double> xs, ys;
  for (const auto& q : frame) {
    xs.push_back(q.x() / q.z());
    ys.push_back(q.y() / q.z());
  }
  const auto [x_lo, x_hi] = Percentiles(xs, 0.0, 1.0);
  const auto [y_lo, y_hi] = Percentiles(ys, 0.0, 1.0);
  const auto [z_lo, z_hi] = Percentiles(zs, 0.02, 0.98);
  const int legend_h = 34;  // the legend's band at the bottom
  const double f =
      0.9 * std::min(W / std::max(x_hi - x_lo, 1e-6), (H - legend_h) / std::max(y_hi - y_lo, 1e-6));
  const double cx = 0.5 * W - f * 0.5 * (x_lo + x_hi),
               cy = 0.5 * (H - legend_h) - f * 0.5 * (y_lo + y_hi);
  auto project = [&](const Eigen::Vector3d& q) { return Eigen::Vector2d(f * q.x() / q.z() + cx, f * q.y() / q.z() + cy); };
  // Splat size: about the projected spacing of the points.
  // Splat size: about the projected spacing of the points, from the area
  // they cover (8 x 8 pixel cells holding a point) over their number.
  int ps = options.point_size_px;
  if (ps == 0) {
    constexpr int kCell = 8;
    const int cw = (W + kCell - 1) / kCell, ch = (H + kCell - 1) / kCell;
    std::vector<char> touched(static_cast<size_t>(cw) * ch, 0);
    long inside = 0;
    for (const auto& q : cam) {
      if (q.z() <= kNear) continue;
      const Eigen::Vector2d uv = project(q);
      if (!(uv.x() >= 0 && uv.y() >= 0 && uv.x() < W && uv.y() < H)) continue;
      ++inside;
      touched[static_cast<size_t>(static_cast<int>(uv.y()) / kCell) * cw +
              static_cast<int>(uv.x()) / kCell] = 1;
    }
    long cells = 0;
    for (const char t : touched) cells += t;
    const double spacing =
        std::sqrt(static_cast<double>(cells) * kCell * kCell / std::max<long>(inside, 1));
    ps = std::clamp(static_cast<int>(std::ceil(1.6 * spacing)), 2, 8);
  }
  double s_lo = 1.0, s_hi = 0.0;
  for (const auto& g : grasps) {
    s_lo = std::min(s_lo, g.score);
    s_hi = std::max(s_hi, g.score);
  }
  auto color_of = [&](double score) {
    if (!options.normalize_colors || grasps.empty()) return ScoreColor(score);
    return ScoreColor(s_hi - s_lo > 1e-9 ? (score - s_lo) / (s_hi - s_lo) : 1.0);
  };

  Canvas canvas;
  canvas.W = W;
  canvas.H = H;
  canvas.image = cv::Mat(H, W, CV_8UC3, cv::Scalar(36, 32, 28));
  canvas.zbuf.assign(static_cast<size_t>(W) * H, std::numeric_limits<float>::infinity());
  const double span = std::max(z_hi - z_lo, 1e-6);
  for (size_t k = 0; k < cam.size(); ++k) {
    const Eigen::Vector3d& q = cam[k];
    if (q.z() <= kNear) continue;
    const Eigen::Index i = pts[k];
    // The recorded colour; else grey by how squarely the normal faces the
    // camera, else by depth (near = bright). Completed points without
    // recorded colours are blue.
    cv::Vec3b bgr;
    if (colored) {
      bgr = cv::Vec3b(cloud.colors(2, i), cloud.colors(1, i), cloud.colors(0, i));
    } else {
      double t;
      if (with_normals && cloud.normals.col(i).allFinite()) {
        const Eigen::Vector3d ray = (camera_B - points.col(i)).normalized();
        t = 0.3 + 0.65 * std::abs(cloud.normals.col(i).normalized().dot(ray));
      } else {
        t = 0.92 - 0.65 * std::clamp((q.z() - z_lo) / span, 0.0, 1.0);
      }
      const int shade = static_cast<int>(std::lround(255 * t));
      bgr = inferred(i) ? cv::Vec3b(static_cast<uchar>(std::min(255, shade + 40)),
                                    static_cast<uchar>(shade * 6 / 10),
                                    static_cast<uchar>(shade * 35 / 100))
                        : cv::Vec3b(static_cast<uchar>(shade), static_cast<uchar>(shade),
                                    static_cast<uchar>(shade));
    }
    const Eigen::Vector2d uv = project(q);
    const int u0 = static_cast<int>(std::floor(uv.x())), v0 = static_cast<int>(std::floor(uv.y()));
    for (int dv = 0; dv < ps; ++dv)
      for (int du = 0; du < ps; ++du) {
        const int u = u0 + du - ps / 2, v = v0 + dv - ps / 2;
        if (u < 0 || v < 0 || u >= W || v >= H) continue;
        float& z = canvas.Z(u, v);
        if (q.z() < z) {
          z = static_cast<float>(q.z());
          canvas.image.at<cv::Vec3b>(v, u) = bgr;
        }
      }
  }

  // Worst first, so the best is drawn on top.
  std::vector<const DrawnGrasp*> order;
  for (const auto& g : grasps) order.push_back(&g);
  std::stable_sort(order.begin(), order.end(), [](const DrawnGrasp* a, const DrawnGrasp* b) {
    const int ra = a->rank > 0 ? a->rank : std::numeric_limits<int>::max();
    const int rb = b->rank > 0 ? b->rank : std::numeric_limits<int>::max();
    return ra > rb;
  });
  for (const DrawnGrasp* g : order) {
    const Eigen::Vector3i rgb = color_of(g->score);
    Eigen::Vector3d label_point = Eigen::Vector3d::Zero();
    int label_count = 0;
    // Faces, flat shaded by how squarely they face the camera.
    for (const collision::OrientedBox& box : g->boxes) {
      const auto corners = BoxCorners(box);
      std::array<Eigen::Vector3d, 8> q;
      bool in_front = true;
      for (size_t k = 0; k < 8; ++k) {
        q[k] = X_CB * corners[k];
        in_front = in_front && q[k].z() > kNear;
      }
      if (!in_front) continue;  // a box reaching behind the camera: edges only
      for (const auto& tri : kTriangles) {
        const Eigen::Vector3d& a = q[static_cast<size_t>(tri[0])];
        const Eigen::Vector3d& b = q[static_cast<size_t>(tri[1])];
        const Eigen::Vector3d& c = q[static_cast<size_t>(tri[2])];
        // The faces towards the camera only (outward normals): they do not
        // overlap, so each pixel of a box is blended once.
        const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
        const double facing = -n.dot(((a + b + c) / 3.0).normalized());
        if (!(facing > 0.0)) continue;
        const double lambert = 0.45 + 0.55 * facing;
        const cv::Vec3b fill(static_cast<uchar>(std::lround(rgb[2] * lambert)),
                             static_cast<uchar>(std::lround(rgb[1] * lambert)),
                             static_cast<uchar>(std::lround(rgb[0] * lambert)));
        FillTriangle(&canvas, a, b, c, fill, 0.55, project);
      }
    }
    // Outlines: dark, the best grasp's white; z-tested like the faces.
    const int lw = g->rank == 1 ? options.line_width_px + 1 : options.line_width_px;
    const cv::Vec3b outline = g->rank == 1 ? cv::Vec3b(255, 255, 255) : cv::Vec3b(20, 20, 20);
    for (const collision::OrientedBox& box : g->boxes) {
      const auto corners = BoxCorners(box);
      for (const auto& e : kEdges) {
        Eigen::Vector3d a = X_CB * corners[static_cast<size_t>(e[0])], b = X_CB * corners[static_cast<size_t>(e[1])];
        if (a.z() <= kNear && b.z() <= kNear) continue;
        if (a.z() <= kNear) a = b + (a - b) * ((b.z() - kNear) / (b.z() - a.z()));
        if (b.z() <= kNear) b = a + (b - a) * ((a.z() - kNear) / (a.z() - b.z()));
        const Eigen::Vector2d pa = project(a), pb = project(b);
        const double len = (pb - pa).norm();
        if (!std::isfinite(len) || len > 8.0 * (W + H)) continue;
        const int steps = std::max(1, static_cast<int>(std::ceil(len)));
        for (int s = 0; s <= steps; ++s) {
          const double t = static_cast<double>(s) / steps;
          const Eigen::Vector2d p = pa + t * (pb - pa);
          const double z = 1.0 / ((1.0 - t) / a.z() + t / b.z());
          for (int dv = 0; dv < lw; ++dv)
            for (int du = 0; du < lw; ++du) {
              const int u = static_cast<int>(std::floor(p.x())) + du - lw / 2;
              const int v = static_cast<int>(std::floor(p.y())) + dv - lw / 2;
              if (u < 0 || v < 0 || u >= W || v >= H) continue;
              cv::Vec3b& px = canvas.image.at<cv::Vec3b>(v, u);
              if (z <= canvas.Z(u, v) + 0.004) {
                px = outline;
              } else {
                for (int c = 0; c < 3; ++c)
                  px[c] = static_cast<uchar>(0.7 * px[c] + 0.3 * outline[c]);
              }
            }
        }
      }
      label_point += X_CB * box.center;
      ++label_count;
    }
    if (options.label_ranks && g->rank > 0 && label_count > 0) {
      const Eigen::Vector3d c = label_point / label_count;
      if (c.z() > kNear) {
        const Eigen::Vector2d uv = project(c);
        const cv::Point at(static_cast<int>(uv.x()) + 8, static_cast<int>(uv.y()) - 8);
        cv::putText(canvas.image, std::to_string(g->rank), at, cv::FONT_HERSHEY_SIMPLEX, 0.5,
                    cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
        cv::putText(canvas.image, std::to_string(g->rank), at, cv::FONT_HERSHEY_SIMPLEX, 0.5,
                    cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
      }
    }
  }

  // The legend: a band with the colour bar, its score range and what the
  // colours mean.
  cv::rectangle(canvas.image, cv::Rect(0, H - legend_h, W, legend_h), cv::Scalar(24, 22, 20),
                cv::FILLED);
  const double font = W >= 480 ? 0.42 : 0.34;
  char legend[200];
  int text_x = 8;
  if (!grasps.empty()) {
    const int bar_w = std::min(120, W / 4), bar_h = 10, bar_x = 8, bar_y = H - legend_h + 6;
    for (int u = 0; u < bar_w; ++u) {
      const Eigen::Vector3i c = ScoreColor(static_cast<double>(u) / (bar_w - 1));
      cv::line(canvas.image, cv::Point(bar_x + u, bar_y), cv::Point(bar_x + u, bar_y + bar_h),
               cv::Scalar(c[2], c[1], c[0]));
    }
    cv::rectangle(canvas.image, cv::Rect(bar_x - 1, bar_y - 1, bar_w + 2, bar_h + 2),
                  cv::Scalar(120, 120, 120));
    const double shown_lo = options.normalize_colors ? s_lo : 0.0,
                 shown_hi = options.normalize_colors ? s_hi : 1.0;
    std::snprintf(legend, sizeof(legend), "%.3f", shown_lo);
    cv::putText(canvas.image, legend, cv::Point(bar_x, H - 6), cv::FONT_HERSHEY_SIMPLEX, font * 0.9,
                cv::Scalar(220, 220, 220), 1, cv::LINE_AA);
    std::snprintf(legend, sizeof(legend), "%.3f", shown_hi);
    cv::putText(canvas.image, legend, cv::Point(bar_x + bar_w - 36, H - 6),
                cv::FONT_HERSHEY_SIMPLEX, font * 0.9, cv::Scalar(220, 220, 220), 1, cv::LINE_AA);
    text_x = bar_x + bar_w + 12;
    std::snprintf(legend, sizeof(legend),
                  "%zu best grippers, colour = score, label = rank (1 outlined white)",
                  grasps.size());
  } else {
    std::snprintf(legend, sizeof(legend), "graspeval: no grasp to draw");
  }
  cv::putText(canvas.image, legend, cv::Point(text_x, H - legend_h + 15), cv::FONT_HERSHEY_SIMPLEX,
              font, cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
  if (any_inferred) {
    const cv::Vec3b c = colored ? cv::Vec3b(kInferredColor[2], kInferredColor[1], kInferredColor[0])
                                : cv::Vec3b(255, 150, 90);
    cv::putText(canvas.image, "blue: completed surface the sensor did not see",
                cv::Point(text_x, H - 6), cv::FONT_HERSHEY_SIMPLEX, font,
                cv::Scalar(c[0], c[1], c[2]), 1, cv::LINE_AA);
  }

  cv::Mat out;
  cv::cvtColor(canvas.image, out, cv::COLOR_BGR2RGB);
  perception::internal::WriteFileAtomically(path,
                  perception::internal::EncodePngRgb(out.cols, out.rows, out.ptr<std::uint8_t>(0),
                                                     static_cast<long>(out.step)));
}

}  // namespace graspeval::pipeline
