#pragma once
/// @file field_schema_json.h
/// The field facts of the OpenAPI document's scenario schemas, written from the engine's field
/// table (engine/scenario/scenario_fields.h): server/http/openapi.json keeps only the schemas'
/// structure (types, required, array sizes, enums, the text of the non-numeric fields) and
/// OpenApiDocument fills in, for each numeric field of the table, its description with its
/// unit(s), its default, the values it allows and whether it is an integer.

#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>

#include "engine/scenario/scenario_fields.h"

namespace nonholo {

/// Calls `visit(schema, table)` for every scenario schema of the OpenAPI document
/// (components/schemas/`schema`) with the field table (a std::span<const Field<T>>) whose fields
/// it has, besides "type" and "label". The one mapping of schemas to tables.
template <class Visit>
void ForEachScenarioSchema(Visit&& visit) {
  namespace t = scenario_fields;
  visit(std::string_view("WmrPlant"), std::span<const Field<PlantConfig>>(t::kPlant));
  visit(std::string_view("WmrNominal"), std::span<const Field<NominalConfig>>(t::kNominal));
  visit(std::string_view("Initial"), std::span<const Field<InitialConfig>>(t::kInitial));
  visit(std::string_view("Disturbance"),
        std::span<const Field<DisturbanceConfig>>(t::kDisturbance));
  visit(std::string_view("Simulation"), std::span<const Field<SimulationConfig>>(t::kSimulation));
  visit(std::string_view("CircleReference"), std::span<const Field<ReferenceConfig>>(t::kCircle));
  visit(std::string_view("LineReference"), std::span<const Field<ReferenceConfig>>(t::kLine));
  visit(std::string_view("FigureEightReference"),
        std::span<const Field<ReferenceConfig>>(t::kFigureEight));
  visit(std::string_view("SinusoidReference"),
        std::span<const Field<ReferenceConfig>>(t::kSinusoid));
  visit(std::string_view("SingleStageController"),
        std::span<const Field<SingleStageConfig>>(t::kSingleStage));
  visit(std::string_view("DoubleStageController"),
        std::span<const Field<DoubleStageConfig>>(t::kDoubleStage));
}

/// The description of a numeric field in a schema: its table description with its unit(s) in
/// parentheses and a full stop: "true mass m (kg).", "kinematic gains k1, k2, k3 (1/s, 1/m^2,
/// 1/m)."; no parentheses for a dimensionless ("1") or mixed ("") unit.
std::string FieldSchemaDescription(const FieldInfo& info);

/// Writes the facts of the table into every scenario schema of ForEachScenarioSchema in
/// `schemas` (an OpenAPI document's components/schemas): for each numeric field of a table, into
/// properties/NAME, "description" (FieldSchemaDescription); for a number or a vector of numbers
/// also "default" (the member's initializer as the codec encodes it; none for an empty vector,
/// which the document leaves out), and into the number's schema (items/ for a vector)
/// "minimum" or "exclusiveMinimum", "maximum" or "exclusiveMaximum" (the finite ends of
/// FieldRange), "not": {"const": 0} (nonzero) and "type": "integer" (integer fields).
void WriteFieldFacts(nlohmann::ordered_json* schemas);

}  // namespace nonholo
