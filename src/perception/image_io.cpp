#include "perception/image_io.hpp"
#include "graspeval/io_error.hpp"

#include <png.h>
#include <tiffio.h>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>

#include <algorithm>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <vector>

namespace graspeval::perception::internal {
namespace {

constexpr long kMaxPixels = long(1) << 26;  // 64 Mpx: far above any depth sensor

struct PngMessage {
  char text[256] = {0};
};

void PngError(png_structp png, png_const_charp message) {
  auto* m = static_cast<PngMessage*>(png_get_error_ptr(png));
  if (m) std::snprintf(m->text, sizeof(m->text), "%s", message ? message : "unknown error");
  png_longjmp(png, 1);
}
void PngWarning(png_structp, png_const_charp) {}  // warnings are not errors; keep stderr quiet

struct File {
  std::FILE* f = nullptr;
  ~File() {
    if (f) std::fclose(f);
  }
};

// libtiff reports through global handlers; the last message of this thread is
// kept for the exception.
thread_local std::string tiff_message;
void TiffHandler(const char* module, const char* fmt, va_list ap) {
  char buf[256];
  std::vsnprintf(buf, sizeof(buf), fmt, ap);
  tiff_message = std::string(module ? module : "") + (module ? ": " : "") + buf;
}
void TiffSilent(const char*, const char*, va_list) {}

}  // namespace

DepthImage DecodePngGray(const std::string& path) {
  File file;
  file.f = std::fopen(path.c_str(), "rb");
  if (!file.f) throw IoError(path, "cannot open for reading");
  PngMessage message;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &message, PngError, PngWarning);
  if (!png) throw IoError(path, "cannot decode PNG (out of memory)");
  png_infop info = png_create_info_struct(png);
  // Everything that must survive a longjmp lives outside the protected part.
  std::vector<png_bytep> rows;
  std::vector<std::uint8_t> data;
  png_uint_32 width = 0, height = 0;
  int bit_depth = 0, color_type = 0;
  std::string why;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw IoError(path, "cannot decode PNG: " + (why.empty() ? message.text : why));
  }
  if (!info) png_error(png, "out of memory");
  png_init_io(png, file.f);
  png_set_user_limits(png, 1u << 16, 1u << 16);
  png_read_info(png, info);
  png_get_IHDR(png, info, &width, &height, &bit_depth, &color_type, nullptr, nullptr, nullptr);
  if (long(width) * long(height) > kMaxPixels) {
    why = std::to_string(width) + " x " + std::to_string(height) + " pixels (absurd)";
    png_error(png, "size");
  }
  if (color_type != PNG_COLOR_TYPE_GRAY) {
    const int channels = png_get_channels(png, info);
    why = "a depth image must have one channel (grayscale), this one has " +
          std::to_string(channels) + (color_type == PNG_COLOR_TYPE_PALETTE ? " (palette)" : "");
    png_error(png, "channels");
  }
  if (bit_depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (bit_depth == 16) png_set_swap(png);  // big-endian in the file
  png_read_update_info(png, info);
  const png_size_t row_bytes = png_get_rowbytes(png, info);
  data.resize(row_bytes * height);
  rows.resize(height);
  for (png_uint_32 v = 0; v < height; ++v) rows[v] = data.data() + v * row_bytes;
  png_read_image(png, rows.data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);

  DepthImage d(static_cast<Eigen::Index>(height), static_cast<Eigen::Index>(width));
  for (png_uint_32 v = 0; v < height; ++v) {
    const std::uint8_t* row = rows[v];
    for (png_uint_32 u = 0; u < width; ++u) {
      if (bit_depth == 16) {
        std::uint16_t x;
        std::memcpy(&x, row + 2 * u, 2);
        d(v, u) = float(x);
      } else {
        d(v, u) = float(row[u]);
      }
    }
  }
  return d;
}

