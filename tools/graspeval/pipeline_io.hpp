// Reading and writing the pipeline's files: scene inputs (cloud, depth image,
// mesh, generated scene) turned into a collision scene, grasp lists, batch
// manifests, results as JSON and the picture files. All parse errors are
// cli::InputError naming the file and, where known, line or field.
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <Eigen/Core>

#include <optional>
#include <string>
#include <vector>

#include "graspeval/cloud.hpp"
#include "graspeval/collision/gripper.hpp"
#include "graspeval/collision/scene.hpp"
#include "graspeval/pipeline/evaluator.hpp"
#include "graspeval/pipeline/prepare.hpp"
#include "graspeval/pipeline/robust.hpp"
#include "report/result_json.hpp"

namespace graspeval::cli {

/// Exactly one of the inputs is set.
struct SceneInput {
  std::string cloud;        ///< PCD / PLY / plain text cloud
  std::string depth;        ///< depth image, with `intrinsics`
  std::string intrinsics;   ///< intrinsics JSON for `depth`
  std::string mesh;         ///< PLY / OBJ / STL object model
  std::string scene_name;   ///< a generated scene (pipeline::NamedScenes())
  std::string Label() const;   ///< the file or scene name, for messages
};

/// Settings of LoadScene: the scene preparation's (seed, viewpoint, plane).
struct LoadOptions {
  pipeline::PrepareOptions prepare;
};

/// An input read and prepared for the Evaluator.
struct LoadedScene {
  std::string label;
  pipeline::PreparedScene prepared;
  double read_s = 0.0;
};

/// Reads the input and prepares it (pipeline::PrepareScene: normals when the
/// file has none, silhouette normals, support plane, collision scene). Throws
/// InputError on unreadable or malformed files, an input with fewer than 10
/// usable points and a viewpoint inside the scene.
LoadedScene LoadScene(const SceneInput& input, const LoadOptions& options);

/// Parses "x,y,z" (three finite numbers); InputError naming `flag` otherwise.
Eigen::Vector3d ParseVector3(const std::string& text, const std::string& flag);

/// Reads grasp poses by extension: a graspnetAPI array (.npy, see
/// pipeline/graspnet.hpp; converted to X_BG for `gripper`), else JSON as below.
std::vector<Eigen::Matrix4d> ReadGraspPoses(const std::string& path, const collision::ParallelJawGripper& gripper);

/// Reads grasp poses: {"grasps": [{"pose": [[4 numbers] x 4], ...}, ...]} with
/// the keys of the result format (rank, score, status, pose, width_m, contacts,
/// metrics; pose required) and an optional "summary"; unknown keys are errors.
/// A pose must be a rigid transform (orthonormal rotation, last row 0 0 0 1).
std::vector<Eigen::Matrix4d> ReadGraspPoses(const std::string& path);

/// One line of a batch manifest.
struct ManifestItem {
  int line = 0;          ///< 1-based line in the manifest
  SceneInput input;
};

/// One input a line: "PATH" (by extension: .pcd .ply .xyz .txt .pts .csv a
/// cloud; .obj .stl a mesh; .png .tif .tiff .exr a depth image with the sidecar
/// STEM.intrinsics.json), or "cloud PATH", "mesh PATH", "depth PATH
/// INTRINSICS", or "scene NAME". Relative paths are relative to the manifest's
/// folder; blank lines and lines starting with '#' are skipped. Throws
/// InputError for an unreadable manifest or an empty one; a line that cannot be
/// understood is returned with an empty input and reported by the batch.
std::vector<ManifestItem> ReadManifest(const std::string& path, std::vector<std::string>* line_errors);

/// The flags `rank` and `evaluate` share.
struct PipelineFlags {
  SceneInput input;
  std::string gripper;
  std::string output;
  int top_k = 10;
  std::uint64_t seed = 1;
  int threads = 1;
  double mass_kg = 0.5;
  std::string gravity;                       ///< "x,y,z" or empty (default from the plane)
  std::string viewpoint;                     ///< "x,y,z" or empty (the cloud's, else the origin)
  double max_occluded_fraction = 0.25;       ///< PrepareOptions::max_occluded_fraction
  std::string complete = "auto";             ///< none | primitive | symmetry | auto
  std::string inferred = "penalize";         ///< ok | penalize | reject
  double inferred_friction_factor = 0.8;     ///< penalize: mu scale for grasps with inferred contacts
  double min_separation_m = 0.01;            ///< rank: near-duplicate suppression (0 = off)
  double min_separation_rad = 0.5;
  bool no_approach_screen = false;  ///< rank: emit every sampled approach (RankOptions::screen_approaches off)
  std::string contact_model = "soft_finger";
  double friction_coefficient = 0.5;
  double torsional_friction_coefficient_m = 0.003;
  double max_grip_force_n = 0.0;             ///< 0: the gripper's default
  bool keep_rejected = false;
  bool verbose = false;
  // Robust quality (pipeline::RobustOptions); robust_samples 0: off.
  int robust_samples = 0;
  double pose_sigma_m = 0.005;
  double pose_sigma_rad = 0.05;
  double mu_sigma = 0.1;
  double com_sigma_m = 0.01;
  double normal_sigma_rad = 0.0;
  double mass_sigma_kg = 0.0;
  std::string rank_by = "nominal";           ///< nominal | robust
  std::string ply;
  std::string png;
  std::string html;        ///< interactive page (pipeline::WriteGraspsHtml)
  int png_width_px = 640;  ///< size of the --png picture (the batch's thumbnails are smaller)
  int png_height_px = 480;
  std::string graspnet_out;                  ///< graspnetAPI .npy of the written grasps
  /// evaluate without --top: every given pose, in the given order, with its status.
  bool given_order = false;
};

/// Registers the shared flags on `sub`.
void AddPipelineFlags(CLI::App* sub, PipelineFlags* flags, bool with_batch_hint);

/// Validates the flag values (InputError naming the flag) and maps them onto
/// the Evaluator's options.
pipeline::EvaluatorOptions EvaluatorOptionsFromFlags(const PipelineFlags& flags);

/// The robust evaluation's options of the flags (--robust S and the sigmas),
/// and the ranking order (--rank-by); InputError naming the flag. Without
/// --robust, --rank-by robust is an error.
pipeline::RobustOptions RobustOptionsFromFlags(const PipelineFlags& flags);
pipeline::RankBy RankByFromFlags(const PipelineFlags& flags);

/// The scene preparation's options of the flags (seed, viewpoint, completion,
/// threads); InputError naming the flag.
pipeline::PrepareOptions PrepareOptionsFromFlags(const PipelineFlags& flags);

/// Draws a progress bar on stderr when it is a terminal; a no-op otherwise.
class ProgressBar {
 public:
  explicit ProgressBar(std::string label);
  ~ProgressBar();
  void Update(int done, int total, const std::string& note = {});
  void Finish();
  bool enabled() const { return enabled_; }

