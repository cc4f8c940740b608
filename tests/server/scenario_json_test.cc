// The scenario codec: decoding with JSON-pointer issues, validation, encoding and parsing limits.
#include "server/json/scenario_json.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "engine/simulation/registry.h"
#include "engine/simulation/simulation.h"

namespace nonholo {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

const std::filesystem::path kPresets = std::filesystem::path(NONHOLO_SOURCE_DIR) / "data/presets";
/// The built-in descriptions that the presets of described plants name.
const PresetFiles kPlants(std::string(NONHOLO_SOURCE_DIR) + "/data/plants");

std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

json Paper() {
  ParseResult parsed = ParseJsonLimited(ReadText(kPresets / "paper-cdc2022.json"));
  EXPECT_TRUE(parsed.value) << parsed.error;
  return parsed.value.value_or(json());
}

/// The issues of the paper preset after `edit`.
std::vector<ScenarioIssue> IssuesAfter(const std::function<void(json&)>& edit) {
  json doc = Paper();
  edit(doc);
  return DecodeScenario(doc).issues;
}

std::string Describe(const std::vector<ScenarioIssue>& issues) {
  std::string out;
  for (const auto& i : issues) out += "\n  " + i.pointer + ": " + i.message;
  return out;
}

/// Exactly one issue, at `pointer`, whose message contains `fragment`.
void ExpectOnlyIssue(const std::vector<ScenarioIssue>& issues, const std::string& pointer,
                     const std::string& fragment) {
  ASSERT_EQ(issues.size(), 1u) << Describe(issues);
  EXPECT_EQ(issues[0].pointer, pointer);
  EXPECT_THAT(issues[0].message, HasSubstr(fragment));
}

/// Sets `doc[pointer] = value` and expects exactly one issue at `pointer` (or `at`).
void ExpectRejected(const std::string& pointer, const json& value, const std::string& fragment,
                    std::string at = {}) {
  SCOPED_TRACE(pointer + " = " + value.dump());
  ExpectOnlyIssue(IssuesAfter([&](json& d) { d[json::json_pointer(pointer)] = value; }),
                  at.empty() ? pointer : at, fragment);
}

/// Removes `doc[pointer]` and expects exactly one issue at `at`.
void ExpectMissing(const std::string& pointer, const std::string& at, const std::string& fragment) {
  SCOPED_TRACE("without " + pointer);
  ExpectOnlyIssue(IssuesAfter([&](json& d) {
                    const json::json_pointer p(pointer);
                    d[p.parent_pointer()].erase(p.back());
                  }),
                  at, fragment);
}

// --- presets, defaults, round trip ----------------------------------------------------------

TEST(Presets, EveryPresetDecodesAndValidates) {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kPresets)) {
    if (entry.path().extension() != ".json") continue;
    SCOPED_TRACE(entry.path().filename().string());
    ++count;
    ParseResult parsed = ParseJsonLimited(ReadText(entry.path()));
    ASSERT_TRUE(parsed.value) << parsed.error;
    DecodeResult decoded = DecodeScenario(*parsed.value, kPlants);
    EXPECT_TRUE(decoded.issues.empty()) << Describe(decoded.issues);
    EXPECT_EQ(decoded.scenario.name, entry.path().stem().string());
    EXPECT_FALSE(decoded.scenario.description.empty());
    EXPECT_FALSE(decoded.scenario.controllers.empty());
  }
  EXPECT_GE(count, 7);
}

TEST(Presets, PaperPresetHasThePaperValues) {
  DecodeResult d = DecodeScenario(Paper());
  ASSERT_TRUE(d.issues.empty()) << Describe(d.issues);
  const Scenario& s = d.scenario;
  EXPECT_EQ(s.plant.R, 0.13);
  EXPECT_EQ(s.nominal.L, 0.6);
  ASSERT_EQ(s.controllers.size(), 2u);
  EXPECT_EQ(s.controllers[0].label, "proposed single-stage");
  EXPECT_EQ(std::get<SingleStageConfig>(s.controllers[0].params).Tbar, 0.3);
  EXPECT_EQ(std::get<DoubleStageConfig>(s.controllers[1].params).knowledge,
            ModelKnowledge::kNominal);
  EXPECT_EQ(s.simulation.metrics_rate, 10000.0);
}

