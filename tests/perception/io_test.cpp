// Readers and writers: round trips, known answers, and bad input (library
// and command line).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>

#include "graspeval/perception/perception.hpp"
#include "perception/lzf.hpp"
#include "perception/shapes.hpp"
#include "test_util.hpp"
#include "util/printable.hpp"

namespace graspeval::perception {
namespace {

using test::ErrorOf;
using test::TmpPath;
using test::WriteFile;

Cloud RandomCloud(int n, bool normals, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Cloud c;
  c.points.resize(3, n);
  for (int i = 0; i < n; ++i) c.points.col(i) << u(rng), u(rng), 2 + u(rng);
  if (normals) {
    c.normals = Eigen::Matrix3Xd::Random(3, n).colwise().normalized();
    c.curvature = (Eigen::VectorXd::Random(n).array().abs() * 0.3).matrix();
  }
  return c;
}

// Writes `text` to `path` and reads it back as a mesh.
Mesh ReadMeshText(const std::string& path, const std::string& text) {
  WriteFile(path, text);
  return ReadMesh(path);
}

void ExpectSameCloud(const Cloud& a, const Cloud& b, double tol) {
  ASSERT_EQ(a.size(), b.size());
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    for (int r = 0; r < 3; ++r) {
      const double x = a.points(r, i), y = b.points(r, i);
      if (std::isnan(x)) { ASSERT_TRUE(std::isnan(y)) << i; continue; }
      ASSERT_NEAR(x, y, tol) << i;
    }
  }
}

TEST(Pcd, RoundTripAllEncodings) {
  Cloud c = RandomCloud(500, true);
  c.width = 25;
  c.height = 20;
  c.points.col(7).setConstant(std::nan(""));
  c.normals.col(9).setConstant(std::nan(""));
  c.viewpoint = Eigen::Vector3d(0.1, -0.2, 0.3);
  for (auto enc : {PcdEncoding::kAscii, PcdEncoding::kBinary, PcdEncoding::kBinaryCompressed}) {
    const std::string path = TmpPath("roundtrip_" + std::to_string(int(enc)) + ".pcd");
    WritePcd(c, path, enc);
    const Cloud r = ReadPcd(path);
    ExpectSameCloud(c, r, 1e-6);
    EXPECT_EQ(r.width, 25);
    EXPECT_EQ(r.height, 20);
    ASSERT_TRUE(r.has_normals());
    EXPECT_TRUE(std::isnan(r.normals(0, 9)));
    EXPECT_NEAR(r.normals(1, 10), c.normals(1, 10), 1e-6);
    EXPECT_NEAR(r.curvature[11], c.curvature[11], 1e-6);
    ASSERT_TRUE(r.viewpoint.has_value());
    EXPECT_NEAR((*r.viewpoint - *c.viewpoint).norm(), 0, 1e-6);
  }
}

TEST(Pcd, ReadsMixedFieldLayouts) {
  // Extra fields of every type before and after x y z; an array field; CRLF ends.
  const std::string path = TmpPath("mixed.pcd");
  WriteFile(path,
            "# comment\r\nVERSION 0.7\r\nFIELDS rgb x y z _ label\r\nSIZE 4 8 8 8 1 2\r\nTYPE U F F F U I\r\n"
            "COUNT 1 1 1 1 3 1\r\nWIDTH 2\r\nHEIGHT 1\r\nPOINTS 2\r\nDATA ascii\r\n"
            "123 1.5 -2 3e-1 0 0 0 -4\r\n0 nan nan nan 1 2 3 5\r\n");
  const Cloud c = ReadPcd(path);
  ASSERT_EQ(c.size(), 2);
  EXPECT_DOUBLE_EQ(c.points(0, 0), 1.5);
  EXPECT_DOUBLE_EQ(c.points(1, 0), -2);
  EXPECT_DOUBLE_EQ(c.points(2, 0), 0.3);
  EXPECT_TRUE(std::isnan(c.points(0, 1)));
  EXPECT_FALSE(c.organized());
  EXPECT_FALSE(c.viewpoint.has_value());

  // Binary with doubles and a leading uint8 field.
  std::string bin = "VERSION 0.7\nFIELDS i x y z\nSIZE 1 8 8 8\nTYPE U F F F\nCOUNT 1 1 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary\n";
  const double xyz[3] = {0.25, 0.5, 0.75};
  bin.push_back('\x07');
  bin.append(reinterpret_cast<const char*>(xyz), 24);
  WriteFile(path, bin);
  const Cloud b = ReadPcd(path);
  EXPECT_DOUBLE_EQ(b.points(2, 0), 0.75);
}

TEST(Lzf, KnownAnswers) {
  // "abc" literal, then a back reference of 3 at distance 3, then an
  // overlapping reference of 5 at distance 1 (run of 'c').
  const std::uint8_t in[] = {2, 'a', 'b', 'c', (1 << 5) | 0, 2, (3 << 5) | 0, 0};
  std::uint8_t out[11];
  LzfDecompress(in, sizeof in, out, sizeof out);
  EXPECT_EQ(std::string(reinterpret_cast<char*>(out), 11), "abcabcccccc");
  // Long match: ctrl length 7 + extra byte.
  const std::uint8_t in2[] = {0, 'x', (7 << 5) | 0, 3, 0};
  std::uint8_t out2[13];
  LzfDecompress(in2, sizeof in2, out2, sizeof out2);
  EXPECT_EQ(std::string(reinterpret_cast<char*>(out2), 13), std::string(13, 'x'));
  // Corrupt streams.
  const std::uint8_t before_start[] = {0, 'x', (1 << 5) | 0, 5};
  EXPECT_THROW(LzfDecompress(before_start, sizeof before_start, out, 4), std::invalid_argument);
  const std::uint8_t short_literal[] = {5, 'a'};
  EXPECT_THROW(LzfDecompress(short_literal, sizeof short_literal, out, 6), std::invalid_argument);
  EXPECT_THROW(LzfDecompress(in, sizeof in, out, 10), std::invalid_argument);  // declared too small
  std::uint8_t big[12];
  EXPECT_THROW(LzfDecompress(in, sizeof in, big, 12), std::invalid_argument);  // declared too large
}

TEST(Ply, RoundTripWithNormalsAndColors) {
  Cloud c = RandomCloud(300, true, 2);
  Eigen::Matrix<std::uint8_t, 3, Eigen::Dynamic> rgb(3, 300);
  rgb.setConstant(200);
  const std::string path = TmpPath("roundtrip.ply");
  WritePly(c, path, &rgb);
  const Cloud r = ReadPlyCloud(path);
  ExpectSameCloud(c, r, 1e-6);
  ASSERT_TRUE(r.has_normals());
  EXPECT_NEAR((r.normals - c.normals).cwiseAbs().maxCoeff(), 0, 1e-6);
}

TEST(Ply, AsciiAndBigEndianMeshes) {
  const std::string a = TmpPath("quad.ply");
  const Mesh m = ReadMeshText(a, "ply\nformat ascii 1.0\ncomment x\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
                               "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                               "0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n");
  EXPECT_EQ(m.num_vertices(), 4);
  ASSERT_EQ(m.num_triangles(), 2);
  EXPECT_EQ(m.triangles(2, 1), 3);
  std::string be = "ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty double x\nproperty double y\nproperty double z\nend_header\n";
  for (double v : {1.0, 2.0, -3.0}) {
    unsigned char b[8];
    std::memcpy(b, &v, 8);
    for (int i = 7; i >= 0; --i) be.push_back(char(b[i]));
  }
  WriteFile(a, be);
  const Cloud c = ReadPlyCloud(a);
  ASSERT_EQ(c.size(), 1);
  EXPECT_DOUBLE_EQ(c.points(2, 0), -3.0);
}

TEST(Text, XyzCommentsBlankLinesAndErrors) {
  const std::string p = TmpPath("pts.xyz");
  WriteFile(p, "# header\n\n1 2 3 0 0 1\n4,5,6,0,1,0  # trailing\n\t7 8 9 1 0 0\n");
  const Cloud c = ReadXyz(p);
  ASSERT_EQ(c.size(), 3);
  EXPECT_TRUE(c.has_normals());
  EXPECT_DOUBLE_EQ(c.points(1, 1), 5);
  WriteFile(p, "1 2 3\n4 5 6\n7 8\n");
  try {
    ReadXyz(p);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(p + ":3:"), std::string::npos) << e.what();
  }
  WriteFile(p, "1 2 3\n4 x 6\n");
  EXPECT_THROW(ReadXyz(p), std::invalid_argument);
}

TEST(Obj, PolygonsNegativeIndicesAndSlashForms) {
  const std::string p = TmpPath("m.obj");
  const Mesh m = ReadMeshText(p, "# obj\nmtllib x.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n"
                               "g a\nf 1/1/1 2/1/1 3/1/1 4/1/1\nf -4//1 -2//1 -1//1\n");
  EXPECT_EQ(m.num_vertices(), 4);
  ASSERT_EQ(m.num_triangles(), 3);
  EXPECT_EQ(m.triangles.col(2), Eigen::Vector3i(0, 2, 3));
  WriteFile(p, "v 0 0 0\nv 1 0 0\nf 1 2 9\n");
  try {
    ReadMesh(p);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(":3:"), std::string::npos) << e.what();
  }
}