DepthImage DecodeTiffGray(const std::string& path) {
  tiff_message.clear();
  TIFFSetErrorHandler(TiffHandler);
  TIFFSetWarningHandler(TiffSilent);
  std::unique_ptr<TIFF, void (*)(TIFF*)> tif(TIFFOpen(path.c_str(), "r"), TIFFClose);
  auto fail = [&](const std::string& what) -> DepthImage {
    throw IoError(path, "cannot decode TIFF: " + what);
  };
  if (!tif) return fail(tiff_message.empty() ? "not a TIFF file" : tiff_message);
  std::uint32_t width = 0, height = 0;
  std::uint16_t bits = 0, samples = 1, format = SAMPLEFORMAT_UINT, planar = PLANARCONFIG_CONTIG;
  TIFFGetField(tif.get(), TIFFTAG_IMAGEWIDTH, &width);
  TIFFGetField(tif.get(), TIFFTAG_IMAGELENGTH, &height);
  TIFFGetFieldDefaulted(tif.get(), TIFFTAG_BITSPERSAMPLE, &bits);
  TIFFGetFieldDefaulted(tif.get(), TIFFTAG_SAMPLESPERPIXEL, &samples);
  TIFFGetFieldDefaulted(tif.get(), TIFFTAG_SAMPLEFORMAT, &format);
  TIFFGetFieldDefaulted(tif.get(), TIFFTAG_PLANARCONFIG, &planar);
  if (width == 0 || height == 0 || long(width) * long(height) > kMaxPixels)
    return fail(std::to_string(width) + " x " + std::to_string(height) + " pixels (absurd)");
  if (samples != 1)
    return fail("a depth image must have one channel, this one has " + std::to_string(samples));
  const bool is_float = format == SAMPLEFORMAT_IEEEFP && (bits == 32 || bits == 64);
  const bool is_uint = format == SAMPLEFORMAT_UINT && (bits == 8 || bits == 16 || bits == 32);
  if (!is_float && !is_uint)
    return fail("unsupported samples (" + std::to_string(bits) + "-bit, format " +
                std::to_string(format) + "); expected 8/16/32-bit unsigned or 32/64-bit float");
  const int bytes = bits / 8;
  auto value = [&](const std::uint8_t* p) -> float {
    switch (bits) {
      case 8:
        return float(*p);
      case 16: {
        std::uint16_t x;
        std::memcpy(&x, p, 2);
        return float(x);
      }
      case 32:
        if (is_float) {
          float x;
          std::memcpy(&x, p, 4);
          return x;
        } else {
          std::uint32_t x;
          std::memcpy(&x, p, 4);
          return float(x);
        }
      default: {
        double x;
        std::memcpy(&x, p, 8);
        return float(x);
      }
    }
  };
  DepthImage d(static_cast<Eigen::Index>(height), static_cast<Eigen::Index>(width));
  if (TIFFIsTiled(tif.get())) {
    std::uint32_t tw = 0, th = 0;
    TIFFGetField(tif.get(), TIFFTAG_TILEWIDTH, &tw);
    TIFFGetField(tif.get(), TIFFTAG_TILELENGTH, &th);
    if (tw == 0 || th == 0) return fail("tiled without a tile size");
    std::vector<std::uint8_t> tile(static_cast<std::size_t>(TIFFTileSize(tif.get())));
    for (std::uint32_t y0 = 0; y0 < height; y0 += th)
      for (std::uint32_t x0 = 0; x0 < width; x0 += tw) {
        if (TIFFReadTile(tif.get(), tile.data(), x0, y0, 0, 0) < 0) return fail(tiff_message);
        for (std::uint32_t y = y0; y < std::min(height, y0 + th); ++y)
          for (std::uint32_t x = x0; x < std::min(width, x0 + tw); ++x)
            d(y, x) = value(tile.data() + (std::size_t(y - y0) * tw + (x - x0)) * bytes);
      }
  } else {
    std::vector<std::uint8_t> line(static_cast<std::size_t>(TIFFScanlineSize(tif.get())));
    if (line.size() < std::size_t(width) * bytes)
      return fail("scanline shorter than the image width");
    for (std::uint32_t y = 0; y < height; ++y) {
      if (TIFFReadScanline(tif.get(), line.data(), y, 0) < 0)
        return fail(tiff_message.empty() ? "truncated at row " + std::to_string(y) : tiff_message);
      for (std::uint32_t x = 0; x < width; ++x)
        d(y, x) = value(line.data() + std::size_t(x) * bytes);
    }
  }
  return d;
}

DepthImage DecodeExrGray(const std::string& path) {
  try {
    Imf::InputFile file(path.c_str());
    const Imf::Header& header = file.header();
    const Imath::Box2i dw = header.dataWindow();
    const long width = long(dw.max.x) - dw.min.x + 1, height = long(dw.max.y) - dw.min.y + 1;
    if (width <= 0 || height <= 0 || width * height > kMaxPixels)
      throw IoError(path, "cannot decode EXR: " + std::to_string(width) + " x " +
                                  std::to_string(height) + " pixels (absurd)");
    const Imf::ChannelList& channels = header.channels();
    const char* name = nullptr;
    for (const char* want : {"Z", "Y", "R"})
      if (channels.findChannel(want)) {
        name = want;
        break;
      }
    int count = 0;
    for (auto it = channels.begin(); it != channels.end(); ++it) ++count;
    if (!name) {
      if (count != 1)
        throw IoError(path, "cannot decode EXR: no Z, Y or R channel among " +
                                    std::to_string(count));
      name = channels.begin().name();
    }
    DepthImage d(height, width);
    Imf::FrameBuffer fb;
    char* base = reinterpret_cast<char*>(d.data()) -
                 (long(dw.min.y) * width + dw.min.x) * long(sizeof(float));
    fb.insert(name,
              Imf::Slice(Imf::FLOAT, base, sizeof(float), sizeof(float) * std::size_t(width)));
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    return d;
  } catch (const std::invalid_argument&) {
    throw;
  } catch (const std::exception& e) {
    throw IoError(path, std::string("cannot decode EXR: ") + e.what());
  }
}

namespace {
void AppendPng(png_structp png, png_bytep data, png_size_t length) {
  static_cast<std::string*>(png_get_io_ptr(png))
      ->append(reinterpret_cast<const char*>(data), length);
}
void FlushPng(png_structp) {}
}  // namespace

std::string EncodePngRgb(int width, int height, const std::uint8_t* rgb, long stride) {
  std::string out;
  PngMessage message;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &message, PngError, PngWarning);
  if (!png) throw std::runtime_error("cannot encode PNG (out of memory)");
  png_infop info = png_create_info_struct(png);
  std::vector<png_bytep> rows(static_cast<std::size_t>(std::max(height, 0)));
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw std::runtime_error(std::string("cannot encode PNG: ") + message.text);
  }
  if (!info) png_error(png, "out of memory");
  png_set_write_fn(png, &out, AppendPng, FlushPng);
  png_set_IHDR(png, info, png_uint_32(width), png_uint_32(height), 8, PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, 6);
  png_write_info(png, info);
  for (int v = 0; v < height; ++v)
    rows[std::size_t(v)] = const_cast<png_bytep>(rgb + long(v) * stride);
  png_write_image(png, rows.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

}  // namespace graspeval::perception::internal
