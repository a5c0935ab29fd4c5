#include "pipeline_io.hpp"

#include "perception/file_util.hpp"
#include "util/strict_json.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <variant>
#include <sstream>
#include <unistd.h>

#include "cli.hpp"
#include "graspeval/perception/depth.hpp"
#include "graspeval/perception/io.hpp"
#include "graspeval/perception/normals.hpp"
#include "graspeval/perception/preprocess.hpp"
#include "graspeval/perception/sampling.hpp"
#include "graspeval/pipeline/contour_normals.hpp"
#include "graspeval/pipeline/html.hpp"
#include "graspeval/pipeline/pictures.hpp"
#include "graspeval/pipeline/graspnet.hpp"
#include "graspeval/pipeline/scenes.hpp"
#include "gripper_json.hpp"
#include "json_dump.hpp"

namespace graspeval::cli {
namespace {

// How the preparation took the input, for --verbose.
std::string ViewKind(const pipeline::PreparedScene& p) {
  if (p.from_mesh) return "mesh";
  if (p.single_view && p.viewpoint_inferred) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "single view (sensor inferred from the normals at %.3f,%.3f,%.3f)",
                  p.viewpoint_B.x(), p.viewpoint_B.y(), p.viewpoint_B.z());
    return buf;
  }
  if (p.single_view) return "single view";
  if (!p.fused) return "fused cloud (viewpoint inside its bounds)";
  char buf[160];
  std::snprintf(buf, sizeof buf, "fused cloud (%.0f%% of its points hidden from the viewpoint%s)",
                100.0 * p.occluded_fraction, p.normals_reoriented ? "; its normals oriented outward" : "");
  return buf;
}

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && Lower(s.substr(s.size() - suffix.size())) == suffix;
}

// A reader's message, with the file named once.
[[noreturn]] void Rethrow(const std::string& path, const std::exception& e) {
  const std::string what = e.what();
  throw InputError(what.find(path) != std::string::npos ? what : path + ": " + what);
}

bool FileReadable(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return f.good();
}

void RequireFile(const std::string& path) {
  if (!FileReadable(path)) throw InputError(path + ": cannot open file");
}

}  // namespace

std::string SceneInput::Label() const {
  if (!cloud.empty()) return cloud;
  if (!depth.empty()) return depth;
  if (!mesh.empty()) return mesh;
  if (!scene_name.empty()) return "scene:" + scene_name;
  return "(no input)";
}

Eigen::Vector3d ParseVector3(const std::string& text, const std::string& flag) {
  Eigen::Vector3d v;
  std::stringstream ss(text);
  std::string item;
  int n = 0;
  while (std::getline(ss, item, ',')) {
    if (n >= 3) throw InputError(flag + ": expected three comma-separated numbers, got '" + text + "'");
    try {
      size_t used = 0;
      v[n] = std::stod(item, &used);
      while (used < item.size() && std::isspace(static_cast<unsigned char>(item[used]))) ++used;
      if (used != item.size()) throw std::invalid_argument("trailing text");
    } catch (const std::exception&) {
      throw InputError(flag + ": '" + item + "' is not a number");
    }
    if (!std::isfinite(v[n])) throw InputError(flag + ": values must be finite");
    ++n;
  }
  if (n != 3) throw InputError(flag + ": expected three comma-separated numbers, got '" + text + "'");
  return v;
}

