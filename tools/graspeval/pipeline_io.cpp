#include "pipeline_io.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include "cli.hpp"
#include "graspeval/perception/depth.hpp"
#include "graspeval/perception/io.hpp"
#include "graspeval/perception/normals.hpp"
#include "graspeval/perception/preprocess.hpp"
#include "graspeval/perception/sampling.hpp"
#include "graspeval/pipeline/contour_normals.hpp"
#include "graspeval/pipeline/scenes.hpp"
#include "gripper_json.hpp"
#include "json_dump.hpp"

namespace graspeval::cli {
namespace {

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

nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json Vec(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(Num(v[i]));
  return a;
}

// Line of a byte offset in a text, 1-based.
long LineOf(const std::string& text, size_t byte) {
  return 1 + static_cast<long>(std::count(text.begin(), text.begin() + static_cast<long>(std::min(byte, text.size())), '\n'));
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
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(Where(path, LineOf(text, e.byte > 0 ? e.byte - 1 : 0)) + ": malformed JSON");
  } catch (const nlohmann::json::exception& e) {  // e.g. a number beyond double's range
    throw InputError(Where(path) + ": malformed JSON: " + e.what());
  }
  if (!doc.is_object()) throw InputError(path + ": expected an object with \"grasps\"");
  for (const auto& [key, value] : doc.items()) {
    (void)value;
    if (key != "grasps" && key != "summary") throw InputError(Where(path, 0, key) + ": unknown key");
  }
  if (!doc.contains("grasps")) throw InputError(Where(path, 0, "grasps") + ": missing");
  const nlohmann::json& grasps = doc["grasps"];
  if (!grasps.is_array()) throw InputError(Where(path, 0, "grasps") + ": expected an array");
  static const char* kKeys[] = {"rank", "score", "status", "pose", "width_m", "contacts", "metrics", "object"};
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

nlohmann::json ResultJson(const pipeline::RankResult& result, const RunInfo& info) {
  nlohmann::json grasps = nlohmann::json::array();
  for (const pipeline::GraspResult& g : result.grasps) {
    nlohmann::json j;
    if (g.status == pipeline::GraspStatus::kOk) j["rank"] = g.rank;
    j["score"] = Num(g.score);
    j["status"] = std::string(pipeline::ToString(g.status));
    nlohmann::json pose = nlohmann::json::array();
    for (int r = 0; r < 4; ++r) pose.push_back(Vec(g.X_BG.row(r).transpose()));
    j["pose"] = pose;
    j["width_m"] = Num(g.width_m);
    if (g.object >= 0) j["object"] = g.object;
    nlohmann::json contacts = nlohmann::json::array();
    for (const mechanics::Contact& c : g.contacts)
      contacts.push_back({{"position", Vec(c.position)}, {"inward_normal", Vec(c.inward_normal)}});
    j["contacts"] = contacts;
    nlohmann::json metrics = nlohmann::json::object();
    if (g.metrics.force_closure)
      metrics["force_closure"] = {{"value", g.metrics.force_closure->value},
                                  {"margin", Num(g.metrics.force_closure->margin)},
                                  {"rank", g.metrics.force_closure->rank}};
    if (g.metrics.antipodal)
      metrics["antipodal"] = {{"value", g.metrics.antipodal->value},
                              {"angles_rad", {Num(g.metrics.antipodal->angles_rad[0]), Num(g.metrics.antipodal->angles_rad[1])}}};
    if (!g.metrics.required_force.empty()) {
      nlohmann::json rf = nlohmann::json::array();
      for (const mechanics::RequiredForceResult& r : g.metrics.required_force) {
        nlohmann::json e = {{"name", r.name}, {"status", std::string(mechanics::ToString(r.status))}};
        if (r.status == mechanics::RequiredForceStatus::kSolved) {
          e["max_normal_force"] = Num(r.max_normal_force_n);
          e["total_normal_force"] = Num(r.total_normal_force_n);
          nlohmann::json forces = nlohmann::json::array();
          for (const Eigen::VectorXd& b : r.contact_forces) forces.push_back(Vec(b));
          e["contact_forces"] = forces;
        }
        rf.push_back(e);
      }
      metrics["required_force"] = rf;
    }
    j["metrics"] = metrics;
    grasps.push_back(j);
  }
  const pipeline::RankSummary& s = result.summary;
  nlohmann::json counts = nlohmann::json::object();
  for (int k = 0; k < pipeline::kNumGraspStatuses; ++k)
    if (s.status_counts[k] > 0) counts[std::string(pipeline::ToString(static_cast<pipeline::GraspStatus>(k)))] = s.status_counts[k];
  nlohmann::json summary = {
      {"candidates", s.candidates},
      {"collision_free", s.collision_free},
      {"scored", s.scored},
      {"holding", s.holding},
      {"objects", s.objects},
      {"objects_holding", s.objects_holding},
      {"status_counts", counts},
      {"timings_s",
       {{"read", info.read_s}, {"normals", info.prepare.normals_s}, {"plane", info.prepare.plane_s},
        {"scene", info.prepare.scene_s}, {"sampling", s.sampling_s}, {"collision", s.collision_s}, {"solve", s.solve_s},
        {"total", s.total_s}}},
      {"input", info.input},
      {"gripper", info.gripper},
      {"seed", info.seed},
      {"threads", s.num_threads}};
  return {{"grasps", grasps}, {"summary", summary}};
}

void WriteFileAtomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream f(tmp, std::ios::binary);
    if (!f) throw InputError(path + ": cannot open for writing");
    f << text;
    f.flush();
    if (!f) {
      f.close();
      std::remove(tmp.c_str());
      throw InputError(path + ": write failed");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw InputError(path + ": cannot write (rename failed)");
  }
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
                  g.metrics.antipodal && g.metrics.antipodal->value ? "yes" : "no", g.X_BG(0, 3), g.X_BG(1, 3), g.X_BG(2, 3));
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
  sub->add_option("--gripper", f->gripper, "Gripper preset (franka_panda, robotiq_2f85) or gripper JSON file")->required();
  sub->add_option("-o,--output", f->output,
                  with_batch_hint ? "Output JSON (with --batch: the output folder)" : "Output JSON")->required();
  sub->add_option("--top", f->top_k, "Ranked grasps to keep (0 = all)")->capture_default_str();
  sub->add_option("--seed", f->seed, "Seed of the sampler (and of the plane RANSAC)")->capture_default_str();
  sub->add_option("--threads", f->threads, "Worker threads (the result does not depend on it)")->capture_default_str();
  sub->add_option("--mass-kg", f->mass_kg, "Object mass, kg (>= 0)")->capture_default_str();
  sub->add_option("--gravity", f->gravity,
                  "Gravity x,y,z in m/s^2 in the cloud frame. Default: -9.81 times the detected support plane's up "
                  "normal, else 9.81 along +y (the camera's down axis)");
  sub->add_option("--viewpoint", f->viewpoint,
                  "Sensor position x,y,z in metres in the cloud frame (default: the PCD VIEWPOINT, else the origin, "
                  "the camera centre of a camera-frame cloud). Normals face it and silhouette normals are turned "
                  "across its rays; it must lie outside the scene");
  sub->add_option("--contact-model", f->contact_model,
                  "frictionless, point_friction, soft_finger or elliptic_soft_finger")->capture_default_str();
  sub->add_option("--friction-coefficient", f->friction_coefficient, "mu (dimensionless, >= 0)")->capture_default_str();
  sub->add_option("--torsional-friction-coefficient", f->torsional_friction_coefficient_m,
                  "gamma of soft_finger, metres (>= 0)")->capture_default_str();
  sub->add_option("--max-grip-force", f->max_grip_force_n,
                  "Largest normal force per finger, N (0 = the gripper's: franka_panda 70, robotiq_2f85 235, else 100)")
      ->capture_default_str();
  sub->add_flag("--keep-rejected", f->keep_rejected, "Also write rejected candidates (with their status, no rank)");
  sub->add_flag("--verbose", f->verbose, "Per-stage timing breakdown on stderr");
  sub->add_option("--ply", f->ply, "Write a PLY of the cloud with the top grippers drawn in, coloured by score");
  sub->add_option("--png", f->png, "Write a PNG render of the cloud with the top grippers");
}

