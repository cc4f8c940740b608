// The plant description codec (SPEC 9.1): the built-in files decode without issues and round-trip;
// every structural problem is reported at its JSON pointer.

#include "server/json/plant_json.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "server/json/plant_report_json.h"

namespace nonholo {
namespace {

using nlohmann::json;

json LoadPlantFile(const std::string& name) {
  std::ifstream in(std::string(NONHOLO_SOURCE_DIR) + "/data/plants/" + name + ".json");
  std::stringstream text;
  text << in.rdbuf();
  return json::parse(text.str());
}

template <class Issue>
std::string IssuesText(const std::vector<Issue>& issues) {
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
  const PlantDescription mm =
      DecodePlantDescription(LoadPlantFile("mobile-manipulator"), "").description;
  EXPECT_EQ(mm.n(), 5);
  EXPECT_EQ(mm.r(), 4);
  EXPECT_EQ(mm.m(), 1);
  ASSERT_EQ(mm.joints.size(), 2u);
  const PlantDescription tt =
      DecodePlantDescription(LoadPlantFile("tractor-trailer"), "").description;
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
    {"unknown top-level field", R"j([{"op": "add", "path": "/mass", "value": 1}])j",
     "/plant/model/mass", "allowed: name, description, coordinates"},
    {"unknown parameter field", R"j([{"op": "add", "path": "/parameters/0/mean", "value": 1}])j",
     "/plant/model/parameters/0/mean", "allowed: name, value, unit, min, max, doc"},
    {"missing name", R"j([{"op": "remove", "path": "/name"}])j", "/plant/model/name",
     "required field is missing"},
    {"null-space entry not a string",
     R"j([{"op": "replace", "path": "/null_space/3/0", "value": 1}])j",
     "/plant/model/null_space/3/0", "must be a string"},
    {"null space short of a row", R"j([{"op": "remove", "path": "/null_space/3"}])j",
     "/plant/model/null_space", "must have 4 rows"},
    {"null-space row short of an entry", R"j([{"op": "remove", "path": "/null_space/3/1"}])j",
     "/plant/model/null_space/3", "must have 2 entries"},
    {"constraint row too many",
     R"j([{"op": "add", "path": "/constraints/-", "value": ["0","0","0","0"]}])j",
     "/plant/model/constraints", "must have 2 rows"},
    {"inputs not r", R"j([{"op": "remove", "path": "/inputs/1"}])j", "/plant/model/inputs",
     "must have r = 2 entries"},
    {"velocities more than n",
     R"j([{"op": "add", "path": "/velocities/-", "value": {"name": "a1", "unit": "-"}},
      {"op": "add", "path": "/velocities/-", "value": {"name": "a2", "unit": "-"}},
      {"op": "add", "path": "/velocities/-", "value": {"name": "a3", "unit": "-"}}])j",
     "/plant/model/velocities", "must have 1 to n = 4 entries"},
    {"friction not n", R"j([{"op": "remove", "path": "/friction/3"}])j", "/plant/model/friction",
     "must have n = 4 entries"},
    {"both T and M", R"j([{"op": "add", "path": "/inertia", "value": [["1"]]}])j", "/plant/model",
     "exactly one of kinetic_energy"},
    {"neither T nor M", R"j([{"op": "remove", "path": "/kinetic_energy"}])j", "/plant/model",
     "exactly one of kinetic_energy"},
    {"parameter below its min",
     R"j([{"op": "replace", "path": "/parameters/0/value", "value": -1}])j",
     "/plant/model/parameters/0/value", "must be at least 0"},
    {"nominal of an unknown parameter", R"j([{"op": "add", "path": "/nominal/Rr", "value": 1}])j",
     "/plant/model/nominal/Rr", "unknown parameter 'Rr'"},
    {"nominal below its min", R"j([{"op": "replace", "path": "/nominal/R", "value": -0.1}])j",
     "/plant/model/nominal/R", "must be at least 0"},
    {"a parameter named like a velocity",
     R"j([{"op": "replace", "path": "/parameters/0/name", "value": "x_dot"}])j",
     "/plant/model/parameters/0/name", "already used"},
    {"pi taken", R"j([{"op": "replace", "path": "/parameters/0/name", "value": "pi"}])j",
     "/plant/model/parameters/0/name", "already used"},
    {"not an identifier", R"j([{"op": "replace", "path": "/coordinates/0/name", "value": "x y"}])j",
     "/plant/model/coordinates/0/name", "must be an identifier"},
    {"pose names no coordinate",
     R"j([{"op": "replace", "path": "/pose/heading", "value": "phi"}])j",
     "/plant/model/pose/heading", "not a coordinate; allowed: x, y, th0, th1"},
    {"pose names no velocity", R"j([{"op": "replace", "path": "/pose/speed", "value": "nu"}])j",
     "/plant/model/pose/speed", "not a velocity; allowed: v, w"},
    {"joint uses the pose's velocity",
     R"j([{"op": "add", "path": "/joints", "value": {"w": "th1"}}])j", "/plant/model/joints/w",
     "already drives another coordinate"},
    {"domain without bounds", R"j([{"op": "remove", "path": "/domain/0/max"}])j",
     "/plant/model/domain/0/max", "needs min, max or both"},
    {"empty expression", R"j([{"op": "replace", "path": "/input_matrix/2/1", "value": ""}])j",
     "/plant/model/input_matrix/2/1", "must be an expression"},
    {"expression too long", R"j([{"op": "replace", "path": "/potential", "value": "LONG"}])j",
     "/plant/model/potential", "at most 2000 characters"},
    {"description too large", R"j([{"op": "replace", "path": "/description", "value": "HUGE"}])j",
     "/plant/model", "at most 65536 bytes"},
    {"not a number", R"j([{"op": "replace", "path": "/parameters/1/value", "value": "3"}])j",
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
  EXPECT_TRUE(
      ValidateDescription(DecodePlantDescription(LoadPlantFile("tractor-trailer"), "").description)
          .empty());
}

/// The check of one edited copy of the tractor-trailer (a JSON Patch), as the route and the CLI
/// make it.
PlantCheckResult CheckEdited(const char* patch) {
  return CheckPlantDocument(LoadPlantFile("tractor-trailer").patch(json::parse(patch)));
}

TEST(PlantCheckDocument, TheTrailersFullReport) {
  const PlantCheckResult checked = CheckPlantDocument(LoadPlantFile("tractor-trailer"));
  ASSERT_TRUE(checked.report) << IssuesText(checked.issues);
  const PlantCheckReport& report = *checked.report;
  EXPECT_EQ(report.n, 4);
  EXPECT_EQ(report.m, 2);
  EXPECT_EQ(report.r, 2);
  ASSERT_EQ(report.q.size(), static_cast<std::size_t>(kCheckPoints + 1));
  EXPECT_TRUE(report.q[0].isZero());
  // finite, M symmetric and definite, A S, rank of S and Bbar, Property 3', T quadratic, pose.
  ASSERT_EQ(report.checks.size(), 9u);
  for (const PlantCheck& c : report.checks) {
    SCOPED_TRACE(c.name);
    EXPECT_TRUE(c.passed);
    EXPECT_GE(c.worst_point, 0);
    EXPECT_TRUE(c.minimum ? c.worst >= c.tolerance : c.worst <= c.tolerance);
  }
  EXPECT_GT(report.mbar_eigenvalue_min, 0.0);
  EXPECT_GE(report.mbar_eigenvalue_max, report.mbar_eigenvalue_min);
  // The largest condition number at one point, at most that of the range over all points.
  EXPECT_GE(report.mbar_condition, 1.0);
  EXPECT_LE(report.mbar_condition,
            report.mbar_eigenvalue_max / report.mbar_eigenvalue_min * (1.0 + 1e-12));
  EXPECT_GT(report.rhs_ad_instructions, 0);

  const json encoded = EncodePlantCheck(checked.description, report);
  EXPECT_EQ(encoded["sizes"], json({{"n", 4}, {"m", 2}, {"r", 2}}));
  EXPECT_EQ(encoded["points"], kCheckPoints + 1);
  ASSERT_EQ(encoded["checks"].size(), report.checks.size());
  const json& rank = encoded["checks"][4];
  EXPECT_EQ(rank["name"], "S full column rank");
  EXPECT_EQ(rank["bound"], "min");
  EXPECT_EQ(rank["at"]["q"].size(), 4u);
  EXPECT_EQ(rank["at"]["q_dot"].size(), 4u);
  EXPECT_EQ(encoded["mbar"]["condition"], report.mbar_condition);
  EXPECT_EQ(encoded["tape"]["instructions"], report.tape_instructions);
}

TEST(PlantCheckDocument, EveryParseErrorAtItsPointerAndColumn) {
  const PlantCheckResult checked = CheckEdited(R"j([
      {"op": "replace", "path": "/null_space/3/0", "value": "sin(th0 - th1) */ L1"},
      {"op": "replace", "path": "/points/0/y", "value": "q"}])j");
  EXPECT_FALSE(checked.report);
  ASSERT_EQ(checked.issues.size(), 2u) << IssuesText(checked.issues);
  EXPECT_EQ(checked.issues[0].pointer, "/null_space/3/0");
  EXPECT_EQ(checked.issues[0].column, 17);
  EXPECT_EQ(checked.issues[1].pointer, "/points/0/y");
  EXPECT_EQ(checked.issues[1].column, 1);
}