TEST(Stl, AsciiAndBinaryWelded) {
  const std::string a = TmpPath("t.stl");
  const Mesh m = ReadMeshText(a, "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n"
                               "facet normal 0 0 1\nouter loop\nvertex 1 0 0\nvertex 1 1 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n");
  EXPECT_EQ(m.num_triangles(), 2);
  EXPECT_EQ(m.num_vertices(), 4);
  std::string bin(80, ' ');
  const std::uint32_t n = 1;
  bin.append(reinterpret_cast<const char*>(&n), 4);
  const float tri[12] = {0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 2, 0};
  bin.append(reinterpret_cast<const char*>(tri), 48);
  bin.append(2, '\0');
  WriteFile(a, bin);
  const Mesh b = ReadMesh(a);
  ASSERT_EQ(b.num_triangles(), 1);
  EXPECT_DOUBLE_EQ(b.vertices(0, b.triangles(1, 0)), 2.0);
  WriteFile(a, bin.substr(0, bin.size() - 10));
  EXPECT_THROW(ReadMesh(a), std::invalid_argument);
}

TEST(Depth, BackProjectionKnownAnswer) {
  DepthImage d(2, 3);
  d << 1000, 0, 2000, std::nanf(""), 500, 1500;
  CameraIntrinsics k;
  k.width = 3; k.height = 2; k.fx = 100; k.fy = 200; k.cx = 1; k.cy = 0.5; k.depth_scale_m_per_unit = 1e-3;
  const Cloud c = DepthToCloud(d, k);
  EXPECT_TRUE(c.organized());
  EXPECT_NEAR(c.points(0, 0), (0 - 1) * 1.0 / 100, 1e-12);
  EXPECT_NEAR(c.points(1, 0), (0 - 0.5) * 1.0 / 200, 1e-12);
  EXPECT_TRUE(std::isnan(c.points(0, 1)));
  EXPECT_TRUE(std::isnan(c.points(2, 3)));
  EXPECT_NEAR(c.points(0, 5), (2 - 1) * 1.5 / 100, 1e-12);
  EXPECT_NEAR(c.points(1, 5), (1 - 0.5) * 1.5 / 200, 1e-12);
  k.width = 4;
  EXPECT_THROW(DepthToCloud(d, k), std::invalid_argument);
  k.width = 3;
  k.fx = 0;
  EXPECT_THROW(DepthToCloud(d, k), std::invalid_argument);
}

