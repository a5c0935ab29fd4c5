// Plain-text clouds, OBJ and STL meshes, and dispatch by extension.
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <string>
#include <unordered_map>
#include <vector>

#include "graspeval/perception/io.hpp"
#include "perception/file_util.hpp"
#include "perception/mesh_util.hpp"
#include "perception/text_util.hpp"
#include "util/printable.hpp"

namespace graspeval::perception {

using internal::Fail;

namespace {

// Calls fn(line_number, begin, end) for each line without its comment.
template <typename Fn>
void ForEachLine(const std::string& bytes, char comment, Fn fn) {
  std::size_t pos = 0;
  long ln = 0;
  while (pos < bytes.size()) {
    std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) eol = bytes.size();
    ++ln;
    const char* b = bytes.data() + pos;
    const char* e = bytes.data() + eol;
    if (const void* c = std::memchr(b, comment, std::size_t(e - b))) e = static_cast<const char*>(c);
    fn(ln, b, e);
    pos = eol + 1;
  }
}

template <typename Fn>
int ForEachToken(const char* b, const char* e, const char* seps, Fn fn) {
  int n = 0;
  const char* c = b;
  while (c < e) {
    while (c < e && std::strchr(seps, *c)) ++c;
    if (c >= e) break;
    const char* t = c;
    while (c < e && !std::strchr(seps, *c)) ++c;
    fn(n++, t, c);
  }
  return n;
}

Mesh ReadObj(const std::string& path) {
  const std::string bytes = internal::ReadFileBytes(path);
  std::vector<Eigen::Vector3d> v;
  std::vector<Eigen::Vector3i> tris;
  std::vector<long> face;
  ForEachLine(bytes, '#', [&](long ln, const char* b, const char* e) {
    std::string kw;
    const char* rest = b;
    ForEachToken(b, e, " \t\r", [&](int i, const char* t0, const char* t1) {
      if (i == 0) { kw.assign(t0, t1); rest = t1; }
    });
    if (kw == "v") {
      Eigen::Vector3d p;
      int count = ForEachToken(rest, e, " \t\r", [&](int i, const char* t0, const char* t1) {
        double x;
        if (!internal::ParseDouble(t0, t1, &x))
          Fail(path, ln,
               "not a number: " + ::graspeval::internal::Quoted(std::string_view(t0, t1 - t0)));
        if (i < 3) p[i] = x;
      });
      if (count < 3) Fail(path, ln, "vertex needs 3 coordinates");
      v.push_back(p);
    } else if (kw == "f") {
      face.clear();
      ForEachToken(rest, e, " \t\r", [&](int, const char* t0, const char* t1) {
        const char* slash = static_cast<const char*>(std::memchr(t0, '/', std::size_t(t1 - t0)));
        const char* end = slash ? slash : t1;
        long idx = 0;
        auto [ptr, ec] = std::from_chars(t0, end, idx);
        if (ec != std::errc() || ptr != end || idx == 0)
          Fail(path, ln,
               "bad face index " + ::graspeval::internal::Quoted(std::string_view(t0, t1 - t0)));
        const long n = long(v.size());
        const long k = idx > 0 ? idx - 1 : n + idx;
        if (k < 0 || k >= n) Fail(path, ln, "face index " + std::to_string(idx) + " out of range (" + std::to_string(n) + " vertices so far)");
        face.push_back(k);
      });
      if (face.size() < 3) Fail(path, ln, "face needs at least 3 vertices");
      for (std::size_t j = 1; j + 1 < face.size(); ++j) tris.emplace_back(int(face[0]), int(face[j]), int(face[j + 1]));
    }
  });
  Mesh m;
  m.vertices.resize(3, Eigen::Index(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) m.vertices.col(Eigen::Index(i)) = v[i];
  m.triangles.resize(3, Eigen::Index(tris.size()));
  for (std::size_t i = 0; i < tris.size(); ++i) m.triangles.col(Eigen::Index(i)) = tris[i];
  return m;
}

struct Vec3fKey {
  float x, y, z;
  bool operator==(const Vec3fKey& o) const { return std::memcmp(this, &o, sizeof(*this)) == 0; }
};
struct Vec3fHash {
  std::size_t operator()(const Vec3fKey& k) const {
    std::uint32_t a, b, c;
    std::memcpy(&a, &k.x, 4); std::memcpy(&b, &k.y, 4); std::memcpy(&c, &k.z, 4);
    return std::size_t(a) * 73856093u ^ std::size_t(b) * 19349663u ^ std::size_t(c) * 83492791u;
  }
};

Mesh WeldTriangles(const std::vector<Vec3fKey>& corners) {
  std::unordered_map<Vec3fKey, int, Vec3fHash> index;
  index.reserve(corners.size());
  std::vector<Vec3fKey> unique;
  std::vector<int> ids(corners.size());
  for (std::size_t i = 0; i < corners.size(); ++i) {
    auto [it, inserted] = index.emplace(corners[i], int(unique.size()));
    if (inserted) unique.push_back(corners[i]);
    ids[i] = it->second;
  }
  Mesh m;
  m.vertices.resize(3, Eigen::Index(unique.size()));
  for (std::size_t i = 0; i < unique.size(); ++i) m.vertices.col(Eigen::Index(i)) << unique[i].x, unique[i].y, unique[i].z;
  m.triangles.resize(3, Eigen::Index(corners.size() / 3));
  for (std::size_t t = 0; t < corners.size() / 3; ++t) m.triangles.col(Eigen::Index(t)) << ids[3 * t], ids[3 * t + 1], ids[3 * t + 2];
  return m;
}

Mesh ReadStl(const std::string& path) {
  const std::string bytes = internal::ReadFileBytes(path);
  std::vector<Vec3fKey> corners;
  if (bytes.size() >= 84) {
    std::uint32_t n;
    std::memcpy(&n, bytes.data() + 80, 4);
    if (84 + 50 * std::uint64_t(n) == bytes.size()) {
      corners.resize(std::size_t(n) * 3);
      for (std::uint32_t t = 0; t < n; ++t)
        for (int c = 0; c < 3; ++c) std::memcpy(&corners[3 * t + std::size_t(c)], bytes.data() + 84 + 50 * std::size_t(t) + 12 + 12 * c, 12);
      for (const auto& k : corners)
        if (!std::isfinite(k.x) || !std::isfinite(k.y) || !std::isfinite(k.z)) Fail(path, 0, "non-finite vertex in binary STL");
      return WeldTriangles(corners);
    }
  }
  if (bytes.compare(0, 5, "solid") != 0) {
    if (bytes.size() >= 84) {
      std::uint32_t n;
      std::memcpy(&n, bytes.data() + 80, 4);
      Fail(path, 0, "binary STL declares " + std::to_string(n) + " triangles (" + std::to_string(84 + 50 * std::uint64_t(n)) +
                        " bytes) but has " + std::to_string(bytes.size()) + " bytes (truncated?)");
    }
    Fail(path, 0, "not an STL file");
  }
  long facet_line = 0;
  int in_loop = -1;
  ForEachLine(bytes, '\0', [&](long ln, const char* b, const char* e) {
    std::string kw;
    double xyz[3];
    int n = ForEachToken(b, e, " \t\r", [&](int i, const char* t0, const char* t1) {
      if (i == 0) kw.assign(t0, t1);
      else if (kw == "vertex" && i <= 3 && !internal::ParseDouble(t0, t1, &xyz[i - 1]))
        Fail(path, ln,
             "not a number: " + ::graspeval::internal::Quoted(std::string_view(t0, t1 - t0)));
    });
    if (kw == "outer") { in_loop = 0; facet_line = ln; }
    else if (kw == "vertex") {
      if (n != 4) Fail(path, ln, "vertex needs 3 coordinates");
      if (in_loop < 0 || in_loop >= 3) Fail(path, ln, "vertex outside a 3-vertex loop");
      corners.push_back(Vec3fKey{float(xyz[0]), float(xyz[1]), float(xyz[2])});
      ++in_loop;
    } else if (kw == "endloop") {
      if (in_loop != 3) Fail(path, ln, "loop of " + std::to_string(in_loop) + " vertices (expected 3)");
      in_loop = -1;
    }
  });
  if (in_loop >= 0) Fail(path, facet_line, "unterminated facet");
  return WeldTriangles(corners);
}

}  // namespace

Cloud ReadXyz(const std::string& path) {
  const std::string bytes = internal::ReadFileBytes(path);
  std::vector<double> values;
  int per_line = 0;
  long first_line = 0;
  ForEachLine(bytes, '#', [&](long ln, const char* b, const char* e) {
    const std::size_t before = values.size();
    const int n = ForEachToken(b, e, " \t\r,;", [&](int, const char* t0, const char* t1) {
      double v;
      if (!internal::ParseDouble(t0, t1, &v))
        Fail(path, ln,
             "not a number: " + ::graspeval::internal::Quoted(std::string_view(t0, t1 - t0)));
      values.push_back(v);
    });
    if (n == 0) return;
    if (n != 3 && n != 6) Fail(path, ln, "expected 3 (x y z) or 6 (x y z nx ny nz) values, found " + std::to_string(n));
    if (per_line == 0) { per_line = n; first_line = ln; }
    if (n != per_line) {
      values.resize(before);
      Fail(path, ln, "found " + std::to_string(n) + " values where line " + std::to_string(first_line) + " had " + std::to_string(per_line));
    }
  });
  Cloud cloud;
  const Eigen::Index n = per_line ? Eigen::Index(values.size()) / per_line : 0;
  cloud.points.resize(3, n);
  if (per_line == 6) {
    cloud.normals.resize(3, n);
    cloud.curvature = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::quiet_NaN());
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    for (int r = 0; r < 3; ++r) cloud.points(r, i) = values[std::size_t(i * per_line + r)];
    if (per_line == 6)
      for (int r = 0; r < 3; ++r) cloud.normals(r, i) = values[std::size_t(i * per_line + 3 + r)];
  }
  return cloud;
}

Cloud ReadCloud(const std::string& path) {
  const std::string ext = internal::Extension(path);
  if (ext == ".pcd") return ReadPcd(path);
  if (ext == ".ply") return ReadPlyCloud(path);
  if (ext == ".xyz" || ext == ".txt" || ext == ".pts" || ext == ".csv") return ReadXyz(path);
  throw IoError(path, "unsupported cloud format '" + ext + "' (expected .pcd, .ply, .xyz, .txt, .pts, .csv)");
}

Mesh ReadMesh(const std::string& path) {
  const std::string ext = internal::Extension(path);
  if (ext == ".obj") return ReadObj(path);
  if (ext == ".stl") return ReadStl(path);
  if (ext == ".ply") {
    internal::PlyData d = internal::ReadPly(path);
    Mesh m;
    m.vertices = std::move(d.vertices);
    m.triangles.resize(3, Eigen::Index(d.triangles.size()));
    for (std::size_t i = 0; i < d.triangles.size(); ++i) m.triangles.col(Eigen::Index(i)) = d.triangles[i];
    return m;
  }
  throw IoError(path, "unsupported mesh format '" + ext + "' (expected .ply, .obj, .stl)");
}

}  // namespace graspeval::perception
