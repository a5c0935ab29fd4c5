// graspeval rank: sample grasp candidates on a scene, evaluate and rank them;
// --batch runs every input of a manifest.
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <memory>

#include "cli.hpp"
#include "json_dump.hpp"
#include "pipeline_io.hpp"
#include "util/printable.hpp"

namespace graspeval::cli {
namespace {

struct RankFlags {
  PipelineFlags common;
  int num_samples = 500;
  std::string batch;
};

std::string BaseName(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  std::string b = slash == std::string::npos ? path : path.substr(slash + 1);
  for (char& c : b)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-')) c = '_';
  return b;
}

int RunBatch(const RankFlags& f) {
  std::vector<std::string> line_errors;
  const std::vector<ManifestItem> items = ReadManifest(f.batch, &line_errors);
  struct stat st {};
  if (::stat(f.common.output.c_str(), &st) != 0) {
    if (::mkdir(f.common.output.c_str(), 0755) != 0) throw InputError(f.common.output + ": cannot create the output folder");
  } else if (!S_ISDIR(st.st_mode)) {
    throw InputError(f.common.output + ": with --batch, -o names a folder");
  }
  struct Row {
    std::string input, status, output;
    int candidates = 0, scored = 0, holding = 0;
    double best = 0.0, seconds = 0.0;
  };
  std::vector<Row> rows;
  ProgressBar bar("batch");
  for (size_t i = 0; i < items.size(); ++i) {
    bar.Update(static_cast<int>(i), static_cast<int>(items.size()), items[i].input.Label());
    Row row;
    row.input = items[i].input.Label();
    char prefix[32];
    std::snprintf(prefix, sizeof(prefix), "%03zu_", i + 1);
    row.output = f.common.output + "/" + prefix + BaseName(row.input) + ".json";
    if (!line_errors[i].empty()) {
      row.status = "error: " + line_errors[i];
      row.output.clear();
    } else {
      try {
        PipelineFlags common = f.common;
        common.ply.clear();
        common.png.clear();
        const RunOutcome o = RunPipeline(common, items[i].input, row.output, nullptr, f.num_samples, false, nullptr);
        row.status = "ok";
        row.candidates = o.result.summary.candidates;
        row.scored = o.result.summary.scored;
        row.holding = o.result.summary.holding;
        row.best = o.best_score;
        row.seconds = o.wall_s;
      } catch (const std::exception& e) {
        row.status = "error: " + graspeval::internal::Printable(e.what(), 1000);
        row.output.clear();
      }
    }
    rows.push_back(row);
  }
  bar.Finish();
  nlohmann::json summary = nlohmann::json::array();
  std::printf("%-4s %-56s %10s %7s %7s %6s %8s  %s\n", "item", "input", "candidates", "scored", "holding", "best", "time_s",
              "status");
  int failed = 0;
  for (size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    failed += r.status != "ok";
    const std::string in = graspeval::internal::Printable(
        r.input.size() > 56 ? "..." + r.input.substr(r.input.size() - 53) : r.input);
    std::printf("%-4zu %-56s %10d %7d %7d %6.3f %8.2f  %s\n", i + 1, in.c_str(), r.candidates, r.scored, r.holding, r.best,
                r.seconds, r.status.c_str());
    summary.push_back({{"item", i + 1}, {"input", r.input}, {"status", r.status}, {"output", r.output},
                       {"candidates", r.candidates}, {"scored", r.scored}, {"holding", r.holding}, {"best_score", r.best}, {"time_s", r.seconds}});
  }
  WriteFileAtomic(f.common.output + "/summary.json",
                  DumpJson(nlohmann::json{{"items", summary}}, 1) + "\n");
  std::printf("%zu item(s), %d failed; results in %s (summary.json)\n", rows.size(), failed, f.common.output.c_str());
  return kExitOk;
}

}  // namespace

Runner AddRankCommand(CLI::App& root) {
  CLI::App* sub = root.add_subcommand("rank", "Sample grasp candidates, evaluate and rank them");
  sub->footer(
      "Exactly one input: --cloud, --depth with --intrinsics, --mesh, --scene or --batch MANIFEST (one input a\n"
      "line: PATH, 'cloud PATH', 'mesh PATH', 'depth PATH INTRINSICS' or 'scene NAME'; -o is then a folder).\n"
      "Score of a grasp that holds: 0.75 / (1 + f_max / (m g)) + 0.25 * clamp(1 - max contact angle / atan(mu), 0, 1).\n"
      "Defaults: soft_finger contacts, mu 0.5, gamma 0.003 m; mass 0.5 kg; gravity from the support plane.");
  auto f = std::make_shared<RankFlags>();
  AddPipelineFlags(sub, &f->common, true);
  sub->add_option("--num-samples", f->num_samples, "Candidates to sample")->capture_default_str();
  sub->add_option("--batch", f->batch, "Manifest of inputs, one a line; -o names the output folder");
  return [f]() -> int {
    const SceneInput& in = f->common.input;
    const int given = !in.cloud.empty() + !in.depth.empty() + !in.mesh.empty() + !in.scene_name.empty() + !f->batch.empty();
    if (given != 1) throw InputError("rank: give exactly one of --cloud, --depth, --mesh, --scene, --batch");
    if (!in.intrinsics.empty() && in.depth.empty()) throw InputError("--intrinsics: only with --depth");
    if (f->num_samples < 0 || f->num_samples > 10000000) throw InputError("--num-samples: must be in [0, 10000000]");
    EvaluatorOptionsFromFlags(f->common);   // flag errors before any work
    if (!f->batch.empty()) return RunBatch(*f);
    std::string report;
    const RunOutcome o = RunPipeline(f->common, in, f->common.output, nullptr, f->num_samples, true,
                                     f->common.verbose ? &report : nullptr);
    if (f->common.verbose) std::cerr << report;
    std::cout << GraspTable(o.result, 10);
    std::cout << o.result.summary.candidates << " candidates, " << o.result.summary.collision_free << " collision free, "
              << o.result.summary.scored << " scored, " << o.result.summary.holding << " hold; wrote " << f->common.output << "\n";
    return kExitOk;
  };
}

}  // namespace graspeval::cli
