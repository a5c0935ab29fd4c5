#include "gripper_json.hpp"

#include "cli.hpp"
#include "util/strict_json.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <fstream>
#include <initializer_list>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace graspeval::cli {
namespace {

using nlohmann::json;

class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void Fail(const std::string& field, const std::string& what) const {
    throw InputError(Where(file_, 0, field) + ": " + what);
  }

  static std::string Join(const std::string& prefix, const std::string& key) {
    return prefix.empty() ? key : prefix + "." + key;
  }

  const json& Object(const json& j, const std::string& field, std::initializer_list<const char*> allowed) const {
    if (!j.is_object()) Fail(field.empty() ? "(top level)" : field, "must be an object");
    std::set<std::string> ok(allowed.begin(), allowed.end());
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (!ok.count(it.key())) {
        std::string list;
        for (const auto& k : ok) list += (list.empty() ? "" : ", ") + k;
        Fail(Join(field, it.key()), "unknown key (allowed: " + list + ")");
      }
    }
    return j;
  }

  const json& Required(const json& obj, const std::string& prefix, const char* key) const {
    auto it = obj.find(key);
    if (it == obj.end()) Fail(Join(prefix, key), "is required");
    return *it;
  }

  double Number(const json& obj, const std::string& prefix, const char* key, std::optional<double> def = {}) const {
    auto it = obj.find(key);
    if (it == obj.end()) {
      if (def) return *def;
      Fail(Join(prefix, key), "is required");
    }
    if (!it->is_number()) Fail(Join(prefix, key), "must be a number");
    const double v = it->get<double>();
    if (!std::isfinite(v)) Fail(Join(prefix, key), "must be finite");
    return v;
  }

  Eigen::Vector3d Vec3(const json& obj, const std::string& prefix, const char* key,
                       std::optional<Eigen::Vector3d> def = {}) const {
    auto it = obj.find(key);
    const std::string f = Join(prefix, key);
    if (it == obj.end()) {
      if (def) return *def;
      Fail(f, "is required");
    }
    if (!it->is_array() || it->size() != 3) Fail(f, "must be an array of 3 numbers");
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) {
      if (!(*it)[i].is_number()) Fail(f, "must be an array of 3 numbers");
      v[i] = (*it)[i].get<double>();
      if (!std::isfinite(v[i])) Fail(f, "must be finite");
    }
    return v;
  }

  std::string String(const json& obj, const std::string& prefix, const char* key, std::optional<std::string> def = {}) const {
    auto it = obj.find(key);
    if (it == obj.end()) {
      if (def) return *def;
      Fail(Join(prefix, key), "is required");
    }
    if (!it->is_string()) Fail(Join(prefix, key), "must be a string");
    return it->get<std::string>();
  }

  collision::OrientedBox Box(const json& j, const std::string& field) const {
    Object(j, field, {"center_m", "size_m", "rpy_rad"});
    collision::OrientedBox b;
    b.center = Vec3(j, field, "center_m");
    const Eigen::Vector3d size = Vec3(j, field, "size_m");
    if ((size.array() <= 0.0).any()) Fail(Join(field, "size_m"), "must be > 0 in every component");
    b.half_extents = 0.5 * size;
    const Eigen::Vector3d rpy = Vec3(j, field, "rpy_rad", Eigen::Vector3d::Zero());
    b.R = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
           Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
              .toRotationMatrix();
    return b;
  }

  std::vector<collision::OrientedBox> Boxes(const json& obj, const std::string& prefix, const char* key,
                                            bool required) const {
    std::vector<collision::OrientedBox> out;
    auto it = obj.find(key);
    const std::string f = Join(prefix, key);
    if (it == obj.end()) {
      if (required) Fail(f, "is required");
      return out;
    }
    if (!it->is_array()) Fail(f, "must be an array of boxes");
    if (it->size() > 10000) Fail(f, "has too many boxes");
    for (size_t i = 0; i < it->size(); ++i) out.push_back(Box((*it)[i], f + "[" + std::to_string(i) + "]"));
    return out;
  }

  Eigen::Vector3d Unit(const json& obj, const std::string& prefix, const char* key,
                       std::optional<Eigen::Vector3d> def = {}) const {
    const Eigen::Vector3d v = Vec3(obj, prefix, key, def);
    if (v.norm() < 1e-12) Fail(Join(prefix, key), "must be a non-zero direction");
    return v.normalized();
  }

  const std::string& file() const { return file_; }

 private:
  std::string file_;
};


// Model field names (prefixes of Validate()'s messages) and the document's
// names for them.
using FieldNames = std::vector<std::pair<std::string, std::string>>;

// Runs the model's Validate() and reports its first bad field under the
// document's name for it.
template <typename Model>
void ValidateAsDocument(const Model& model, const FieldNames& names, const Reader& r) {
  try {
    model.Validate();
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    const size_t space = msg.find(' ');
    std::string field = msg.substr(0, space);
    for (const auto& [from, to] : names) {
      if (field.rfind(from, 0) == 0) field = to + field.substr(from.size());
    }
    r.Fail(field, msg.substr(space + 1));
  }
}

