// The engine's field table (engine/scenario/scenario_fields.h) and the served OpenAPI document
// (OpenApiDocument: server/http/openapi.json with the facts WriteFieldFacts writes) agree field
// by field, for every schema of ForEachScenarioSchema: each has exactly the table's fields
// (besides "type" and "label"); every numeric field's description is the table's with its unit
// ("(kg)", or one per entry "(m, m, rad)"), its default is the member's initializer, its bounds
// (minimum, exclusiveMinimum, maximum, exclusiveMaximum, "not": {"const": 0}, of each entry for an
// array) are the values the table allows, and it is an "integer" exactly when the table says so.
// The file itself carries none of these facts for those fields: their one home is the table.
// tests/api/openapi_test.sh holds the schema to the server's behaviour (every bound just inside and
// just outside gets the same verdict from the schema and from the server), and the engine's
// scenario_fields_test the validation to the table.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>

#include "engine/scenario/scenario_fields.h"
#include "server/http/http_server.h"
#include "server/json/field_schema_json.h"

namespace nonholo {
namespace {

using nlohmann::json;

/// The schemas of the served document.
const json& Schemas() {
  static const json doc = json::parse(OpenApiDocument("http://127.0.0.1:8080"));
  return doc.at("components").at("schemas");
}

/// The schemas of server/http/openapi.json as written.
const json& FileSchemas() {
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

/// The schema of a number property, or of each entry of an array property (inline or by $ref).
const json& NumberSchema(const json& property) {
  const json* s = &property;
  if (s->contains("$ref")) {
    const std::string ref = s->at("$ref");
    s = &Schemas().at(ref.substr(sizeof("#/components/schemas/") - 1));
  }
  return s->contains("items") ? s->at("items") : *s;
}

/// The values a number schema allows.
FieldRange RangeOfSchema(const json& n) {
  FieldRange r;
  if (n.contains("minimum")) r.lo = n.at("minimum");
  if (n.contains("exclusiveMinimum")) {
    r.lo = n.at("exclusiveMinimum");
    r.lo_open = true;
  }
  if (n.contains("maximum")) r.hi = n.at("maximum");
  if (n.contains("exclusiveMaximum")) {
    r.hi = n.at("exclusiveMaximum");
    r.hi_open = true;
  }
  r.nonzero = n.value("not", json()) == json{{"const", 0}};
  return r;
}

/// The default of a number or vector field: its member's initializer (null: none, an empty
/// vector being an absent optional field).
template <class T>
json DefaultOf(const Field<T>& f) {
  static const T defaults{};
  return std::visit(
      [](auto member) -> json {
        const auto& v = defaults.*member;
        using M = std::remove_cvref_t<decltype(v)>;
        if constexpr (std::is_same_v<M, double>) {
          return v;
        } else if constexpr (std::is_same_v<M, std::vector<double>>) {
          return v.empty() ? json() : json(v);
        } else {
          return json();
        }
      },
      f.member);
}

template <class T>
void ExpectBoundsAndDefault(const Field<T>& f, const json& property) {
  SCOPED_TRACE(std::string(f.name));
  const json& number = NumberSchema(property);
  const FieldRange schema = RangeOfSchema(number);
  const FieldRange& table = f.info.allowed;
  EXPECT_EQ(Describe(schema), Describe(table)) << "the schema allows other values than the table";
  EXPECT_EQ(schema.lo_open, table.lo_open && std::isfinite(table.lo));
  EXPECT_EQ(schema.hi_open, table.hi_open && std::isfinite(table.hi));
  EXPECT_EQ(number.value("type", "") == "integer", f.info.integer) << "integer";
  EXPECT_EQ(property.value("default", json()), DefaultOf(f)) << "default";
}

template <class T>
void ExpectAgreement(std::string_view schema_name, std::span<const Field<T>> table) {
  const std::string schema(schema_name);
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
    EXPECT_TRUE(description.starts_with(f.info.description))
        << "/" << f.name << ": \"" << description << "\" is not the table's \""
        << f.info.description << "\"";
    EXPECT_TRUE(NamesUnits(description, f.info))
        << "/" << f.name << ": the table's units (" << units << ") are not in \"" << description
        << "\"";
    if (!std::holds_alternative<std::map<std::string, double> T::*>(f.member)) {
      ExpectBoundsAndDefault(f, properties.at(f.name));
    }
  }
}

/// The facts of a field that are the table's: none of them may be written in the file.
template <class T>
void ExpectNoFactsInFile(std::string_view schema_name, std::span<const Field<T>> table) {
  const std::string schema(schema_name);
  SCOPED_TRACE(schema);
  const json& properties = FileSchemas().at(schema).at("properties");
  for (const Field<T>& f : table) {
    if (f.info.scale == FieldScale::kNotNumeric) continue;
    const json& property = properties.at(f.name);
    const json items = property.value("items", json::object());
    for (const json* s : {&property, &items}) {
      for (const char* fact : {"description", "default", "minimum", "exclusiveMinimum", "maximum",
                               "exclusiveMaximum", "not"}) {
        EXPECT_FALSE(s->contains(fact)) << "/" << f.name << " writes its " << fact;
      }
      EXPECT_NE(s->value("type", ""), "integer") << "/" << f.name << " writes its integer type";
    }
  }
}

TEST(FieldTableAgreementTest, TheServedSchemasHaveTheTablesFieldsAndFacts) {
  ForEachScenarioSchema(
      [](std::string_view schema, auto table) { ExpectAgreement(schema, table); });
}

TEST(FieldTableAgreementTest, TheFileLeavesTheTablesFactsToTheTable) {
  ForEachScenarioSchema(
      [](std::string_view schema, auto table) { ExpectNoFactsInFile(schema, table); });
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
