// Depth images (PNG, TIFF, EXR through perception/image_io) and pinhole back-projection.
#include "graspeval/perception/depth.hpp"

#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include "perception/file_util.hpp"
#include "perception/image_io.hpp"
#include "util/strict_json.hpp"

namespace graspeval::perception {

using internal::FailField;

namespace {

constexpr long kMaxPixels = long(1) << 26;  // 64 Mpx: far above any depth sensor

// Width and height from a PNG's IHDR chunk, without decoding; false if not a PNG.
bool PngSize(const std::string& path, long* width, long* height) {
  std::ifstream in(path, std::ios::binary);
  unsigned char b[24];
  if (!in.read(reinterpret_cast<char*>(b), 24)) return false;
  static const unsigned char kSig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  for (int i = 0; i < 8; ++i)
    if (b[i] != kSig[i]) return false;
  auto be32 = [&](int o) { return (long(b[o]) << 24) | (long(b[o + 1]) << 16) | (long(b[o + 2]) << 8) | long(b[o + 3]); };
  *width = be32(16);
  *height = be32(20);
  return true;
}

// Walks the PNG chunk structure and checks every CRC, so that a truncated or
// corrupt file is rejected here rather than inside the codec (which reports
// on stderr).
void CheckPngStructure(const std::string& path) {
  const std::string bytes = internal::ReadFileBytes(path);
  std::uint32_t table[256];
  for (std::uint32_t n = 0; n < 256; ++n) {
    std::uint32_t c = n;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[n] = c;
  }
  auto be32 = [&](std::size_t o) {
    return (std::uint32_t(std::uint8_t(bytes[o])) << 24) | (std::uint32_t(std::uint8_t(bytes[o + 1])) << 16) |
           (std::uint32_t(std::uint8_t(bytes[o + 2])) << 8) | std::uint32_t(std::uint8_t(bytes[o + 3]));
  };
  std::size_t pos = 8;
  bool first = true, end = false;
  while (!end) {
    if (bytes.size() - pos < 12) throw IoError(path, "broken PNG: truncated at byte " + std::to_string(pos));
    const std::uint32_t len = be32(pos);
    if (len > bytes.size() - pos - 12) throw IoError(path, "broken PNG: chunk past the end of the file (truncated)");
    const std::string type = bytes.substr(pos + 4, 4);
    if (first && type != "IHDR") throw IoError(path, "broken PNG: first chunk is not IHDR");
    std::uint32_t crc = 0xFFFFFFFFu;
    for (std::size_t i = pos + 4; i < pos + 8 + len; ++i) crc = table[(crc ^ std::uint8_t(bytes[i])) & 0xFF] ^ (crc >> 8);
    if ((crc ^ 0xFFFFFFFFu) != be32(pos + 8 + len))
      throw IoError(path, "broken PNG: CRC error in chunk '" + type + "'");
    end = type == "IEND";
    first = false;
    pos += 12 + len;
  }
}

// The checks of CameraIntrinsics::Validate; `bad(field, what)` does not return.
template <typename Bad>
void CheckIntrinsics(const CameraIntrinsics& c, Bad&& bad) {
  if (c.width <= 0 || long(c.width) * long(c.height) > kMaxPixels) bad("width", "must be positive (and width x height at most 64 Mpx)");
  if (c.height <= 0 || long(c.width) * long(c.height) > kMaxPixels) bad("height", "must be positive (and width x height at most 64 Mpx)");
  if (!(c.fx > 0) || !std::isfinite(c.fx)) bad("fx", "must be positive and finite");
  if (!(c.fy > 0) || !std::isfinite(c.fy)) bad("fy", "must be positive and finite");
  if (!std::isfinite(c.cx)) bad("cx", "must be finite");
  if (!std::isfinite(c.cy)) bad("cy", "must be finite");
  if (!(c.depth_scale_m_per_unit > 0) || !std::isfinite(c.depth_scale_m_per_unit))
    bad("depth_scale_m_per_unit", "must be positive and finite");
}

}  // namespace

void CameraIntrinsics::Validate() const {
  CheckIntrinsics(*this, [](const char* field, const char* what) {
    throw std::invalid_argument(std::string("CameraIntrinsics: field '") + field + "': " + what);
  });
}

CameraIntrinsics ReadIntrinsicsJson(const std::string& path) {
  const std::string text = internal::ReadFileBytes(path);
  const nlohmann::json j = ::graspeval::internal::ParseJsonStrict(path, text);
  if (!j.is_object()) throw IoError(path, "expected a JSON object");
  auto number = [&](const char* key) -> double {
    if (!j.contains(key)) FailField(path, key, "missing");
    const auto& v = j[key];
    if (!v.is_number()) FailField(path, key, "must be a number");
    return v.get<double>();
  };
  auto integer = [&](const char* key) -> int {
    const double v = number(key);
    if (v != std::floor(v) || v <= 0 || v > 1e6) FailField(path, key, "must be a positive integer");
    return int(v);
  };
  CameraIntrinsics c;
  c.width = integer("width");
  c.height = integer("height");
  c.fx = number("fx");
  c.fy = number("fy");
  c.cx = number("cx");
  c.cy = number("cy");
  c.depth_scale_m_per_unit = number("depth_scale_m_per_unit");
  CheckIntrinsics(c, [&](const char* field, const char* what) { FailField(path, field, what); });
  return c;
}

DepthImage ReadDepthImage(const std::string& path) {
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw IoError(path, "cannot open for reading");
  }
  long w = 0, h = 0;
  if (PngSize(path, &w, &h) && (w <= 0 || h <= 0 || w * h > kMaxPixels))
    throw IoError(path, "PNG header declares " + std::to_string(w) + " x " + std::to_string(h) + " pixels (absurd)");
  if (w > 0) CheckPngStructure(path);
  unsigned char magic[4] = {0, 0, 0, 0};
  {
    std::ifstream in(path, std::ios::binary);
    in.read(reinterpret_cast<char*>(magic), 4);
  }
  if (w > 0) return internal::DecodePngGray(path);
  if ((magic[0] == 'I' && magic[1] == 'I' && magic[2] == 42 && magic[3] == 0) ||
      (magic[0] == 'M' && magic[1] == 'M' && magic[2] == 0 && magic[3] == 42))
    return internal::DecodeTiffGray(path);
  if (magic[0] == 0x76 && magic[1] == 0x2f && magic[2] == 0x31 && magic[3] == 0x01) return internal::DecodeExrGray(path);
  throw IoError(path, "cannot decode image: not a PNG, TIFF or OpenEXR file");
}

