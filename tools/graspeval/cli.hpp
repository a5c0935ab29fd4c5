// Shared pieces of the graspeval command-line tool: error types mapped onto
// exit codes, and the subcommand registry. Parsing of files and flags lives in
// tools/; the libraries never see a flag or a JSON document.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <stdexcept>
#include <string>

#include "graspeval/io_error.hpp"

namespace graspeval::cli {

/// Exit codes of the command-line contract.
inline constexpr int kExitOk = 0;          ///< the run completed, whatever the verdicts
inline constexpr int kExitInternal = 1;    ///< a bug: an unexpected exception
inline constexpr int kExitBadInput = 2;    ///< bad usage or bad input

/// Bad usage or bad input: printed as one line on stderr, exit code 2. The
/// library's file error, so a file the library rejects and a flag the command
/// line rejects end the same way. Build the message with Where() so that it
/// names the file, line and field.
using InputError = ::graspeval::IoError;

/// "FILE:LINE: field 'F'" prefix pieces, each optional (line <= 0 or empty
/// field leave it out).
inline std::string Where(const std::string& file, long line = 0, const std::string& field = {}) {
  return ::graspeval::IoError::Where(file, line, field);
}

/// A subcommand's body, run after the command line parsed.
using Runner = std::function<int()>;

/// Each subcommand registers itself on the root app and returns its runner.
Runner AddSocpCommand(CLI::App& root);
Runner AddScoreCommand(CLI::App& root);
Runner AddNormalsCommand(CLI::App& root);
Runner AddEvaluateCommand(CLI::App& root);
Runner AddRankCommand(CLI::App& root);

}  // namespace graspeval::cli
