// The plant description codec (SPEC 9.1): the built-in files decode without issues and round-trip;
// every structural problem is reported at its JSON pointer.

#include "server/json/plant_json.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

namespace nonholo {
namespace {

using nlohmann::json;

json LoadPlantFile(const std::string& name) {
  std::ifstream in(std::string(NONHOLO_SOURCE_DIR) + "/data/plants/" + name + ".json");
  std::stringstream text;
  text << in.rdbuf();
  return json::parse(text.str());
}

std::string IssuesText(const std::vector<ScenarioIssue>& issues) {
  std::string out;
  for (const auto& i : issues) out += i.pointer + ": " + i.message + "\n";
  return out;
}

TEST(PlantJson, BuiltInDescriptionsDecodeAndRoundTrip) {
  for (const char* name : {"wmr", "tractor-trailer", "mobile-manipulator"}) {
    SCOPED_TRACE(name);
    const json doc = LoadPlantFile(name);
    const PlantDecodeResult result = DecodePlantDescription(doc, "");
    ASSERT_TRUE(result.issues.empty()) << IssuesText(result.issues);
    EXPECT_EQ(result.description.name, name);
    const json encoded = EncodePlantDescription(result.description);
    EXPECT_EQ(encoded, doc) << encoded.dump(1);
    const PlantDecodeResult again = DecodePlantDescription(encoded, "/plant/model");
    ASSERT_TRUE(again.issues.empty()) << IssuesText(again.issues);
    EXPECT_EQ(EncodePlantDescription(again.description), encoded);
  }
}

TEST(PlantJson, SizesOfTheBuiltIns) {
  const PlantDescription mm = DecodePlantDescription(LoadPlantFile("mobile-manipulator"), "")
                                  .description;
  EXPECT_EQ(mm.n(), 5);
  EXPECT_EQ(mm.r(), 4);
  EXPECT_EQ(mm.m(), 1);
  ASSERT_EQ(mm.joints.size(), 2u);
  const PlantDescription tt = DecodePlantDescription(LoadPlantFile("tractor-trailer"), "")
                                  .description;
  EXPECT_EQ(tt.n(), 4);
  EXPECT_EQ(tt.m(), 2);
}

/// One edit of the tractor-trailer file, the pointer it must be reported at and a part of the
/// message.
struct BadEdit {
  const char* label;
  const char* patch;  ///< a JSON Patch (RFC 6902) applied to the file
  const char* pointer;
  const char* message;
};

const BadEdit kBadEdits[] = {
    {"unknown top-level field", R"([{"op": "add", "path": "/mass", "value": 1}])", "/plant/model/mass",
     "allowed: name, description, coordinates"},
    {"unknown parameter field", R"([{"op": "add", "path": "/parameters/0/mean", "value": 1}])",
     "/plant/model/parameters/0/mean", "allowed: name, value, unit, min, max, doc"},
    {"missing name", R"([{"op": "remove", "path": "/name"}])", "/plant/model/name",
     "required field is missing"},
    {"null-space entry not a string", R"([{"op": "replace", "path": "/null_space/3/0", "value": 1}])",
     "/plant/model/null_space/3/0", "must be a string"},
    {"null space short of a row", R"([{"op": "remove", "path": "/null_space/3"}])",
     "/plant/model/null_space", "must have 4 rows"},
    {"null-space row short of an entry", R"([{"op": "remove", "path": "/null_space/3/1"}])",
     "/plant/model/null_space/3", "must have 2 entries"},
    {"constraint row too many", R"([{"op": "add", "path": "/constraints/-", "value": ["0","0","0","0"]}])",
     "/plant/model/constraints", "must have 2 rows"},
    {"inputs not r", R"([{"op": "remove", "path": "/inputs/1"}])", "/plant/model/inputs",
     "must have r = 2 entries"},
    {"velocities more than n", R"([{"op": "add", "path": "/velocities/-", "value": {"name": "a1", "unit": "-"}},
      {"op": "add", "path": "/velocities/-", "value": {"name": "a2", "unit": "-"}},
      {"op": "add", "path": "/velocities/-", "value": {"name": "a3", "unit": "-"}}])",
     "/plant/model/velocities", "must have 1 to n = 4 entries"},
    {"friction not n", R"([{"op": "remove", "path": "/friction/3"}])", "/plant/model/friction",
     "must have n = 4 entries"},
    {"both T and M", R"([{"op": "add", "path": "/inertia", "value": [["1"]]}])", "/plant/model",
     "exactly one of kinetic_energy"},
    {"neither T nor M", R"([{"op": "remove", "path": "/kinetic_energy"}])", "/plant/model",
     "exactly one of kinetic_energy"},
    {"parameter below its min", R"([{"op": "replace", "path": "/parameters/0/value", "value": -1}])",
     "/plant/model/parameters/0/value", "must be at least 0"},
    {"nominal of an unknown parameter", R"([{"op": "add", "path": "/nominal/Rr", "value": 1}])",
     "/plant/model/nominal/Rr", "unknown parameter 'Rr'"},
    {"nominal below its min", R"([{"op": "replace", "path": "/nominal/R", "value": -0.1}])",
     "/plant/model/nominal/R", "must be at least 0"},
    {"a parameter named like a velocity", R"([{"op": "replace", "path": "/parameters/0/name", "value": "x_dot"}])",
     "/plant/model/parameters/0/name", "already used"},
    {"pi taken", R"([{"op": "replace", "path": "/parameters/0/name", "value": "pi"}])",
     "/plant/model/parameters/0/name", "already used"},
    {"not an identifier", R"([{"op": "replace", "path": "/coordinates/0/name", "value": "x y"}])",
     "/plant/model/coordinates/0/name", "must be an identifier"},
    {"pose names no coordinate", R"([{"op": "replace", "path": "/pose/heading", "value": "phi"}])",
     "/plant/model/pose/heading", "not a coordinate; allowed: x, y, th0, th1"},
    {"pose names no velocity", R"([{"op": "replace", "path": "/pose/speed", "value": "nu"}])",
     "/plant/model/pose/speed", "not a velocity; allowed: v, w"},
    {"joint uses the pose's velocity", R"([{"op": "add", "path": "/joints", "value": {"w": "th1"}}])",
     "/plant/model/joints/w", "already drives another coordinate"},
    {"domain without bounds", R"([{"op": "remove", "path": "/domain/0/max"}])",
     "/plant/model/domain/0/max", "needs min, max or both"},
    {"empty expression", R"([{"op": "replace", "path": "/input_matrix/2/1", "value": ""}])",
     "/plant/model/input_matrix/2/1", "must be an expression"},
    {"expression too long", R"([{"op": "replace", "path": "/potential", "value": "LONG"}])",
     "/plant/model/potential", "at most 2000 characters"},
    {"description too large", R"([{"op": "replace", "path": "/description", "value": "HUGE"}])",
     "/plant/model", "at most 65536 bytes"},
    {"not a number", R"([{"op": "replace", "path": "/parameters/1/value", "value": "3"}])",
     "/plant/model/parameters/1/value", "must be a number"},
};