Cloud DepthToCloud(const DepthImage& depth, const CameraIntrinsics& c) {
  c.Validate();
  if (depth.rows() != c.height || depth.cols() != c.width)
    throw std::invalid_argument("DepthToCloud: image is " + std::to_string(depth.cols()) + " x " + std::to_string(depth.rows()) +
                                " but the intrinsics say " + std::to_string(c.width) + " x " + std::to_string(c.height));
  Cloud cloud;
  cloud.width = c.width;
  cloud.height = c.height;
  cloud.points.resize(3, Eigen::Index(c.width) * c.height);
  cloud.viewpoint = Eigen::Vector3d::Zero();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double ifx = 1.0 / c.fx, ify = 1.0 / c.fy;
  for (int v = 0; v < c.height; ++v) {
    for (int u = 0; u < c.width; ++u) {
      const double d = depth(v, u);
      const Eigen::Index i = Eigen::Index(v) * c.width + u;
      if (!(d > 0) || !std::isfinite(d)) {
        cloud.points.col(i).setConstant(nan);
        continue;
      }
      const double z = d * c.depth_scale_m_per_unit;
      cloud.points(0, i) = (u - c.cx) * z * ifx;
      cloud.points(1, i) = (v - c.cy) * z * ify;
      cloud.points(2, i) = z;
    }
  }
  return cloud;
}

Cloud ReadDepthCloud(const std::string& depth_path, const std::string& intrinsics_path) {
  const CameraIntrinsics c = ReadIntrinsicsJson(intrinsics_path);
  long w = 0, h = 0;
  if (PngSize(depth_path, &w, &h) && (w != c.width || h != c.height))
    throw IoError(depth_path, "image is " + std::to_string(w) + " x " + std::to_string(h) + " but " +
                                intrinsics_path + " says " + std::to_string(c.width) + " x " + std::to_string(c.height));
  const DepthImage d = ReadDepthImage(depth_path);
  if (d.rows() != c.height || d.cols() != c.width)
    throw IoError(depth_path, "image is " + std::to_string(d.cols()) + " x " + std::to_string(d.rows()) + " but " +
                                intrinsics_path + " says " + std::to_string(c.width) + " x " + std::to_string(c.height));
  return DepthToCloud(d, c);
}

}  // namespace graspeval::perception