collision::ParallelJawGripper ParseParallel(const json& doc, const Reader& r) {
  r.Object(doc, "", {"type", "name", "max_opening_m", "min_opening_m", "pad", "finger", "palm"});
  collision::ParallelJawGripper g;
  g.name = r.String(doc, "", "name", std::string("custom"));
  g.max_opening_m = r.Number(doc, "", "max_opening_m");
  g.min_opening_m = r.Number(doc, "", "min_opening_m", 0.0);
  const json& pad = r.Object(r.Required(doc, "", "pad"), "pad", {"width_m", "height_m", "center_z_m"});
  g.pad_width_m = r.Number(pad, "pad", "width_m");
  g.pad_height_m = r.Number(pad, "pad", "height_m");
  g.pad_center_z_m = r.Number(pad, "pad", "center_z_m", 0.0);
  const json& finger = r.Object(r.Required(doc, "", "finger"), "finger", {"thickness_m", "length_m", "extra_boxes"});
  g.finger_thickness_m = r.Number(finger, "finger", "thickness_m");
  g.finger_length_m = r.Number(finger, "finger", "length_m");
  g.finger_extra_boxes = r.Boxes(finger, "finger", "extra_boxes", false);
  const json& palm = r.Object(r.Required(doc, "", "palm"), "palm", {"boxes"});
  g.palm_boxes = r.Boxes(palm, "palm", "boxes", true);
  static const FieldNames kNames = {
      {"pad_width_m", "pad.width_m"},         {"pad_height_m", "pad.height_m"},
      {"pad_center_z_m", "pad.center_z_m"},   {"finger_thickness_m", "finger.thickness_m"},
      {"finger_length_m", "finger.length_m"}, {"finger_extra_boxes", "finger.extra_boxes"},
      {"palm_boxes", "palm.boxes"}};
  ValidateAsDocument(g, kNames, r);
  return g;
}

collision::MultiFingerHand ParseMulti(const json& doc, const Reader& r) {
  r.Object(doc, "", {"type", "name", "fingertips", "palm"});
  collision::MultiFingerHand h;
  h.name = r.String(doc, "", "name", std::string("custom"));
  const json& tips = r.Required(doc, "", "fingertips");
  if (!tips.is_array()) r.Fail("fingertips", "must be an array");
  if (tips.size() > 64) r.Fail("fingertips", "has more than 64 fingertips");
  for (size_t i = 0; i < tips.size(); ++i) {
    const std::string f = "fingertips[" + std::to_string(i) + "]";
    r.Object(tips[i], f, {"shape", "position_m", "closing_direction", "travel_m", "radius_m", "length_m", "axis",
                          "link_boxes"});
    collision::Fingertip t;
    const std::string shape = r.String(tips[i], f, "shape", std::string("sphere"));
    if (shape == "sphere") t.shape = collision::FingertipShape::kSphere;
    else if (shape == "capsule") t.shape = collision::FingertipShape::kCapsule;
    else r.Fail(f + ".shape", "must be \"sphere\" or \"capsule\" (got \"" + shape + "\")");
    t.position_m = r.Vec3(tips[i], f, "position_m");
    t.closing_direction = r.Unit(tips[i], f, "closing_direction");
    t.travel_m = r.Number(tips[i], f, "travel_m");
    t.radius_m = r.Number(tips[i], f, "radius_m");
    if (t.shape == collision::FingertipShape::kCapsule) {
      t.length_m = r.Number(tips[i], f, "length_m");
      t.axis = r.Unit(tips[i], f, "axis");
    } else {
      if (tips[i].contains("length_m")) r.Fail(f + ".length_m", "applies to capsules only");
      if (tips[i].contains("axis")) r.Fail(f + ".axis", "applies to capsules only");
    }
    t.link_boxes = r.Boxes(tips[i], f, "link_boxes", false);
    h.fingertips.push_back(t);
  }
  if (doc.contains("palm")) {
    const json& palm = r.Object(doc["palm"], "palm", {"boxes"});
    h.palm_boxes = r.Boxes(palm, "palm", "boxes", false);
  }
  static const FieldNames kNames = {{"palm_boxes", "palm.boxes"}};
  ValidateAsDocument(h, kNames, r);
  return h;
}

}  // namespace

GripperModel ParseGripperJson(const nlohmann::json& doc, const std::string& file) {
  const Reader r(file);
  if (!doc.is_object()) r.Fail("(top level)", "must be an object");
  const std::string type = r.String(doc, "", "type");
  if (type == "parallel_jaw") return ParseParallel(doc, r);
  if (type == "multi_finger") return ParseMulti(doc, r);
  r.Fail("type", "must be \"parallel_jaw\" or \"multi_finger\" (got \"" + type + "\")");
}

GripperModel LoadGripper(const std::string& preset_or_path) {
  for (const std::string& name : collision::PresetNames()) {
    if (name == preset_or_path) return collision::GripperPreset(name);
  }
  for (const std::string& name : collision::HandPresetNames()) {
    if (name == preset_or_path) return collision::HandPreset(name);
  }
  std::ifstream in(preset_or_path, std::ios::binary);
  if (!in) {
    std::string known;
    for (const std::string& n : collision::PresetNames()) known += (known.empty() ? "" : ", ") + n;
    for (const std::string& n : collision::HandPresetNames()) known += ", " + n;
    throw InputError(Where(preset_or_path) + ": cannot open gripper file (and not a preset: " + known + ")");
  }
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  constexpr std::streamoff kMaxBytes = 16 << 20;
  if (size > kMaxBytes) throw InputError(Where(preset_or_path) + ": gripper file larger than 16 MiB");
  in.seekg(0);
  std::string text(size_t(std::max<std::streamoff>(size, 0)), '\0');
  in.read(text.data(), std::streamsize(text.size()));
  return ParseGripperJson(internal::ParseJsonStrict(preset_or_path, text), preset_or_path);
}

collision::ParallelJawGripper LoadParallelJawGripper(const std::string& preset_or_path) {
  GripperModel m = LoadGripper(preset_or_path);
  if (auto* g = std::get_if<collision::ParallelJawGripper>(&m)) return *g;
  throw InputError(Where(preset_or_path, 0, "type") + ": a parallel_jaw gripper is needed here");
}

}  // namespace graspeval::cli
