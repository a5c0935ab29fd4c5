// Text from input files quoted in error messages. A file can hold anything
// (a binary file given as a cloud, a Latin-1 name in a manifest), but a
// message must stay one readable line that a JSON writer accepts: valid UTF-8
// and printable ASCII are kept, every other byte (control characters, bytes
// that are not valid UTF-8) is written as \xNN, and long text is cut.
// Header-only, so that every library (graspeval::socp too) can use it.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace graspeval::internal {

/// Length of the valid UTF-8 sequence (printable ASCII counts) at text[i], or
/// 0 for a control character or a byte that does not start one.
inline std::size_t PrintableSequence(std::string_view text, std::size_t i) {
  const auto at = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char c = at(i);
  if (c >= 0x20 && c < 0x7f) return 1;
  std::size_t len = 0;
  if (c >= 0xc2 && c <= 0xdf)
    len = 2;
  else if (c >= 0xe0 && c <= 0xef)
    len = 3;
  else if (c >= 0xf0 && c <= 0xf4)
    len = 4;
  if (len == 0 || i + len > text.size()) return 0;
  for (std::size_t k = 1; k < len; ++k)
    if ((at(i + k) & 0xc0) != 0x80) return 0;
  const unsigned char c1 = at(i + 1);
  // Overlong forms, UTF-16 surrogates and code points beyond U+10FFFF.
  if ((c == 0xe0 && c1 < 0xa0) || (c == 0xed && c1 > 0x9f) || (c == 0xf0 && c1 < 0x90) ||
      (c == 0xf4 && c1 > 0x8f))
    return 0;
  // C1 control characters (U+0080 to U+009F).
  if (c == 0xc2 && c1 < 0xa0) return 0;
  return len;
}

/// `text` with every byte outside printable UTF-8 written as \xNN, cut after
/// about max_bytes bytes of output (then "..." is appended).
inline std::string Printable(std::string_view text, std::size_t max_bytes = 300) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string out;
  std::size_t i = 0;
  while (i < text.size()) {
    if (out.size() >= max_bytes) {
      out += "...";
      break;
    }
    const std::size_t len = PrintableSequence(text, i);
    if (len > 0) {
      out.append(text.data() + i, len);
      i += len;
    } else {
      const unsigned char c = static_cast<unsigned char>(text[i++]);
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  return out;
}

/// A token from a file in single quotes, made printable and cut to about
/// max_bytes (a line of binary data is one long token).
inline std::string Quoted(std::string_view token, std::size_t max_bytes = 40) {
  return "'" + Printable(token, max_bytes) + "'";
}

}  // namespace graspeval::internal
