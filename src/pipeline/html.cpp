#include "graspeval/pipeline/html.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "graspeval/pipeline/pictures.hpp"
#include "graspeval/pipeline/prepare.hpp"
#include "perception/file_util.hpp"
#include "pipeline/html_page.hpp"

namespace graspeval::pipeline {
namespace {

constexpr char kBase64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

std::string Base64(const std::uint8_t* data, std::size_t size) {
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < size; i += 3) {
    const std::uint32_t v =
        (std::uint32_t(data[i]) << 16) | (std::uint32_t(data[i + 1]) << 8) | data[i + 2];
    out += kBase64[(v >> 18) & 63];
    out += kBase64[(v >> 12) & 63];
    out += kBase64[(v >> 6) & 63];
    out += kBase64[v & 63];
  }
  if (i < size) {
    std::uint32_t v = std::uint32_t(data[i]) << 16;
    if (i + 1 < size) v |= std::uint32_t(data[i + 1]) << 8;
    out += kBase64[(v >> 18) & 63];
    out += kBase64[(v >> 12) & 63];
    out += i + 1 < size ? kBase64[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

// Numbers to 5 decimals (10 um, 1e-5 N): the page shows them, and shorter
// numbers keep it small (JSON writes the shortest form of the rounded value).
double Round5(double v) { return std::isfinite(v) ? std::round(v * 1e5) / 1e5 : v; }

nlohmann::json Num(double v) {
  return std::isfinite(v) ? nlohmann::json(Round5(v)) : nlohmann::json(nullptr);
}

nlohmann::json Vec(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(Num(v[i]));
  return a;
}

// JSON inside <script>: "</" would end the element, so it is written "<\/"
// (the same string to JSON).
std::string ScriptSafe(const std::string& json) {
  std::string out;
  out.reserve(json.size());
  for (std::size_t i = 0; i < json.size(); ++i) {
    out += json[i];
    if (json[i] == '<' && i + 1 < json.size() && json[i + 1] == '/') out += '\\';
  }
  return out;
}

// Grey shading of a point without colours: how squarely its normal faces the
// sensor (bright when facing it), else a neutral grey.
Eigen::Matrix<std::uint8_t, 3, 1> Shade(const Cloud& cloud, Eigen::Index i,
                                        const Eigen::Vector3d& viewpoint) {
  double t = 0.55;
  if (cloud.has_normals() && cloud.normals.col(i).allFinite()) {
    const Eigen::Vector3d ray = (viewpoint - cloud.points.col(i)).normalized();
    t = 0.3 + 0.65 * std::abs(cloud.normals.col(i).normalized().dot(ray));
  }
  const auto v = static_cast<std::uint8_t>(std::lround(std::clamp(255.0 * t, 0.0, 255.0)));
  return Eigen::Matrix<std::uint8_t, 3, 1>(v, v, v);
}

}  // namespace

void HtmlOptions::Validate() const {
  if (max_points < 1000 || max_points > 5000000)
    throw std::invalid_argument("HtmlOptions.max_points must be in [1000, 5e6]");
  if (viewpoint_B && !viewpoint_B->allFinite())
    throw std::invalid_argument("HtmlOptions.viewpoint_B must be finite");
}

std::string HtmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '&')
      out += "&amp;";
    else if (c == '"')
      out += "&quot;";
    else
      out += c;
  }
  return out;
}

bool HtmlAvailable() {
  return std::strlen(internal::kThreeJs) > 0 && std::strlen(internal::kOrbitControlsJs) > 0;
}

