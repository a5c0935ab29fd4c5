// graspeval rank: sample grasp candidates on a scene, evaluate and rank them;
// --batch runs every input of a manifest.
#include <cstdio>
#include <iostream>
#include <memory>

#include "batch.hpp"
#include "cli.hpp"
#include "pipeline_io.hpp"

namespace graspeval::cli {
namespace {

int RunBatch(const RankFlags& f) {
  std::vector<std::string> line_errors;
  const std::vector<ManifestItem> items = ReadManifest(f.batch, &line_errors);
  PrepareBatchFolder(f.common.output);
  std::vector<BatchRow> rows;
  ProgressBar bar("batch");
  for (size_t i = 0; i < items.size(); ++i) {
    bar.Update(static_cast<int>(i), static_cast<int>(items.size()), items[i].input.Label());
    rows.push_back(RunBatchItem(f, items[i], line_errors[i], i));
  }
  bar.Finish();
  std::fputs(BatchTable(rows).c_str(), stdout);
  WriteBatchFiles(f, rows);
  std::fputs(BatchFooter(f, rows).c_str(), stdout);
  return kExitOk;
}

}  // namespace

Runner AddRankCommand(CLI::App& root) {
  CLI::App* sub = root.add_subcommand("rank", "Sample grasp candidates, evaluate and rank them");
  sub->footer(R"(Exactly one input: --cloud, --depth with --intrinsics, --mesh, --scene or --batch MANIFEST (one input a
line: PATH, 'cloud PATH', 'mesh PATH', 'depth PATH INTRINSICS' or 'scene NAME'; -o is then a folder).
Score of a grasp that holds: 0.75 / (1 + f_max / (m g)) + 0.25 * clamp(1 - max contact angle / atan(mu), 0, 1).
Defaults: soft_finger contacts, mu 0.5, gamma 0.003 m; mass 0.5 kg; gravity from the support plane.)");
  auto f = std::make_shared<RankFlags>();
  AddRankFlags(sub, f.get());
  return [f]() -> int {
    const SceneInput& in = f->common.input;
    ValidateRankFlags(*f);  // flag errors before any work
    if (!f->batch.empty()) return RunBatch(*f);
    std::string report;
    const RunOutcome o = RunPipeline(f->common, in, f->common.output, nullptr, f->num_samples, true,
                                     f->common.verbose ? &report : nullptr);
    if (f->common.verbose) std::cerr << report;
    std::cout << GraspTable(o.result, 10);
    std::cout << o.result.summary.candidates << " candidates, " << o.result.summary.collision_free
              << " collision free, " << o.result.summary.scored << " scored, "
              << o.result.summary.holding << " hold; " << WroteLine(f->common, o) << "\n";
    return kExitOk;
  };
}

}  // namespace graspeval::cli
