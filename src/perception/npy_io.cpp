#include "graspeval/perception/npy.hpp"

#include <cctype>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "perception/file_util.hpp"

namespace graspeval::perception {
namespace {

constexpr char kMagic[] = "\x93NUMPY";
constexpr std::size_t kMagicSize = 6;

[[noreturn]] void Fail(const std::string& path, const std::string& what) {
  throw IoError(path, "npy: " + ::graspeval::internal::Printable(what));
}

bool LittleEndianHost() {
  const std::uint16_t one = 1;
  unsigned char first = 0;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

// The header is a Python dict literal, e.g.
//   {'descr': '<f8', 'fortran_order': False, 'shape': (3, 17), }
// This reads exactly that grammar: string keys, and string, True/False or
// tuple-of-integers values.
class HeaderParser {
 public:
  HeaderParser(const std::string& text, const std::string& path) : s_(text), path_(path) {}

  void Parse(std::string* descr, bool* fortran_order, std::vector<long long>* shape) {
    bool have_descr = false, have_order = false, have_shape = false;
    Expect('{');
    while (true) {
      SkipSpace();
      if (Peek() == '}') break;
      const std::string key = String();
      Expect(':');
      SkipSpace();
      if (key == "descr") {
        *descr = String();
        have_descr = true;
      } else if (key == "fortran_order") {
        *fortran_order = Bool();
        have_order = true;
      } else if (key == "shape") {
        *shape = Tuple();
        have_shape = true;
      } else {
        Fail(path_, "unexpected header key '" + key + "'");
      }
      SkipSpace();
      if (Peek() == ',') {
        ++i_;
        continue;
      }
      SkipSpace();
      if (Peek() != '}') Fail(path_, "malformed header");
    }
    if (!have_descr || !have_order || !have_shape)
      Fail(path_, "header lacks 'descr', 'fortran_order' or 'shape'");
  }

 private:
  char Peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
  void SkipSpace() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  void Expect(char c) {
    SkipSpace();
    if (Peek() != c) Fail(path_, std::string("malformed header (expected '") + c + "')");
    ++i_;
  }
  std::string String() {
    SkipSpace();
    const char quote = Peek();
    if (quote != '\'' && quote != '"') Fail(path_, "malformed header (expected a string)");
    const std::size_t end = s_.find(quote, i_ + 1);
    if (end == std::string::npos) Fail(path_, "malformed header (unterminated string)");
    std::string out = s_.substr(i_ + 1, end - i_ - 1);
    i_ = end + 1;
    return out;
  }
  bool Bool() {
    if (s_.compare(i_, 4, "True") == 0) {
      i_ += 4;
      return true;
    }
    if (s_.compare(i_, 5, "False") == 0) {
      i_ += 5;
      return false;
    }
    Fail(path_, "malformed header (expected True or False)");
  }
  std::vector<long long> Tuple() {
    Expect('(');
    std::vector<long long> out;
    while (true) {
      SkipSpace();
      if (Peek() == ')') {
        ++i_;
        return out;
      }
      if (!std::isdigit(static_cast<unsigned char>(Peek())))
        Fail(path_, "malformed header (shape)");
      long long v = 0;
      while (std::isdigit(static_cast<unsigned char>(Peek()))) {
        if (v > (std::numeric_limits<long long>::max() - 9) / 10) Fail(path_, "shape too large");
        v = v * 10 + (s_[i_++] - '0');
      }
      out.push_back(v);
      SkipSpace();
      if (Peek() == ',') ++i_;
    }
  }

  const std::string& s_;
  const std::string& path_;
  std::size_t i_ = 0;
};

}  // namespace

NpyMatrix ReadNpy(const std::string& path) {
  const std::string bytes = internal::ReadFileBytes(path);
  if (bytes.size() < kMagicSize + 4 || bytes.compare(0, kMagicSize, kMagic, kMagicSize) != 0)
    Fail(path, "not a .npy file (no \\x93NUMPY magic)");
  const auto major = static_cast<unsigned char>(bytes[6]);
  const auto minor = static_cast<unsigned char>(bytes[7]);
  std::size_t header_len = 0, offset = 0;
  if (major == 1 && minor == 0) {
    header_len = static_cast<unsigned char>(bytes[8]) |
                 (std::size_t(static_cast<unsigned char>(bytes[9])) << 8);
    offset = 10;
  } else if (major == 2 && minor == 0) {
    if (bytes.size() < 12) Fail(path, "truncated header");
    for (int k = 0; k < 4; ++k)
      header_len |= std::size_t(static_cast<unsigned char>(bytes[8 + k])) << (8 * k);
    offset = 12;
  } else {
    Fail(path, "format version " + std::to_string(major) + "." + std::to_string(minor) +
                   " is not supported (1.0 or 2.0)");
  }
  if (header_len > bytes.size() - offset) Fail(path, "truncated header");
  const std::string header = bytes.substr(offset, header_len);
  std::string descr;
  bool fortran_order = false;
  std::vector<long long> shape;
  HeaderParser(header, path).Parse(&descr, &fortran_order, &shape);
  std::size_t item = 0;
  if (descr == "<f8") {
    item = 8;
  } else if (descr == "<f4") {
    item = 4;
  } else {
    Fail(path,
         "dtype '" + descr + "' is not supported (float32 '<f4' or float64 '<f8', little-endian)");
  }
  if (fortran_order) Fail(path, "Fortran-order arrays are not supported (C order only)");
  if (shape.size() != 2)
    Fail(path, "expected a 2-D array, got " + std::to_string(shape.size()) + " dimension(s)");
  const std::size_t data_offset = offset + header_len;
  const std::size_t available = bytes.size() - data_offset;
  const auto rows = static_cast<unsigned long long>(shape[0]),
             cols = static_cast<unsigned long long>(shape[1]);
  if (cols != 0 && rows > available / item / cols)
    Fail(path, "truncated data (shape (" + std::to_string(rows) + ", " + std::to_string(cols) +
                   ") needs more bytes)");
  if (rows * cols * item != available)
    Fail(path, "data size " + std::to_string(available) + " bytes does not match shape (" +
                   std::to_string(rows) + ", " + std::to_string(cols) + ")");
  NpyMatrix m(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
  const bool swap = !LittleEndianHost();
  const char* p = bytes.data() + data_offset;
  for (Eigen::Index k = 0; k < m.size(); ++k, p += item) {
    unsigned char b[8];
    std::memcpy(b, p, item);
    if (swap)
      for (std::size_t j = 0; j < item / 2; ++j) std::swap(b[j], b[item - 1 - j]);
    if (item == 8) {
      double v;
      std::memcpy(&v, b, 8);
      m.data()[k] = v;
    } else {
      float v;
      std::memcpy(&v, b, 4);
      m.data()[k] = static_cast<double>(v);
    }
  }
  return m;
}

void WriteNpy(const std::string& path, const NpyMatrix& matrix) {
  std::string dict = "{'descr': '<f8', 'fortran_order': False, 'shape': (" +
                     std::to_string(matrix.rows()) + ", " + std::to_string(matrix.cols()) + "), }";
  // numpy pads the header with spaces and a newline so the data starts on a
  // 64-byte boundary.
  const std::size_t unpadded = kMagicSize + 4 + dict.size() + 1;
  dict.append((64 - unpadded % 64) % 64, ' ');
  dict += '\n';
  std::string out(kMagic, kMagicSize);
  out += '\x01';
  out += '\x00';
  out += static_cast<char>(dict.size() & 0xff);
  out += static_cast<char>((dict.size() >> 8) & 0xff);
  out += dict;
  const bool swap = !LittleEndianHost();
  for (Eigen::Index k = 0; k < matrix.size(); ++k) {
    unsigned char b[8];
    const double v = matrix.data()[k];
    std::memcpy(b, &v, 8);
    if (swap)
      for (int j = 0; j < 4; ++j) std::swap(b[j], b[7 - j]);
    out.append(reinterpret_cast<const char*>(b), 8);
  }
  internal::WriteFileAtomically(path, out);
}

}  // namespace graspeval::perception
