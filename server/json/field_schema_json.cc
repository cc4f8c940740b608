#include "server/json/field_schema_json.h"

#include <cmath>
#include <cstdint>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

namespace nonholo {
namespace {

using nlohmann::ordered_json;

/// A bound of the number schema: an integer field's as an integer (1, not 1.0).
ordered_json Bound(double v, bool integer) {
  return integer ? ordered_json(static_cast<std::int64_t>(v)) : ordered_json(v);
}

/// Writes the values `info` allows, and its integer type, into the schema of a number.
void WriteNumberFacts(const FieldInfo& info, ordered_json* number) {
  const FieldRange& r = info.allowed;
  if (std::isfinite(r.lo)) {
    (*number)[r.lo_open ? "exclusiveMinimum" : "minimum"] = Bound(r.lo, info.integer);
  }
  if (std::isfinite(r.hi)) {
    (*number)[r.hi_open ? "exclusiveMaximum" : "maximum"] = Bound(r.hi, info.integer);
  }
  if (r.nonzero) (*number)["not"] = {{"const", 0}};
  if (info.integer) (*number)["type"] = "integer";
}

template <class T>
void WriteTableFacts(std::span<const Field<T>> table, ordered_json* properties) {
  static const T defaults{};
  for (const Field<T>& f : table) {
    if (f.info.scale == FieldScale::kNotNumeric) continue;
    ordered_json& property = properties->at(std::string(f.name));
    property["description"] = FieldSchemaDescription(f.info);
    std::visit(
        [&](auto member) {
          const auto& value = defaults.*member;
          using M = std::remove_cvref_t<decltype(value)>;
          if constexpr (std::is_same_v<M, double>) {
            property["default"] = value;
            WriteNumberFacts(f.info, &property);
          } else if constexpr (std::is_same_v<M, std::vector<double>>) {
            // An empty vector is the default of an optional field (kj): the codec leaves it out.
            if (!value.empty()) property["default"] = value;
            ordered_json items = property.value("items", ordered_json::object());
            WriteNumberFacts(f.info, &items);
            if (!items.empty()) property["items"] = std::move(items);
          }
        },
        f.member);
  }
}

}  // namespace

std::string FieldSchemaDescription(const FieldInfo& info) {
  std::string out(info.description);
  std::string units;
  for (const std::string_view u : info.units) {
    if (u.empty() || u == "1") {
      units.clear();
      break;
    }
    units += units.empty() ? "" : ", ";
    units += u;
  }
  if (!units.empty()) out += " (" + units + ")";
  return out + ".";
}

void WriteFieldFacts(ordered_json* schemas) {
  ForEachScenarioSchema([&](std::string_view schema, auto table) {
    WriteTableFacts(table, &schemas->at(std::string(schema)).at("properties"));
  });
}

}  // namespace nonholo