TEST(Defaults, MinimalDocumentResolvesToThePaperValues) {
  const json minimal = {{"plant", {{"type", "wmr"}}},
                        {"reference", {{"type", "circle"}}},
                        {"controllers", {{{"type", "single_stage"}}}}};
  DecodeResult d = DecodeScenario(minimal);
  ASSERT_TRUE(d.issues.empty()) << Describe(d.issues);
  EXPECT_EQ(d.scenario.controllers[0].label, "single_stage");  // the default label is the type

  json expected = EncodeScenario(DecodeScenario(Paper()).scenario);
  expected["name"] = "unnamed";
  expected["description"] = "";
  expected["controllers"].erase(1);
  expected["controllers"][0]["label"] = "single_stage";
  EXPECT_EQ(EncodeScenario(d.scenario), expected);
}

TEST(RoundTrip, EncodeDecodeEncodeIsStable) {
  for (const auto& entry : std::filesystem::directory_iterator(kPresets)) {
    SCOPED_TRACE(entry.path().filename().string());
    const json encoded = EncodeScenario(
        DecodeScenario(*ParseJsonLimited(ReadText(entry.path())).value, kPlants).scenario);
    // The resolved document is itself a valid document, through text as well.
    ParseResult reparsed = ParseJsonLimited(encoded.dump());
    ASSERT_TRUE(reparsed.value) << reparsed.error;
    DecodeResult again = DecodeScenario(*reparsed.value);
    EXPECT_TRUE(again.issues.empty()) << Describe(again.issues);
    EXPECT_EQ(EncodeScenario(again.scenario), encoded);
  }
}

TEST(RoundTrip, ResolvedDocumentHasEveryField) {
  const json e = EncodeScenario(DecodeScenario(Paper()).scenario);
  for (const char* key : {"name", "description", "plant", "nominal", "initial", "reference",
                          "disturbance", "controllers", "simulation"}) {
    EXPECT_TRUE(e.contains(key)) << key;
  }
  for (const char* key :
       {"max_step", "settling_tol", "state_bound", "max_rhs_evals", "wall_time_limit"}) {
    EXPECT_TRUE(e["simulation"].contains(key)) << key;
  }
  EXPECT_EQ(e["controllers"][1]["knowledge"], "nominal");
  EXPECT_EQ(e["controllers"][1].size(), 5u);  // type, label, k, K4, knowledge
}

TEST(RoundTrip, ReferenceCarriesOnlyTheFieldsOfItsType) {
  const std::map<std::string, std::set<std::string>> fields = {
      {"circle", {"type", "center", "radius", "rate"}},
      {"line", {"type", "start", "heading", "speed"}},
      {"figure_eight", {"type", "center", "size", "period"}},
      {"sinusoid", {"type", "amplitude", "wavelength", "speed"}},
      {"kinematic", {"type", "initial", "velocities"}}};
  for (const std::string& type : ReferenceTypes()) {
    SCOPED_TRACE(type);
    json doc = Paper();
    doc["reference"] = {{"type", type}};
    if (type == "kinematic") {  // it needs every coordinate and velocity
      doc["reference"]["initial"] = {{"x", 0.0}, {"y", -2.0}, {"phi", 0.0}};
      doc["reference"]["velocities"] = {{"nu", "2"}, {"omega", "1"}};
    }
    DecodeResult d = DecodeScenario(doc);
    EXPECT_TRUE(d.issues.empty()) << Describe(d.issues);
    const json reference = EncodeScenario(d.scenario)["reference"];
    std::set<std::string> keys;
    for (const auto& [key, value] : reference.items()) keys.insert(key);
    EXPECT_EQ(keys, fields.at(type));
  }
}

// --- simulation settings --------------------------------------------------------------------

TEST(Simulation, StepMustBePositive) {
  ExpectRejected("/simulation/dt", 0.0, "must be > 0 (got 0)");
  ExpectRejected("/simulation/dt", -1e-4, "must be > 0 (got -0.0001)");
}

