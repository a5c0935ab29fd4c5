// Helpers shared by the tests: paths to data, and running the CLI.
#pragma once

#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace graspeval::test {

inline std::string RealData(const std::string& rel) { return std::string(GRASPEVAL_REALDATA_DIR) + "/" + rel; }
inline std::string SocpData(const std::string& rel) { return std::string(GRASPEVAL_SOCP_DATA_DIR) + "/" + rel; }
inline std::string SourceDir(const std::string& rel) { return std::string(GRASPEVAL_SOURCE_DIR) + "/" + rel; }
inline std::string TmpPath(const std::string& name) { return std::string(GRASPEVAL_TEST_TMPDIR) + "/" + name; }

inline bool FileExists(const std::string& path) { std::ifstream f(path); return f.good(); }

inline void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}

inline std::string ReadFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

struct RunResult {
  int exit_code = -1;
  std::string out;   ///< stdout
  std::string err;   ///< stderr
};

/// Runs `command` through /bin/sh, capturing stdout and stderr.
inline RunResult Run(const std::string& command) {
  static int counter = 0;
  const std::string err_path = TmpPath("stderr_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".txt");
  RunResult r;
  FILE* pipe = ::popen((command + " 2>" + err_path).c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf{};
  size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) r.out.append(buf.data(), n);
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.err = ReadFile(err_path);
  std::remove(err_path.c_str());
  return r;
}

#ifdef GRASPEVAL_CLI
/// Runs the graspeval executable with `args` (already shell-quoted).
inline RunResult RunCli(const std::string& args) { return Run(std::string(GRASPEVAL_CLI) + " " + args); }
#endif

/// The message of the std::invalid_argument (the library's input errors,
/// IoError among them) that `f` throws, or "" when it throws none; any other
/// exception propagates.
inline std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

/// Number of lines in `text` (a trailing newline does not start a line).
inline int LineCount(const std::string& text) {
  int n = 0;
  for (char ch : text) n += ch == '\n';
  if (!text.empty() && text.back() != '\n') ++n;
  return n;
}

}  // namespace graspeval::test