pipeline::EvaluatorOptions EvaluatorOptionsFromFlags(const PipelineFlags& f) {
  pipeline::EvaluatorOptions o;
  if (!(f.mass_kg >= 0.0) || !std::isfinite(f.mass_kg)) throw InputError("--mass-kg: must be a finite number >= 0");
  if (f.top_k < 0) throw InputError("--top: must be >= 0");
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
  try {
    o.Validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(e.what());
  }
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
  const collision::ParallelJawGripper gripper = LoadParallelJawGripper(flags.gripper);
  LoadOptions lo;
  lo.prepare.seed = flags.seed;
  if (!flags.viewpoint.empty()) lo.prepare.viewpoint_B = ParseVector3(flags.viewpoint, "--viewpoint");
  const LoadedScene scene = LoadScene(input, lo);
  const pipeline::PreparedScene& prepared = scene.prepared;
  const auto t_built = Clock::now();
  pipeline::Evaluator evaluator(prepared, gripper, options);
  const double setup_s = Since(t_built);

  ProgressBar bar(poses ? "evaluate" : "rank");
  pipeline::ProgressCallback progress;
  if (show_progress && bar.enabled())
    progress = [&bar](int done, int total) {
      bar.Update(done, total, "candidates");
      return true;
    };
  RunOutcome out;
  if (poses) {
    out.result = evaluator.Evaluate(*poses, flags.top_k, flags.keep_rejected, progress);
  } else {
    pipeline::RankOptions ro;
    ro.sampling.num_samples = num_samples;
    ro.seed = flags.seed;
    ro.top_k = flags.top_k;
    ro.keep_rejected = flags.keep_rejected;
    out.result = evaluator.Rank(ro, progress);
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
  const auto t_write = Clock::now();
  WriteFileAtomic(output, DumpJson(ResultJson(out.result, info), 1) + "\n");
  const int draw = flags.top_k > 0 ? std::min(flags.top_k, 5) : 5;   // more would hide the object
  try {
    if (!flags.ply.empty()) pipeline::WriteGraspsPly(flags.ply, prepared.cloud.points, evaluator.DrawGrasps(out.result.grasps, draw));
    if (!flags.png.empty()) pipeline::WriteGraspsPng(flags.png, prepared.cloud.points, evaluator.DrawGrasps(out.result.grasps, draw));
  } catch (const std::runtime_error& e) {
    throw InputError(e.what());
  }
  const double write_s = Since(t_write);
  out.wall_s = Since(t0);
  if (stage_report) {
    const pipeline::RankSummary& s = out.result.summary;
    char buf[1024];
    std::snprintf(buf, sizeof(buf),
                  "%s: %ld points, support plane %s, %d object cluster(s), gravity (%.3f, %.3f, %.3f) m/s^2, max grip force %.0f N\n"
                  "  read        %8.4f s\n  normals     %8.4f s\n  plane       %8.4f s\n  scene       %8.4f s\n"
                  "  setup       %8.4f s (object clusters)\n  sampling    %8.4f s\n"
                  "  collision   %8.4f s (thread time; contact search included)\n  solve       %8.4f s (thread time)\n"
                  "  evaluation  %8.4f s wall, %d thread(s), %.0f candidates/s\n"
                  "  ranking     %8.4f s wall (sampling + evaluation + ordering), %.0f candidates/s\n"
                  "  write       %8.4f s\n  total       %8.4f s\n",
                  scene.label.c_str(), static_cast<long>(prepared.cloud.size()), prepared.support_plane ? "found" : "none",
                  evaluator.num_object_clusters(), evaluator.gravity_mps2().x(), evaluator.gravity_mps2().y(),
                  evaluator.gravity_mps2().z(), evaluator.max_grip_force_n(), scene.read_s, prepared.timings.normals_s, prepared.timings.plane_s,
                  prepared.timings.scene_s, setup_s, s.sampling_s, s.collision_s, s.solve_s, s.evaluate_wall_s, s.num_threads,
                  s.evaluate_wall_s > 0 ? s.candidates / s.evaluate_wall_s : 0.0, s.total_s,
                  s.total_s > 0 ? s.candidates / s.total_s : 0.0, write_s, out.wall_s);
    std::string report = buf;
    report += "  statuses:";
    for (int k = 0; k < pipeline::kNumGraspStatuses; ++k)
      if (s.status_counts[k] > 0)
        report += " " + std::string(pipeline::ToString(static_cast<pipeline::GraspStatus>(k))) + " " + std::to_string(s.status_counts[k]);
    report += "\n";
    *stage_report = report;
  }
  return out;
}

}  // namespace graspeval::cli
