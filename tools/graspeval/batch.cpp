// Batch ranking, one item at a time (see batch.hpp).
#include "batch.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cstdio>
#include <type_traits>

#include "graspeval/pipeline/html.hpp"
#include "json_dump.hpp"
#include "util/printable.hpp"

namespace graspeval::cli {
namespace {

std::string BaseName(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  std::string b = slash == std::string::npos ? path : path.substr(slash + 1);
  for (char& c : b)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-')) c = '_';
  return b;
}

// Batch inputs may name files in any encoding: printable UTF-8 first.
std::string HtmlEscape(const std::string& s) {
  return pipeline::HtmlEscape(graspeval::internal::Printable(s, s.size() + 1));
}

}  // namespace

void AddRankFlags(CLI::App* sub, RankFlags* f) {
  AddPipelineFlags(sub, &f->common, true);
  sub->add_option("--num-samples", f->num_samples, "Candidates to sample")->capture_default_str();
  sub->add_option("--min-separation-m", f->common.min_separation_m,
                  "Leave a holding grasp out of the ranked list when a better listed one has its tool centre "
                  "within this distance, metres, and a rotation within --min-separation-rad (near-duplicates; "
                  "counted in summary.duplicates). 0 lists every grasp")
      ->capture_default_str();
  sub->add_option("--min-separation-rad", f->common.min_separation_rad,
                  "Rotation below which two nearby grasps are near-duplicates, radians")
      ->capture_default_str();
  sub->add_flag("--no-approach-screen", f->common.no_approach_screen,
                "Emit every sampled approach as a candidate. By default the sampler drops approaches whose palm "
                "meets the points or whose open gripper reaches below the support plane (the collision check "
                "would reject them) and tries the pair's others, so the samples go to poses that can hold; "
                "summary.sampling.approaches_screened counts the dropped ones");
  sub->add_option("--batch", f->batch, "Manifest of inputs, one a line; -o names the output folder");
  sub->add_flag("--batch-pages", f->batch_pages,
                "With --batch: also write each item's interactive page (about 1 MB each: three.js is embedded) "
                "and link it from index.html; thumbnails are always written");
}

void ValidateRankFlags(const RankFlags& f) {
  const SceneInput& in = f.common.input;
  const int given = !in.cloud.empty() + !in.depth.empty() + !in.mesh.empty() + !in.scene_name.empty() + !f.batch.empty();
  if (given != 1) throw InputError("rank: give exactly one of --cloud, --depth, --mesh, --scene, --batch");
  if (!in.intrinsics.empty() && in.depth.empty()) throw InputError("--intrinsics: only with --depth");
  // One path for every item would keep only the last item's grasps.
  if (!f.batch.empty() && !f.common.graspnet_out.empty())
    throw InputError("--graspnet-out: not with --batch (it names one file; each item's grasps are in its JSON)");
  if (f.num_samples < 0 || f.num_samples > 10000000) throw InputError("--num-samples: must be in [0, 10000000]");
  EvaluatorOptionsFromFlags(f.common);
  RobustOptionsFromFlags(f.common);
}

nlohmann::json BatchRowToJson(const BatchRow& r) {
  return {{"input", r.input},           {"status", r.status},   {"output", r.output},
          {"page", r.page},             {"thumbnail", r.thumbnail}, {"candidates", r.candidates},
          {"scored", r.scored},         {"holding", r.holding}, {"best", r.best},
          {"seconds", r.seconds},       {"status_counts", r.status_counts}};
}

BatchRow BatchRowFromJson(const nlohmann::json& j) {
  if (!j.is_object()) throw InputError("batch row: expected an object");
  BatchRow r;
  auto get = [&](const char* key, auto* value) {
    const auto it = j.find(key);
    if (it == j.end()) throw InputError(std::string("batch row: field '") + key + "': missing");
    try {
      *value = it->template get<std::remove_pointer_t<decltype(value)>>();
    } catch (const nlohmann::json::exception&) {
      throw InputError(std::string("batch row: field '") + key + "': wrong type");
    }
  };
  get("input", &r.input);
  get("status", &r.status);
  get("output", &r.output);
  get("page", &r.page);
  get("thumbnail", &r.thumbnail);
  get("candidates", &r.candidates);
  get("scored", &r.scored);
  get("holding", &r.holding);
  get("best", &r.best);
  get("seconds", &r.seconds);
  get("status_counts", &r.status_counts);
  if (!r.status_counts.is_object()) throw InputError("batch row: field 'status_counts': expected an object");
  for (const auto& [status, count] : r.status_counts.items())
    if (!count.is_number_integer()) throw InputError("batch row: field 'status_counts." + status + "': expected an integer");
  return r;
}

void PrepareBatchFolder(const std::string& dir) {
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0) {
    if (::mkdir(dir.c_str(), 0755) != 0 && !(::stat(dir.c_str(), &st) == 0 && S_ISDIR(st.st_mode)))
      throw InputError(dir + ": cannot create the output folder");
  } else if (!S_ISDIR(st.st_mode)) {
    throw InputError(dir + ": with --batch, -o names a folder");
  }
}

std::string BatchStem(std::size_t index, const std::string& label) {
  char prefix[32];
  std::snprintf(prefix, sizeof(prefix), "%03zu_", index + 1);
  return prefix + BaseName(label);
}