TEST(PlantCheckDocument, ACoordinateNamedAfterAFunctionIsAnIssueAtItsName) {
  const PlantCheckResult checked = CheckEdited(R"j([
      {"op": "replace", "path": "/coordinates/3/name", "value": "sin"}])j");
  EXPECT_FALSE(checked.report);
  ASSERT_FALSE(checked.issues.empty());
  EXPECT_EQ(checked.issues[0].pointer, "/coordinates/3/name") << IssuesText(checked.issues);
}

TEST(PlantCheckDocument, ANumericalFailureNamesTheFieldAndThePoint) {
  const PlantCheckResult checked = CheckEdited(R"j([
      {"op": "replace", "path": "/kinetic_energy", "value": "-0.5*m*(x_dot^2 + y_dot^2)"}])j");
  EXPECT_FALSE(checked.report);
  ASSERT_FALSE(checked.issues.empty());
  EXPECT_EQ(checked.issues[0].pointer, "/kinetic_energy") << IssuesText(checked.issues);
  EXPECT_NE(checked.issues[0].message.find("M positive definite fails"), std::string::npos)
      << IssuesText(checked.issues);
  // The point with each coordinate and velocity by its name.
  EXPECT_NE(checked.issues[0].message.find("at x = 0, y = 0, th0 = 0, th1 = 0; x_dot = "),
            std::string::npos)
      << IssuesText(checked.issues);
  EXPECT_NE(checked.issues[0].message.find(", th1_dot = "), std::string::npos)
      << IssuesText(checked.issues);
}

}  // namespace
}  // namespace nonholo