TEST(Simulation, Rk4StepMustNotExceedDuration) {
  ExpectOnlyIssue(IssuesAfter([](json& d) {
                    d["simulation"]["integrator"] = "rk4";
                    d["simulation"]["dt"] = 5.0;
                  }),
                  "/simulation/dt", "must be <= duration (4)");
  // dopri5 does not use dt.
  EXPECT_TRUE(IssuesAfter([](json& d) { d["simulation"]["dt"] = 5.0; }).empty());
}

TEST(Simulation, DurationMustBeInRange) {
  ExpectRejected("/simulation/duration", 0.0, "must be in (0, 3600] (got 0)");
  ExpectRejected("/simulation/duration", -1.0, "must be in (0, 3600] (got -1)");
  ExpectRejected("/simulation/duration", 3601.0, "must be in (0, 3600] (got 3601)");
}

TEST(Simulation, ToleranceAndRatesMustBeInRange) {
  ExpectRejected("/simulation/rtol", 0.2, "must be in (0, 0.1]");
  ExpectRejected("/simulation/rtol", 0.0, "must be in (0, 0.1]");
  ExpectRejected("/simulation/atol", 0.0, "must be > 0");
  ExpectRejected("/simulation/max_step", -1.0, "must be >= 0");
  ExpectRejected("/simulation/record_rate", 0.0, "must be > 0");
  ExpectRejected("/simulation/metrics_rate", -1.0, "must be > 0");
  ExpectRejected("/simulation/metrics_rate", 1500.0,
                 "must be an integer multiple of record_rate (1000)");
  ExpectRejected("/simulation/metrics_rate", 500.0, "integer multiple");
  ExpectRejected("/simulation/settling_tol", 0.0, "must be > 0");
  ExpectRejected("/simulation/state_bound", 0.0, "must be > 0");
  ExpectRejected("/simulation/max_rhs_evals", 0.5, "must be in [1, 1e+18] (got 0.5)");
  ExpectRejected("/simulation/wall_time_limit", 0.0, "must be > 0");
}

TEST(Simulation, MetricsRateIsAPositiveMultipleOfRecordRate) {
  // A ratio that underflows to 0 gave the simulation a record stride of 0 (SIGFPE); one that
  // overflows to inf passed the integer check.
  ExpectRejected("/simulation/metrics_rate", 5e-324, "integer multiple");
  ExpectOnlyIssue(IssuesAfter([](json& d) { d["simulation"]["record_rate"] = 5e-324; }),
                  "/simulation/metrics_rate", "integer multiple");
}

TEST(Simulation, MetricSamplesAreBounded) {
  ExpectOnlyIssue(IssuesAfter([](json& d) {
                    d["simulation"]["duration"] = 3600.0;
                    d["simulation"]["metrics_rate"] = 1e5;
                  }),
                  "/simulation/metrics_rate",
                  "must be <= 27777.777777777777 Hz for duration 3600 s (duration * "
                  "metrics_rate at most 100000000 metric samples), got 100000");
}

TEST(Simulation, UnknownIntegrator) {
  ExpectRejected("/simulation/integrator", "euler",
                 "unknown integrator 'euler'; allowed: dopri5, rk4");
}

// --- numbers --------------------------------------------------------------------------------

TEST(Numbers, NonFiniteValuesAreRejected) {
  ExpectRejected("/plant/m", std::numeric_limits<double>::quiet_NaN(), "must be a finite number");
  ExpectRejected("/nominal/R", std::numeric_limits<double>::infinity(), "must be a finite number");
  ExpectRejected("/initial/q/1", -std::numeric_limits<double>::infinity(), "finite");
}

TEST(Numbers, OutOfDoubleRangeIsRejectedWithItsPointer) {
  ParseResult r = ParseJsonLimited(R"({"plant": {"type": "wmr", "m": 1e999}})");
  EXPECT_FALSE(r.value);
  EXPECT_EQ(r.pointer, "/plant/m");
  EXPECT_THAT(r.error, HasSubstr("out of double range"));

  EXPECT_THAT(r.error, HasSubstr("number 1e999 "));

  r = ParseJsonLimited(R"({"initial": {"q": [1, -1e999, 0]}})");
  EXPECT_FALSE(r.value);
  EXPECT_EQ(r.pointer, "/initial/q/1");
}

