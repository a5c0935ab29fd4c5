// Colours in the readers: PCD's packed rgb (float) and rgba (uint) fields in
// every encoding, PLY's red green blue (integer and float channels).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <random>

#include "graspeval/perception/perception.hpp"
#include "test_util.hpp"

namespace graspeval::perception {
namespace {

using test::TmpPath;
using test::WriteFile;

float PackedAsFloat(std::uint32_t packed) {
  float f;
  std::memcpy(&f, &packed, 4);
  return f;
}

std::string Bytes(const void* p, std::size_t n) {
  return std::string(static_cast<const char*>(p), n);
}

// Writes `text` to a temporary file `name` and reads it back as a cloud (the
// format from the name's extension).
Cloud ReadCloudText(const std::string& name, const std::string& text) {
  const std::string path = TmpPath(name);
  WriteFile(path, text);
  return ReadCloud(path);
}

// A PCD header of `n` points with the given FIELDS, SIZE and TYPE (COUNT 1
// each) and DATA `data`.
std::string PcdHeader(const std::string& fields, const std::string& sizes, const std::string& types, int n,
                      const std::string& data) {
  std::string count = "1";
  for (char ch : fields)
    if (ch == ' ') count += " 1";
  const std::string np = std::to_string(n);
  return "VERSION 0.7\nFIELDS " + fields + "\nSIZE " + sizes + "\nTYPE " + types + "\nCOUNT " + count +
         "\nWIDTH " + np + "\nHEIGHT 1\nPOINTS " + np + "\nDATA " + data + "\n";
}

// An ASCII PLY header of `n` vertices with float x, y, z and then `extra`
// property lines.
std::string PlyHeader(int n, const std::string& extra) {
  return "ply\nformat ascii 1.0\nelement vertex " + std::to_string(n) +
         "\nproperty float x\nproperty float y\nproperty float z\n" + extra + "end_header\n";
}

void ExpectColor(const Cloud& c, Eigen::Index i, int r, int g, int b) {
  ASSERT_TRUE(c.has_colors());
  EXPECT_EQ(int(c.colors(0, i)), r) << "point " << i;
  EXPECT_EQ(int(c.colors(1, i)), g) << "point " << i;
  EXPECT_EQ(int(c.colors(2, i)), b) << "point " << i;
}

TEST(PcdColors, AsciiPackedFloatRgb) {
  // PCL's PointXYZRGB: rgb is a float whose bits are 0x00RRGGBB.
  char line[160];
  std::string text = PcdHeader("x y z rgb", "4 4 4 4", "F F F F", 2, "ascii");
  std::snprintf(line, sizeof line, "0.1 0.2 0.5 %.9g\n", double(PackedAsFloat(0x00ff8040u)));
  text += line;
  std::snprintf(line, sizeof line, "0.3 0.2 0.5 %.9g\n", double(PackedAsFloat(0x000a141eu)));
  text += line;
  const Cloud c = ReadCloudText("rgb_ascii.pcd", text);
  ASSERT_EQ(c.size(), 2);
  ExpectColor(c, 0, 255, 128, 64);
  ExpectColor(c, 1, 10, 20, 30);
  EXPECT_DOUBLE_EQ(c.points(0, 1), 0.3);
}

TEST(PcdColors, BinaryRgbaUintWithAlphaAndOtherFields) {
  // rgba as an unsigned integer 0xAARRGGBB with alpha 255 (a NaN pattern as a
  // float): the bits are read as they are, whatever the alpha.
  std::string text = PcdHeader("x y z rgba label", "4 4 4 4 2", "F F F U U", 3, "binary");
  const std::uint32_t colors[3] = {0xff112233u, 0x80fefdfcu, 0x00000000u};
  for (int i = 0; i < 3; ++i) {
    const float xyz[3] = {0.01f * i, 0.0f, 0.4f};
    const std::uint16_t label = 7;
    text += Bytes(xyz, 12) + Bytes(&colors[i], 4) + Bytes(&label, 2);
  }
  const Cloud c = ReadCloudText("rgba_binary.pcd", text);
  ASSERT_EQ(c.size(), 3);
  ExpectColor(c, 0, 0x11, 0x22, 0x33);
  ExpectColor(c, 1, 0xfe, 0xfd, 0xfc);
  ExpectColor(c, 2, 0, 0, 0);
  EXPECT_FLOAT_EQ(float(c.points(0, 2)), 0.02f);
}

TEST(PcdColors, BinaryCompressedFloatRgbWithNanAlphaPattern) {
  // Field-major data in LZF literal runs; one colour with alpha 255 stored in
  // a float field (a NaN bit pattern that must survive).
  const int n = 4;
  const std::uint32_t packed[n] = {0xff0080ffu, 0x00102030u, 0x00ffffffu, 0xffa0b0c0u};
  std::string raw;
  for (int r = 0; r < 3; ++r)
    for (int i = 0; i < n; ++i) {
      const float v = r == 2 ? 0.5f : 0.01f * float(i + r);
      raw += Bytes(&v, 4);
    }
  for (int i = 0; i < n; ++i) raw += Bytes(&packed[i], 4);
  std::string lzf;
  for (std::size_t k = 0; k < raw.size(); k += 32) {
    const std::size_t len = std::min<std::size_t>(32, raw.size() - k);
    lzf.push_back(char(len - 1));
    lzf += raw.substr(k, len);
  }
  const std::uint32_t sizes[2] = {std::uint32_t(lzf.size()), std::uint32_t(raw.size())};
  const std::string text = PcdHeader("x y z rgb", "4 4 4 4", "F F F F", n, "binary_compressed") + Bytes(sizes, 8) + lzf;
  const Cloud c = ReadCloudText("rgb_compressed.pcd", text);
  ASSERT_EQ(c.size(), n);
  ExpectColor(c, 0, 0x00, 0x80, 0xff);
  ExpectColor(c, 1, 0x10, 0x20, 0x30);
  ExpectColor(c, 2, 0xff, 0xff, 0xff);
  ExpectColor(c, 3, 0xa0, 0xb0, 0xc0);
}

TEST(PcdColors, NoColourFieldLeavesColorsEmptyAndBadFieldIsAnError) {
  const std::string path = TmpPath("no_rgb.pcd");
  const Cloud c = ReadCloudText("no_rgb.pcd", PcdHeader("x y z", "4 4 4", "F F F", 1, "ascii") + "1 2 3\n");
  EXPECT_FALSE(c.has_colors());
  EXPECT_EQ(c.colors.cols(), 0);
  WriteFile(path, PcdHeader("x y z rgb", "4 4 4 2", "F F F U", 1, "ascii") + "1 2 3 4\n");
  try {
    ReadPcd(path);
    FAIL() << "a 2-byte rgb field is not a packed colour";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rgb"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadCloudText("no_rgb.pcd", PcdHeader("x y z rgba", "4 4 4 4", "F F F U", 1, "ascii") + "1 2 3 -5\n"),
               std::invalid_argument);
  // A signed field (some tools write rgb as I), and a field that is 0 on every
  // point, a placeholder: no colours.
  const std::string signed_rgb = PcdHeader("x y z rgb", "4 4 4 4", "F F F I", 2, "ascii");
  const Cloud s = ReadCloudText("no_rgb.pcd", signed_rgb + "1 2 3 65280\n1 2 4 -16777216\n");
  ExpectColor(s, 0, 0, 255, 0);
  ExpectColor(s, 1, 0, 0, 0);
  EXPECT_FALSE(ReadCloudText("no_rgb.pcd", signed_rgb + "1 2 3 0\n1 2 4 0\n").has_colors());
}

TEST(PlyColors, BinaryRoundTripIsExact) {
  std::mt19937 rng(5);
  const int n = 500;
  Cloud c;
  c.points = Eigen::Matrix3Xd::Random(3, n);
  Colors rgb(3, n);
  for (int i = 0; i < n; ++i)
    for (int r = 0; r < 3; ++r) rgb(r, i) = std::uint8_t(rng() % 256);
  const std::string path = TmpPath("colors_roundtrip.ply");
  WritePly(c, path, &rgb);
  const Cloud back = ReadPlyCloud(path);
  ASSERT_TRUE(back.has_colors());
  EXPECT_TRUE((back.colors.cast<int>() - rgb.cast<int>()).cwiseAbs().maxCoeff() == 0);
  EXPECT_FALSE(back.has_normals());
}

TEST(PlyColors, AsciiIntegerAndFloatChannels) {
  const std::string name = "colors_ascii.ply";
  const std::string rgba = "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n";
  Cloud c = ReadCloudText(name, PlyHeader(2, rgba) + "0 0 1 250 10 0 255\n1 0 1 0 128 255 255\n");
  ASSERT_EQ(c.size(), 2);
  ExpectColor(c, 0, 250, 10, 0);
  ExpectColor(c, 1, 0, 128, 255);
  const std::string rgb_float = "property float red\nproperty float green\nproperty float blue\n";
  c = ReadCloudText(name, PlyHeader(1, rgb_float) + "0 0 1 1.0 0.5 0\n");
  ExpectColor(c, 0, 255, 128, 0);
  // Only some channels: no colours.
  EXPECT_FALSE(ReadCloudText(name, PlyHeader(1, "property uchar red\n") + "0 0 1 9\n").has_colors());
}

TEST(CloudColors, ExtractIndicesAndVoxelDownsampleCarryThem) {
  Cloud c;
  c.points.resize(3, 4);
  c.points << 0.0, 0.001, 0.5, 0.501, 0, 0, 0, 0, 1, 1, 1, 1;
  c.colors.resize(3, 4);
  c.colors << 10, 20, 200, 202, 0, 0, 100, 100, 50, 51, 0, 1;
  const Cloud picked = ExtractIndices(c, {3, 0});
  ExpectColor(picked, 0, 202, 100, 1);
  ExpectColor(picked, 1, 10, 0, 50);
  VoxelOptions vo;
  vo.leaf_size_m = 0.01;
  const Cloud down = VoxelDownsample(c, vo);
  ASSERT_EQ(down.size(), 2);
  for (Eigen::Index j = 0; j < 2; ++j) {
    if (down.points(0, j) < 0.1)
      ExpectColor(down, j, 15, 0, 51);  // (50 + 51) / 2 rounds to 51 (half away from zero)
    else
      ExpectColor(down, j, 201, 100, 1);
  }
}

}  // namespace
}  // namespace graspeval::perception