LoadedScene LoadScene(const SceneInput& input, const LoadOptions& options) {
  LoadedScene out;
  out.label = input.Label();
  const auto t = Clock::now();
  std::optional<Mesh> mesh;
  Cloud cloud;
  try {
    if (!input.scene_name.empty()) {
      try {
        cloud = pipeline::MakeNamedScene(input.scene_name).cloud;
      } catch (const std::invalid_argument& e) {
        throw InputError(std::string("--scene: ") + e.what());
      }
    } else if (!input.cloud.empty()) {
      RequireFile(input.cloud);
      cloud = perception::ReadCloud(input.cloud);
    } else if (!input.depth.empty()) {
      RequireFile(input.depth);
      if (input.intrinsics.empty()) throw InputError(input.depth + ": a depth image needs --intrinsics");
      RequireFile(input.intrinsics);
      cloud = perception::ReadDepthCloud(input.depth, input.intrinsics);
    } else if (!input.mesh.empty()) {
      RequireFile(input.mesh);
      mesh = perception::ReadMesh(input.mesh);
    } else {
      throw InputError("no input: give --cloud, --depth with --intrinsics, --mesh or --scene");
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    Rethrow(out.label, e);
  }
  out.read_s = Since(t);
  try {
    out.prepared = mesh ? pipeline::PrepareScene(*mesh, options.prepare) : pipeline::PrepareScene(std::move(cloud), options.prepare);
  } catch (const std::invalid_argument& e) {
    // The viewpoint is the one option a user gives here: name the flag.
    const std::string what = e.what();
    const std::string key = "PrepareOptions.viewpoint_B";
    if (what.rfind(key, 0) == 0) throw InputError(out.label + ": --viewpoint" + what.substr(key.size()));
    Rethrow(out.label, e);
  }
  return out;
}

std::vector<Eigen::Matrix4d> ReadGraspPoses(const std::string& path) {
  RequireFile(path);
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string text = ss.str();
  const nlohmann::json doc = internal::ParseJsonStrict(path, text);
  if (!doc.is_object()) throw InputError(path + ": expected an object with \"grasps\"");
  for (const auto& [key, value] : doc.items()) {
    (void)value;
    if (key != "grasps" && key != "summary") throw InputError(Where(path, 0, key) + ": unknown key");
  }
  if (!doc.contains("grasps")) throw InputError(Where(path, 0, "grasps") + ": missing");
  const nlohmann::json& grasps = doc["grasps"];
  if (!grasps.is_array()) throw InputError(Where(path, 0, "grasps") + ": expected an array");
  static const char* kKeys[] = {"rank", "score", "status", "pose", "width_m", "contacts", "metrics", "object", "inferred_contacts", "finger", "reason"};
  std::vector<Eigen::Matrix4d> poses;
  for (size_t i = 0; i < grasps.size(); ++i) {
    const std::string field = "grasps[" + std::to_string(i) + "]";
    const nlohmann::json& g = grasps[i];
    if (!g.is_object()) throw InputError(Where(path, 0, field) + ": expected an object");
    for (const auto& [key, value] : g.items()) {
      (void)value;
      if (std::find(std::begin(kKeys), std::end(kKeys), key) == std::end(kKeys))
        throw InputError(Where(path, 0, field + "." + key) + ": unknown key");
    }
    if (!g.contains("pose")) throw InputError(Where(path, 0, field + ".pose") + ": missing");
    const nlohmann::json& pose = g["pose"];
    Eigen::Matrix4d X;
    if (!pose.is_array() || pose.size() != 4) throw InputError(Where(path, 0, field + ".pose") + ": expected 4 rows of 4 numbers");
    for (int r = 0; r < 4; ++r) {
      const nlohmann::json& row = pose[static_cast<size_t>(r)];
      if (!row.is_array() || row.size() != 4) throw InputError(Where(path, 0, field + ".pose") + ": expected 4 rows of 4 numbers");
      for (int c = 0; c < 4; ++c) {
        const nlohmann::json& v = row[static_cast<size_t>(c)];
        if (!v.is_number()) throw InputError(Where(path, 0, field + ".pose") + ": expected numbers");
        X(r, c) = v.get<double>();
      }
    }
    const Eigen::Matrix3d R = X.block<3, 3>(0, 0);
    if (!X.allFinite() || (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-4 ||
        R.determinant() < 0.0 || (X.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9)
      throw InputError(Where(path, 0, field + ".pose") + ": not a rigid transform (rotation must be orthonormal, last row 0 0 0 1)");
    // Re-orthonormalise what passed the tolerance, so the evaluation sees a rotation.
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    X.block<3, 3>(0, 0) = svd.matrixU() * svd.matrixV().transpose();
    poses.push_back(X);
  }
  return poses;
}

std::vector<Eigen::Matrix4d> ReadGraspPoses(const std::string& path, const collision::ParallelJawGripper& gripper) {
  if (!EndsWith(path, ".npy")) return ReadGraspPoses(path);
  RequireFile(path);
  try {
    return pipeline::ReadGraspNetPoses(path, gripper);
  } catch (const std::invalid_argument& e) {
    Rethrow(path, e);
  }
}

std::vector<ManifestItem> ReadManifest(const std::string& path, std::vector<std::string>* line_errors) {
  RequireFile(path);
  std::ifstream f(path);
  std::string dir;
  const size_t slash = path.find_last_of('/');
  if (slash != std::string::npos) dir = path.substr(0, slash + 1);
  auto resolve = [&](const std::string& p) { return (!p.empty() && p[0] == '/') ? p : dir + p; };
  std::vector<ManifestItem> items;
  std::string line;
  int n = 0;
  while (std::getline(f, line)) {
    ++n;
    if (n > 1000000) throw InputError(Where(path, n) + ": too many lines");
    std::stringstream ls(line);
    std::vector<std::string> words;
    std::string w;
    while (ls >> w) words.push_back(w);
    if (words.empty() || words[0][0] == '#') continue;
    ManifestItem item;
    item.line = n;
    std::string error;
    const std::string kind = Lower(words[0]);
    if (kind == "cloud" && words.size() == 2) {
      item.input.cloud = resolve(words[1]);
    } else if (kind == "mesh" && words.size() == 2) {
      item.input.mesh = resolve(words[1]);
    } else if (kind == "depth" && words.size() == 3) {
      item.input.depth = resolve(words[1]);
      item.input.intrinsics = resolve(words[2]);
    } else if (kind == "scene" && words.size() == 2) {
      item.input.scene_name = words[1];
    } else if (words.size() == 1) {
      const std::string p = resolve(words[0]);
      if (EndsWith(p, ".obj") || EndsWith(p, ".stl")) {
        item.input.mesh = p;
      } else if (EndsWith(p, ".png") || EndsWith(p, ".tif") || EndsWith(p, ".tiff") || EndsWith(p, ".exr")) {
        item.input.depth = p;
        item.input.intrinsics = p.substr(0, p.find_last_of('.')) + ".intrinsics.json";
      } else {
        item.input.cloud = p;
      }
    } else {
      error = Where(path, n) + ": expected PATH, 'cloud PATH', 'mesh PATH', 'depth PATH INTRINSICS' or 'scene NAME'";
    }
    if (line_errors) line_errors->push_back(error);
    items.push_back(item);
  }
  if (items.empty()) throw InputError(path + ": the manifest lists no input");
  return items;
}

void WriteFileAtomic(const std::string& path, const std::string& text) {
  try {
    perception::internal::WriteFileAtomically(path, text);
  } catch (const std::invalid_argument& e) {
    throw InputError(e.what());
  }
}

std::string WroteLine(const PipelineFlags& flags, const RunOutcome& outcome) {
  std::string line = "wrote " + flags.output;
  if (!flags.html.empty()) {
    char buf[64];
    std::snprintf(buf, sizeof(buf), " (page %.2f MB)",
                  static_cast<double>(outcome.html_bytes) / 1e6);
    line += ", " + flags.html + buf;
  }
  return line;
}

std::string GraspTable(const pipeline::RankResult& result, int max_rows) {
  std::string out = "rank  score   width_m  f_max_N  antipodal  centre_B (m)\n";
  char buf[256];
  int rows = 0;
  for (const pipeline::GraspResult& g : result.grasps) {
    if (g.status != pipeline::GraspStatus::kOk) continue;
    if (rows++ >= max_rows) break;
    const double f = g.metrics.required_force.empty() ? NAN : g.metrics.required_force[0].max_normal_force_n;
    std::snprintf(buf, sizeof(buf), "%4d  %.3f  %7.4f  %7.3f  %-9s  (%+.3f, %+.3f, %+.3f)\n", g.rank, g.score, g.width_m, f,
                  !g.metrics.antipodal ? "-" : g.metrics.antipodal->value ? "yes" : "no", g.X_BG(0, 3), g.X_BG(1, 3), g.X_BG(2, 3));
    out += buf;
  }
  if (rows == 0) out += "(no grasp holds)\n";
  return out;
}

}  // namespace graspeval::cli

namespace graspeval::cli {

void AddPipelineFlags(CLI::App* sub, PipelineFlags* f, bool with_batch_hint) {
  sub->add_option("--cloud", f->input.cloud, "Point cloud in the sensor/object frame: .pcd, .ply, .xyz/.txt/.pts/.csv");
  sub->add_option("--depth", f->input.depth, "Depth image (16-bit PNG, 0 = no reading; or float TIFF/EXR), with --intrinsics");
  sub->add_option("--intrinsics", f->input.intrinsics, "Intrinsics JSON of --depth: width, height, fx, fy, cx, cy, depth_scale_m_per_unit");
  sub->add_option("--mesh", f->input.mesh, "Object mesh: .ply, .obj, .stl (metres)");
  sub->add_option("--scene", f->input.scene_name, "A generated scene instead of a file: box_on_table, cylinder_on_table");
  sub->add_option("--gripper", f->gripper,
                  "Gripper preset (franka_panda, robotiq_2f85; multi-finger hands: robotiq_3f_basic, robotiq_3f_wide, "
                  "circular_3finger) or gripper JSON file (\"type\": \"parallel_jaw\" or \"multi_finger\")")
      ->required();
  sub->add_option("-o,--output", f->output,
                  with_batch_hint ? "Output JSON (with --batch: the output folder)" : "Output JSON")->required();
  sub->add_option("--top", f->top_k, "Ranked grasps to keep (0 = all)")->capture_default_str();
  sub->add_option("--seed", f->seed, "Seed of the sampler (and of the plane RANSAC)")->capture_default_str();
  sub->add_option("--threads", f->threads, "Threads of every stage: normals, shape completion, candidate checks (the result does not depend on it)")->capture_default_str();
  sub->add_option("--mass-kg", f->mass_kg, "Object mass, kg (>= 0)")->capture_default_str();
  sub->add_option("--gravity", f->gravity,
                  "Gravity x,y,z in m/s^2 in the cloud frame. Default: -9.81 times the detected support plane's up "
                  "normal, else 9.81 along +y (the camera's down axis)");
  sub->add_option("--viewpoint", f->viewpoint,
                  "Sensor position x,y,z in metres in the cloud frame (default: the PCD VIEWPOINT, else the origin, "
                  "the camera centre of a camera-frame cloud). Normals face it and silhouette normals are turned "
                  "across its rays; it must lie outside the scene");
  sub->add_option("--max-occluded-fraction", f->max_occluded_fraction,
                  "An unorganized cloud seen from outside its bounds is a single view unless more than this share of "
                  "its points lies behind others as seen from the viewpoint; then it is fused (a scan merged from all "
                  "sides): outward normals, no completion, approaches from all round. In [0, 1]; 1 takes every such "
                  "cloud for a single view")
      ->capture_default_str();
  sub->add_option("--complete", f->complete,
                  "Shape completion of each object on single views: the hidden side from a fitted cylinder, box or "
                  "sphere (primitive), a mirror checked against what the sensor saw (symmetry), the hidden side of "
                  "the points' convex hull (hull), the primitive when one fits else the mirror, or the hull where no "
                  "support plane is found (auto), or none. Completed surface is a contact surface and an obstacle")
      ->check(CLI::IsMember({"none", "primitive", "symmetry", "hull", "auto"}))
      ->capture_default_str();
  sub->add_option("--inferred", f->inferred,
                  "Grasps with a contact on completed (unseen) surface: rank them as any other (ok); make them hold "
                  "with the friction scaled by --inferred-friction-factor and multiply their score by 0.7 per "
                  "inferred contact (penalize); or reject them with status inferred_contact (reject)")
      ->check(CLI::IsMember({"ok", "penalize", "reject"}))
      ->capture_default_str();
  sub->add_option("--inferred-friction-factor", f->inferred_friction_factor,
                  "With --inferred penalize: the friction coefficients (mu and the torsional one) a grasp with an "
                  "inferred contact must hold with, as a share of the given ones, in (0, 1]. A guessed surface's "
                  "normals are only as good as the guess")
      ->capture_default_str();
  sub->add_option("--contact-model", f->contact_model,
                  "frictionless, point_friction, soft_finger or elliptic_soft_finger")->capture_default_str();
  sub->add_option("--friction-coefficient", f->friction_coefficient, "mu (dimensionless, >= 0)")->capture_default_str();
  sub->add_option("--torsional-friction-coefficient", f->torsional_friction_coefficient_m,
                  "gamma of soft_finger, metres (>= 0)")->capture_default_str();
  sub->add_option("--max-grip-force", f->max_grip_force_n,
                  "Largest normal force per finger, N (0 = the gripper's: franka_panda 70, robotiq_2f85 235, else 100)")
      ->capture_default_str();
  sub->add_option("--robust", f->robust_samples,
                  "Robust quality: S perturbed worlds per reported grasp (pose, friction, centre of mass; the contact "
                  "search and the mechanics run again in each); adds metrics.robust {p_hold, p_force_closure, "
                  "required_force_quantiles_N [q10, q50, q90], samples}. 0 = off")
      ->capture_default_str();
  sub->add_option("--pose-sigma-m", f->pose_sigma_m, "Robust: gripper translation error per axis, m")
      ->capture_default_str();
  sub->add_option("--pose-sigma-rad", f->pose_sigma_rad, "Robust: gripper rotation error per axis (about the TCP), rad")
      ->capture_default_str();
  sub->add_option("--mu-sigma", f->mu_sigma, "Robust: friction coefficient error (truncated at 0; gamma scales with mu)")
      ->capture_default_str();
  sub->add_option("--com-sigma-m", f->com_sigma_m, "Robust: centre-of-mass error per axis, m")->capture_default_str();
  sub->add_option("--normal-sigma-rad", f->normal_sigma_rad, "Robust: contact normal tilt per tangent axis, rad")
      ->capture_default_str();
  sub->add_option("--mass-sigma-kg", f->mass_sigma_kg, "Robust: object mass error, kg (truncated at 0)")
      ->capture_default_str();
  sub->add_option("--rank-by", f->rank_by,
                  "Order of the ranked grasps: nominal score, or robust p_hold (needs --robust; then every holding "
                  "candidate is estimated, not only the top ones: S times the mechanics of the holding candidates)")
      ->capture_default_str();
  sub->add_flag("--keep-rejected", f->keep_rejected, "Also write rejected candidates (with their status, no rank)");
  sub->add_flag("--verbose", f->verbose, "Per-stage timing breakdown on stderr");
  sub->add_option("--ply", f->ply, "Write a PLY of the cloud with the top grippers drawn in, coloured by score");
  sub->add_option("--png", f->png, "Write a PNG render of the cloud with the top grippers");
  sub->add_option("--html", f->html,
                  "Write one self-contained interactive page (opens offline): the cloud in its "
                  "colours, the listed grippers coloured by score, their metrics, and rejected "
                  "candidates when kept");
  sub->add_option("--graspnet-out", f->graspnet_out,
                  "Also write the grasps as a graspnetAPI array (.npy, K x 17 float64, graspnetAPI's gripper frame)");
}

pipeline::EvaluatorOptions EvaluatorOptionsFromFlags(const PipelineFlags& f) {
  pipeline::EvaluatorOptions o;
  if (!(f.mass_kg >= 0.0) || !std::isfinite(f.mass_kg)) throw InputError("--mass-kg: must be a finite number >= 0");
  if (f.top_k < 0) throw InputError("--top: must be >= 0");
  if (!(f.min_separation_m >= 0.0) || !std::isfinite(f.min_separation_m))
    throw InputError("--min-separation-m: must be a finite number >= 0");
  if (!(f.min_separation_rad >= 0.0) || !std::isfinite(f.min_separation_rad))
    throw InputError("--min-separation-rad: must be a finite number >= 0");
  if (f.threads < 1 || f.threads > 256) throw InputError("--threads: must be in [1, 256]");
  if (!(f.friction_coefficient >= 0.0) || !std::isfinite(f.friction_coefficient))
    throw InputError("--friction-coefficient: must be a finite number >= 0");
  if (!(f.torsional_friction_coefficient_m >= 0.0) || !std::isfinite(f.torsional_friction_coefficient_m))
    throw InputError("--torsional-friction-coefficient: must be a finite number >= 0");
  if (!(f.max_grip_force_n >= 0.0) || !std::isfinite(f.max_grip_force_n))
    throw InputError("--max-grip-force: must be a finite number >= 0");
  try {
    o.contact_model.type = mechanics::ParseContactModelType(f.contact_model);
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("--contact-model: ") + e.what());
  }
  o.contact_model.friction_coefficient = f.friction_coefficient;
  o.contact_model.torsional_friction_coefficient_m = f.torsional_friction_coefficient_m;
  o.mass_kg = f.mass_kg;
  if (!f.gravity.empty()) o.gravity_mps2 = ParseVector3(f.gravity, "--gravity");
  if (f.max_grip_force_n > 0.0) o.max_grip_force_n = f.max_grip_force_n;
  o.num_threads = f.threads;
  if (f.inferred == "ok")
    o.inferred = pipeline::InferredPolicy::kOk;
  else if (f.inferred == "penalize")
    o.inferred = pipeline::InferredPolicy::kPenalize;
  else if (f.inferred == "reject")
    o.inferred = pipeline::InferredPolicy::kReject;
  else
    throw InputError("--inferred: must be ok, penalize or reject, not '" + f.inferred + "'");
  if (!(f.inferred_friction_factor > 0.0 && f.inferred_friction_factor <= 1.0))
    throw InputError("--inferred-friction-factor: must be a number in (0, 1]");
  o.inferred_friction_factor = f.inferred_friction_factor;
  try {
    o.Validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(e.what());
  }
  return o;
}

pipeline::RobustOptions RobustOptionsFromFlags(const PipelineFlags& f) {
  pipeline::RobustOptions o;
  if (f.robust_samples < 0 || f.robust_samples > 1000000) throw InputError("--robust: must be in [0, 1000000]");
  const auto sigma = [](double v, double max, const char* flag, const char* range) {
    if (!(v >= 0.0 && v <= max)) throw InputError(std::string(flag) + ": must be a number in " + range);
    return v;
  };
  o.samples = std::max(1, f.robust_samples);
  o.pose_sigma_m = sigma(f.pose_sigma_m, 1.0, "--pose-sigma-m", "[0, 1] (metres)");
  o.pose_sigma_rad = sigma(f.pose_sigma_rad, 1.0, "--pose-sigma-rad", "[0, 1] (radians)");
  o.mu_sigma = sigma(f.mu_sigma, 10.0, "--mu-sigma", "[0, 10]");
  o.com_sigma_m = sigma(f.com_sigma_m, 1.0, "--com-sigma-m", "[0, 1] (metres)");
  o.normal_sigma_rad = sigma(f.normal_sigma_rad, 1.0, "--normal-sigma-rad", "[0, 1] (radians)");
  o.mass_sigma_kg = sigma(f.mass_sigma_kg, 1e6, "--mass-sigma-kg", "[0, 1e6] (kg)");
  o.seed = f.seed;
  RankByFromFlags(f);
  try {
    o.Validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("--robust: ") + e.what());
  }
  return o;
}

pipeline::RankBy RankByFromFlags(const PipelineFlags& f) {
  if (f.rank_by == "nominal") return pipeline::RankBy::kNominal;
  if (f.rank_by != "robust") throw InputError("--rank-by: must be nominal or robust, not '" + f.rank_by + "'");
  if (f.robust_samples <= 0) throw InputError("--rank-by: robust needs --robust S (S > 0)");
  return pipeline::RankBy::kRobust;
}

pipeline::PrepareOptions PrepareOptionsFromFlags(const PipelineFlags& f) {
  pipeline::PrepareOptions o;
  o.seed = f.seed;
  if (!f.viewpoint.empty()) o.viewpoint_B = ParseVector3(f.viewpoint, "--viewpoint");
  if (!(f.max_occluded_fraction >= 0.0 && f.max_occluded_fraction <= 1.0))
    throw InputError("--max-occluded-fraction: must be a number in [0, 1]");
  o.max_occluded_fraction = f.max_occluded_fraction;
  if (f.complete == "none")
    o.completion.method = perception::CompletionMethod::kNone;
  else if (f.complete == "primitive")
    o.completion.method = perception::CompletionMethod::kPrimitive;
  else if (f.complete == "symmetry")
    o.completion.method = perception::CompletionMethod::kSymmetry;
  else if (f.complete == "hull")
    o.completion.method = perception::CompletionMethod::kHull;
  else if (f.complete == "auto")
    o.completion.method = perception::CompletionMethod::kAuto;
  else
    throw InputError("--complete: must be none, primitive, symmetry, hull or auto, not '" + f.complete + "'");
  if (f.threads < 1 || f.threads > 256) throw InputError("--threads: must be in [1, 256]");
  // --threads bounds every stage: clusters completed at once, and the normal
  // and silhouette passes (whose own default is every core).
  o.num_threads = f.threads;
  o.normals.num_threads = f.threads;
  o.silhouette.num_threads = f.threads;
  return o;
}

ProgressBar::ProgressBar(std::string label) : label_(std::move(label)), enabled_(::isatty(2) != 0) {}
ProgressBar::~ProgressBar() { Finish(); }

void ProgressBar::Update(int done, int total, const std::string& note) {
  if (!enabled_ || total <= 0) return;
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(static_cast<long>(kWidth) * done / total);
  std::string bar(static_cast<size_t>(filled), '#');
  bar.resize(kWidth, '.');
  std::fprintf(stderr, "\r%s [%s] %d/%d %s\033[K", label_.c_str(), bar.c_str(), done, total, note.c_str());
  std::fflush(stderr);
  drawn_ = true;
}

void ProgressBar::Finish() {
  if (enabled_ && drawn_) {
    std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
  }
  drawn_ = false;
}

}  // namespace graspeval::cli