// ---- Bad input: the library throws, nothing absurd is allocated. ----

std::string PcdHeader(const std::string& data, long w, long h, long points) {
  return "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " + std::to_string(w) + "\nHEIGHT " +
         std::to_string(h) + "\nPOINTS " + std::to_string(points) + "\nDATA " + data + "\n";
}

TEST(BadInput, PcdTruncatedGarbageAndAbsurd) {
  const std::string p = TmpPath("bad.pcd");
  WriteFile(p, PcdHeader("binary", 100, 1, 100) + std::string(600, '\0'));  // needs 1200 bytes
  EXPECT_NE(ErrorOf([&] { ReadPcd(p); }).find("truncated"), std::string::npos);
  WriteFile(p, PcdHeader("binary", 100000, 30000, 3000000000L) + std::string(64, '\0'));
  EXPECT_NE(ErrorOf([&] { ReadPcd(p); }).find("POINTS"), std::string::npos);
  WriteFile(p, PcdHeader("ascii", 100000, 30000, 3000000000L) + "1 2 3\n");
  EXPECT_NE(ErrorOf([&] { ReadPcd(p); }), "");
  WriteFile(p, PcdHeader("ascii", 3, 1, 3) + "1 2 3\n4 5 6\n");
  EXPECT_NE(ErrorOf([&] { ReadPcd(p); }).find("truncated"), std::string::npos);
  WriteFile(p, PcdHeader("ascii", 2, 1, 2) + "1 2 3\n4 five 6\n");
  EXPECT_NE(ErrorOf([&] { ReadPcd(p); }).find(":11:"), std::string::npos);
  WriteFile(p, PcdHeader("ascii", 2, 1, 5) + "1 2 3\n4 5 6\n");
  EXPECT_NE(ErrorOf([&] { ReadPcd(p); }).find("POINTS"), std::string::npos);
  // binary_compressed declaring a huge uncompressed size from a few bytes.
  std::string bc = PcdHeader("binary_compressed", 100000000, 1, 100000000);
  const std::uint32_t sz[2] = {4, 1200000000u};
  bc.append(reinterpret_cast<const char*>(sz), 8);
  bc.append("\x03""abcd");
  WriteFile(p, bc);
  EXPECT_NE(ErrorOf([&] { ReadPcd(p); }), "");
  // Inconsistent SIZE/TYPE/COUNT.
  WriteFile(p, "FIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3\n");
  EXPECT_NE(ErrorOf([&] { ReadPcd(p); }).find("SIZE"), std::string::npos);
  WriteFile(p, "FIELDS a b c\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3\n");
  EXPECT_NE(ErrorOf([&] { ReadPcd(p); }).find("x, y and z"), std::string::npos);
  std::string garbage(4096, '\0');
  std::mt19937 rng(9);
  for (char& ch : garbage) ch = char(rng());
  WriteFile(p, garbage);
  EXPECT_NE(ErrorOf([&] { ReadPcd(p); }), "");
  EXPECT_NE(ErrorOf([&] { ReadPcd(TmpPath("does_not_exist.pcd")); }).find("cannot open"), std::string::npos);
}