TEST(Numbers, NaNAndInfinityLiteralsGetAPointerAsWellAsAColumn) {
  for (const char* literal : {"NaN", "Infinity", "-Infinity", "nan", "inf"}) {
    SCOPED_TRACE(literal);
    const ParseResult r = ParseJsonLimited(std::string(R"({"plant": {"m": 3, "Ic": )") + literal +
                                           R"(}, "initial": {}})");
    EXPECT_FALSE(r.value);
    EXPECT_EQ(r.pointer, "/plant/Ic");
    EXPECT_THAT(r.error, HasSubstr("column"));
    EXPECT_THAT(r.error, HasSubstr("NaN and Infinity are not JSON numbers"));
  }
  const ParseResult listed = ParseJsonLimited(R"({"initial": {"q": [1, NaN]}})");
  EXPECT_EQ(listed.pointer, "/initial/q/1");
}

TEST(Numbers, ALiteralThatReadsAsZeroIsRejectedWithItsText) {
  // strtod gives 0 (or -0) for these: they must not pass as 0.
  for (const char* literal : {"1e-400", "-2.5E-999", "0.000001e-330"}) {
    SCOPED_TRACE(literal);
    const ParseResult r =
        ParseJsonLimited(std::string(R"({"plant": {"type": "wmr", "m": )") + literal + "}}");
    EXPECT_FALSE(r.value);
    EXPECT_EQ(r.pointer, "/plant/m");
    EXPECT_THAT(r.error, HasSubstr(std::string("number ") + literal +
                                   " is below the smallest positive double"));
  }
  // Zero written as zero, and the smallest subnormal, are numbers like any other.
  for (const char* literal : {"0", "0.0", "-0e5", "0e-400", "5e-324"}) {
    SCOPED_TRACE(literal);
    EXPECT_TRUE(ParseJsonLimited(std::string(R"({"m": )") + literal + "}").value);
  }
}

TEST(Strings, NameAndLabelAreAtMost200Characters) {
  const std::string greek_200 = [] {
    std::string s;
    for (int i = 0; i < 100; ++i) s += "\u03a3\u03c3";  // 2 bytes each in UTF-8
    return s;
  }();
  EXPECT_TRUE(IssuesAfter([&](json& d) { d["name"] = greek_200; }).empty());  // 400 bytes
  ExpectRejected("/name", std::string(201, 'n'), "at most 200 characters (got 201)");
  ExpectRejected("/name", std::string(500000, 'n'), "at most 200 characters (got 500000)");
  ExpectRejected("/controllers/1/label", greek_200 + "x", "at most 200 characters (got 201)");
  ExpectRejected("/description", std::string(2001, 'd'), "at most 2000 characters (got 2001)");
}

TEST(Numbers, NonNumbersAreRejected) {
  ExpectRejected("/plant/m", "3", "must be a number (got string)");
  ExpectRejected("/initial/q/2", true, "must be a number (got boolean)");
  ExpectRejected("/initial/q", 1.0, "must be an array of numbers (got number)");
  ExpectRejected("/plant/friction/0", nullptr, "must be a number (got null)");
}

// --- plant and nominal model ----------------------------------------------------------------

TEST(Plant, MassesAndRadiiMustBePositive) {
  ExpectRejected("/plant/m", -3.0, "must be > 0 (got -3)");
  ExpectRejected("/plant/m", 0.0, "must be > 0 (got 0)");
  ExpectRejected("/plant/Ic", 0.0, "must be > 0");
  ExpectRejected("/plant/R", 0.0, "must be > 0 (got 0)");
  ExpectRejected("/plant/R", -0.13, "must be > 0 (got -0.13)");
  ExpectRejected("/plant/L", 0.0, "must be > 0");
  ExpectRejected("/plant/d", -0.2, "must be >= 0");
  ExpectRejected("/nominal/m", 0.0, "must be > 0");
  ExpectRejected("/nominal/Ic", -1.0, "must be > 0");
}

TEST(Plant, FrictionNeedsThreeNonNegativeEntries) {
  ExpectRejected("/plant/friction", json::array({0.05, 0.08}), "must have 3 entries");
  ExpectRejected("/plant/friction/1", -0.08, "must be >= 0 (got -0.08)");
}

