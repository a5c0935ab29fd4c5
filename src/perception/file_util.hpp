// Internal helpers: whole-file reading with a size cap, atomic writing, errors.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

#include "graspeval/io_error.hpp"
#include "util/printable.hpp"

namespace graspeval::perception::internal {

/// Largest file a reader accepts, bytes.
inline constexpr std::uint64_t kMaxFileBytes = std::uint64_t(4) << 30;

/// Reads the whole file; throws IoError "PATH: cannot open ..." .
std::string ReadFileBytes(const std::string& path);

/// Writes `bytes` to a temporary file beside `path`, then renames it over
/// `path`. Throws IoError when it cannot; removes the temporary.
void WriteFileAtomically(const std::string& path, const std::string& bytes);

[[noreturn]] inline void Fail(const std::string& path, long line, const std::string& what) {
  throw IoError(path, line, {}, ::graspeval::internal::Printable(what));
}

[[noreturn]] inline void FailField(const std::string& path, const std::string& field, const std::string& what) {
  throw IoError(path, 0, field, ::graspeval::internal::Printable(what));
}

/// Lower-case extension including the dot ("" when none).
std::string Extension(const std::string& path);

}  // namespace graspeval::perception::internal