TEST(PlantJson, EveryStructuralProblemIsReportedAtItsPointer) {
  const json base = LoadPlantFile("tractor-trailer");
  for (const BadEdit& edit : kBadEdits) {
    SCOPED_TRACE(edit.label);
    json patch = json::parse(edit.patch);
    for (auto& op : patch) {
      if (op.contains("value") && op["value"] == "LONG") op["value"] = std::string(2001, '1');
      if (op.contains("value") && op["value"] == "HUGE") op["value"] = std::string(70000, 'a');
    }
    const PlantDecodeResult result = DecodePlantDescription(base.patch(patch), "/plant/model");
    bool found = false;
    for (const auto& issue : result.issues) {
      found = found || (issue.pointer == edit.pointer &&
                        issue.message.find(edit.message) != std::string::npos);
    }
    EXPECT_TRUE(found) << "want " << edit.pointer << ": " << edit.message << "\ngot\n"
                       << IssuesText(result.issues);
  }
}

TEST(PlantJson, ValidateDescriptionOfTheBuiltInsIsClean) {
  // Guards the table above: the base file itself has no issue, so each issue comes from its edit.
  EXPECT_TRUE(ValidateDescription(
                  DecodePlantDescription(LoadPlantFile("tractor-trailer"), "").description)
                  .empty());
}

}  // namespace
}  // namespace nonholo