TEST(Plant, NominalWheelGeometryMakingBhatSingular) {
  ExpectRejected("/nominal/L", 0.0, "Bhat");
  ExpectRejected("/nominal/L", 0.0, "singular");
  ExpectRejected("/nominal/R", -0.15, "singular");
}

TEST(Plant, UnknownPlantType) {
  ExpectRejected("/plant/type", "tank", "unknown type 'tank'; allowed: wmr");
}

// --- initial conditions ---------------------------------------------------------------------

TEST(Initial, VectorSizes) {
  ExpectRejected("/initial/q", json::array({2.5, -1.5}), "must have 3 entries");
  ExpectRejected("/initial/qdot", json::array({0, 0, 0.6, 0}), "must have 3 entries");
}

TEST(Initial, VelocityMustSatisfyTheConstraint) {
  ExpectRejected("/initial/qdot", json::array({1.0, 0.0, 0.0}), "constraint");
  // Along the heading phi = 0.5 it is admissible.
  EXPECT_TRUE(IssuesAfter([](json& d) {
                d["initial"]["qdot"] = {std::cos(0.5), std::sin(0.5), 0.0};
              }).empty());
}

// --- reference and disturbance --------------------------------------------------------------

TEST(Reference, ParametersMustBeInRange) {
  ExpectRejected("/reference/radius", 0.0, "must be > 0");
  ExpectRejected("/reference/rate", 0.0, "must be != 0");
  ExpectRejected("/reference/center", json::array({0, 0, 0}), "must have 2 entries");
  auto with = [](json reference) {
    return IssuesAfter([&](json& d) { d["reference"] = reference; });
  };
  ExpectOnlyIssue(with({{"type", "line"}, {"speed", 0.0}}), "/reference/speed", "must be > 0");
  ExpectOnlyIssue(with({{"type", "line"}, {"start", {1.0}}}), "/reference/start",
                  "must have 2 entries");
  ExpectOnlyIssue(with({{"type", "figure_eight"}, {"period", -20.0}}), "/reference/period",
                  "must be > 0");
  ExpectOnlyIssue(with({{"type", "figure_eight"}, {"size", 0.0}}), "/reference/size",
                  "must be > 0");
  ExpectOnlyIssue(with({{"type", "sinusoid"}, {"amplitude", -1.0}}), "/reference/amplitude",
                  "must be >= 0");
  ExpectOnlyIssue(with({{"type", "sinusoid"}, {"wavelength", 0.0}}), "/reference/wavelength",
                  "must be > 0");
}

TEST(Reference, UnknownReferenceType) {
  ExpectRejected("/reference/type", "spiral",
                 "unknown type 'spiral'; allowed: circle, line, figure_eight, sinusoid");
}

// On the robot every coordinate and velocity is the pose's: a circle takes none of them, and a
// kinematic reference needs them all; each issue names its entry.
TEST(Reference, InitialAndVelocitiesByName) {
  const auto with = [](const json& initial, const json& velocities) {
    return IssuesAfter([&](json& doc) {
      doc["reference"]["initial"] = initial;
      doc["reference"]["velocities"] = velocities;
    });
  };
  ExpectOnlyIssue(with({{"x", 1.0}}, json::object()), "/reference/initial/x",
                  "coordinate 'x' is the pose's; the shape 'circle' gives it");
  ExpectOnlyIssue(with(json::object(), {{"om/ega", "1"}}), "/reference/velocities/om~1ega",
                  "unknown velocity 'om/ega'; allowed: nu, omega");
  ExpectOnlyIssue(with({{"x", "1"}}, json::object()), "/reference/initial/x", "must be a number");
  ExpectOnlyIssue(with(json::object(), {{"nu", 1}}), "/reference/velocities/nu",
                  "must be a string");
  ExpectOnlyIssue(with(json::array(), json::object()), "/reference/initial",
                  "must be an object of numbers by name");

  const auto kinematic = IssuesAfter([](json& doc) {
    doc["reference"] = {{"type", "kinematic"},
                        {"initial", {{"x", 0.0}, {"y", 0.0}, {"phi", 0.0}}},
                        {"velocities", {{"nu", "1"}, {"omega", "0.5*sin(2*t"}}}};
  });
  ExpectOnlyIssue(kinematic, "/reference/velocities/omega", "at column");
}

