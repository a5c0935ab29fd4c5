// The one error type of every file graspeval reads or writes.
#pragma once

#include <stdexcept>
#include <string>
#include <utility>

namespace graspeval {

/// A file that cannot be opened, read, decoded or written, or whose content is
/// not valid: a missing file, malformed JSON, a PCD header that contradicts its
/// data, a field out of range, a folder that cannot be written into. what() is
/// one line, "FILE[:LINE][: field 'F']: reason"; file(), line() (0 when not
/// known) and field() ("" when none) give the parts.
///
/// It derives from std::invalid_argument, the library's error for bad input,
/// so a caller who handles bad input handles bad files too. The command line
/// prints what() and exits with code 2; Python raises ValueError.
class IoError : public std::invalid_argument {
 public:
  IoError(std::string file, long line, std::string field, const std::string& reason)
      : std::invalid_argument(Format(file, line, field, reason)),
        file_(std::move(file)),
        field_(std::move(field)),
        line_(line > 0 ? line : 0) {}
  IoError(std::string file, const std::string& reason) : IoError(std::move(file), 0, {}, reason) {}
  /// A whole, preformatted message (bad usage that names no file, such as a flag).
  explicit IoError(const std::string& message) : std::invalid_argument(message) {}

  const std::string& file() const noexcept { return file_; }
  long line() const noexcept { return line_; }
  const std::string& field() const noexcept { return field_; }

  /// "FILE[:LINE][: field 'F']": the prefix of what(), each part optional.
  static std::string Where(const std::string& file, long line = 0, const std::string& field = {}) {
    std::string out = file;
    if (line > 0) out += ":" + std::to_string(line);
    if (!field.empty()) out += (out.empty() ? "" : ": ") + std::string("field '") + field + "'";
    return out;
  }

 private:
  static std::string Format(const std::string& file, long line, const std::string& field, const std::string& reason) {
    const std::string where = Where(file, line, field);
    return where.empty() ? reason : where + ": " + reason;
  }

  std::string file_;
  std::string field_;
  long line_ = 0;
};

}  // namespace graspeval
