// graspeval socp solve FILE.cbf [--json] [--solution] [--repeat N]
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "graspeval/socp/cbf.hpp"
#include "graspeval/socp/solver.hpp"
#include "json_dump.hpp"

namespace graspeval::cli {

namespace {

struct SocpOptions {
  std::string file;
  bool json = false;
  bool solution = false;
  int repeat = 1;
  int max_iterations = socp::Settings{}.max_iterations;
  double tol = socp::Settings{}.tol_feas;
  bool verbose = false;
};

std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char ch : s) out += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return out + "'";
}

// The file's bytes; gzip-compressed files (by their magic number) go through gzip -dc.
std::string ReadInput(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(Where(path) + ": cannot open file");
  std::stringstream ss;
  ss << f.rdbuf();
  std::string bytes = ss.str();
  if (bytes.size() >= 2 && static_cast<unsigned char>(bytes[0]) == 0x1f &&
      static_cast<unsigned char>(bytes[1]) == 0x8b) {
    FILE* pipe = ::popen(("gzip -dc -- " + ShellQuote(path) + " 2>/dev/null").c_str(), "r");
    if (!pipe) throw InputError(Where(path) + ": cannot run gzip to decompress");
    std::string out;
    char buf[65536];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof(buf), pipe)) > 0) out.append(buf, n);
    const int status = ::pclose(pipe);
    if (status != 0) throw InputError(Where(path) + ": corrupt or truncated gzip data");
    return out;
  }
  return bytes;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t k = v.size() / 2;
  return v.size() % 2 ? v[k] : 0.5 * (v[k - 1] + v[k]);
}

int RunSolve(const SocpOptions& opt) {
  socp::Settings settings;
  settings.max_iterations = opt.max_iterations;
  settings.tol_feas = opt.tol;
  settings.tol_gap_abs = opt.tol;
  settings.tol_gap_rel = opt.tol;
  settings.tol_infeas = opt.tol;
  settings.verbose = opt.verbose;
  try {
    settings.Validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("socp solve: ") + e.what());
  }
  const std::string text = ReadInput(opt.file);
  socp::CbfModel model;
  try {
    model = socp::ParseCbf(text, opt.file);
  } catch (const std::invalid_argument& e) {
    throw InputError(e.what());
  }

  socp::Solver solver(settings);
  const auto t0 = std::chrono::steady_clock::now();
  try {
    solver.Setup(model.problem);
  } catch (const std::invalid_argument& e) {
    throw InputError(Where(opt.file) + ": " + e.what());
  }
  const double setup_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::vector<double> times;
  socp::Result result;
  for (int k = 0; k < opt.repeat; ++k) {
    if (k > 0) solver.Update(model.problem);
    result = solver.Solve();
    times.push_back(result.solve_time_s);
  }
  const double solve_s = Median(times);
  const double objective = model.FileObjective(result.primal_objective);
  const double dual_objective = model.FileObjective(result.dual_objective);

  if (opt.json) {
    nlohmann::ordered_json j;
    j["status"] = std::string(socp::ToString(result.status));
    j["objective"] = objective;
    j["dual_objective"] = dual_objective;
    j["iterations"] = result.iterations;
    j["solve_time_s"] = solve_s;
    j["primal_residual"] = result.primal_residual;
    j["dual_residual"] = result.dual_residual;
    if (opt.repeat > 1) {
      j["setup_time_s"] = setup_s;
      j["repeat"] = opt.repeat;
    }
    if (opt.solution) {
      std::vector<double> x(result.x.data(), result.x.data() + result.x.size());
      j["x"] = x;
    }
    std::cout << DumpJson(j) << "\n";
  } else {
    std::printf("%s: %s after %d iterations\n", opt.file.c_str(), std::string(socp::ToString(result.status)).c_str(),
                result.iterations);
    std::printf("  objective       %.10g (dual %.10g)\n", objective, dual_objective);
    std::printf("  residuals       primal %.2e  dual %.2e (original data)\n", result.primal_residual,
                result.dual_residual);
    std::printf("  size            %d variables, %ld equality rows, %ld cone rows (%d nonneg + %zu SOC)\n",
                model.num_variables, static_cast<long>(model.problem.b.size()),
                static_cast<long>(model.problem.h.size()), model.problem.cones.nonneg,
                model.problem.cones.soc.size());
    std::printf("  time            setup %.4f s, solve %.6f s%s\n", setup_s, solve_s,
                opt.repeat > 1 ? (" (median of " + std::to_string(opt.repeat) + ")").c_str() : "");
    if (opt.solution) {
      std::printf("  x              ");
      for (int i = 0; i < result.x.size(); ++i) std::printf(" %.10g", result.x[i]);
      std::printf("\n");
    }
  }
  return kExitOk;
}

}  // namespace

Runner AddSocpCommand(CLI::App& root) {
  CLI::App* socp = root.add_subcommand("socp", "Solve a conic problem (CBF file) with the SOCP solver");
  socp->require_subcommand(1, 1);
  auto opt = std::make_shared<SocpOptions>();
  CLI::App* solve = socp->add_subcommand(
      "solve",
      "Solve a second-order cone program given in CBLIB's Conic Benchmark Format (CBF).\n"
      "Supported: VER, OBJSENSE, VAR, CON, OBJACOORD, OBJBCOORD, ACOORD, BCOORD with cones\n"
      "F, L+, L-, L=, Q, QR; gzip-compressed files are accepted. Anything else (INT, PSDVAR,\n"
      "PSDCON, HCOORD, DCOORD, EXP, POW, ...) is rejected with exit code 2.\n"
      "The objective is reported in the file's sense (MAX is negated back), with the constant;\n"
      "residuals are relative infinity norms on the original data.");
  solve->add_option("FILE", opt->file, "CBF file (.cbf or gzip-compressed)")->required();
  solve->add_flag("--json", opt->json,
                  "Print one JSON object: status, objective, dual_objective, iterations, solve_time_s,\n"
                  "primal_residual, dual_residual (plus setup_time_s with --repeat)");
  solve->add_flag("--solution", opt->solution, "Also print the primal solution x (\"x\" in JSON)");
  solve->add_option("--repeat", opt->repeat,
                    "Solve N times after one setup (symbolic analysis reused); report the median\n"
                    "solve_time_s and the setup_time_s")
      ->check(CLI::Range(1, 1000000));
  solve->add_option("--max-iterations", opt->max_iterations, "Interior-point iteration limit (>= 1)")
      ->check(CLI::Range(1, 100000));
  solve->add_option("--tol", opt->tol,
                    "Feasibility, gap and infeasibility tolerance (> 0; default 1e-8)")
      ->check(CLI::PositiveNumber);
  solve->add_flag("--verbose", opt->verbose, "Print the iteration log on stderr");
  return [opt, solve]() -> int {
    if (!solve->parsed()) throw InputError("graspeval socp: a sub-subcommand is required (solve)");
    return RunSolve(*opt);
  };
}

}  // namespace graspeval::cli