// A kinematic reference on the robot decodes, runs and encodes back to the same document.
TEST(Reference, KinematicRoundTrips) {
  json doc = Paper();
  doc["reference"] = {{"type", "kinematic"},
                      {"initial", {{"x", 0.0}, {"y", -2.0}, {"phi", 0.0}}},
                      {"velocities", {{"nu", "2"}, {"omega", "1"}}}};
  const auto decoded = DecodeScenario(doc);
  ASSERT_TRUE(decoded.issues.empty()) << Describe(decoded.issues);
  const json encoded = EncodeScenario(decoded.scenario);
  EXPECT_EQ(encoded["reference"], doc["reference"]);
  // The paper's circle, integrated: q_d.x(4) = 2 sin 4 to the integrator's tolerance.
  RunOptions options;
  const RunResult run = Simulate(decoded.scenario, 0, options);
  ASSERT_EQ(run.status, RunStatus::kSucceeded) << run.message;
  const auto& names = run.series.names;
  const auto col = std::find(names.begin(), names.end(), "q_d.x") - names.begin();
  EXPECT_NEAR(run.series.columns[static_cast<std::size_t>(col)].back(), 2.0 * std::sin(4.0), 1e-6);
  // The circle itself leaves initial and velocities out.
  EXPECT_FALSE(EncodeScenario(DecodeScenario(Paper()).scenario)["reference"].contains("initial"));
}

TEST(Reference, FieldsOfAnotherTypeAreUnknown) {
  ExpectRejected("/reference/speed", 1.0, "unknown field 'speed' for reference type 'circle'");
}

TEST(Disturbance, VectorSizesAndTypes) {
  ExpectRejected("/disturbance/amplitude", json::array({0.1, 0.3, 0.01, 0}), "must have 3 entries");
  ExpectRejected("/disturbance/phase", json::array({0.0}), "must have 3 entries");
  ExpectRejected("/disturbance/enabled", 1, "must be true or false (got number)");
}

// --- controllers ----------------------------------------------------------------------------

TEST(Controllers, SingleStageGainsMustBePositive) {
  ExpectRejected("/controllers/0/K/1", -145.0, "must be > 0 (got -145)");
  ExpectRejected("/controllers/0/P/0", 0.0, "must be > 0");
  ExpectRejected("/controllers/0/alpha/1", 0.0, "must be > 0");
  ExpectRejected("/controllers/0/eps0", 0.0, "must be > 0");
  ExpectRejected("/controllers/0/eps1", -25.0, "must be > 0");
  ExpectRejected("/controllers/0/eps", 0.0, "must be > 0");
  ExpectRejected("/controllers/0/theta0/0", -0.005, "must be >= 0");
  ExpectRejected("/controllers/0/gamma0", -0.005, "must be >= 0");
}

TEST(Controllers, TbarMustBeInUnitInterval) {
  ExpectRejected("/controllers/0/Tbar", -0.1, "must be in [0, 1) (got -0.1)");
  ExpectRejected("/controllers/0/Tbar", 1.0, "must be in [0, 1) (got 1)");
  EXPECT_TRUE(IssuesAfter([](json& d) { d["controllers"][0]["Tbar"] = 0.0; }).empty());
}

TEST(Controllers, GainVectorSizes) {
  ExpectRejected("/controllers/0/K", json::array({14.5, 145.0, 1.0}), "must have 2 entries");
  ExpectRejected("/controllers/0/P", json::array({14.5, 145.0}), "must have 3 entries");
  ExpectRejected("/controllers/0/alpha", json::array({35.0}), "must have 2 entries");
  ExpectRejected("/controllers/0/theta0", json::array({0.005}), "must have 2 entries");
  ExpectRejected("/controllers/1/k", json::array({0.4, 0.2}), "must have 3 entries");
  ExpectRejected("/controllers/1/K4", json::array({20.0}), "must have 2 entries");
}

TEST(Controllers, DoubleStageGainsMustBePositive) {
  ExpectRejected("/controllers/1/k/2", 0.0, "must be > 0");
  ExpectRejected("/controllers/1/K4/0", -20.0, "must be > 0");
}

TEST(Controllers, UnknownControllerType) {
  ExpectRejected("/controllers/1/type", "pid",
                 "unknown type 'pid'; allowed: single_stage, double_stage");
}