TEST(Printable, KeepsUtf8EscapesTheRestAndCuts) {
  using graspeval::internal::Printable;
  using graspeval::internal::Quoted;
  EXPECT_EQ(Printable("plain ascii, 1.5e-3"), "plain ascii, 1.5e-3");
  const std::string utf8 =
      "caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x99\x82";  // two-, three-, four-byte forms
  EXPECT_EQ(Printable(utf8), utf8);
  EXPECT_EQ(Printable("a\nb\x01\x7f"), "a\\x0Ab\\x01\\x7F");
  EXPECT_EQ(Printable("caf\xe9"), "caf\\xE9");                       // Latin-1
  EXPECT_EQ(Printable("\xc1\x81"), "\\xC1\\x81");                    // overlong two-byte form
  EXPECT_EQ(Printable("\xe0\x80\x80"), "\\xE0\\x80\\x80");           // overlong three-byte form
  EXPECT_EQ(Printable("\xed\xa0\x80"), "\\xED\\xA0\\x80");           // UTF-16 surrogate
  EXPECT_EQ(Printable("\xf4\x90\x80\x80"), "\\xF4\\x90\\x80\\x80");  // beyond U+10FFFF
  EXPECT_EQ(Printable("\xc2\x85"), "\\xC2\\x85");                    // C1 control
  EXPECT_EQ(Printable("ab\xc3"), "ab\\xC3");                         // cut inside a sequence
  EXPECT_EQ(Printable(std::string(50, 'a'), 10), std::string(10, 'a') + "...");
  EXPECT_EQ(Quoted("tok"), "'tok'");
}

