// The engine's field table (engine/scenario_fields.h) and the JSON codec name the same numeric
// leaves: every number of an encoded scenario is a listed field with the same value, and every
// listed field is a number of the encoded document, for every reference type.
#include <gtest/gtest.h>

#include <map>

#include "engine/simulation/registry.h"
#include "engine/scenario/scenario_fields.h"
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

}  // namespace
}  // namespace nonholo