namespace graspeval::cli {

RunOutcome RunPipeline(const PipelineFlags& flags, const SceneInput& input, const std::string& output,
                       const std::vector<Eigen::Matrix4d>* poses, int num_samples, bool show_progress,
                       std::string* stage_report) {
  const auto t0 = Clock::now();
  const pipeline::EvaluatorOptions options = EvaluatorOptionsFromFlags(flags);
  const pipeline::RobustOptions robust = RobustOptionsFromFlags(flags);
  const pipeline::RankBy rank_by = RankByFromFlags(flags);
  const bool with_robust = flags.robust_samples > 0;
  const GripperModel model = LoadGripper(flags.gripper);
  const collision::ParallelJawGripper* jaw = std::get_if<collision::ParallelJawGripper>(&model);
  const collision::MultiFingerHand* hand = std::get_if<collision::MultiFingerHand>(&model);
  if (hand && !flags.graspnet_out.empty())
    throw InputError("--graspnet-out: graspnetAPI arrays describe parallel-jaw grasps; --gripper " + flags.gripper +
                     " is a multi-finger hand");
  LoadOptions lo;
  lo.prepare = PrepareOptionsFromFlags(flags);
  const LoadedScene scene = LoadScene(input, lo);
  const pipeline::PreparedScene& prepared = scene.prepared;
  const auto t_built = Clock::now();
  std::optional<pipeline::Evaluator> built;
  if (jaw)
    built.emplace(prepared, *jaw, options);
  else
    built.emplace(prepared, *hand, options);
  const pipeline::Evaluator& evaluator = *built;
  const double setup_s = Since(t_built);

  ProgressBar bar(poses ? "evaluate" : "rank");
  pipeline::ProgressCallback progress;
  if (show_progress && bar.enabled())
    progress = [&bar](int done, int total) {
      bar.Update(done, total, "candidates");
      return true;
    };
  RunOutcome out;
  if (poses && with_robust) {
    out.result = pipeline::EvaluateRobustPoses(evaluator, *poses, flags.given_order ? 0 : flags.top_k,
                                               flags.given_order || flags.keep_rejected, robust, rank_by, progress);
    if (flags.given_order) pipeline::OrderByCandidate(&out.result.grasps);
  } else if (poses && flags.given_order) {
    out.result = evaluator.Evaluate(*poses, 0, true, progress);
    pipeline::OrderByCandidate(&out.result.grasps);
  } else if (poses) {
    out.result = evaluator.Evaluate(*poses, flags.top_k, flags.keep_rejected, progress);
  } else {
    pipeline::RankOptions ro;
    ro.sampling.num_samples = num_samples;
    ro.seed = flags.seed;
    ro.top_k = flags.top_k;
    ro.keep_rejected = flags.keep_rejected;
    ro.min_separation_m = flags.min_separation_m;
    ro.min_separation_rad = flags.min_separation_rad;
    ro.screen_approaches = !flags.no_approach_screen;
    out.result = with_robust ? pipeline::RankRobust(evaluator, ro, robust, rank_by, progress) : evaluator.Rank(ro, progress);
  }
  bar.Finish();
  out.result.summary.normals_s = prepared.timings.normals_s;
  for (const auto& g : out.result.grasps)
    if (g.status == pipeline::GraspStatus::kOk) {
      out.best_score = g.score;
      break;
    }

  RunInfo info;
  info.input = scene.label;
  info.gripper = flags.gripper;
  info.seed = flags.seed;
  info.read_s = scene.read_s;
  info.prepare = prepared.timings;
  info.completion = CompletionJson(prepared, lo.prepare);
  if (with_robust) info.robust = robust;
  info.rank_by = rank_by;
  const auto t_write = Clock::now();
  const nlohmann::json doc = ResultJson(out.result, info);
  WriteFileAtomic(output, DumpJson(doc, 1) + "\n");
  if (!flags.graspnet_out.empty()) {
    try {
      pipeline::WriteGraspNet(flags.graspnet_out, out.result.grasps, *jaw);
    } catch (const std::invalid_argument& e) {
      throw InputError(e.what());
    }
  }
  const int draw = flags.top_k > 0 ? std::min(flags.top_k, 5) : 5;   // more would hide the object
  try {
    if (!flags.ply.empty()) pipeline::WriteGraspsPly(flags.ply, prepared.cloud.points, evaluator.DrawGrasps(out.result.grasps, draw),
                                                      &prepared.observed);
    if (!flags.png.empty()) {
      pipeline::RenderOptions ro;
      ro.width_px = flags.png_width_px;
      ro.height_px = flags.png_height_px;
      pipeline::WriteGraspsPng(flags.png, prepared.cloud,
                               evaluator.DrawGrasps(out.result.grasps, draw), ro,
                               &prepared.observed);
    }
    if (!flags.html.empty()) {
      // Every listed grasp, rejected ones too: open at the contact width, or
      // fully open when the contact search never ran.
      std::vector<std::vector<collision::OrientedBox>> boxes;
      for (const pipeline::GraspResult& g : out.result.grasps) {
        if (g.status == pipeline::GraspStatus::kInvalidPose) {
          boxes.emplace_back();
          continue;
        }
        if (hand) {
          boxes.push_back(collision::HandBoxes(*hand, Eigen::Isometry3d(g.X_BG), g.travel_m));
          continue;
        }
        const double opening = g.width_m > 0.0 ? g.width_m : jaw->max_opening_m;
        boxes.push_back(collision::GripperBoxes(*jaw, Eigen::Isometry3d(g.X_BG), opening));
      }
      pipeline::HtmlOptions ho;
      ho.title = "graspeval: " + scene.label;
      const pipeline::HtmlReport hr =
          pipeline::WriteGraspsHtml(flags.html, prepared.cloud, &prepared.observed,
                                    out.result.grasps, boxes, doc["summary"].dump(), ho);
      out.html_bytes = hr.bytes;
      out.html_points = hr.points_written;
    }
  } catch (const std::runtime_error& e) {
    throw InputError(e.what());
  }
  const double write_s = Since(t_write);
  out.wall_s = Since(t0);
  if (stage_report) {
    const pipeline::RankSummary& s = out.result.summary;
    char buf[1280];
    std::snprintf(buf, sizeof(buf),
                  "%s: %ld points, %s, support plane %s, %d object cluster(s), gravity (%.3f, %.3f, %.3f) m/s^2, max grip force %.0f N\n"
                  "  read        %8.4f s\n  normals     %8.4f s\n  plane       %8.4f s\n"
                  "  completion  %8.4f s (%d of %d clusters completed, %ld inferred points)\n  scene       %8.4f s\n"
                  "  setup       %8.4f s (object clusters)\n  sampling    %8.4f s (%ld pair searches, %ld line walks, %ld pairs, %ld approaches screened out)\n"
                  "  collision   %8.4f s (thread time; contact search included)\n  solve       %8.4f s (thread time)\n"
                  "  evaluation  %8.4f s wall, %d thread(s), %.0f candidates/s\n"
                  "  ranking     %8.4f s wall (sampling + evaluation + ordering), %.0f candidates/s\n"
                  "  robust      %8.4f s wall\n  write       %8.4f s\n  total       %8.4f s\n",
                  scene.label.c_str(), static_cast<long>(prepared.cloud.size()), ViewKind(prepared).c_str(),
                  prepared.support_plane ? "found" : "none",
                  evaluator.num_object_clusters(), evaluator.gravity_mps2().x(), evaluator.gravity_mps2().y(),
                  evaluator.gravity_mps2().z(), evaluator.max_grip_force_n(), scene.read_s, prepared.timings.normals_s, prepared.timings.plane_s,
                  prepared.timings.completion_s, info.completion.value("clusters_completed", 0),
                  info.completion.value("clusters_tried", 0), prepared.num_inferred, prepared.timings.scene_s, setup_s, s.sampling_s, s.pair_searches, s.line_walks, s.pairs_found, s.approaches_screened, s.collision_s, s.solve_s, s.evaluate_wall_s, s.num_threads,
                  s.evaluate_wall_s > 0 ? s.candidates / s.evaluate_wall_s : 0.0, s.total_s,
                  s.total_s > 0 ? s.candidates / s.total_s : 0.0, s.robust_s, write_s, out.wall_s);
    std::string report = buf;
    report += "  statuses:";
    for (int k = 0; k < pipeline::kNumGraspStatuses; ++k)
      if (s.status_counts[k] > 0)
        report += " " + std::string(pipeline::ToString(static_cast<pipeline::GraspStatus>(k))) + " " + std::to_string(s.status_counts[k]);
    report += "\n";
    // Per object, largest first (at most 12 lines).
    if (!s.per_object.empty()) {
      std::vector<const pipeline::ObjectSummary*> order;
      for (const pipeline::ObjectSummary& o : s.per_object) order.push_back(&o);
      std::stable_sort(order.begin(), order.end(),
                       [](const pipeline::ObjectSummary* a, const pipeline::ObjectSummary* b) {
                         return a->info.points > b->info.points;
                       });
      report +=
          "  objects (largest first): id points width_mm height_mm fits searches pairs scored holding "
          "across\n";
      const size_t shown = std::min<size_t>(order.size(), 12);
      for (size_t k = 0; k < shown; ++k) {
        const pipeline::ObjectSummary& o = *order[k];
        char line[200];
        std::snprintf(line, sizeof(line), "    %4d %7d %6.0f %6.0f   %s %6ld %6ld %6d %6d %6d\n",
                      o.info.object, o.info.points, 1000.0 * o.info.width_m,
                      1000.0 * o.info.height_m, o.info.fits_stroke ? "yes" : " no",
                      o.pair_searches, o.pairs_found, o.scored, o.holding, o.holding_across);
        report += line;
      }
      if (order.size() > shown)
        report += "    ... " + std::to_string(order.size() - shown) +
                  " smaller object(s) in summary.per_object\n";
    }
    if (out.html_bytes > 0)
      report += "  html page   " + std::to_string(out.html_bytes) + " bytes, " +
                std::to_string(out.html_points) + " points\n";
    *stage_report = report;
  }
  return out;
}

}  // namespace graspeval::cli