// Whatever a file holds, the message quoting it is one bounded line of
// printable UTF-8 (so that it can go into a batch's JSON summary).
TEST(BadInput, MessagesQuotingBinaryDataStayPrintable) {
  std::mt19937 rng(5);
  std::string binary(100000, 'x');
  for (char& ch : binary) {
    const int v = int(rng() % 200);
    ch = char(v < 8 ? v + 1 : 0x80 + (v - 8) % 128);  // no whitespace: one token of 100 kB
  }
  const std::string pcd = TmpPath("binary_line.pcd"), ply = TmpPath("binary_line.ply"),
                    xyz = TmpPath("binary_line.xyz");
  WriteFile(pcd, binary + "\n");
  WriteFile(ply,
            "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
            "property float z\nend_header\n1 2 " +
                binary + "\n");
  WriteFile(xyz, "1 2 3\n4 " + binary + " 6\n");
  const std::pair<std::string, std::string> cases[] = {
      {ErrorOf([&] { ReadPcd(pcd); }), pcd + ":1:"},
      {ErrorOf([&] { ReadPlyCloud(ply); }), ply + ":8:"},
      {ErrorOf([&] { ReadCloud(xyz); }), xyz + ":2:"}};
  for (const auto& [e, where] : cases) {
    EXPECT_NE(e.find(where), std::string::npos) << e;
    EXPECT_EQ(graspeval::internal::Printable(e, e.size() + 1), e) << "not printable: " << e;
    EXPECT_LT(e.size(), where.size() + 200) << e;
  }
  EXPECT_NE(cases[0].first.find("not a PCD file"), std::string::npos) << cases[0].first;
}

TEST(BadInput, PcdCorruptCompressedData) {
  Cloud c = RandomCloud(200, false);
  const std::string p = TmpPath("corrupt_bc.pcd");
  WritePcd(c, p, PcdEncoding::kBinaryCompressed);
  std::string bytes = test::ReadFile(p);
  WriteFile(p, bytes.substr(0, bytes.size() - 100));
  EXPECT_NE(ErrorOf([&] { ReadPcd(p); }).find("truncated"), std::string::npos);
  bytes[bytes.find("DATA binary_compressed\n") + 23 + 8] = char(0xE0);  // a back reference at the start
  WriteFile(p, bytes);
  EXPECT_NE(ErrorOf([&] { ReadPcd(p); }).find("corrupt"), std::string::npos);
}

TEST(BadInput, PlyTruncatedAndAbsurd) {
  const std::string p = TmpPath("bad.ply");
  const std::string head = "ply\nformat binary_little_endian 1.0\nelement vertex 1000\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  WriteFile(p, head + std::string(100, '\0'));
  EXPECT_NE(ErrorOf([&] { ReadPlyCloud(p); }), "");
  WriteFile(p, "ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n");
  EXPECT_NE(ErrorOf([&] { ReadPlyCloud(p); }).find("cannot fit"), std::string::npos);
  WriteFile(p, "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n");
  EXPECT_NE(ErrorOf([&] { ReadPlyCloud(p); }).find("truncated"), std::string::npos);
  WriteFile(p, "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n");
  EXPECT_NE(ErrorOf([&] { ReadPlyCloud(p); }), "");
  WriteFile(p, "solid nope\n");
  EXPECT_NE(ErrorOf([&] { ReadPlyCloud(p); }).find("not a PLY"), std::string::npos);
}

