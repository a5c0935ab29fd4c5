// The depth image codecs (libpng, libtiff, OpenEXR): exact values back from
// files written by the codecs' own libraries, and one-line errors naming the
// file for what a depth image cannot be.
#include <gtest/gtest.h>

#include <png.h>
#include <tiffio.h>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "graspeval/perception/depth.hpp"
#include "perception/file_util.hpp"
#include "perception/image_io.hpp"
#include "test_util.hpp"

namespace graspeval::test {
namespace {

using perception::DepthImage;

// A w x h grayscale PNG of `bits` (8 or 16) with value(u, v).
void WriteGrayPng(const std::string& path, int w, int h, int bits, int color_type,
                  const std::function<int(int, int)>& value) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  ASSERT_NE(f, nullptr);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  png_init_io(png, f);
  png_set_IHDR(png, info, w, h, bits, color_type, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  const int channels = color_type == PNG_COLOR_TYPE_RGB ? 3 : 1;
  std::vector<std::uint8_t> row(static_cast<size_t>(w * channels * bits / 8));
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w * channels; ++u) {
      const int x = value(u / channels, v);
      if (bits == 16) {
        row[static_cast<size_t>(2 * u)] = static_cast<std::uint8_t>(x >> 8);  // big-endian
        row[static_cast<size_t>(2 * u + 1)] = static_cast<std::uint8_t>(x & 0xff);
      } else {
        row[static_cast<size_t>(u)] = static_cast<std::uint8_t>(x);
      }
    }
    png_write_row(png, row.data());
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  std::fclose(f);
}

TEST(ImageIo, SixteenBitPngValuesComeBackExactly) {
  const std::string path = TmpPath("depth16.png");
  WriteGrayPng(path, 7, 5, 16, PNG_COLOR_TYPE_GRAY, [](int u, int v) {
    return u == 0 && v == 0 ? 0 : 1000 * v + 97 * u + 60000 * (u == 6);
  });
  const DepthImage d = perception::ReadDepthImage(path);
  ASSERT_EQ(d.rows(), 5);
  ASSERT_EQ(d.cols(), 7);
  EXPECT_EQ(d(0, 0), 0.0f);
  EXPECT_EQ(d(3, 2), 3000.0f + 194.0f);
  EXPECT_EQ(d(4, 6), 4000.0f + 582.0f + 60000.0f);
  const std::string path8 = TmpPath("depth8.png");
  WriteGrayPng(path8, 3, 2, 8, PNG_COLOR_TYPE_GRAY, [](int u, int v) { return 100 * v + u; });
  const DepthImage e = perception::ReadDepthImage(path8);
  EXPECT_EQ(e(1, 2), 102.0f);
}

TEST(ImageIo, ColourPngIsRefusedNamingTheFile) {
  const std::string path = TmpPath("colour.png");
  WriteGrayPng(path, 4, 4, 8, PNG_COLOR_TYPE_RGB, [](int, int) { return 7; });
  const std::string e = ErrorOf([&] { perception::ReadDepthImage(path); });
  EXPECT_NE(e.find(path), std::string::npos) << e;
  EXPECT_NE(e.find("one channel"), std::string::npos) << e;
}

TEST(ImageIo, FloatTiffValuesComeBackExactly) {
  for (const bool tiled : {false, true}) {
    const std::string path = TmpPath(tiled ? "depth_tiled.tif" : "depth.tif");
    TIFF* t = TIFFOpen(path.c_str(), "w");
    ASSERT_NE(t, nullptr);
    const std::uint32_t w = 40, h = 20;
    TIFFSetField(t, TIFFTAG_IMAGEWIDTH, w);
    TIFFSetField(t, TIFFTAG_IMAGELENGTH, h);
    TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, 32);
    TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 1);
    TIFFSetField(t, TIFFTAG_SAMPLEFORMAT, SAMPLEFORMAT_IEEEFP);
    TIFFSetField(t, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
    TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
    auto value = [](std::uint32_t u, std::uint32_t v) {
      return 0.5f + 0.001f * float(u) + 0.25f * float(v);
    };
    if (tiled) {
      TIFFSetField(t, TIFFTAG_TILEWIDTH, 16);
      TIFFSetField(t, TIFFTAG_TILELENGTH, 16);
      std::vector<float> tile(16 * 16);
      for (std::uint32_t y0 = 0; y0 < h; y0 += 16)
        for (std::uint32_t x0 = 0; x0 < w; x0 += 16) {
          for (std::uint32_t y = 0; y < 16; ++y)
            for (std::uint32_t x = 0; x < 16; ++x) tile[y * 16 + x] = value(x0 + x, y0 + y);
          ASSERT_GE(TIFFWriteTile(t, tile.data(), x0, y0, 0, 0), 0);
        }
    } else {
      std::vector<float> row(w);
      for (std::uint32_t v = 0; v < h; ++v) {
        for (std::uint32_t u = 0; u < w; ++u) row[u] = value(u, v);
        ASSERT_GE(TIFFWriteScanline(t, row.data(), v, 0), 0);
      }
    }
    TIFFClose(t);
    const DepthImage d = perception::ReadDepthImage(path);
    ASSERT_EQ(d.rows(), 20);
    ASSERT_EQ(d.cols(), 40);
    EXPECT_EQ(d(0, 0), value(0, 0));
    EXPECT_EQ(d(19, 39), value(39, 19)) << tiled;
    EXPECT_EQ(d(17, 21), value(21, 17)) << tiled;
  }
}

