// The engine's field table (engine/scenario/scenario_fields.h) and the OpenAPI document
// (server/http/openapi.json) agree field by field: every schema of a scenario part has exactly
// the table's fields (besides "type" and "label"), and every numeric field's description names
// the table's unit: "(kg)", or one per entry "(m, m, rad)" or "k1 (1/s), k2 (1/m^2), ...". The
// defaults, bounds and enums of the schema are held to the codec and the validation by
// tests/api/openapi_test.sh (the resolved scenario has the schema's defaults; every bound just
// inside and just outside gets the same verdict from the schema and from the server).

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <span>
#include <string>

#include "engine/scenario/scenario_fields.h"

namespace nonholo {
namespace {

using nlohmann::json;

const json& Schemas() {
  static const json doc = [] {
    std::ifstream in(std::filesystem::path(NONHOLO_SOURCE_DIR) / "server/http/openapi.json");
    return json::parse(in);
  }();
  return doc.at("components").at("schemas");
}

/// Whether `description` names the units of `info`: "(u)" for one unit; for one per entry, all
/// at once "(u0, u1, ...)" or each in order "k1 (u0), k2 (u1), ...". True when the field has
/// none to name (dimensionless "1" or mixed "").
bool NamesUnits(const std::string& description, const FieldInfo& info) {
  std::string all;
  for (const std::string_view u : info.units) {
    if (u == "1" || u.empty()) return true;
    all += all.empty() ? "(" : ", ";
    all += u;
  }
  if (description.find(all + ")") != std::string::npos) return true;
  std::size_t at = 0;
  for (const std::string_view u : info.units) {
    std::string one = "(";
    one += u;
    one += ')';
    at = description.find(one, at);
    if (at == std::string::npos) return false;
    ++at;
  }
  return true;
}

template <class T>
void ExpectAgreement(const std::string& schema, std::span<const Field<T>> table) {
  SCOPED_TRACE(schema);
  const json& properties = Schemas().at(schema).at("properties");
  std::set<std::string> in_schema;
  for (const auto& [name, _] : properties.items()) {
    if (name != "type" && name != "label") in_schema.insert(name);
  }
  std::set<std::string> in_table;
  for (const Field<T>& f : table) in_table.insert(std::string(f.name));
  EXPECT_EQ(in_schema, in_table);
  for (const Field<T>& f : table) {
    if (f.info.scale == FieldScale::kNotNumeric || !properties.contains(f.name)) continue;
    const std::string description = properties.at(f.name).value("description", "");
    std::string units;
    for (const std::string_view u : f.info.units) {
      units += units.empty() ? "" : ", ";
      units += u;
    }
    EXPECT_TRUE(NamesUnits(description, f.info))
        << "/" << f.name << ": the table's units (" << units << ") are not in \"" << description
        << "\"";
  }
}

TEST(FieldTableAgreementTest, TheOpenApiSchemaHasTheTablesFieldsAndUnits) {
  namespace t = scenario_fields;
  ExpectAgreement<PlantConfig>("WmrPlant", t::kPlant);
  ExpectAgreement<NominalConfig>("WmrNominal", t::kNominal);
  ExpectAgreement<InitialConfig>("Initial", t::kInitial);
  ExpectAgreement<DisturbanceConfig>("Disturbance", t::kDisturbance);
  ExpectAgreement<SimulationConfig>("Simulation", t::kSimulation);
  ExpectAgreement<ReferenceConfig>("CircleReference", t::kCircle);
  ExpectAgreement<ReferenceConfig>("LineReference", t::kLine);
  ExpectAgreement<ReferenceConfig>("FigureEightReference", t::kFigureEight);
  ExpectAgreement<ReferenceConfig>("SinusoidReference", t::kSinusoid);
  ExpectAgreement<SingleStageConfig>("SingleStageController", t::kSingleStage);
  ExpectAgreement<DoubleStageConfig>("DoubleStageController", t::kDoubleStage);
}

TEST(FieldTableAgreementTest, EveryReferenceShapeHasItsSchema) {
  std::set<std::string> shapes;
  for (const auto& shape : scenario_fields::kReferenceShapes)
    shapes.insert(std::string(shape.type));
  std::set<std::string> in_schema;
  for (const json& ref : Schemas().at("Reference").at("oneOf")) {
    const std::string name =
        ref.at("$ref").get<std::string>().substr(sizeof("#/components/schemas/") - 1);
    in_schema.insert(Schemas().at(name).at("properties").at("type").at("const").get<std::string>());
  }
  EXPECT_EQ(in_schema, shapes);
}

}  // namespace
}  // namespace nonholo