TEST(Controllers, KnowledgeMustBeNominalOrExact) {
  ExpectRejected("/controllers/1/knowledge", "partial",
                 "unknown value 'partial'; allowed: nominal, exact");
  EXPECT_TRUE(IssuesAfter([](json& d) { d["controllers"][1]["knowledge"] = "exact"; }).empty());
}

TEST(Controllers, FieldsOfAnotherTypeAreUnknown) {
  ExpectRejected("/controllers/0/K4", json::array({20.0, 20.0}),
                 "unknown field 'K4' for controller type 'single_stage'");
}

TEST(Controllers, AtLeastOneIsRequired) {
  ExpectRejected("/controllers", json::array(), "at least one controller");
}

TEST(Controllers, EveryPlantTypeIsAcceptedBySomeController) {
  for (const std::string& plant : PlantTypes()) {
    bool any = false;
    for (const std::string& c : ControllerTypes()) any = any || ControllerAcceptsPlant(c, plant);
    EXPECT_TRUE(any) << plant;
  }
}

// --- document structure ---------------------------------------------------------------------

TEST(Structure, UnknownFieldsAtTopLevelAndNested) {
  ExpectRejected("/foo", 1, "unknown field 'foo'; allowed: name, description, plant");
  ExpectRejected("/plant/mass", 3.0,
                 "unknown field 'mass'; allowed: type, m, Ic, d, R, L, friction");
  ExpectRejected("/simulation/tol", 1e-6, "unknown field 'tol'");
  ExpectRejected("/nominal/Rhat", 0.15, "unknown field 'Rhat'");
  ExpectRejected("/a~1b", 1, "unknown field 'a/b'");  // the pointer is escaped (RFC 6901)
}

TEST(Structure, WrongTypes) {
  ExpectRejected("/plant", json::array(), "must be an object (got array)");
  ExpectRejected("/simulation", "fast", "must be an object (got string)");
  ExpectRejected("/controllers", json::object(), "must be an array of controllers (got object)");
  ExpectRejected("/controllers/0", 5, "must be an object (got number)");
  ExpectRejected("/name", 5, "must be a string (got number)");
  ExpectRejected("/controllers/0/label", false, "must be a string");
  ExpectOnlyIssue(DecodeScenario(json::array()).issues, "", "must be an object (got array)");
}

TEST(Structure, MissingRequiredFields) {
  ExpectMissing("/plant", "/plant", "required field is missing");
  ExpectMissing("/plant/type", "/plant/type", "required field is missing; one of wmr");
  ExpectMissing("/reference", "/reference", "required field is missing");
  ExpectMissing("/reference/type", "/reference/type", "required field is missing; one of circle");
  ExpectMissing("/controllers", "/controllers", "required field is missing");
  ExpectMissing("/controllers/1/type", "/controllers/1/type", "one of single_stage, double_stage");
}

TEST(Structure, EveryIssueIsReportedOnce) {
  std::vector<ScenarioIssue> issues = IssuesAfter([](json& d) {
    d["plant"]["m"] = -1.0;
    d["plant"]["foo"] = 1;
    d["simulation"]["dt"] = "small";
    d["controllers"][0]["type"] = "pid";
  });
  std::set<std::string> pointers;
  for (const auto& i : issues) pointers.insert(i.pointer);
  EXPECT_EQ(pointers, (std::set<std::string>{"/plant/m", "/plant/foo", "/simulation/dt",
                                             "/controllers/0/type"}))
      << Describe(issues);
  EXPECT_EQ(issues.size(), pointers.size()) << Describe(issues);
}

// --- parsing limits -------------------------------------------------------------------------

TEST(Parse, DepthBeyond32IsRejected) {
  auto nested = [](int depth) { return std::string(depth, '[') + std::string(depth, ']'); };
  EXPECT_TRUE(ParseJsonLimited(nested(32)).value);
  ParseResult r = ParseJsonLimited(nested(33));
  EXPECT_FALSE(r.value);
  EXPECT_THAT(r.error, HasSubstr("nesting deeper than 32"));
  std::string pointer;
  for (int i = 0; i < 32; ++i) pointer += "/0";
  EXPECT_EQ(r.pointer, pointer);

  r = ParseJsonLimited(R"({"plant": {"x": )" + nested(31) + "}}");
  EXPECT_FALSE(r.value);
  EXPECT_THAT(r.pointer, ::testing::StartsWith("/plant/x/0/0"));
  EXPECT_FALSE(ParseJsonLimited(nested(5), 4).value);
}

