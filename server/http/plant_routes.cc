// GET /api/plants, GET /api/plants/{name}, POST /api/plants/check.
#include "server/http/route_context.h"
#include "server/json/json_reader.h"
#include "server/json/plant_json.h"
#include "server/json/plant_report_json.h"
#include "server/json/preset_files.h"

namespace nonholo {

using nlohmann::json;

void HttpServer::Impl::ListPlants(Exchange& ex) {
  json plants = json::array();
  json unreadable = json::array();
  for (const auto& [name, doc] : PresetFiles(options.plants_dir).All()) {
    const PlantDecodeResult decoded = DecodePlantDescription(doc, "");
    if (decoded.issues.empty()) {
      plants.push_back(EncodePlantSummary(name, decoded.description));
    } else {
      const ScenarioIssue& first = decoded.issues.front();
      unreadable.push_back(
          {{"name", name}, {"pointer", first.pointer}, {"message", first.message}});
    }
  }
  WriteJson(ex, 200, {{"plants", std::move(plants)}, {"unreadable", std::move(unreadable)}});
}

PlantDescription HttpServer::Impl::RequirePlant(const std::string& name) {
  const PresetFiles plants(options.plants_dir);
  const std::optional<json> doc = plants.Find(name);
  if (!doc) {
    throw Problem(ProblemKind::kNotFound,
                  "no plant description named '" + name + "'; available: " + Join(plants.Names()));
  }
  PlantDecodeResult decoded = DecodePlantDescription(*doc, "");
  if (!decoded.issues.empty()) {
    throw Problem(ProblemKind::kInternal, "plant description '" + name +
                                              "' does not read: " + decoded.issues[0].pointer +
                                              ": " + decoded.issues[0].message);
  }
  return std::move(decoded.description);
}

void HttpServer::Impl::GetPlant(Exchange& ex) {
  WriteJson(ex, 200, EncodePlantDescription(RequirePlant(ex.captures.at(0))));
}

void HttpServer::Impl::CheckPlant(Exchange& ex) {
  const PlantCheckResult checked = CheckPlantDocument(ParseBody(ex));
  if (!checked.report) {
    std::vector<FieldError> errors;
    for (const PlantIssue& i : checked.issues) {
      FieldError e{i.pointer, "", i.message};
      if (i.column > 0) e.column = i.column;
      errors.push_back(std::move(e));
    }
    throw Problem(ProblemKind::kInvalidPlant, checked.summary, std::move(errors));
  }
  WriteJson(ex, 200, EncodePlantCheck(checked.description, *checked.report));
}

}  // namespace nonholo
