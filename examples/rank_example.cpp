// Ranking grasps from a perception stack: points and outward normals in the
// camera frame go in as Eigen views, ranked grasps with statuses come out.
//
//   rank_example [CLOUD.pcd]     (default: a generated box on a table)
#include <cstdio>
#include <string>
#include <utility>

#include "graspeval/graspeval.hpp"
#include "graspeval/collision/gripper.hpp"
#include "graspeval/perception/io.hpp"
#include "graspeval/pipeline/evaluator.hpp"
#include "graspeval/pipeline/prepare.hpp"
#include "graspeval/pipeline/scenes.hpp"

int main(int argc, char** argv) {
  using namespace graspeval;
  try {
    // 1. Points in the camera frame {B}: a recording, or a generated box on a table.
    Cloud cloud = argc > 1 ? perception::ReadCloud(argv[1]) : pipeline::MakeBoxOnTable().cloud;

    // 2. The scene preparation the command-line tool uses: outward normals
    //    (when the cloud has none), silhouette normals, the support plane and
    //    the collision scene.
    const pipeline::PreparedScene scene = pipeline::PrepareScene(std::move(cloud));

    // 3. The evaluator: immutable, shareable, deterministic for any thread count.
    pipeline::EvaluatorOptions options;   // soft finger, mu 0.5, 0.5 kg, gravity from the plane
    options.num_threads = 2;
    const pipeline::Evaluator evaluator(scene, collision::GripperPreset("franka_panda"), options);

    // 4. Sample, evaluate, rank.
    pipeline::RankOptions rank;
    rank.sampling.num_samples = 300;
    rank.top_k = 5;
    const pipeline::RankResult result = evaluator.Rank(rank, [](int done, int total) {
      std::fprintf(stderr, "\r%d/%d", done, total);
      return true;   // false would cancel
    });
    std::fprintf(stderr, "\n");

    for (const pipeline::GraspResult& g : result.grasps) {
      std::printf("rank %d  score %.3f  width %.4f m  squeeze %.2f N  TCP (%.3f, %.3f, %.3f)\n", g.rank, g.score, g.width_m,
                  g.metrics.required_force[0].max_normal_force_n, g.X_BG(0, 3), g.X_BG(1, 3), g.X_BG(2, 3));
    }
    std::printf("%s\n", result.summary.BriefReport().c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rank_example: %s\n", e.what());
    return 2;
  }
}
