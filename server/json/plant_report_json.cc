#include "server/json/plant_report_json.h"

#include <algorithm>
#include <vector>

#include "server/json/plant_json.h"

namespace nonholo {

namespace {

using nlohmann::json;

json VecJson(const Vec& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

std::vector<PlantIssue> PlantIssues(const std::vector<DescriptionIssue>& issues) {
  std::vector<PlantIssue> out;
  for (const DescriptionIssue& i : issues) {
    out.push_back({DescriptionPointer("", i.where), i.message, i.column});
  }
  return out;
}

}  // namespace

double NominalValue(const PlantDescription& d, const DescribedParameter& p) {
  const auto it = std::find_if(d.nominal.begin(), d.nominal.end(),
                               [&](const auto& entry) { return entry.first == p.name; });
  return it == d.nominal.end() ? p.value : it->second;
}

json EncodePlantSummary(const std::string& name, const PlantDescription& d) {
  json parameters = json::array();
  for (const DescribedParameter& p : d.parameters) {
    json entry = {{"name", p.name},
                  {"value", p.value},
                  {"nominal", NominalValue(d, p)},
                  {"unit", p.unit},
                  {"doc", p.doc}};
    if (p.min) entry["min"] = *p.min;
    if (p.max) entry["max"] = *p.max;
    parameters.push_back(std::move(entry));
  }
  json points = json::array();
  for (const DescribedPoint& p : d.points) points.push_back(p.name);
  json described = EncodePlantDescription(d);
  return {{"name", name},
          {"description", d.description},
          {"n", d.n()},
          {"m", d.m()},
          {"r", d.r()},
          {"coordinates", std::move(described["coordinates"])},
          {"velocities", std::move(described["velocities"])},
          {"inputs", std::move(described["inputs"])},
          {"parameters", std::move(parameters)},
          {"pose", d.pose.has_value()},
          {"points", std::move(points)}};
}

json EncodePlantCheck(const PlantDescription& d, const PlantCheckReport& report) {
  json checks = json::array();
  for (const PlantCheck& c : report.checks) {
    json entry = {
        {"name", c.name},           {"condition", c.condition},           {"worst", c.worst},
        {"tolerance", c.tolerance}, {"bound", c.minimum ? "min" : "max"}, {"passed", c.passed}};
    if (c.worst_point >= 0) {
      const auto point = static_cast<std::size_t>(c.worst_point);
      entry["at"] = {{"point", c.worst_point},
                     {"q", VecJson(report.q[point])},
                     {"q_dot", VecJson(report.qdot[point])}};
    }
    checks.push_back(std::move(entry));
  }
  return {{"name", d.name},
          {"sizes", {{"n", report.n}, {"m", report.m}, {"r", report.r}}},
          {"points", report.q.size()},
          {"checks", std::move(checks)},
          {"mbar",
           {{"eigenvalue_min", report.mbar_eigenvalue_min},
            {"eigenvalue_max", report.mbar_eigenvalue_max},
            {"condition", report.mbar_condition}}},
          {"tape",
           {{"instructions", report.tape_instructions},
            {"rhs_autodiff_instructions", report.rhs_ad_instructions},
            {"rhs_double_instructions", report.rhs_double_instructions},
            {"rhs_seconds", report.rhs_seconds}}}};
}

PlantCheckResult CheckPlantDocument(const json& doc) {
  PlantCheckResult out;
  PlantDecodeResult decoded = DecodePlantDescription(doc, "");
  out.description = std::move(decoded.description);
  if (!decoded.issues.empty()) {
    for (ScenarioIssue& i : decoded.issues) {
      out.issues.push_back({std::move(i.pointer), std::move(i.message)});
    }
    out.summary = std::to_string(out.issues.size()) + " field(s) of the description are invalid";
    return out;
  }
  try {
    CheckedDescription checked = CompileAndCheck(out.description);
    if (checked.report.ok()) {
      out.report = std::move(checked.report);
      return out;
    }
    out.issues = PlantIssues(checked.report.issues);
    out.summary = std::to_string(out.issues.size()) + " check(s) of the description fail";
  } catch (const DescriptionError& e) {
    out.issues = PlantIssues(e.issues());
    out.summary = std::to_string(out.issues.size()) + " problem(s) compiling the description";
  }
  return out;
}

}  // namespace nonholo
