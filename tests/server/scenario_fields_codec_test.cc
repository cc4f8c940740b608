// The engine's field table (engine/scenario/scenario_fields.h) and the JSON codec name the same
// numeric leaves: every number of an encoded scenario is a listed field with the same value, and
// every listed field is a number of the encoded document, for every reference type; and a
// document that leaves every field out decodes to the table's defaults.
#include <gtest/gtest.h>

#include <map>
#include <optional>
#include <vector>

#include "engine/scenario/scenario_fields.h"
#include "engine/simulation/registry.h"
#include "server/json/scenario_json.h"

namespace nonholo {
namespace {

TEST(ScenarioFieldsCodec, TableAndCodecNameTheSameNumbers) {
  for (const std::string& type : ReferenceTypes()) {
    Scenario s;
    s.reference.type = type;
    s.controllers = {{"single", SingleStageConfig{}}, {"double", DoubleStageConfig{}}};
    std::map<std::string, double> encoded;
    const nlohmann::json flat = EncodeScenario(s).flatten();
    for (const auto& [pointer, value] : flat.items()) {
      if (value.is_number()) encoded[pointer] = value.get<double>();
    }
    std::map<std::string, double> listed;
    for (const NumericField& f : NumericFields(s)) listed[f.pointer] = f.value;
    EXPECT_EQ(listed, encoded) << "reference type " << type;
  }
}

TEST(ScenarioFieldsCodec, ALeftOutFieldDecodesToTheTablesDefault) {
  for (const char* type : {"circle", "line", "figure_eight", "sinusoid"}) {
    const DecodeResult decoded = DecodeScenario(
        nlohmann::json{{"plant", {{"type", "wmr"}}},
                       {"reference", {{"type", type}}},
                       {"controllers", {{{"type", "single_stage"}}, {{"type", "double_stage"}}}}});
    ASSERT_TRUE(decoded.issues.empty()) << type;
    const std::vector<NumericField> fields = NumericFields(decoded.scenario);
    EXPECT_GT(fields.size(), 40u);
    for (const NumericField& f : fields) {
      EXPECT_EQ(std::optional(f.value), f.default_value) << type << " " << f.pointer;
    }
  }
}

}  // namespace
}  // namespace nonholo