HtmlReport WriteGraspsHtml(const std::string& path, const Cloud& cloud,
                           const std::vector<std::uint8_t>* observed,
                           const std::vector<GraspResult>& grasps,
                           const std::vector<std::vector<collision::OrientedBox>>& boxes,
                           const std::string& summary_json, const HtmlOptions& options) {
  options.Validate();
  if (observed && observed->size() != static_cast<std::size_t>(cloud.size()))
    throw std::invalid_argument("WriteGraspsHtml: " + std::to_string(observed->size()) +
                                " observed flags for " + std::to_string(cloud.size()) + " points");
  if (boxes.size() != grasps.size())
    throw std::invalid_argument("WriteGraspsHtml: " + std::to_string(boxes.size()) +
                                " box lists for " + std::to_string(grasps.size()) + " grasps");
  nlohmann::json summary = nlohmann::json::object();
  if (!summary_json.empty()) {
    try {
      summary = nlohmann::json::parse(summary_json);
    } catch (const nlohmann::json::exception& e) {
      throw std::invalid_argument(std::string("WriteGraspsHtml: summary_json is not JSON: ") +
                                  e.what());
    }
  }
  if (!HtmlAvailable())
    throw std::runtime_error(
        "the HTML page needs three.js, which this build of graspeval does not embed "
        "(install libjs-three and rebuild, or set GRASPEVAL_THREE_JS_DIR)");

  // The finite points, decimated by an even stride above max_points.
  std::vector<Eigen::Index> finite;
  finite.reserve(static_cast<std::size_t>(cloud.size()));
  for (Eigen::Index i = 0; i < cloud.size(); ++i)
    if (cloud.points.col(i).allFinite()) finite.push_back(i);
  HtmlReport report;
  report.points = static_cast<long>(finite.size());
  const std::size_t stride =
      std::max<std::size_t>(1, (finite.size() + static_cast<std::size_t>(options.max_points) - 1) /
                                   static_cast<std::size_t>(options.max_points));
  std::vector<Eigen::Index> kept;
  for (std::size_t k = 0; k < finite.size(); k += stride) kept.push_back(finite[k]);
  report.points_written = static_cast<long>(kept.size());

  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  if (!kept.empty()) {
    lo = hi = cloud.points.col(kept[0]);
    for (const Eigen::Index i : kept) {
      lo = lo.cwiseMin(cloud.points.col(i));
      hi = hi.cwiseMax(cloud.points.col(i));
    }
  }
  // The initial camera: the sensor, when it sees the scene from outside, else
  // a camera on -z of the points.
  Eigen::Vector3d viewpoint =
      options.viewpoint_B.value_or(cloud.viewpoint.value_or(Eigen::Vector3d::Zero()));
  const bool inside =
      (viewpoint.array() >= lo.array()).all() && (viewpoint.array() <= hi.array()).all();
  if (inside || (!options.viewpoint_B && !cloud.viewpoint && !kept.empty() && lo.z() <= 0.0)) {
    const double radius = std::max(0.5 * (hi - lo).norm(), 0.05);
    viewpoint = 0.5 * (lo + hi) - Eigen::Vector3d(0, 0, 2.5 * radius);
  }

  std::vector<std::uint16_t> q(3 * kept.size());
  std::vector<std::uint8_t> rgb(3 * kept.size()), obs;
  long inferred = 0;
  const Eigen::Vector3d span = (hi - lo).cwiseMax(1e-9);
  for (std::size_t k = 0; k < kept.size(); ++k) {
    const Eigen::Index i = kept[k];
    for (int a = 0; a < 3; ++a)
      q[3 * k + static_cast<std::size_t>(a)] = static_cast<std::uint16_t>(
          std::lround(std::clamp((cloud.points(a, i) - lo[a]) / span[a], 0.0, 1.0) * 65535.0));
    const bool seen = !observed || (*observed)[static_cast<std::size_t>(i)] != 0;
    inferred += !seen;
    Eigen::Matrix<std::uint8_t, 3, 1> c;
    if (cloud.has_colors())
      c = cloud.colors.col(i);
    else if (!seen)
      c = kInferredColor;
    else
      c = Shade(cloud, i, viewpoint);
    for (int a = 0; a < 3; ++a) rgb[3 * k + static_cast<std::size_t>(a)] = c[a];
  }
  if (inferred > 0) {
    obs.resize(kept.size());
    for (std::size_t k = 0; k < kept.size(); ++k)
      obs[k] = !observed || (*observed)[static_cast<std::size_t>(kept[k])] != 0;
  }
  // Little-endian 16-bit values, as the page's Uint16Array reads them.
  std::vector<std::uint8_t> qbytes(2 * q.size());
  for (std::size_t k = 0; k < q.size(); ++k) {
    qbytes[2 * k] = static_cast<std::uint8_t>(q[k] & 0xff);
    qbytes[2 * k + 1] = static_cast<std::uint8_t>(q[k] >> 8);
  }

  // Score colours relative to the listed grasps, as the PNG draws them.
  double s_lo = 1.0, s_hi = 0.0;
  for (const GraspResult& g : grasps)
    if (g.status == GraspStatus::kOk) {
      s_lo = std::min(s_lo, g.score);
      s_hi = std::max(s_hi, g.score);
    }
  if (s_lo > s_hi) s_lo = 0.0, s_hi = 1.0;
  auto score_color = [&](double s) {
    return ScoreColor(s_hi - s_lo > 1e-9 ? (s - s_lo) / (s_hi - s_lo) : 1.0);
  };
  // Rejected candidates, one colour per status.
  auto status_color = [](GraspStatus s) -> Eigen::Vector3i {
    switch (s) {
      case GraspStatus::kInCollision:
        return {200, 60, 200};
      case GraspStatus::kNoContact:
        return {120, 120, 140};
      case GraspStatus::kCannotHold:
        return {240, 120, 40};
      case GraspStatus::kInferredContact:
        return {80, 150, 255};
      case GraspStatus::kDegenerateNormals:
        return {160, 110, 70};
      default:
        return {90, 200, 210};
    }
  };

  nlohmann::json jgrasps = nlohmann::json::array();
  nlohmann::json rejected_counts = nlohmann::json::object();
  for (std::size_t k = 0; k < grasps.size(); ++k) {
    const GraspResult& g = grasps[k];
    const bool ranked = g.status == GraspStatus::kOk && g.rank > 0;
    const Eigen::Vector3i color = ranked ? score_color(g.score) : status_color(g.status);
    const std::string status(ToString(g.status));
    if (!ranked) rejected_counts[status] = rejected_counts.value(status, 0) + 1;
    nlohmann::json jb = nlohmann::json::array();
    for (const collision::OrientedBox& b : boxes[k]) {
      nlohmann::json e = nlohmann::json::array();
      for (int a = 0; a < 3; ++a) e.push_back(Round5(b.center[a]));
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) e.push_back(Round5(b.R(r, c)));
      for (int a = 0; a < 3; ++a) e.push_back(Round5(b.half_extents[a]));
      jb.push_back(e);
    }
    const Eigen::Vector3d center = g.X_BG.block<3, 1>(0, 3);
    nlohmann::json j = {
        {"rank", ranked ? g.rank : 0},
        {"score", std::isfinite(g.score) ? nlohmann::json(std::round(g.score * 1e6) / 1e6)
                                         : nlohmann::json(nullptr)},
        {"status", status},
        {"width_m", Num(g.width_m)},
        {"object", g.object},
        {"inferred_contacts", g.inferred_contacts},
        {"color", {color[0], color[1], color[2]}},
        {"center", Vec(center)},
        {"boxes", jb}};
    const mechanics::RequiredForceResult* rf =
        g.metrics.required_force.empty() ? nullptr : &g.metrics.required_force[0];
    nlohmann::json contacts = nlohmann::json::array();
    for (std::size_t c = 0; c < g.contacts.size(); ++c) {
      nlohmann::json jc = {
          {"p", Vec(g.contacts[c].position)},
          {"n", Vec(g.contacts[c].inward_normal)},
          {"observed", c >= g.contact_observed.size() || g.contact_observed[c] != 0}};
      if (rf && rf->status == mechanics::RequiredForceStatus::kSolved &&
          c < rf->contact_forces.size())
        jc["force"] = Vec(rf->contact_forces[c]);
      contacts.push_back(jc);
    }
    j["contacts"] = contacts;
    if (rf)
      j["required_force"] = {{"name", rf->name},
                             {"status", std::string(mechanics::ToString(rf->status))},
                             {"max_normal_force", Num(rf->max_normal_force_n)},
                             {"total_normal_force", Num(rf->total_normal_force_n)}};
    if (g.metrics.force_closure)
      j["force_closure"] = {{"value", g.metrics.force_closure->value},
                            {"margin", Num(g.metrics.force_closure->margin)},
                            {"rank", g.metrics.force_closure->rank}};
    if (g.metrics.robust)
      j["robust"] = {{"samples", g.metrics.robust->samples},
                     {"p_hold", Num(g.metrics.robust->p_hold)},
                     {"p_force_closure", Num(g.metrics.robust->p_force_closure)},
                     {"mean_required_force", Num(g.metrics.robust->mean_required_force_n)}};
    if (g.metrics.antipodal)
      j["antipodal"] = {{"value", g.metrics.antipodal->value},
                        {"angles_deg",
                         {Num(g.metrics.antipodal->angles_rad[0] * 180.0 / M_PI),
                          Num(g.metrics.antipodal->angles_rad[1] * 180.0 / M_PI)}}};
    jgrasps.push_back(j);
    if (ranked) ++report.grasps;
  }
  nlohmann::json colorbar = nlohmann::json::array();
  for (int k = 0; k <= 8; ++k) {
    const Eigen::Vector3i c = ScoreColor(k / 8.0);
    colorbar.push_back({c[0], c[1], c[2]});
  }
  nlohmann::json cloud_json = {{"count", kept.size()},
                               {"lo", Vec(lo)},
                               {"hi", Vec(hi)},
                               {"inferred", inferred},
                               {"positions", Base64(qbytes.data(), qbytes.size())},
                               {"colors", Base64(rgb.data(), rgb.size())}};
  if (!obs.empty()) cloud_json["observed"] = Base64(obs.data(), obs.size());
  const nlohmann::json data = {{"cloud", cloud_json},
                               {"viewpoint", Vec(viewpoint)},
                               {"grasps", jgrasps},
                               {"rejected_counts", rejected_counts},
                               {"score_range", {s_lo, s_hi}},
                               {"colorbar", colorbar},
                               {"force_layout", "(f_t, f_o, f_n[, tau_n]) N, N m"},
                               {"summary", summary}};

  std::string page;
  page.reserve(std::strlen(internal::kThreeJs) + 4 * kept.size() * 3 + 65536);
  const std::string title = HtmlEscape(options.title);
  page += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" + title +
          "</title>\n<style>";
  page += internal::kPageStyle;
  page += "</style>\n</head>\n<body>\n<div id=\"side\">\n<h1>" + title + "</h1>\n";
  char line[256];
  std::snprintf(line, sizeof(line),
                "<div class=\"note\">%ld points shown of %ld%s; %d grasp(s) listed</div>\n",
                report.points_written, report.points, stride > 1 ? " (decimated)" : "",
                report.grasps);
  page += line;
  page +=
      "<h2>Score</h2><div id=\"colorbar\"></div><div class=\"bar-labels\"><span "
      "id=\"bar-lo\"></span>"
      "<span id=\"bar-hi\"></span></div>\n<h2>Show</h2><div id=\"toggles\"></div>\n"
      "<label>point size <input id=\"point-size\" type=\"range\" min=\"1\" max=\"8\" step=\"1\" "
      "value=\"2\"></label>\n"
      "<label>gripper opacity <input id=\"gripper-opacity\" type=\"range\" min=\"0.2\" max=\"1\" "
      "step=\"0.1\" value=\"1\"></label>\n"
      "<button id=\"home\">sensor view</button>\n"
      "<h2>Grasps</h2><ol id=\"grasp-list\"></ol>\n<h2>Selected</h2><div id=\"details\"></div>\n"
      "<p class=\"note\">Drag to orbit, wheel to zoom, right-drag to pan.</p>\n</div>\n"
      "<div id=\"view\"></div><div id=\"message\"></div>\n<pre id=\"graspeval-probe\"></pre>\n";
  page += "<script type=\"application/json\" id=\"graspeval-data\">";
  page += ScriptSafe(data.dump());
  page += "</script>\n<script>\n";
  page += internal::kThreeJs;
  page += "\n</script>\n<script>\n";
  page += internal::kOrbitControlsJs;
  page += "\n</script>\n<script>";
  page += internal::kPageScript;
  page += "</script>\n</body>\n</html>\n";
  perception::internal::WriteFileAtomically(path, page);
  report.bytes = page.size();
  return report;
}

}  // namespace graspeval::pipeline