TEST(ImageIo, ExrDepthChannelComesBackExactly) {
  const std::string path = TmpPath("depth.exr");
  const int w = 9, h = 4;
  std::vector<float> z(static_cast<size_t>(w * h));
  for (int i = 0; i < w * h; ++i) z[static_cast<size_t>(i)] = 0.25f * float(i);
  {
    Imf::Header header(w, h);
    header.channels().insert("Z", Imf::Channel(Imf::FLOAT));
    Imf::OutputFile file(path.c_str(), header);
    Imf::FrameBuffer fb;
    fb.insert("Z", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(z.data()), sizeof(float),
                              sizeof(float) * w));
    file.setFrameBuffer(fb);
    file.writePixels(h);
  }
  const DepthImage d = perception::ReadDepthImage(path);
  ASSERT_EQ(d.rows(), h);
  ASSERT_EQ(d.cols(), w);
  EXPECT_EQ(d(3, 8), 0.25f * 35);
  EXPECT_EQ(d(1, 2), 0.25f * 11);
}

TEST(ImageIo, TruncatedAndForeignFilesGetOneLineNamingTheFile) {
  const std::string tif = TmpPath("truncated.tif");
  {
    std::ofstream f(tif, std::ios::binary);
    f << std::string("II*\0", 4) << std::string(20, '\x01');
  }
  std::string e = ErrorOf([&] { perception::ReadDepthImage(tif); });
  EXPECT_NE(e.find(tif), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  const std::string jpg = TmpPath("photo.jpg");
  {
    std::ofstream f(jpg, std::ios::binary);
    f << "\xff\xd8\xff\xe0 not a depth image";
  }
  e = ErrorOf([&] { perception::ReadDepthImage(jpg); });
  EXPECT_NE(e.find(jpg), std::string::npos) << e;
  EXPECT_NE(e.find("not a PNG, TIFF or OpenEXR"), std::string::npos) << e;
}

TEST(ImageIo, RgbPngWriterRoundTrip) {
  const std::string path = TmpPath("rgb.png");
  std::vector<std::uint8_t> rgb(6 * 3 * 2);
  for (size_t i = 0; i < rgb.size(); ++i) rgb[i] = static_cast<std::uint8_t>(i * 7);
  const std::string bytes = perception::internal::EncodePngRgb(6, 2, rgb.data(), 18);
  {
    std::ofstream f(path, std::ios::binary);
    f << bytes;
  }
  // Read back with libpng's simplified reader.
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  ASSERT_TRUE(png_image_begin_read_from_file(&image, path.c_str()));
  image.format = PNG_FORMAT_RGB;
  std::vector<std::uint8_t> back(PNG_IMAGE_SIZE(image));
  ASSERT_TRUE(png_image_finish_read(&image, nullptr, back.data(), 0, nullptr));
  EXPECT_EQ(back, rgb);
  // The pictures' atomic writer: a folder that does not exist is an error, and
  // no temporary is left.
  EXPECT_THROW(perception::internal::WriteFileAtomically(TmpPath("no/such/dir/x.png"), bytes),
               std::invalid_argument);
}

}  // namespace
}  // namespace graspeval::test
