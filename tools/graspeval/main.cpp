// graspeval: the command-line tool. Exit codes: 0 the run completed, 2 bad
// usage or bad input (one line on stderr), 1 an internal error.
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "cli.hpp"
#include "graspeval/version.hpp"
#include "util/printable.hpp"

int main(int argc, char** argv) {
  using namespace graspeval::cli;
  CLI::App app{
      "graspeval: which grasps will hold, and how hard the fingers must squeeze.\n"
      "Reads point clouds, depth images or meshes plus a gripper; estimates outward normals,\n"
      "finds finger contacts (FCL), builds the grasp matrix of the chosen contact model and\n"
      "scores each grasp with a sparse interior-point SOCP solver. SI units throughout\n"
      "(metres, newtons, kilograms, radians). Run 'graspeval SUBCOMMAND --help' for details.",
      "graspeval"};
  app.set_version_flag("--version", std::string("graspeval ") + graspeval::Version());
  app.require_subcommand(1, 1);
  app.footer(
      "Exit codes: 0 the run completed (whatever the verdicts), 2 bad usage or bad input,\n"
      "1 an internal error.");

  std::vector<std::pair<std::string, Runner>> commands;
  commands.emplace_back("socp", AddSocpCommand(app));
  commands.emplace_back("score", AddScoreCommand(app));
  commands.emplace_back("normals", AddNormalsCommand(app));
  commands.emplace_back("evaluate", AddEvaluateCommand(app));
  commands.emplace_back("rank", AddRankCommand(app));

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string msg = e.what();
    if (argc <= 1) msg = "a subcommand is required (socp, score, normals, evaluate, rank); see --help";
    std::cerr << "graspeval: " << msg << "\n";
    return kExitBadInput;
  }

  try {
    for (auto& [name, run] : commands) {
      if (app.get_subcommand(name)->parsed()) return run();
    }
    std::cerr << "graspeval: a subcommand is required; see --help\n";
    return kExitBadInput;
  } catch (const InputError& e) {
    std::cerr << "graspeval: " << graspeval::internal::Printable(e.what(), 1000) << "\n";
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {
    std::cerr << "graspeval: " << graspeval::internal::Printable(e.what(), 1000) << "\n";
    return kExitBadInput;
  } catch (const std::bad_alloc&) {
    std::cerr << "graspeval: out of memory\n";
    return kExitInternal;
  } catch (const std::exception& e) {
    std::cerr << "graspeval: internal error: " << graspeval::internal::Printable(e.what(), 1000)
              << "\n";
    return kExitInternal;
  }
}