BatchRow RunBatchItem(const RankFlags& f, const ManifestItem& item, const std::string& line_error, std::size_t index) {
  const bool pages = f.batch_pages && pipeline::HtmlAvailable();
  BatchRow row;
  row.input = item.input.Label();
  const std::string stem = BatchStem(index, row.input);
  row.output = f.common.output + "/" + stem + ".json";
  if (!line_error.empty()) {
    row.status = "error: " + line_error;
    row.output.clear();
    return row;
  }
  try {
    PipelineFlags common = f.common;
    common.ply.clear();
    // Each item's thumbnail and page, linked from index.html.
    common.png = f.common.output + "/" + stem + ".png";
    common.png_width_px = 320;
    common.png_height_px = 240;
    common.html = pages ? f.common.output + "/" + stem + ".html" : std::string();
    const RunOutcome o = RunPipeline(common, item.input, row.output, nullptr, f.num_samples, false, nullptr);
    row.thumbnail = stem + ".png";
    if (pages) row.page = stem + ".html";
    for (int k = 0; k < pipeline::kNumGraspStatuses; ++k)
      if (o.result.summary.status_counts[k] > 0)
        row.status_counts[std::string(pipeline::ToString(static_cast<pipeline::GraspStatus>(k)))] =
            o.result.summary.status_counts[k];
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
  return row;
}

std::string BatchTable(const std::vector<BatchRow>& rows) {
  std::string text;
  char line[1024];
  std::snprintf(line, sizeof(line), "%-4s %-56s %10s %7s %7s %6s %8s  %s\n", "item", "input", "candidates", "scored",
                "holding", "best", "time_s", "status");
  text += line;
  for (size_t i = 0; i < rows.size(); ++i) {
    const BatchRow& r = rows[i];
    const std::string in = graspeval::internal::Printable(
        r.input.size() > 56 ? "..." + r.input.substr(r.input.size() - 53) : r.input);
    // The status may be long (an error naming a file): appended, not formatted.
    std::snprintf(line, sizeof(line), "%-4zu %-56s %10d %7d %7d %6.3f %8.2f  ", i + 1, in.c_str(), r.candidates,
                  r.scored, r.holding, r.best, r.seconds);
    text += line + r.status + "\n";
  }
  return text;
}

void WriteBatchFiles(const RankFlags& f, const std::vector<BatchRow>& rows) {
  nlohmann::json summary = nlohmann::json::array();
  for (size_t i = 0; i < rows.size(); ++i) {
    const BatchRow& r = rows[i];
    summary.push_back({{"item", i + 1}, {"input", r.input}, {"status", r.status}, {"output", r.output},
                       {"candidates", r.candidates}, {"scored", r.scored}, {"holding", r.holding}, {"best_score", r.best}, {"time_s", r.seconds}});
  }
  WriteFileAtomic(f.common.output + "/summary.json", DumpJson(nlohmann::json{{"items", summary}}, 1) + "\n");
  // index.html: one row per item, linking its thumbnail and page.
  std::string html =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>graspeval "
      "batch</title>\n<style>\n"
      "body { font: 13px sans-serif; background: #1c2024; color: #e6e6e6; margin: 16px; }\n"
      "table { border-collapse: collapse; } td, th { padding: 4px 8px; border-bottom: 1px solid "
      "#3a4046; text-align: left; "
      "vertical-align: middle; }\na { color: #9cd; } img { display: block; }\n.error { color: "
      "#f88; }\n</style>\n</head>\n<body>\n"
      "<h1>graspeval batch: " +
      HtmlEscape(f.batch) +
      "</h1>\n<table>\n<tr><th>item</th><th>picture</th><th>input</th>"
      "<th>candidates</th><th>scored</th><th>holding</th><th>best</th><th>statuses</th><th>time "
      "s</th><th>result</th></tr>\n";
  for (size_t i = 0; i < rows.size(); ++i) {
    const BatchRow& r = rows[i];
    char nums[160];
    std::snprintf(nums, sizeof(nums), "<td>%d</td><td>%d</td><td>%d</td><td>%.3f</td>", r.candidates, r.scored,
                  r.holding, r.best);
    std::string counts;
    for (const auto& [status, count] : r.status_counts.items())
      counts += (counts.empty() ? "" : ", ") + status + " " + std::to_string(count.get<int>());
    std::string picture = r.thumbnail.empty()
                              ? ""
                              : "<img src=\"" + HtmlEscape(r.thumbnail) + "\" width=\"320\" height=\"240\" alt=\"\">";
    if (!r.page.empty() && !picture.empty()) picture = "<a href=\"" + HtmlEscape(r.page) + "\">" + picture + "</a>";
    std::string result;
    if (r.status != "ok") {
      result = "<span class=\"error\">" + HtmlEscape(r.status) + "</span>";
    } else {
      if (!r.page.empty()) result += "<a class=\"page\" href=\"" + HtmlEscape(r.page) + "\">page</a> ";
      const std::string json = r.output.substr(r.output.find_last_of('/') + 1);
      result += "<a href=\"" + HtmlEscape(json) + "\">json</a>";
    }
    char time[32];
    std::snprintf(time, sizeof(time), "%.2f", r.seconds);
    html += "<tr class=\"item\"><td>" + std::to_string(i + 1) + "</td><td>" + picture + "</td><td>" +
            HtmlEscape(r.input) + "</td>" + nums + "<td>" + HtmlEscape(counts) + "</td><td>" + time + "</td><td>" +
            result + "</td></tr>\n";
  }
  html += "</table>\n</body>\n</html>\n";
  WriteFileAtomic(f.common.output + "/index.html", html);
}

std::string BatchFooter(const RankFlags& f, const std::vector<BatchRow>& rows) {
  int failed = 0;
  for (const BatchRow& r : rows) failed += r.status != "ok";
  return std::to_string(rows.size()) + " item(s), " + std::to_string(failed) + " failed; results in " +
         f.common.output + " (summary.json, index.html)\n";
}

}  // namespace graspeval::cli
