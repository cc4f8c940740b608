// The engine's field table (engine/scenario/scenario_fields.h) and the OpenAPI document
// (server/http/openapi.json) agree field by field: every schema of a scenario part has exactly
// the table's fields (besides "type" and "label"), and every numeric field's description names
// the table's unit: "(kg)", or one per entry "(m, m, rad)". The defaults, bounds and enums of the
// schema are held to the codec and the validation by tests/api/openapi_test.sh (the resolved
// scenario has the schema's defaults; every bound just inside and just outside gets the same
// verdict from the schema and from the server).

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

/// "(u)" for one unit, "(u0, u1, ...)" for one per entry; empty when the field has none to name
/// (dimensionless "1" or mixed "").
std::string UnitText(const FieldInfo& info) {
  std::string out;
  for (const std::string_view u : info.units) {
    if (u == "1" || u.empty()) return {};
    out += (out.empty() ? "(" : ", ") + std::string(u);
  }
  return out + ")";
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
    const std::string unit = UnitText(f.info);
    if (unit.empty()) continue;
    const std::string description = properties.at(f.name).value("description", "");
    EXPECT_NE(description.find(unit), std::string::npos)
        << "/" << f.name << ": the table's unit " << unit << " is not in \"" << description << "\"";
  }
}

TEST(FieldTableAgreementTest, TheOpenApiSchemaHasTheTablesFieldsAndUnits) {
  namespace t = scenario_fields;
  ExpectAgreement<PlantConfig>("Plant", t::kPlant);
  ExpectAgreement<NominalConfig>("Nominal", t::kNominal);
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
