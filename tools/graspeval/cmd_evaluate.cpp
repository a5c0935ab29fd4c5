// graspeval evaluate: score given grasp poses on a scene.
#include <iostream>
#include <memory>
#include <variant>

#include "cli.hpp"
#include "gripper_json.hpp"
#include "pipeline_io.hpp"

namespace graspeval::cli {

Runner AddEvaluateCommand(CLI::App& root) {
  CLI::App* sub = root.add_subcommand("evaluate", "Evaluate given grasp poses on a cloud, depth image or mesh");
  sub->footer(R"(--grasps FILE.json: {"grasps": [{"pose": [[...4], [...4], [...4], [0, 0, 0, 1]], ...}]}, the grasp
objects of the rank output (pose X_BG required, row-major), or FILE.npy: graspnetAPI grasp rows
[score, width, height, depth, R (9), t (3), object_id] in graspnetAPI's gripper frame (converted to X_BG:
see the README). Without --top every given pose is written, in the given order, with its status (rank on
those that hold); with --top K only the K best, and the rejected ones with --keep-rejected.)");
  auto f = std::make_shared<PipelineFlags>();
  auto grasps = std::make_shared<std::string>();
  AddPipelineFlags(sub, f.get(), false);
  sub->get_option("--top")
      ->description("Keep only the K best grasps (default: every given pose, in the given order)")
      ->default_str("");
  sub->add_option("--grasps", *grasps, "Grasp poses to evaluate (JSON, or graspnetAPI .npy)")->required();
  return [f, grasps, sub]() -> int {
    f->given_order = sub->get_option("--top")->count() == 0;
    if (f->given_order) f->top_k = 0;
    const SceneInput& in = f->input;
    const int given = !in.cloud.empty() + !in.depth.empty() + !in.mesh.empty() + !in.scene_name.empty();
    if (given != 1) throw InputError("evaluate: give exactly one of --cloud, --depth, --mesh, --scene");
    EvaluatorOptionsFromFlags(*f);
    RobustOptionsFromFlags(*f);
    const GripperModel model = LoadGripper(f->gripper);
    std::vector<Eigen::Matrix4d> poses;
    if (const auto* jaw = std::get_if<collision::ParallelJawGripper>(&model)) {
      poses = ReadGraspPoses(*grasps, *jaw);
    } else {
      const std::string& path = *grasps;
      if (path.size() >= 4 && (path.compare(path.size() - 4, 4, ".npy") == 0 || path.compare(path.size() - 4, 4, ".NPY") == 0))
        throw InputError(path + ": graspnetAPI arrays describe parallel-jaw grasps; --gripper " + f->gripper +
                         " is a multi-finger hand");
      poses = ReadGraspPoses(path);
    }
    std::string report;
    const RunOutcome o = RunPipeline(*f, in, f->output, &poses, 0, true, f->verbose ? &report : nullptr);
    if (f->verbose) std::cerr << report;
    std::cout << GraspTable(o.result, 10);
    std::cout << o.result.summary.candidates << " grasps, " << o.result.summary.holding << " hold; "
              << WroteLine(*f, o) << "\n";
    return kExitOk;
  };
}

}  // namespace graspeval::cli
