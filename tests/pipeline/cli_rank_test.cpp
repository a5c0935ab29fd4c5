// The rank and evaluate commands: output keys, cross-checks, bad input, batches.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <sstream>

#include "graspeval/collision/gripper.hpp"
#include "graspeval/perception/io.hpp"
#include "graspeval/pipeline/evaluator.hpp"
#include "graspeval/pipeline/prepare.hpp"
#include "graspeval/pipeline/scenes.hpp"
#include "test_util.hpp"
#include "util/printable.hpp"

namespace graspeval::test {
namespace {

nlohmann::json ReadJson(const std::string& path) { return nlohmann::json::parse(ReadFile(path)); }

// Each bad input: exit 2, one line on stderr naming `expect`, and no output file.
void ExpectBadInput(const std::string& args, const std::string& out, const std::string& expect) {
  std::remove(out.c_str());
  const RunResult r = RunCli(args + " -o " + out);
  EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
  EXPECT_EQ(LineCount(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(expect), std::string::npos) << "stderr should name '" << expect << "': " << r.err;
  EXPECT_FALSE(FileExists(out)) << "partial output left: " << out;
}

TEST(CliRank, OutputHasTheDocumentedKeys) {
  const std::string out = TmpPath("rank_box.json");
  std::remove(out.c_str());
  const RunResult r = RunCli("rank --scene box_on_table --gripper franka_panda --num-samples 120 --top 5 --seed 3 -o " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("rank"), std::string::npos);
  const nlohmann::json j = ReadJson(out);
  ASSERT_TRUE(j.contains("grasps") && j["grasps"].is_array());
  ASSERT_GE(j["grasps"].size(), 1u);
  EXPECT_LE(j["grasps"].size(), 5u);
  int expected_rank = 1;
  double last = 2.0;
  for (const auto& g : j["grasps"]) {
    for (const char* key : {"rank", "score", "status", "pose", "width_m", "contacts", "metrics"})
      EXPECT_TRUE(g.contains(key)) << key;
    EXPECT_EQ(g["rank"].get<int>(), expected_rank++);
    EXPECT_EQ(g["status"], "ok");
    EXPECT_LE(g["score"].get<double>(), last);
    last = g["score"].get<double>();
    ASSERT_EQ(g["pose"].size(), 4u);
    EXPECT_EQ(g["pose"][3], nlohmann::json::parse("[0.0, 0.0, 0.0, 1.0]"));
    ASSERT_EQ(g["contacts"].size(), 2u);
    EXPECT_TRUE(g["contacts"][0].contains("position") && g["contacts"][0].contains("inward_normal"));
    for (const char* key : {"force_closure", "antipodal", "required_force"}) EXPECT_TRUE(g["metrics"].contains(key)) << key;
    EXPECT_EQ(g["metrics"]["required_force"][0]["status"], "solved");
  }
  const auto& s = j["summary"];
  for (const char* key : {"candidates", "collision_free", "scored", "timings_s"}) EXPECT_TRUE(s.contains(key)) << key;
  for (const char* key : {"normals", "collision", "solve"}) EXPECT_TRUE(s["timings_s"].contains(key)) << key;
  EXPECT_EQ(s["candidates"].get<int>(), 120);
  EXPECT_GE(s["collision_free"].get<int>(), s["scored"].get<int>());
  // scored: the mechanics ran (ok, cannot_hold, solver_failed); holding: ok.
  int evaluated = 0;
  for (const char* key : {"ok", "cannot_hold", "solver_failed"})
    if (s["status_counts"].contains(key)) evaluated += s["status_counts"][key].get<int>();
  EXPECT_EQ(s["scored"].get<int>(), evaluated);
  EXPECT_EQ(s["holding"].get<int>(), s["status_counts"].value("ok", 0));
  // What the sampler spent: each pair search walks at least one line, and the
  // candidates come from the pairs found (5 approaches about each, 8 all round).
  const auto& sm = s["sampling"];
  ASSERT_TRUE(sm.contains("pair_searches") && sm.contains("line_walks") && sm.contains("pairs_found")) << sm.dump();
  EXPECT_GT(sm["pairs_found"].get<long>(), 0);
  EXPECT_GE(sm["pair_searches"].get<long>(), sm["pairs_found"].get<long>());
  EXPECT_GE(sm["line_walks"].get<long>(), sm["pair_searches"].get<long>());
  EXPECT_GE(8 * sm["pairs_found"].get<long>(), s["candidates"].get<long>());
}

// The sampler's approach screen (on by default) and --no-approach-screen: the
// screened run counts what it turned down and passes more candidates through
// the collision stage; the plain one emits every approach.
TEST(CliRank, ApproachScreenIsCountedAndCanBeTurnedOff) {
  const std::string a = TmpPath("rank_screen_on.json"), b = TmpPath("rank_screen_off.json");
  const std::string args = "rank --scene box_on_table --gripper franka_panda --num-samples 300 --top 0 --seed 2";
  const RunResult on = RunCli(args + " -o " + a);
  ASSERT_EQ(on.exit_code, 0) << on.err;
  const RunResult off = RunCli(args + " --no-approach-screen -o " + b);
  ASSERT_EQ(off.exit_code, 0) << off.err;
  const nlohmann::json s_on = ReadJson(a)["summary"], s_off = ReadJson(b)["summary"];
  EXPECT_GT(s_on["sampling"]["approaches_screened"].get<long>(), 0) << s_on["sampling"].dump();
  EXPECT_EQ(s_off["sampling"]["approaches_screened"].get<long>(), 0);
  EXPECT_EQ(s_on["candidates"].get<int>(), 300);
  EXPECT_EQ(s_off["candidates"].get<int>(), 300);
  EXPECT_GT(s_on["collision_free"].get<int>(), s_off["collision_free"].get<int>());
  EXPECT_GE(s_on["holding"].get<int>(), s_off["holding"].get<int>());
  const RunResult help = RunCli("rank --help");
  EXPECT_NE(help.out.find("--no-approach-screen"), std::string::npos);
}

TEST(CliRank, KeepRejectedListsStatusesWithoutRank) {
  const std::string out = TmpPath("rank_rejected.json");
  const RunResult r = RunCli("rank --scene box_on_table --gripper robotiq_2f85 --num-samples 60 --top 0 --keep-rejected -o " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = ReadJson(out);
  EXPECT_EQ(j["grasps"].size(), 60u);
  int rejected = 0;
  for (const auto& g : j["grasps"]) {
    if (g["status"] == "ok") continue;
    ++rejected;
    EXPECT_FALSE(g.contains("rank"));
    EXPECT_TRUE(g["status"] == "in_collision" || g["status"] == "no_contact" || g["status"] == "degenerate_normals" ||
                g["status"] == "cannot_hold" || g["status"] == "solver_failed")
        << g["status"];
    // Every rejection says why in words: the part that collides, the finger
    // that found nothing, the wrench that cannot be resisted.
    ASSERT_TRUE(g.contains("reason") && g["reason"].is_string()) << g.dump();
    const std::string why = g["reason"];
    if (g["status"] == "in_collision") {
      EXPECT_NE(why.find("hits"), std::string::npos) << why;
    } else if (g["status"] == "no_contact") {
      EXPECT_NE(why.find("meets no object"), std::string::npos) << why;
    } else if (g["status"] == "cannot_hold") {
      EXPECT_NE(why.find("gravity"), std::string::npos) << why;
    } else {
      EXPECT_FALSE(why.empty());
    }
  }
  EXPECT_GT(rejected, 0);
  for (const auto& g : j["grasps"]) {
    if (g["status"] == "ok") {
      EXPECT_FALSE(g.contains("reason")) << g.dump();
    }
  }
}

// Provenance: every contact says whether the sensor saw it, every grasp counts
// its inferred contacts, the summary reports the completion; --inferred reject
// leaves no ranked grasp with an inferred contact.
TEST(CliRank, ContactsSayWhetherTheyWereObserved) {
  const std::string out = TmpPath("rank_observed.json");
  const RunResult r = RunCli("rank --scene cylinder_on_table --gripper franka_panda --num-samples 300 --top 0 --keep-rejected"
                             " --inferred ok -o " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = ReadJson(out);
  const auto& c = j["summary"]["completion"];
  EXPECT_EQ(c["method"], "auto");
  EXPECT_EQ(c["clusters_completed"], 1);
  EXPECT_EQ(c["shapes"]["cylinder"], 1);
  EXPECT_GT(c["inferred_points"].get<int>(), 100);
  ASSERT_EQ(c["clusters"].size(), 1u);
  EXPECT_EQ(c["clusters"][0]["shape"], "cylinder");
  EXPECT_TRUE(j["summary"]["timings_s"].contains("completion"));
  int ok_inferred = 0;
  for (const auto& g : j["grasps"]) {
    ASSERT_TRUE(g.contains("inferred_contacts"));
    int count = 0;
    for (const auto& contact : g["contacts"]) {
      ASSERT_TRUE(contact.contains("observed"));
      count += contact["observed"].get<bool>() ? 0 : 1;
    }
    EXPECT_EQ(g["inferred_contacts"].get<int>(), count);
    if (g["status"] == "ok" && count > 0) ++ok_inferred;
  }
  EXPECT_GT(ok_inferred, 0);

  const RunResult rej = RunCli("rank --scene cylinder_on_table --gripper franka_panda --num-samples 300 --top 0"
                               " --keep-rejected --inferred reject -o " + out);
  ASSERT_EQ(rej.exit_code, 0) << rej.err;
  const nlohmann::json k = ReadJson(out);
  EXPECT_GE(k["summary"]["status_counts"].value("inferred_contact", 0), ok_inferred);
  for (const auto& g : k["grasps"]) {
    if (g["status"] == "ok") {
      EXPECT_EQ(g["inferred_contacts"], 0);
    }
  }

  const RunResult none = RunCli("rank --scene cylinder_on_table --gripper franka_panda --num-samples 100 --complete none -o " + out);
  ASSERT_EQ(none.exit_code, 0) << none.err;
  const nlohmann::json n = ReadJson(out);
  EXPECT_EQ(n["summary"]["completion"]["inferred_points"], 0);
  for (const auto& g : n["grasps"]) EXPECT_EQ(g["inferred_contacts"], 0);

  ExpectBadInput("rank --scene cylinder_on_table --gripper franka_panda --complete sometimes", out, "--complete");
  ExpectBadInput("rank --scene cylinder_on_table --gripper franka_panda --inferred maybe", out, "--inferred");
}

TEST(CliEvaluate, RankedPosesScoreTheSameWhenEvaluated) {
  const std::string ranked = TmpPath("rank_for_eval.json"), out = TmpPath("evaluated.json");
  ASSERT_EQ(RunCli("rank --scene cylinder_on_table --gripper franka_panda --num-samples 100 --top 4 -o " + ranked).exit_code, 0);
  const RunResult r = RunCli("evaluate --scene cylinder_on_table --gripper franka_panda --grasps " + ranked + " -o " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json a = ReadJson(ranked), b = ReadJson(out);
  ASSERT_EQ(a["grasps"].size(), b["grasps"].size());
  ASSERT_GE(a["grasps"].size(), 1u);
  for (size_t i = 0; i < a["grasps"].size(); ++i) {
    EXPECT_NEAR(a["grasps"][i]["score"].get<double>(), b["grasps"][i]["score"].get<double>(), 1e-6) << i;
    EXPECT_EQ(a["grasps"][i]["status"], b["grasps"][i]["status"]);
  }
}

TEST(CliRank, SameOutputForOneAndTwoThreads) {
  const std::string a = TmpPath("rank_t1.json"), b = TmpPath("rank_t2.json");
  ASSERT_EQ(RunCli("rank --scene box_on_table --gripper franka_panda --num-samples 100 --threads 1 -o " + a).exit_code, 0);
  ASSERT_EQ(RunCli("rank --scene box_on_table --gripper franka_panda --num-samples 100 --threads 2 -o " + b).exit_code, 0);
  EXPECT_EQ(ReadJson(a)["grasps"], ReadJson(b)["grasps"]);
}

TEST(CliRank, BadInputsExit2WithOneLineAndNoOutput) {
  const std::string out = TmpPath("bad_out.json");
  ExpectBadInput("rank --cloud /no/such/cloud.pcd --gripper franka_panda", out, "/no/such/cloud.pcd");
  ExpectBadInput("rank --scene box_on_table --gripper no_such_gripper", out, "no_such_gripper");
  ExpectBadInput("rank --scene box_on_table --gripper franka_panda --mass-kg -1", out, "--mass-kg");
  ExpectBadInput("rank --scene box_on_table --gripper franka_panda --gravity 1,2", out, "--gravity");
  ExpectBadInput("rank --scene box_on_table --gripper franka_panda --contact-model sticky", out, "--contact-model");
  ExpectBadInput("rank --scene teapot --gripper franka_panda", out, "teapot");
  ExpectBadInput("rank --scene box_on_table --gripper franka_panda --max-occluded-fraction 1.5", out,
                 "--max-occluded-fraction");
  ExpectBadInput("rank --scene box_on_table --gripper franka_panda --inferred-friction-factor 0", out,
                 "--inferred-friction-factor");
  ExpectBadInput("rank --gripper franka_panda", out, "exactly one");
  const std::string garbage = TmpPath("garbage.pcd");
  WriteFile(garbage, "this is not a point cloud\n");
  ExpectBadInput("rank --cloud " + garbage + " --gripper franka_panda", out, garbage);
}

TEST(CliEvaluate, BadGraspFilesExit2NamingFileAndField) {
  const std::string out = TmpPath("bad_eval.json");
  const std::string base = "evaluate --scene box_on_table --gripper franka_panda --grasps ";
  const std::string malformed = TmpPath("grasps_malformed.json");
  WriteFile(malformed, "{\"grasps\": [\n  {\"pose\": [[1,0,0,0],\n");
  ExpectBadInput(base + malformed, out, malformed);
  const std::string no_pose = TmpPath("grasps_no_pose.json");
  WriteFile(no_pose, "{\"grasps\": [{\"score\": 0.5}]}");
  ExpectBadInput(base + no_pose, out, "grasps[0].pose");
  const std::string unknown = TmpPath("grasps_unknown.json");
  WriteFile(unknown, "{\"grasps\": [{\"pose\": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]], \"poze\": 1}]}");
  ExpectBadInput(base + unknown, out, "poze");
  const std::string sheared = TmpPath("grasps_sheared.json");
  WriteFile(sheared, "{\"grasps\": [{\"pose\": [[1,0.5,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]}");
  ExpectBadInput(base + sheared, out, "grasps[0].pose");
  ExpectBadInput(base + "/no/such/grasps.json", out, "/no/such/grasps.json");
  const std::string overflow = TmpPath("grasps_overflow.json");
  WriteFile(overflow, "{\"grasps\": [{\"pose\": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1e999]]}]}");
  ExpectBadInput(base + overflow, out, overflow + ": malformed JSON");
}

TEST(CliRank, BatchReportsTheBadItemAndProcessesTheRest) {
  const std::string dir = TmpPath("batch_out");
  const std::string manifest = TmpPath("batch.txt");
  WriteFile(manifest, "# two scenes and a missing file\nscene box_on_table\n/no/such/file.pcd\nscene cylinder_on_table\n");
  const RunResult r = RunCli("rank --batch " + manifest + " --gripper franka_panda --num-samples 60 -o " + dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("/no/such/file.pcd"), std::string::npos) << r.out;
  const nlohmann::json s = ReadJson(dir + "/summary.json");
  ASSERT_EQ(s["items"].size(), 3u);
  EXPECT_EQ(s["items"][0]["status"], "ok");
  EXPECT_NE(s["items"][1]["status"].get<std::string>().find("error"), std::string::npos);
  EXPECT_EQ(s["items"][2]["status"], "ok");
  EXPECT_TRUE(FileExists(s["items"][0]["output"].get<std::string>()));
  EXPECT_TRUE(FileExists(s["items"][2]["output"].get<std::string>()));
  EXPECT_GT(s["items"][2]["scored"].get<int>(), 0);
}

// --graspnet-out names one file: a batch refuses it rather than have every
// item overwrite it, and writes nothing.
TEST(CliRank, BatchRefusesOneGraspNetFileForAllItems) {
  const std::string dir = TmpPath("batch_graspnet_out");
  const std::string manifest = TmpPath("batch_graspnet.txt");
  const std::string npy = TmpPath("batch_graspnet.npy");
  std::remove(npy.c_str());
  WriteFile(manifest, "scene box_on_table\nscene cylinder_on_table\n");
  const RunResult r = RunCli("rank --batch " + manifest + " --gripper franka_panda --num-samples 20 --graspnet-out " +
                             npy + " -o " + dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(LineCount(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("--graspnet-out"), std::string::npos) << r.err;
  EXPECT_FALSE(FileExists(npy));
  EXPECT_FALSE(FileExists(dir + "/summary.json"));
}

// A binary file and a file name that is not UTF-8 (Latin-1 "caf\xe9") are
// items with an error status; the summary is still written, as valid JSON.
TEST(CliRank, BatchSurvivesBinaryItemsAndNonUtf8Names) {
  const std::string dir = TmpPath("batch_binary_out");
  const std::string manifest = TmpPath("batch_binary.txt");
  std::string binary(3000, 'x');
  for (size_t i = 0; i < binary.size(); ++i) binary[i] = char(0x80 + (i * 53) % 128);
  const std::string bin_pcd = TmpPath("binary_item.pcd"), latin1 = TmpPath("caf\xe9.pcd");
  WriteFile(bin_pcd, binary + "\n");
  WriteFile(latin1, "not a cloud\n");
  WriteFile(manifest, bin_pcd + "\n" + latin1 + "\nscene box_on_table\n");
  const RunResult r =
      RunCli("rank --batch " + manifest + " --gripper franka_panda --num-samples 60 -o " + dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json s = ReadJson(dir + "/summary.json");
  ASSERT_EQ(s["items"].size(), 3u);
  const std::string e0 = s["items"][0]["status"].get<std::string>();
  EXPECT_EQ(e0.rfind("error: " + bin_pcd + ":1:", 0), 0u) << e0;
  EXPECT_LT(e0.size(), 300u) << e0;
  EXPECT_EQ(s["items"][1]["status"].get<std::string>().rfind("error: ", 0), 0u);
  EXPECT_NE(s["items"][1]["input"].get<std::string>().find("caf\xef\xbf\xbd.pcd"),
            std::string::npos)
      << "the Latin-1 byte becomes U+FFFD";
  EXPECT_EQ(s["items"][2]["status"], "ok");
  std::stringstream lines(r.out);
  for (std::string line; std::getline(lines, line);)
    EXPECT_EQ(graspeval::internal::Printable(line, line.size() + 1), line)
        << "stdout line not printable";
}

TEST(CliRank, WritesPictures) {
  const std::string out = TmpPath("pic.json"), ply = TmpPath("pic.ply"), png = TmpPath("pic.png");
  std::remove(ply.c_str());
  std::remove(png.c_str());
  const RunResult r = RunCli("rank --scene cylinder_on_table --gripper franka_panda --num-samples 60 --top 3 -o " + out +
                             " --ply " + ply + " --png " + png);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string header = ReadFile(ply).substr(0, 400);
  EXPECT_EQ(header.rfind("ply\nformat binary_little_endian 1.0", 0), 0u);
  EXPECT_NE(header.find("element face"), std::string::npos);
  const std::string png_bytes = ReadFile(png);
  ASSERT_GT(png_bytes.size(), 1000u);
  EXPECT_EQ(png_bytes.substr(1, 3), "PNG");
}

}  // namespace
}  // namespace graspeval::test

namespace graspeval::test {
namespace {

// A rendered organized frame without normals, through the command-line tool
// and through the library's stages: the same grasps, poses and scores.
TEST(CliRank, LibraryAndCliRankTheSameCloudAlike) {
  pipeline::CylinderOnTableOptions o;
  o.scene.views[0].width_px = 320;
  o.scene.views[0].height_px = 240;
  o.scene.organized = true;
  o.scene.depth_noise_m = 0.001;
  Cloud frame = pipeline::MakeCylinderOnTable(o).cloud;
  frame.normals.resize(3, 0);
  const std::string pcd = TmpPath("library_vs_cli.pcd"), out = TmpPath("library_vs_cli.json");
  perception::WritePcd(frame, pcd);
  const RunResult r =
      RunCli("rank --cloud " + pcd + " --gripper franka_panda --num-samples 300 --top 10 --seed 4 --threads 2 -o " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json cli = ReadJson(out);

  pipeline::PrepareOptions po;
  po.seed = 4;
  const pipeline::PreparedScene scene = pipeline::PrepareScene(perception::ReadCloud(pcd), po);
  pipeline::EvaluatorOptions eo;
  eo.num_threads = 2;
  const pipeline::Evaluator evaluator(scene, collision::GripperPreset("franka_panda"), eo);
  pipeline::RankOptions ro;
  ro.sampling.num_samples = 300;
  ro.top_k = 10;
  ro.seed = 4;
  const pipeline::RankResult lib = evaluator.Rank(ro);

  ASSERT_GT(lib.grasps.size(), 0u) << lib.summary.BriefReport();
  ASSERT_EQ(cli["grasps"].size(), lib.grasps.size());
  EXPECT_EQ(cli["summary"]["candidates"].get<int>(), lib.summary.candidates);
  EXPECT_EQ(cli["summary"]["holding"].get<int>(), lib.summary.holding);
  for (size_t k = 0; k < lib.grasps.size(); ++k) {
    const nlohmann::json& g = cli["grasps"][k];
    EXPECT_EQ(g["rank"].get<int>(), lib.grasps[k].rank);
    EXPECT_NEAR(g["score"].get<double>(), lib.grasps[k].score, 1e-12);
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) EXPECT_NEAR(g["pose"][i][j].get<double>(), lib.grasps[k].X_BG(i, j), 1e-12);
  }
}

// --verbose says what the input was taken for; the box scene hides 13% of its
// points from its viewpoint, so a limit of 0.1 makes it fused.
TEST(CliRank, VerboseSaysWhetherTheCloudIsASingleViewOrFused) {
  const std::string out = TmpPath("view_kind.json");
  const RunResult view = RunCli("rank --scene box_on_table --gripper franka_panda --num-samples 50 --verbose -o " + out);
  ASSERT_EQ(view.exit_code, 0) << view.err;
  EXPECT_NE(view.err.find("points, single view, support plane found"), std::string::npos) << view.err;
  const RunResult fused = RunCli(
      "rank --scene box_on_table --gripper franka_panda --num-samples 50 --verbose --max-occluded-fraction 0.1 -o " +
      out);
  ASSERT_EQ(fused.exit_code, 0) << fused.err;
  EXPECT_NE(fused.err.find("points, fused cloud (13% of its points hidden from the viewpoint"), std::string::npos)
      << fused.err;
}

TEST(CliRank, ViewpointInsideTheSceneExits2NamingTheFlag) {
  ExpectBadInput("rank --scene cylinder_on_table --gripper franka_panda --viewpoint 0,-0.02,0.56", TmpPath("vp.json"),
                 "--viewpoint");
  ExpectBadInput("rank --scene cylinder_on_table --gripper franka_panda --viewpoint 0,nan,1", TmpPath("vp.json"),
                 "--viewpoint");
}

}  // namespace
}  // namespace graspeval::test
