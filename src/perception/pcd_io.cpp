// PCD reader and writer (own parser: the header is validated against the
// file size before anything is allocated).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "graspeval/perception/io.hpp"
#include "perception/file_util.hpp"
#include "perception/lzf.hpp"
#include "perception/text_util.hpp"
#include "util/printable.hpp"

namespace graspeval::perception {

using internal::Fail;
using internal::FailField;

void LzfDecompress(const std::uint8_t* in, std::size_t in_size, std::uint8_t* out, std::size_t out_size) {
  const std::uint8_t* ip = in;
  const std::uint8_t* const in_end = in + in_size;
  std::uint8_t* op = out;
  std::uint8_t* const out_end = out + out_size;
  while (ip < in_end) {
    const unsigned ctrl = *ip++;
    if (ctrl < 32) {  // literal run of ctrl + 1 bytes
      const std::size_t len = ctrl + 1;
      if (std::size_t(in_end - ip) < len) throw std::invalid_argument("LZF: literal run past the end of the input");
      if (std::size_t(out_end - op) < len) throw std::invalid_argument("LZF: output larger than declared");
      std::memcpy(op, ip, len);
      op += len;
      ip += len;
    } else {  // back reference
      std::size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= in_end) throw std::invalid_argument("LZF: truncated back reference");
        len += *ip++;
      }
      len += 2;
      if (ip >= in_end) throw std::invalid_argument("LZF: truncated back reference");
      const std::size_t dist = ((std::size_t(ctrl) & 0x1f) << 8) + *ip++ + 1;
      if (dist > std::size_t(op - out)) throw std::invalid_argument("LZF: back reference before the start");
      if (std::size_t(out_end - op) < len) throw std::invalid_argument("LZF: output larger than declared");
      const std::uint8_t* ref = op - dist;
      for (std::size_t i = 0; i < len; ++i) op[i] = ref[i];  // may overlap: byte by byte
      op += len;
    }
  }
  if (op != out_end) throw std::invalid_argument("LZF: output smaller than declared");
}

namespace {

struct PcdField {
  std::string name;
  int size = 4;
  char type = 'F';
  long count = 1;
  std::size_t offset = 0;  // bytes from the start of a point (AoS)
};

// Reads element 0 of a field stored at `p` as double.
double ReadScalar(const std::uint8_t* p, char type, int size) {
  switch (type) {
    case 'F':
      if (size == 4) { float v; std::memcpy(&v, p, 4); return v; }
      { double v; std::memcpy(&v, p, 8); return v; }
    case 'I':
      switch (size) {
        case 1: { std::int8_t v; std::memcpy(&v, p, 1); return v; }
        case 2: { std::int16_t v; std::memcpy(&v, p, 2); return v; }
        case 4: { std::int32_t v; std::memcpy(&v, p, 4); return v; }
        default: { std::int64_t v; std::memcpy(&v, p, 8); return double(v); }
      }
    default:
      switch (size) {
        case 1: return *p;
        case 2: { std::uint16_t v; std::memcpy(&v, p, 2); return v; }
        case 4: { std::uint32_t v; std::memcpy(&v, p, 4); return v; }
        default: { std::uint64_t v; std::memcpy(&v, p, 8); return double(v); }
      }
  }
}

long ParseHeaderInt(const std::string& path, long line, const std::string& field, const std::string& tok,
                    long lo, long hi) {
  long v = 0;
  const char* b = tok.data();
  const char* e = b + tok.size();
  auto [ptr, ec] = std::from_chars(b, e, v);
  if (ec != std::errc() || ptr != e)
    Fail(path, line,
         "field '" + field + "': not an integer: " + ::graspeval::internal::Quoted(tok));
  if (v < lo || v > hi) {
    Fail(path, line, "field '" + field + "': value " + tok + " out of range [" + std::to_string(lo) + ", " +
                         std::to_string(hi) + "]");
  }
  return v;
}

// A colour field that is 0 on every point is a placeholder some tools write
// (an all-black recording is not a thing): no colours.
void DropPlaceholderColors(Cloud* cloud) {
  if (cloud->colors.size() > 0 && (cloud->colors.array() == 0).all()) cloud->colors.resize(3, 0);
}

}  // namespace