TEST(BadInput, DepthAndIntrinsics) {
  const std::string png = TmpPath("broken.png");
  WriteFile(png, std::string("\x89PNG\r\n\x1a\n", 8) + std::string("\0\0\0\rIHDR\0\0\x02\x80\0\0\x01\xe0\x10\0\0\0\0garbage", 28));
  EXPECT_NE(ErrorOf([&] { ReadDepthImage(png); }).find(png), std::string::npos);
  const std::string huge = TmpPath("huge.png");
  WriteFile(huge, std::string("\x89PNG\r\n\x1a\n", 8) + std::string("\0\0\0\rIHDR\x7f\0\0\0\x7f\0\0\0\x10\0\0\0\0", 21));
  EXPECT_NE(ErrorOf([&] { ReadDepthImage(huge); }).find("absurd"), std::string::npos);
  const std::string json = TmpPath("k.json");
  WriteFile(json, R"({"width": 640, "height": 480, "fx": 0, "fy": 525, "cx": 320, "cy": 240, "depth_scale_m_per_unit": 0.001})");
  EXPECT_NE(ErrorOf([&] { ReadIntrinsicsJson(json); }).find("field 'fx'"), std::string::npos);
  WriteFile(json, R"({"width": 640, "height": 480, "fx": 525, "fy": -1, "cx": 320, "cy": 240, "depth_scale_m_per_unit": 0.001})");
  EXPECT_NE(ErrorOf([&] { ReadIntrinsicsJson(json); }).find("field 'fy'"), std::string::npos);
  WriteFile(json, R"({"width": 640, "height": 480, "fx": 525, "fy": 525, "cx": 320, "cy": 240, "depth_scale_m_per_unit": 0})");
  EXPECT_NE(ErrorOf([&] { ReadIntrinsicsJson(json); }).find("depth_scale_m_per_unit"), std::string::npos);
  WriteFile(json, R"({"width": 640, "height": 480, "fx": 525})");
  EXPECT_NE(ErrorOf([&] { ReadIntrinsicsJson(json); }).find("missing"), std::string::npos);
  WriteFile(json, "{not json");
  EXPECT_NE(ErrorOf([&] { ReadIntrinsicsJson(json); }).find(json), std::string::npos);
  WriteFile(json, R"({"width": 640, "height": 480, "fx": 1e999, "fy": 525, "cx": 320, "cy": 240, "depth_scale_m_per_unit": 0.001})");
  EXPECT_NE(ErrorOf([&] { ReadIntrinsicsJson(json); }).find(json + ": malformed JSON"), std::string::npos);
}

// Every reader and writer throws the one file error, with its parts.
TEST(BadInput, FileErrorsAreIoErrorsWithFileLineAndField) {
  const std::string xyz = TmpPath("bad_line.xyz");
  WriteFile(xyz, "0 0 1\n0 0 1\n0 zero 1\n");
  try {
    ReadCloud(xyz);
    FAIL() << "no error";
  } catch (const IoError& e) {
    EXPECT_EQ(e.file(), xyz);
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(std::string(e.what()).rfind(xyz + ":3: ", 0), 0u) << e.what();
  }
  const std::string json = TmpPath("k_field.json");
  WriteFile(json, R"({"width": 640, "height": 480, "fx": 0, "fy": 525, "cx": 320, "cy": 240, "depth_scale_m_per_unit": 0.001})");
  try {
    ReadIntrinsicsJson(json);
    FAIL() << "no error";
  } catch (const IoError& e) {
    EXPECT_EQ(e.file(), json);
    EXPECT_EQ(e.field(), "fx");
  }
  EXPECT_THROW(ReadCloud(TmpPath("no_such_cloud.pcd")), IoError);
  EXPECT_THROW(WritePly(test::Sphere(10, 0.05, Eigen::Vector3d(0, 0, 0.5), 0).cloud, TmpPath("no_such_dir/x.ply")), IoError);
}

