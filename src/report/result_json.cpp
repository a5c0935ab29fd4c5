#include "report/result_json.hpp"

#include <cmath>

#include "graspeval/perception/completion.hpp"
#include "graspeval/socp/solver.hpp"

namespace graspeval::report {
namespace {

nlohmann::json Num(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

nlohmann::json Vec(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(Num(v[i]));
  return a;
}

using OrderedJson = nlohmann::ordered_json;

OrderedJson NumberOrNull(double v) {
  return std::isfinite(v) ? OrderedJson(v) : OrderedJson(nullptr);
}

}  // namespace

nlohmann::json GraspJson(const pipeline::GraspResult& g) {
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
  for (size_t i = 0; i < g.contacts.size(); ++i) {
    const mechanics::Contact& c = g.contacts[i];
    const bool observed = i >= g.contact_observed.size() || g.contact_observed[i] != 0;
    contacts.push_back({{"position", Vec(c.position)},
                        {"inward_normal", Vec(c.inward_normal)},
                        {"observed", observed}});
  }
  j["contacts"] = contacts;
  j["inferred_contacts"] = g.inferred_contacts;
  if (g.finger >= 0) j["finger"] = g.finger;
  if (!g.reason.empty()) j["reason"] = g.reason;
  nlohmann::json metrics = nlohmann::json::object();
  if (g.metrics.force_closure)
    metrics["force_closure"] = {{"value", g.metrics.force_closure->value},
                                {"margin", Num(g.metrics.force_closure->margin)},
                                {"rank", g.metrics.force_closure->rank}};
  if (g.metrics.antipodal)
    metrics["antipodal"] = {
        {"value", g.metrics.antipodal->value},
        {"angles_rad",
         {Num(g.metrics.antipodal->angles_rad[0]), Num(g.metrics.antipodal->angles_rad[1])}}};
  if (g.metrics.epsilon) metrics["epsilon"] = {{"value", Num(g.metrics.epsilon->value)}};
  if (g.metrics.isotropy) metrics["isotropy"] = {{"value", Num(*g.metrics.isotropy)}};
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
  if (g.metrics.robust) {
    const pipeline::RobustResult& r = *g.metrics.robust;
    metrics["robust"] = {
        {"p_hold", r.p_hold},
        {"p_force_closure", r.p_force_closure},
        {"required_force_quantiles_N",
         {Num(r.required_force_quantiles_n[0]), Num(r.required_force_quantiles_n[1]),
          Num(r.required_force_quantiles_n[2])}},
        {"mean_required_force_N", Num(r.mean_required_force_n)},
        {"samples", r.samples}};
  }
  j["metrics"] = metrics;
  return j;
}

namespace {

// One entry per object: its size beside what the run found on it.
nlohmann::json PerObjectJson(const pipeline::RankSummary& s) {
  nlohmann::json out = nlohmann::json::array();
  for (const pipeline::ObjectSummary& o : s.per_object) {
    const pipeline::ObjectInfo& d = o.info;
    out.push_back({{"object", d.object},
                   {"points", d.points},
                   {"centroid_m", {d.centroid_B.x(), d.centroid_B.y(), d.centroid_B.z()}},
                   {"width_m", d.width_m},
                   {"height_m", d.height_m},
                   {"fits_stroke", d.fits_stroke},
                   {"pair_searches", o.pair_searches},
                   {"pairs_found", o.pairs_found},
                   {"scored", o.scored},
                   {"holding", o.holding},
                   {"holding_across", o.holding_across}});
  }
  return out;
}

}  // namespace

nlohmann::json SummaryJson(const pipeline::RankSummary& s, const RunInfo& info) {
  nlohmann::json counts = nlohmann::json::object();
  for (int k = 0; k < pipeline::kNumGraspStatuses; ++k)
    if (s.status_counts[k] > 0)
      counts[std::string(pipeline::ToString(static_cast<pipeline::GraspStatus>(k)))] =
          s.status_counts[k];
  nlohmann::json summary = {
      {"candidates", s.candidates},
      {"collision_free", s.collision_free},
      {"scored", s.scored},
      {"holding", s.holding},
      {"duplicates", s.duplicates},
      {"objects", s.objects},
      {"objects_holding", s.objects_holding},
      {"per_object", PerObjectJson(s)},
      {"status_counts", counts},
      {"sampling",
       {{"pair_searches", s.pair_searches},
        {"line_walks", s.line_walks},
        {"pairs_found", s.pairs_found},
        {"approaches_screened", s.approaches_screened}}},
      {"completion", info.completion.is_null() ? nlohmann::json::object() : info.completion},
      {"timings_s",
       {{"read", info.read_s},
        {"normals", info.prepare.normals_s},
        {"plane", info.prepare.plane_s},
        {"completion", info.prepare.completion_s},
        {"scene", info.prepare.scene_s},
        {"sampling", s.sampling_s},
        {"collision", s.collision_s},
        {"solve", s.solve_s},
        {"robust", s.robust_s},
        {"total", s.total_s}}},
      {"input", info.input},
      {"gripper", info.gripper},
      {"seed", info.seed},
      {"threads", s.num_threads}};
  if (info.robust) {
    const pipeline::RobustOptions& r = *info.robust;
    summary["robust"] = {{"samples", r.samples},
                         {"pose_sigma_m", r.pose_sigma_m},
                         {"pose_sigma_rad", r.pose_sigma_rad},
                         {"mu_sigma", r.mu_sigma},
                         {"com_sigma_m", r.com_sigma_m},
                         {"normal_sigma_rad", r.normal_sigma_rad},
                         {"mass_sigma_kg", r.mass_sigma_kg},
                         {"rank_by", pipeline::ToString(info.rank_by)}};
  }
  return summary;
}

nlohmann::json CompletionJson(const pipeline::PreparedScene& prepared,
                              const pipeline::PrepareOptions& options) {
  nlohmann::json shapes = nlohmann::json::object();
  nlohmann::json clusters = nlohmann::json::array();
  int completed = 0;
  for (const pipeline::CompletedObject& c : prepared.completions) {
    nlohmann::json e = {{"centroid_m", Vec(c.centroid_m)},
                        {"points", c.num_points},
                        {"shape", perception::ToString(c.result.shape)},
                        {"inferred_points", c.num_inferred}};
    if (!c.result.reason.empty()) e["reason"] = c.result.reason;
    clusters.push_back(e);
    if (c.result.shape == perception::CompletionShape::kNone) continue;
    ++completed;
    const std::string name = perception::ToString(c.result.shape);
    shapes[name] = shapes.value(name, 0) + 1;
  }
  return {{"method", perception::ToString(options.completion.method)},
          {"clusters_tried", prepared.completions.size()},
          {"clusters_completed", completed},
          {"shapes", shapes},
          {"inferred_points", prepared.num_inferred},
          {"clusters", clusters}};
}

nlohmann::json ResultJson(const pipeline::RankResult& result, const RunInfo& info) {
  nlohmann::json grasps = nlohmann::json::array();
  for (const pipeline::GraspResult& g : result.grasps) grasps.push_back(GraspJson(g));
  return {{"grasps", grasps}, {"summary", SummaryJson(result.summary, info)}};
}

nlohmann::ordered_json ScoresJson(const mechanics::GraspScores& s) {
  OrderedJson out = OrderedJson::object();
  if (s.force_closure) {
    out["force_closure"] = {{"value", s.force_closure->value},
                            {"margin", NumberOrNull(s.force_closure->margin)},
                            {"rank", s.force_closure->rank}};
  }
  if (s.antipodal) {
    out["antipodal"] = {
        {"value", s.antipodal->value},
        {"angles_rad",
         {NumberOrNull(s.antipodal->angles_rad[0]), NumberOrNull(s.antipodal->angles_rad[1])}}};
  }
  if (s.epsilon) out["epsilon"] = {{"value", s.epsilon->value}};
  if (!s.required_force.empty()) {
    OrderedJson list = OrderedJson::array();
    for (const mechanics::RequiredForceResult& r : s.required_force) {
      OrderedJson e;
      e["name"] = r.name;
      e["status"] = std::string(mechanics::ToString(r.status));
      const bool solved = r.status == mechanics::RequiredForceStatus::kSolved;
      e["max_normal_force"] = solved ? NumberOrNull(r.max_normal_force_n) : OrderedJson(nullptr);
      e["total_normal_force"] =
          solved ? NumberOrNull(r.total_normal_force_n) : OrderedJson(nullptr);
      if (solved) {
        OrderedJson forces = OrderedJson::array();
        for (const Eigen::VectorXd& b : r.contact_forces) {
          OrderedJson f = OrderedJson::array();
          for (int i = 0; i < b.size(); ++i) f.push_back(b[i]);
          forces.push_back(f);
        }
        e["contact_forces"] = forces;
      } else {
        e["contact_forces"] = nullptr;
      }
      if (r.status == mechanics::RequiredForceStatus::kSolverFailed) {
        e["solver_status"] = std::string(socp::ToString(r.solver_status));
      }
      list.push_back(e);
    }
    out["required_force"] = list;
  }
  return out;
}

}  // namespace graspeval::report