 private:
  std::string label_;
  bool enabled_ = false;
  bool drawn_ = false;
};

/// The outcome of one pipeline run (one input).
struct RunOutcome {
  pipeline::RankResult result;
  double best_score = 0.0;
  double wall_s = 0.0;
  std::size_t html_bytes = 0;  ///< size of the --html page, 0 when none was written
  long html_points = 0;        ///< cloud points on the page (after decimation)
};

/// Loads `input`, evaluates `poses` (evaluate) or samples `num_samples`
/// candidates (rank), writes the JSON to `output` (and the PLY/PNG/HTML when asked)
/// and returns the result. `stage_report`: when non-null, receives the
/// per-stage timing lines of --verbose. Throws InputError on bad input.
RunOutcome RunPipeline(const PipelineFlags& flags, const SceneInput& input, const std::string& output,
                       const std::vector<Eigen::Matrix4d>* poses, int num_samples, bool show_progress,
                       std::string* stage_report);

/// The result document, the summary's "completion" object and what goes into the
/// document besides the grasps: one serializer for the command-line tool and the
/// Python package (src/report).
using report::CompletionJson;
using report::ResultJson;
using report::RunInfo;

/// Writes `text` to `path` through a temporary file and a rename, so no partial
/// file is ever left under `path`. InputError when it cannot be written.
void WriteFileAtomic(const std::string& path, const std::string& text);

/// "wrote OUT.json[, PAGE.html (page 1.23 MB)]": the end of rank's and evaluate's summary line.
std::string WroteLine(const PipelineFlags& flags, const RunOutcome& outcome);

/// The top grasps as a short table (rank, score, width, required force, centre).
std::string GraspTable(const pipeline::RankResult& result, int max_rows);

}  // namespace graspeval::cli
