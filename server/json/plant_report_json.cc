#include "server/json/plant_report_json.h"

#include <algorithm>

#include "server/json/plant_json.h"

namespace nonholo {

namespace {

using nlohmann::json;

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

json EncodePlantCheck(const PlantDescription& d, const TermsReport& terms) {
  return {{"name", d.name},
          {"sizes", {{"n", d.n()}, {"m", d.m()}, {"r", d.r()}}},
          {"expressions", terms.expressions},
          {"variables", terms.variables},
          {"graph_nodes", terms.graph_nodes},
          {"tape",
           {{"operations", terms.operations},
            {"arithmetic", terms.cost.arithmetic},
            {"transcendental", terms.cost.transcendental}}}};
}

}  // namespace nonholo