Cloud ReadPcd(const std::string& path) {
  const std::string bytes = internal::ReadFileBytes(path);
  std::vector<PcdField> fields;
  std::vector<int> sizes;
  std::vector<char> types;
  std::vector<long> counts;
  long width = -1, height = 1, points = -1;
  std::optional<Eigen::Vector3d> viewpoint;
  std::string data_kind;
  std::size_t pos = 0;
  long line_no = 0;
  long data_line = 0;
  while (pos < bytes.size()) {
    const std::size_t eol = std::min(bytes.find('\n', pos), bytes.size());
    std::string line = bytes.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    if (line_no > 1000) Fail(path, line_no, "no DATA line in the first 1000 lines: not a PCD file");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto tokens = internal::SplitWhitespace(line);
    if (tokens.empty() || tokens[0][0] == '#') continue;
    std::string key = tokens[0];
    std::transform(key.begin(), key.end(), key.begin(), [](unsigned char c) { return char(std::toupper(c)); });
    const std::vector<std::string> args(tokens.begin() + 1, tokens.end());
    if (key == "VERSION") {
      continue;
    } else if (key == "FIELDS" || key == "COLUMNS") {
      if (args.empty()) Fail(path, line_no, "field 'FIELDS': empty");
      if (args.size() > 10000) Fail(path, line_no, "field 'FIELDS': too many fields");
      fields.clear();
      for (const auto& a : args) fields.push_back(PcdField{a});
    } else if (key == "SIZE") {
      sizes.clear();
      for (const auto& a : args) {
        const long s = ParseHeaderInt(path, line_no, "SIZE", a, 1, 8);
        if (s != 1 && s != 2 && s != 4 && s != 8) Fail(path, line_no, "field 'SIZE': must be 1, 2, 4 or 8, got " + a);
        sizes.push_back(int(s));
      }
    } else if (key == "TYPE") {
      types.clear();
      for (const auto& a : args) {
        if (a.size() != 1 || (a[0] != 'F' && a[0] != 'I' && a[0] != 'U'))
          Fail(path, line_no,
               "field 'TYPE': must be F, I or U, got " + ::graspeval::internal::Quoted(a));
        types.push_back(a[0]);
      }
    } else if (key == "COUNT") {
      counts.clear();
      for (const auto& a : args) counts.push_back(ParseHeaderInt(path, line_no, "COUNT", a, 1, 1 << 20));
    } else if (key == "WIDTH") {
      if (args.size() != 1) Fail(path, line_no, "field 'WIDTH': expected one value");
      width = ParseHeaderInt(path, line_no, "WIDTH", args[0], 0, std::numeric_limits<int>::max());
    } else if (key == "HEIGHT") {
      if (args.size() != 1) Fail(path, line_no, "field 'HEIGHT': expected one value");
      height = ParseHeaderInt(path, line_no, "HEIGHT", args[0], 1, std::numeric_limits<int>::max());
    } else if (key == "POINTS") {
      if (args.size() != 1) Fail(path, line_no, "field 'POINTS': expected one value");
      points = ParseHeaderInt(path, line_no, "POINTS", args[0], 0, std::numeric_limits<long>::max());
    } else if (key == "VIEWPOINT") {
      if (args.size() != 7) Fail(path, line_no, "field 'VIEWPOINT': expected 7 values");
      Eigen::Vector3d t;
      for (int i = 0; i < 3; ++i) {
        if (!internal::ParseDouble(args[i], &t[i]) || !std::isfinite(t[i]))
          Fail(path, line_no,
               "field 'VIEWPOINT': not a number: " + ::graspeval::internal::Quoted(args[i]));
      }
      viewpoint = t;
    } else if (key == "DATA") {
      if (args.size() != 1) Fail(path, line_no, "field 'DATA': expected ascii, binary or binary_compressed");
      data_kind = args[0];
      data_line = line_no;
      break;
    } else {
      Fail(
          path, line_no,
          "unknown header line " + ::graspeval::internal::Quoted(tokens[0]) + " (not a PCD file?)");
    }
  }
  if (data_kind.empty()) Fail(path, 0, "no DATA line: not a PCD file or truncated header");
  if (fields.empty()) FailField(path, "FIELDS", "missing");
  if (sizes.size() != fields.size()) FailField(path, "SIZE", "has " + std::to_string(sizes.size()) + " entries for " + std::to_string(fields.size()) + " fields");
  if (types.size() != fields.size()) FailField(path, "TYPE", "has " + std::to_string(types.size()) + " entries for " + std::to_string(fields.size()) + " fields");
  if (counts.empty()) counts.assign(fields.size(), 1);
  if (counts.size() != fields.size()) FailField(path, "COUNT", "has " + std::to_string(counts.size()) + " entries for " + std::to_string(fields.size()) + " fields");
  if (width < 0) FailField(path, "WIDTH", "missing");
  const std::uint64_t wh = std::uint64_t(width) * std::uint64_t(height);
  if (points < 0) points = long(wh);
  if (std::uint64_t(points) != wh)
    FailField(path, "POINTS", std::to_string(points) + " differs from WIDTH x HEIGHT = " + std::to_string(wh));
  std::size_t point_bytes = 0;
  long num_values = 0;
  for (std::size_t f = 0; f < fields.size(); ++f) {
    if (types[f] == 'F' && sizes[f] != 4 && sizes[f] != 8) FailField(path, "SIZE", "type F needs size 4 or 8 for field '" + fields[f].name + "'");
    fields[f].size = sizes[f];
    fields[f].type = types[f];
    fields[f].count = counts[f];
    fields[f].offset = point_bytes;
    point_bytes += std::size_t(sizes[f]) * std::size_t(counts[f]);
    num_values += counts[f];
  }
  if (point_bytes > (std::size_t(1) << 24)) FailField(path, "COUNT", "points of more than 16 MiB");
  auto find = [&](const char* name) -> int {
    for (std::size_t f = 0; f < fields.size(); ++f)
      if (fields[f].name == name) return int(f);
    return -1;
  };
  const int fx = find("x"), fy = find("y"), fz = find("z");
  if (fx < 0 || fy < 0 || fz < 0) FailField(path, "FIELDS", "needs x, y and z");
  const int fnx = find("normal_x"), fny = find("normal_y"), fnz = find("normal_z"), fc = find("curvature");
  const bool has_normals = fnx >= 0 && fny >= 0 && fnz >= 0;
  // PCL packs colours into one 4-byte field, 0xAARRGGBB, stored as a float
  // (rgb, type F) or an integer (rgba, type U; I in some tools); either name.
  int frgb = find("rgb");
  if (frgb < 0) frgb = find("rgba");
  if (frgb >= 0 && (fields[std::size_t(frgb)].size != 4 || fields[std::size_t(frgb)].count != 1))
    FailField(path, "SIZE",
              "field '" + fields[std::size_t(frgb)].name + "' must be one packed 4-byte value");
  const std::size_t data_start = std::min(pos, bytes.size());
  const std::size_t remaining = bytes.size() - data_start;
  const std::uint64_t n = std::uint64_t(points);

  // Size checks before allocation.
  if (data_kind == "ascii") {
    if (n > 0 && n > (remaining + 1) / (2 * std::uint64_t(num_values)))
      FailField(path, "POINTS", std::to_string(n) + " points cannot fit in the " + std::to_string(remaining) + " data bytes (truncated or absurd header)");
  } else if (data_kind == "binary") {
    if (n * point_bytes > remaining)
      FailField(path, "POINTS", std::to_string(n) + " points of " + std::to_string(point_bytes) + " bytes need more than the " + std::to_string(remaining) + " data bytes (truncated?)");
  } else if (data_kind == "binary_compressed") {
    if (remaining < 8) Fail(path, data_line, "binary_compressed data truncated (no sizes)");
    std::uint32_t sz[2];
    std::memcpy(sz, bytes.data() + data_start, 8);
    if (sz[1] != n * point_bytes)
      FailField(path, "POINTS", "uncompressed size " + std::to_string(sz[1]) + " differs from POINTS x point size = " + std::to_string(n * point_bytes));
    if (sz[0] > remaining - 8) Fail(path, data_line, "binary_compressed data truncated: " + std::to_string(sz[0]) + " compressed bytes declared, " + std::to_string(remaining - 8) + " present");
    // LZF expands at most ~ 264x over its input (back references of 264 bytes from 2-3 input bytes).
    if (n * point_bytes > std::uint64_t(sz[0]) * 300 + 64)
      FailField(path, "POINTS", "uncompressed size cannot come from " + std::to_string(sz[0]) + " compressed bytes");
  } else {
    Fail(path, data_line,
         "field 'DATA': unsupported encoding " + ::graspeval::internal::Quoted(data_kind));
  }

  Cloud cloud;
  cloud.points.resize(3, Eigen::Index(n));
  if (has_normals) {
    cloud.normals.resize(3, Eigen::Index(n));
    cloud.curvature = Eigen::VectorXd::Constant(Eigen::Index(n), std::numeric_limits<double>::quiet_NaN());
  }
  if (frgb >= 0) cloud.colors.resize(3, Eigen::Index(n));
  auto set_color = [&cloud](std::uint64_t i, std::uint32_t packed) {
    cloud.colors(0, Eigen::Index(i)) = std::uint8_t((packed >> 16) & 0xff);
    cloud.colors(1, Eigen::Index(i)) = std::uint8_t((packed >> 8) & 0xff);
    cloud.colors(2, Eigen::Index(i)) = std::uint8_t(packed & 0xff);
  };
  if (height > 1) {
    cloud.width = int(width);
    cloud.height = int(height);
  }
  cloud.viewpoint = viewpoint;

  if (data_kind == "ascii") {
    // Value index (in the token sequence) of each wanted field.
    std::vector<long> value_index(fields.size());
    long acc = 0;
    for (std::size_t f = 0; f < fields.size(); ++f) { value_index[f] = acc; acc += fields[f].count; }
    struct Want {
      long token;
      int row;
      int target;
    };  // target 0 points, 1 normals, 2 curvature, 3 colour
    std::vector<Want> wants = {{value_index[fx], 0, 0}, {value_index[fy], 1, 0}, {value_index[fz], 2, 0}};
    if (has_normals) {
      wants.push_back({value_index[fnx], 0, 1});
      wants.push_back({value_index[fny], 1, 1});
      wants.push_back({value_index[fnz], 2, 1});
      if (fc >= 0) wants.push_back({value_index[fc], 0, 2});
    }
    if (frgb >= 0) wants.push_back({value_index[frgb], 0, 3});
    const bool rgb_is_float = frgb >= 0 && fields[std::size_t(frgb)].type == 'F';
    std::sort(wants.begin(), wants.end(), [](const Want& a, const Want& b) { return a.token < b.token; });
    std::size_t p = data_start;
    long ln = data_line;
    std::uint64_t i = 0;
    while (i < n) {
      if (p >= bytes.size()) Fail(path, ln, "truncated: " + std::to_string(i) + " of " + std::to_string(n) + " points");
      const std::size_t eol = std::min(bytes.find('\n', p), bytes.size());
      ++ln;
      const char* s = bytes.data() + p;
      const char* e = bytes.data() + eol;
      p = eol + 1;
      long tok = 0;
      std::size_t w = 0;
      const char* c = s;
      while (true) {
        while (c < e && (*c == ' ' || *c == '\t' || *c == '\r')) ++c;
        if (c >= e) break;
        const char* t0 = c;
        while (c < e && *c != ' ' && *c != '\t' && *c != '\r') ++c;
        if (w < wants.size() && wants[w].token == tok && wants[w].target == 3) {
          // The float's bits are the colour: read them exactly (an rgba with
          // alpha 255 is a NaN pattern as a float, written "nan" by some tools).
          std::uint32_t packed = 0;
          if (rgb_is_float) {
            double v;
            if (internal::ParseDouble(t0, c, &v) && std::isfinite(v)) {
              const float fv = float(v);
              std::memcpy(&packed, &fv, 4);
            }
          } else {
            long long u = 0;
            auto [ptr, ec] = std::from_chars(t0, c, u);
            if (ec != std::errc() || ptr != c || u > 0xffffffffLL || u < -0x80000000LL ||
                (u < 0 && fields[std::size_t(frgb)].type == 'U'))
              Fail(path, ln,
                   "field '" + fields[std::size_t(frgb)].name + "': not a packed colour: " +
                       ::graspeval::internal::Quoted(std::string_view(t0, c - t0)));
            packed = std::uint32_t(u);
          }
          set_color(i, packed);
          ++w;
        } else if (w < wants.size() && wants[w].token == tok) {
          double v;
          if (!internal::ParseDouble(t0, c, &v))
            Fail(path, ln,
                 "not a number: " + ::graspeval::internal::Quoted(std::string_view(t0, c - t0)));
          while (w < wants.size() && wants[w].token == tok) {
            const Want& wt = wants[w];
            if (wt.target == 0) cloud.points(wt.row, Eigen::Index(i)) = v;
            else if (wt.target == 1) cloud.normals(wt.row, Eigen::Index(i)) = v;
            else cloud.curvature[Eigen::Index(i)] = v;
            ++w;
          }
        }
        ++tok;
      }
      if (tok == 0) continue;  // blank line
      if (tok != num_values)
        Fail(path, ln, "expected " + std::to_string(num_values) + " values, found " + std::to_string(tok));
      ++i;
    }
    DropPlaceholderColors(&cloud);
    return cloud;
  }

  std::vector<std::uint8_t> decompressed;
  const std::uint8_t* data = reinterpret_cast<const std::uint8_t*>(bytes.data()) + data_start;
  const bool soa = data_kind == "binary_compressed";
  if (soa) {
    std::uint32_t sz[2];
    std::memcpy(sz, data, 8);
    decompressed.resize(sz[1]);
    try {
      LzfDecompress(data + 8, sz[0], decompressed.data(), decompressed.size());
    } catch (const std::invalid_argument& e) {
      Fail(path, data_line, std::string("binary_compressed data corrupt: ") + e.what());
    }
    data = decompressed.data();
  }
  // Where field f's value of point i lies: base + i * stride.
  struct Column {
    const std::uint8_t* base = nullptr;
    std::uint64_t stride = 0;
    char type = 'F';
    int size = 4;
  };
  auto column = [&](int f) {
    const PcdField& fd = fields[std::size_t(f)];
    Column c;
    c.base = soa ? data + n * fd.offset : data + fd.offset;
    c.stride = soa ? std::uint64_t(fd.size) * std::uint64_t(fd.count) : point_bytes;
    c.type = fd.type;
    c.size = fd.size;
    return c;
  };
  auto read = [](const Column& c, std::uint64_t i) { return ReadScalar(c.base + i * c.stride, c.type, c.size); };
  const Column xyz[3] = {column(fx), column(fy), column(fz)};
  Column nxyz[3], curvature, rgb;
  if (has_normals) {
    for (int r = 0; r < 3; ++r) nxyz[r] = column(r == 0 ? fnx : r == 1 ? fny : fnz);
    if (fc >= 0) curvature = column(fc);
  }
  if (frgb >= 0) rgb = column(frgb);
  for (std::uint64_t i = 0; i < n; ++i) {
    for (int r = 0; r < 3; ++r) cloud.points(r, Eigen::Index(i)) = read(xyz[r], i);
    if (has_normals) {
      for (int r = 0; r < 3; ++r) cloud.normals(r, Eigen::Index(i)) = read(nxyz[r], i);
      if (fc >= 0) cloud.curvature[Eigen::Index(i)] = read(curvature, i);
    }
    if (frgb >= 0) {
      std::uint32_t packed;
      std::memcpy(&packed, rgb.base + i * rgb.stride, 4);
      set_color(i, packed);
    }
  }
  DropPlaceholderColors(&cloud);
  return cloud;
}

