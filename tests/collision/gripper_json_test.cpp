// Gripper JSON: the shipped descriptions load, and every error names the file and field.
#include "gripper_json.hpp"

#include "cli.hpp"
#include "test_util.hpp"

#include <gtest/gtest.h>

namespace graspeval::cli {
namespace {

using graspeval::test::SourceDir;
using graspeval::test::TmpPath;
using graspeval::test::WriteFile;

std::string ErrorOf(const std::string& text) {
  const std::string path = TmpPath("gripper_json_test.json");
  WriteFile(path, text);
  try {
    LoadGripper(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

const char* kValid = R"({"type": "parallel_jaw", "max_opening_m": 0.08,
  "pad": {"width_m": 0.02, "height_m": 0.02},
  "finger": {"thickness_m": 0.01, "length_m": 0.05},
  "palm": {"boxes": [{"center_m": [0, 0, -0.06], "size_m": [0.04, 0.12, 0.02]}]}})";

TEST(CollisionGripperJson, ShippedFilesMatchThePresets) {
  for (const std::string& name : collision::PresetNames()) {
    const collision::ParallelJawGripper file = LoadParallelJawGripper(SourceDir("data/grippers/" + name + ".json"));
    const collision::ParallelJawGripper& preset = collision::GripperPreset(name);
    EXPECT_EQ(file.name, preset.name);
    EXPECT_DOUBLE_EQ(file.max_opening_m, preset.max_opening_m);
    EXPECT_NEAR(file.pad_center_z_m, preset.pad_center_z_m, 1e-9);
    const auto a = collision::GripperBoxes(file, Eigen::Isometry3d::Identity(), 0.05);
    const auto b = collision::GripperBoxes(preset, Eigen::Isometry3d::Identity(), 0.05);
    ASSERT_EQ(a.size(), b.size()) << name;
    for (size_t i = 0; i < a.size(); ++i) {
      EXPECT_LT((a[i].center - b[i].center).norm(), 1e-6) << name << " box " << i;
      EXPECT_LT((a[i].half_extents - b[i].half_extents).norm(), 1e-6) << name << " box " << i;
      EXPECT_LT((a[i].R - b[i].R).norm(), 1e-6) << name << " box " << i;
    }
  }
  for (const char* hand : {"example_3finger", "example_4finger"}) {
    const GripperModel m = LoadGripper(SourceDir(std::string("data/grippers/") + hand + ".json"));
    ASSERT_TRUE(std::holds_alternative<collision::MultiFingerHand>(m));
    EXPECT_EQ(std::get<collision::MultiFingerHand>(m).fingertips.size(), hand[8] == '3' ? 3u : 4u);
  }
  EXPECT_DOUBLE_EQ(LoadParallelJawGripper("robotiq_2f85").max_opening_m, 0.085);
}

TEST(CollisionGripperJson, ErrorsNameTheField) {
  EXPECT_EQ(ErrorOf(kValid), "(no error)");
  std::string t = kValid;
  auto with = [&](const std::string& from, const std::string& to) {
    std::string s = kValid;
    const size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  EXPECT_NE(ErrorOf(with("\"width_m\"", "\"widht_m\"")).find("field 'pad.widht_m': unknown key"), std::string::npos);
  EXPECT_NE(ErrorOf(with("\"width_m\": 0.02", "\"width_m\": -0.02")).find("field 'pad.width_m'"), std::string::npos);
  EXPECT_NE(ErrorOf(with("\"width_m\": 0.02", "\"width_m\": \"wide\"")).find("field 'pad.width_m': must be a number"),
            std::string::npos);
  EXPECT_NE(ErrorOf(with("\"max_opening_m\": 0.08,", "")).find("field 'max_opening_m': is required"), std::string::npos);
  EXPECT_NE(ErrorOf(with("\"length_m\": 0.05", "\"length_m\": 0.01")).find("field 'finger.length_m'"), std::string::npos);
  EXPECT_NE(ErrorOf(with("[0.04, 0.12, 0.02]", "[0.04, 0.12]")).find("field 'palm.boxes[0].size_m'"), std::string::npos);
  EXPECT_NE(ErrorOf(with("parallel_jaw", "parallel")).find("field 'type'"), std::string::npos);
  EXPECT_NE(ErrorOf(with("\"palm\"", "\"palms\"")).find("field 'palms': unknown key"), std::string::npos);
  const std::string syntax = ErrorOf("{\"type\":\n \"parallel_jaw\",\n ]");
  EXPECT_NE(syntax.find("gripper_json_test.json:3"), std::string::npos) << syntax;
  // A number beyond double's range is malformed input (nlohmann reports it as
  // out_of_range, not as a parse error).
  const std::string overflow = ErrorOf(with("\"width_m\": 0.02", "\"width_m\": 2e999"));
  EXPECT_NE(overflow.find("gripper_json_test.json: malformed JSON"), std::string::npos) << overflow;
  // A repeated key would otherwise keep its last value silently.
  const std::string twice = ErrorOf(with("\"max_opening_m\": 0.08", "\"max_opening_m\": 0.08, \"max_opening_m\": 0.2"));
  EXPECT_NE(twice.find("gripper_json_test.json: duplicate key 'max_opening_m'"), std::string::npos) << twice;
  const std::string multi = ErrorOf(R"({"type": "multi_finger", "fingertips": [
      {"position_m": [0.05, 0, 0], "closing_direction": [-1, 0, 0], "travel_m": 0.05, "radius_m": 0.01},
      {"position_m": [-0.05, 0, 0], "closing_direction": [1, 0, 0], "travel_m": 0.05, "radius_m": 0}]})");
  EXPECT_NE(multi.find("field 'fingertips[1].radius_m'"), std::string::npos) << multi;
  EXPECT_NE(ErrorOf("[1, 2]").find("must be an object"), std::string::npos);
  // Not a file and not a preset: the message lists the presets.
  try {
    LoadGripper("no_such_gripper");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("franka_panda"), std::string::npos);
  }
  // A multi-finger hand where a parallel jaw is needed.
  EXPECT_THROW(LoadParallelJawGripper(SourceDir("data/grippers/example_3finger.json")), InputError);
}

}  // namespace
}  // namespace graspeval::cli