// Intrinsics are parsed by the strict JSON reader: a repeated key is an error
// (it would otherwise silently keep the last value), syntax errors name the
// line, and keys it does not know (a "source" note, distortion) are allowed.
TEST(BadInput, IntrinsicsJsonIsReadStrictly) {
  const std::string json = TmpPath("k_strict.json");
  WriteFile(json, "{\"width\": 640, \"height\": 480, \"fx\": 525, \"fy\": 525,\n \"cx\": 320, \"cy\": 240,\n"
                  " \"fx\": 600, \"depth_scale_m_per_unit\": 0.001}");
  EXPECT_NE(ErrorOf([&] { ReadIntrinsicsJson(json); }).find(json + ": duplicate key 'fx'"), std::string::npos);
  WriteFile(json, "{\"width\": 640,\n \"height\": 480,\n \"fx\" 525}");
  EXPECT_NE(ErrorOf([&] { ReadIntrinsicsJson(json); }).find(json + ":3: malformed JSON"), std::string::npos);
  WriteFile(json, R"({"width": 640, "height": 480, "fx": 525, "fy": 525, "cx": 320, "cy": 240,
                      "depth_scale_m_per_unit": 0.001, "source": "a note", "distortion": [0.1, 0.0]})");
  const CameraIntrinsics k = ReadIntrinsicsJson(json);
  EXPECT_EQ(k.width, 640);
  EXPECT_DOUBLE_EQ(k.fx, 525.0);
}

#ifdef GRASPEVAL_CLI
TEST(Cli, NormalsWritesOrganizedPcdWithOutwardNormals) {
  Cloud c = test::Sphere(2000, 0.05, Eigen::Vector3d(0, 0, 0.5), 0).cloud;
  const std::string in = TmpPath("cli_sphere.ply");
  WritePly(c, in);
  const std::string out = TmpPath("cli_sphere_normals.pcd");
  std::remove(out.c_str());
  auto r = test::RunCli("normals " + in + " -o " + out + " --viewpoint 0,0,0.5 --k 20");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Cloud n = ReadPcd(out);
  ASSERT_EQ(n.size(), 2000);
  ASSERT_TRUE(n.has_normals());
  for (Eigen::Index i = 0; i < n.size(); ++i)
    ASSERT_GT(n.normals.col(i).dot(n.points.col(i) - Eigen::Vector3d(0, 0, 0.5)), 0) << i;
  EXPECT_NE(test::ReadFile(out).find("FIELDS x y z normal_x normal_y normal_z curvature"), std::string::npos);
  r = test::RunCli("normals --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("metres"), std::string::npos);
}

TEST(Cli, BadInputExitsTwoWithOneLineAndNoOutput) {
  const std::string out = TmpPath("cli_bad_out.pcd");
  const std::string bad = TmpPath("cli_bad.pcd");
  WriteFile(bad, PcdHeader("binary", 100000, 30000, 3000000000L) + std::string(64, '\0'));
  std::remove(out.c_str());
  auto r = test::RunCli("normals " + bad + " -o " + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(test::LineCount(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(bad), std::string::npos) << r.err;
  EXPECT_FALSE(test::FileExists(out));
  // An existing output stays untouched on failure.
  WriteFile(out, "previous");
  const std::string png = TmpPath("cli_broken.png"), json = TmpPath("cli_k.json");
  WriteFile(png, "not a png at all");
  WriteFile(json, R"({"width": 640, "height": 480, "fx": 525, "fy": 525, "cx": 320, "cy": 240, "depth_scale_m_per_unit": 0.001})");
  r = test::RunCli("normals --depth " + png + " --intrinsics " + json + " -o " + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(png), std::string::npos) << r.err;
  EXPECT_EQ(test::ReadFile(out), "previous");
  WriteFile(json, R"({"width": 640, "height": 480, "fx": -5, "fy": 525, "cx": 320, "cy": 240, "depth_scale_m_per_unit": 0.001})");
  r = test::RunCli("normals --depth " + png + " --intrinsics " + json + " -o " + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("fx"), std::string::npos) << r.err;
  const std::string ply = TmpPath("cli_trunc.ply");
  WriteFile(ply, "ply\nformat binary_little_endian 1.0\nelement vertex 1000\nproperty float x\nproperty float y\nproperty float z\nend_header\nabc");
  r = test::RunCli("normals " + ply + " -o " + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(ply), std::string::npos) << r.err;
  r = test::RunCli("normals " + ply + " -o " + out + " --k 10 --radius 0.01");
  EXPECT_EQ(r.exit_code, 2);
  r = test::RunCli("normals " + ply + " -o " + out + " --viewpoint 1,2");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(test::ReadFile(out), "previous");
}
#endif

}  // namespace
}  // namespace graspeval::perception