void WritePcd(const Cloud& cloud, const std::string& path, PcdEncoding encoding) {
  const Eigen::Index n = cloud.size();
  const bool normals = cloud.has_normals();
  const bool curv = normals && cloud.curvature.size() == n;
  const int nf = normals ? 7 : 3;
  std::ostringstream h;
  h << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n";
  h << (normals ? "FIELDS x y z normal_x normal_y normal_z curvature\nSIZE 4 4 4 4 4 4 4\nTYPE F F F F F F F\nCOUNT 1 1 1 1 1 1 1\n"
                : "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n");
  const bool org = cloud.organized();
  h << "WIDTH " << (org ? Eigen::Index(cloud.width) : n) << "\nHEIGHT " << (org ? cloud.height : 1) << "\n";
  const Eigen::Vector3d vp = cloud.viewpoint.value_or(Eigen::Vector3d::Zero());
  h.precision(9);
  h << "VIEWPOINT " << vp.x() << " " << vp.y() << " " << vp.z() << " 1 0 0 0\nPOINTS " << n << "\n";
  const float nan = std::numeric_limits<float>::quiet_NaN();
  auto value = [&](Eigen::Index i, int f) -> float {
    if (f < 3) return float(cloud.points(f, i));
    if (f < 6) return float(cloud.normals(f - 3, i));
    return curv ? float(cloud.curvature[i]) : nan;
  };
  std::string out;
  if (encoding == PcdEncoding::kAscii) {
    h << "DATA ascii\n";
    out = h.str();
    out.reserve(out.size() + std::size_t(n) * std::size_t(nf) * 12);
    char buf[64];
    for (Eigen::Index i = 0; i < n; ++i) {
      for (int f = 0; f < nf; ++f) {
        const float v = value(i, f);
        const int len = std::isnan(v) ? std::snprintf(buf, sizeof buf, "nan") : std::snprintf(buf, sizeof buf, "%.9g", double(v));
        out.append(buf, std::size_t(len));
        out.push_back(f + 1 == nf ? '\n' : ' ');
      }
    }
  } else if (encoding == PcdEncoding::kBinary) {
    h << "DATA binary\n";
    out = h.str();
    const std::size_t start = out.size();
    out.resize(start + std::size_t(n) * std::size_t(nf) * 4);
    char* p = out.data() + start;
    for (Eigen::Index i = 0; i < n; ++i)
      for (int f = 0; f < nf; ++f) {
        const float v = value(i, f);
        std::memcpy(p, &v, 4);
        p += 4;
      }
  } else {
    h << "DATA binary_compressed\n";
    out = h.str();
    // Field-major layout, LZF-framed as literal runs only (valid LZF, no gain):
    // simple and exact; the readers decompress it like any other LZF stream.
    std::vector<std::uint8_t> raw(std::size_t(n) * std::size_t(nf) * 4);
    for (int f = 0; f < nf; ++f)
      for (Eigen::Index i = 0; i < n; ++i) {
        const float v = value(i, f);
        std::memcpy(raw.data() + (std::size_t(f) * std::size_t(n) + std::size_t(i)) * 4, &v, 4);
      }
    std::string lzf;
    lzf.reserve(raw.size() + raw.size() / 32 + 1);
    for (std::size_t k = 0; k < raw.size(); k += 32) {
      const std::size_t len = std::min<std::size_t>(32, raw.size() - k);
      lzf.push_back(char(len - 1));
      lzf.append(reinterpret_cast<const char*>(raw.data() + k), len);
    }
    const std::uint32_t sz[2] = {std::uint32_t(lzf.size()), std::uint32_t(raw.size())};
    out.append(reinterpret_cast<const char*>(sz), 8);
    out += lzf;
  }
  internal::WriteFileAtomically(path, out);
}

}  // namespace graspeval::perception