TEST(Parse, MalformedJsonGivesPositionAndMessage) {
  ParseResult r = ParseJsonLimited(R"({"plant": {"type": "wmr",}})");
  EXPECT_FALSE(r.value);
  EXPECT_EQ(r.position, 26u);
  EXPECT_THAT(r.error, HasSubstr("line 1, column 26"));
  EXPECT_THAT(r.error, ::testing::Not(HasSubstr("json.exception")));

  EXPECT_THAT(ParseJsonLimited("{} x").error, HasSubstr("syntax error"));
  EXPECT_FALSE(ParseJsonLimited("").value);
  EXPECT_THAT(ParseJsonLimited("{\"a\": 1,\n \"b\" 2}").error, HasSubstr("line 2"));
}

TEST(Parse, DuplicateKeysAreRejected) {
  ParseResult r = ParseJsonLimited(R"({"plant": {"m": 1, "m": 2}})");
  EXPECT_FALSE(r.value);
  EXPECT_EQ(r.pointer, "/plant/m");
  EXPECT_THAT(r.error, HasSubstr("duplicate key 'm'"));
}

TEST(Parse, BuildsTheSameDocumentAsNlohmann) {
  const std::string text = ReadText(kPresets / "paper-cdc2022.json");
  EXPECT_EQ(*ParseJsonLimited(text).value, json::parse(text));
  EXPECT_EQ(*ParseJsonLimited(R"([1, -2, 3.5, "x", null, true, {"a": [{}]}])").value,
            json::parse(R"([1, -2, 3.5, "x", null, true, {"a": [{}]}])"));
}

// --- result encoders ------------------------------------------------------------------------

TEST(Encode, MetricsShape) {
  Metrics m;
  m.rate = 10000;
  m.samples = 40001;
  m.e_q.table_norm = 209.1;
  m.e_u.table_norm = 172.4;
  m.tau.table_norm = 60.1;
  m.e_q.iae = {1, 2, 3};
  m.e_u.settling_time = 1.25;
  const json j = EncodeMetrics(m);
  EXPECT_EQ(j["table1"], (json{{"e_q", 209.1}, {"e_u", 172.4}, {"tau", 60.1}}));
  EXPECT_EQ(j["samples"], 40001);
  EXPECT_TRUE(j["e_q"]["settling_time"].is_null());
  EXPECT_EQ(j["e_u"]["settling_time"], 1.25);
  EXPECT_EQ(j["e_q"]["iae"], json::array({1, 2, 3}));
  for (const char* key : {"table_norm", "l2", "rms", "max", "final", "iae", "max_abs",
                          "settling_time", "ultimate_bound"}) {
    EXPECT_TRUE(j["tau"].contains(key)) << key;
  }
  EXPECT_TRUE(j.contains("effort"));
}

TEST(Encode, AssumptionsShape) {
  AssumptionReport a;
  a.t_norm = 0.442;
  a.assumption2_holds = false;
  a.bbar_rank = 2;
  a.r = 2;
  a.warnings = {"|T| = 0.442 exceeds Tbar = 0.3"};
  json j = EncodeAssumptions(a);
  EXPECT_TRUE(j["tbar"].is_null());
  EXPECT_EQ(j["assumption2_holds"], false);
  EXPECT_EQ(j["warnings"].size(), 1u);
  a.tbar = 0.3;
  EXPECT_EQ(EncodeAssumptions(a)["tbar"], 0.3);
  EXPECT_EQ(EncodeAssumptions(a).size(), 11u);
}

TEST(Encode, IssuesShape) {
  EXPECT_EQ(EncodeIssues({{"/plant/m", "must be > 0 (got -3)"}}),
            json::parse(R"j([{"pointer": "/plant/m", "message": "must be > 0 (got -3)"}])j"));
  EXPECT_EQ(EncodeIssues({}), json::array());
}

}  // namespace
}  // namespace nonholo
