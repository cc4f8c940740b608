// Scenario fields by JSON pointer and the list of numeric fields with their offered ranges.
#include "engine/scenario/scenario_fields.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

#include "engine/format.h"
#include "tests/engine/paper_scenario.h"

namespace nonholo {
namespace {

using ::testing::HasSubstr;

TEST(ScenarioFields, GetsAndSetsNumericLeaves) {
  Scenario s = PaperScenario();
  EXPECT_EQ(GetNumericField(s, "/plant/m"), 3.0);
  EXPECT_EQ(GetNumericField(s, "/plant/friction/0"), 0.05);
  EXPECT_EQ(GetNumericField(s, "/nominal/R"), 0.15);
  EXPECT_EQ(GetNumericField(s, "/initial/q/2"), 0.5);
  EXPECT_EQ(GetNumericField(s, "/reference/radius"), 2.0);
  EXPECT_EQ(GetNumericField(s, "/disturbance/amplitude/1"), 0.3);
  EXPECT_EQ(GetNumericField(s, "/controllers/0/K/1"), 145.0);
  EXPECT_EQ(GetNumericField(s, "/controllers/1/K4/0"), 20.0);
  EXPECT_EQ(GetNumericField(s, "/simulation/duration"), 4.0);

  SetNumericField(s, "/plant/m", 4.5);
  SetNumericField(s, "/plant/friction/2", 0.1);
  SetNumericField(s, "/controllers/0/K/1", 100.0);
  SetNumericField(s, "/controllers/1/k/2", 3.0);
  SetNumericField(s, "/simulation/max_rhs_evals", 1e6);
  EXPECT_EQ(s.plant.m, 4.5);
  EXPECT_EQ(s.plant.friction[2], 0.1);
  EXPECT_EQ(std::get<SingleStageConfig>(s.controllers[0].params).K[1], 100.0);
  EXPECT_EQ(std::get<DoubleStageConfig>(s.controllers[1].params).k[2], 3.0);
  EXPECT_EQ(s.simulation.max_rhs_evals, 1e6);
}

TEST(ScenarioFields, LeafCarriesItsUnitAndField) {
  Scenario s = PaperScenario();
  const NumericLeaf phi = FindNumericLeaf(s, "/initial/q/2");
  ASSERT_NE(phi.value, nullptr);
  EXPECT_EQ(phi.value, &s.initial.q[2]);
  EXPECT_EQ(phi.unit, "rad");
  EXPECT_EQ(FindNumericLeaf(s, "/initial/q/0").unit, "m");
  EXPECT_EQ(FindNumericLeaf(s, "/plant/friction/2").unit, "N m s/rad");
  EXPECT_EQ(FindNumericLeaf(s, "/controllers/0/K/1").unit, "N m s/rad");
  EXPECT_TRUE(FindNumericLeaf(s, "/simulation/max_rhs_evals").info->integer);
  EXPECT_FALSE(FindNumericLeaf(s, "/simulation/duration").info->integer);
}

/// The error of a pointer that leads to no number.
std::string ErrorOf(const Scenario& scenario, std::string_view pointer) {
  Scenario s = scenario;
  const NumericLeaf leaf = FindNumericLeaf(s, pointer);
  EXPECT_EQ(leaf.value, nullptr) << pointer;
  EXPECT_THROW(GetNumericField(s, pointer), std::invalid_argument) << pointer;
  EXPECT_THROW(SetNumericField(s, pointer, 1.0), std::invalid_argument) << pointer;
  return leaf.error;
}

TEST(ScenarioFields, AnythingButANumberIsAClearError) {
  const Scenario s = PaperScenario();
  EXPECT_THAT(ErrorOf(s, ""), HasSubstr("whole scenario"));
  EXPECT_THAT(ErrorOf(s, "plant/m"), HasSubstr("must start with '/'"));
  EXPECT_THAT(ErrorOf(s, "/plant"),
              HasSubstr("'/plant' is an object (the plant); name one of its numeric fields: m, "
                        "Ic, d, R, L, friction"));
  EXPECT_THAT(ErrorOf(s, "/plant/friction"),
              HasSubstr("is an array of 3 numbers; name an entry, /plant/friction/0 to "
                        "/plant/friction/2"));
  EXPECT_THAT(ErrorOf(s, "/plant/friction/3"), HasSubstr("names no entry of /plant/friction"));
  EXPECT_THAT(ErrorOf(s, "/plant/friction/01"), HasSubstr("names no entry"));
  EXPECT_THAT(ErrorOf(s, "/plant/friction/-1"), HasSubstr("names no entry"));
  EXPECT_THAT(ErrorOf(s, "/plant/m/0"), HasSubstr("goes past the number /plant/m"));
  EXPECT_THAT(ErrorOf(s, "/plant/friction/0/x"), HasSubstr("goes past the number"));
  EXPECT_THAT(ErrorOf(s, "/plant/type"), HasSubstr("is a name (a string), not a number"));
  EXPECT_THAT(ErrorOf(s, "/name"), HasSubstr("is a string"));
  EXPECT_THAT(ErrorOf(s, "/disturbance/enabled"), HasSubstr("is a flag (true or false)"));
  EXPECT_THAT(ErrorOf(s, "/simulation/integrator"), HasSubstr("not a number"));
  EXPECT_THAT(ErrorOf(s, "/controllers/1/knowledge"), HasSubstr("not a number"));
  EXPECT_THAT(ErrorOf(s, "/controllers/0/label"), HasSubstr("not a number"));
  EXPECT_THAT(ErrorOf(s, "/plant/x"),
              HasSubstr("the plant has no field 'x'; its numeric fields: m, Ic, d, R, L"));
  EXPECT_THAT(ErrorOf(s, "/foo"), HasSubstr("a scenario has no field 'foo'"));
  EXPECT_THAT(ErrorOf(s, "/plant/~2"), HasSubstr("'~' not followed by 0 or 1"));
  EXPECT_THAT(ErrorOf(s, "/plant/m~1x"), HasSubstr("no field 'm/x'"));
  EXPECT_THAT(ErrorOf(s, "/controllers"), HasSubstr("is the array of controllers"));
  EXPECT_THAT(ErrorOf(s, "/controllers/2/K/0"),
              HasSubstr("names no controller (controllers 0 to 1)"));
  // A field of the other controller type, or of another reference type, says so.
  EXPECT_THAT(ErrorOf(s, "/controllers/1/K/0"),
              HasSubstr("controller 1 ('double_stage') has no field 'K' ('K' is a field of "
                        "controller type single_stage); its numeric fields: k, K4"));
  EXPECT_THAT(ErrorOf(s, "/controllers/0/K4/0"),
              HasSubstr("('K4' is a field of controller type double_stage)"));
  EXPECT_THAT(ErrorOf(s, "/reference/speed"),
              HasSubstr("reference type 'circle' has no field 'speed' ('speed' is a field of "
                        "reference type line, sinusoid)"));
}

TEST(ScenarioFields, ReferenceFieldsFollowTheType) {
  Scenario s = PaperScenario();
  s.reference.type = "line";
  EXPECT_EQ(GetNumericField(s, "/reference/speed"), 1.0);
  EXPECT_THAT(ErrorOf(s, "/reference/radius"), HasSubstr("('radius' is a field of reference "
                                                         "type circle)"));
  EXPECT_TRUE(ReferenceFields("spiral").empty());
}

// /reference/initial/NAME is a numeric leaf, for studies and tuning (SPEC 9.5).
TEST(ScenarioFields, ReferenceInitialEntriesAreLeaves) {
  Scenario s = PaperScenario();
  s.reference.initial = {{"th1", -0.25}};
  s.reference.velocities = {{"w1", "0.3*cos(t)"}};
  EXPECT_EQ(GetNumericField(s, "/reference/initial/th1"), -0.25);
  SetNumericField(s, "/reference/initial/th1", 0.5);
  EXPECT_EQ(s.reference.initial.at("th1"), 0.5);
  EXPECT_THAT(ErrorOf(s, "/reference/initial/th2"),
              HasSubstr("names no entry of /reference/initial; its entries: th1"));
  EXPECT_THAT(ErrorOf(s, "/reference/initial"), HasSubstr("is an object of numbers by name"));
  EXPECT_THAT(ErrorOf(s, "/reference/velocities/w1"), HasSubstr("not a number"));
  const std::vector<NumericField> fields = NumericFields(s);
  EXPECT_EQ(std::count_if(fields.begin(), fields.end(),
                          [](const NumericField& f) {
                            return f.pointer == "/reference/initial/th1" && f.value == 0.5;
                          }),
            1);
}

TEST(ScenarioFields, ListsEveryNumericLeafOnce) {
  const Scenario s = PaperScenario();
  const std::vector<NumericField> fields = NumericFields(s);
  // plant 5 + 3, nominal 5, initial 3 + 3, circle 2 + 2, disturbance 3 + 1 + 3,
  // single-stage 2 + 3 + 2 + 4 + 2 + 1, double-stage 3 + 2, simulation 11.
  EXPECT_EQ(fields.size(), 8u + 5u + 6u + 4u + 7u + 14u + 5u + 11u);
  std::set<std::string> seen;
  for (const NumericField& f : fields) {
    EXPECT_TRUE(seen.insert(f.pointer).second) << f.pointer;
    EXPECT_EQ(GetNumericField(s, f.pointer), f.value) << f.pointer;
    EXPECT_LE(f.min, f.value) << f.pointer;
    EXPECT_GE(f.max, f.value) << f.pointer;
    EXPECT_LT(f.min, f.max) << f.pointer;
    EXPECT_FALSE(f.description.empty()) << f.pointer;
    EXPECT_EQ(f.integer, f.pointer == "/simulation/max_rhs_evals") << f.pointer;
  }
  EXPECT_EQ(fields.front().pointer, "/plant/m");
  EXPECT_EQ(fields.back().pointer, "/simulation/wall_time_limit");
}

const NumericField& FieldAt(const std::vector<NumericField>& fields, std::string_view pointer) {
  for (const NumericField& f : fields) {
    if (f.pointer == pointer) return f;
  }
  throw std::out_of_range(std::string(pointer));
}

TEST(ScenarioFields, OffersRangesByScale) {
  const std::vector<NumericField> fields = NumericFields(PaperScenario());
  const NumericField& m = FieldAt(fields, "/plant/m");  // a magnitude: [v/2, 2 v]
  EXPECT_EQ(m.unit, "kg");
  EXPECT_EQ(m.min, 1.5);
  EXPECT_EQ(m.max, 6.0);
  EXPECT_FALSE(m.log_scale);
  const NumericField& k = FieldAt(fields, "/controllers/0/K/1");  // a gain: [v/10, 10 v]
  EXPECT_EQ(k.unit, "N m s/rad");
  EXPECT_DOUBLE_EQ(k.min, 14.5);
  EXPECT_DOUBLE_EQ(k.max, 1450.0);
  EXPECT_TRUE(k.log_scale);
  const NumericField& phi = FieldAt(fields, "/initial/q/2");  // an angle: v -+ span
  EXPECT_EQ(phi.unit, "rad");
  EXPECT_EQ(phi.min, -0.5);
  EXPECT_EQ(phi.max, 1.5);
  const NumericField& tbar = FieldAt(fields, "/controllers/0/Tbar");
  EXPECT_EQ(tbar.min, 0.15);
  EXPECT_EQ(tbar.max, 0.6);
  const NumericField& max_step = FieldAt(fields, "/simulation/max_step");  // v = 0: [0, span]
  EXPECT_EQ(max_step.min, 0.0);
  EXPECT_EQ(max_step.max, 0.01);
  const NumericField& rtol = FieldAt(fields, "/simulation/rtol");
  EXPECT_DOUBLE_EQ(rtol.max, 1e-7);
  EXPECT_EQ(FieldAt(fields, "/simulation/max_rhs_evals").max, 5e8);

  Scenario high_tbar = PaperScenario();
  std::get<SingleStageConfig>(high_tbar.controllers[0].params).Tbar = 0.8;
  EXPECT_EQ(FieldAt(NumericFields(high_tbar), "/controllers/0/Tbar").max, 0.95);  // the cap
}

TEST(ScenarioFields, OfferedRangeEndsAreValidScenarios) {
  const Scenario base = PaperScenario();
  for (const NumericField& f : NumericFields(base)) {
    // q'(0) x and y alone break the constraint qdot_y cos(phi) - qdot_x sin(phi) = 0.
    if (f.pointer == "/initial/qdot/0" || f.pointer == "/initial/qdot/1") continue;
    for (const double v : {f.min, f.max}) {
      Scenario s = base;
      SetNumericField(s, f.pointer, v);
      const std::vector<ScenarioIssue> issues = Validate(s);
      EXPECT_TRUE(issues.empty()) << f.pointer << " = " << v << ": " << issues[0].message;
    }
  }
}

TEST(ScenarioFields, PointersOverlapOnWholeTokens) {
  EXPECT_TRUE(PointersOverlap("/plant/m", "/plant/m"));
  EXPECT_TRUE(PointersOverlap("/plant", "/plant/m"));
  EXPECT_TRUE(PointersOverlap("/plant/friction/0", "/plant/friction"));
  EXPECT_FALSE(PointersOverlap("/plant/m", "/plant/mu"));
  EXPECT_FALSE(PointersOverlap("/plant/mu", "/plant/m"));
  EXPECT_FALSE(PointersOverlap("/plant/m", "/nominal/m"));
}

}  // namespace
}  // namespace nonholo

namespace nonholo {
namespace {

/// The values just outside a range (each end, or 0 when it refuses 0) and just inside it.
struct Probes {
  std::vector<double> outside, inside;
};
Probes ProbesOf(const FieldRange& r) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  Probes p;
  if (std::isfinite(r.lo)) {
    p.outside.push_back(r.lo_open ? r.lo : std::nextafter(r.lo, -kInf));
    p.inside.push_back(r.lo_open ? std::nextafter(r.lo, kInf) : r.lo);
  }
  if (std::isfinite(r.hi)) {
    p.outside.push_back(r.hi_open ? r.hi : std::nextafter(r.hi, kInf));
    p.inside.push_back(r.hi_open ? std::nextafter(r.hi, -kInf) : r.hi);
  }
  if (r.nonzero) p.outside.push_back(0.0);
  return p;
}

/// The messages of the issues at `pointer` that name the range: "must be > 0 (got 0)".
std::vector<std::string> RangeIssues(const Scenario& s, const NumericField& f) {
  std::vector<std::string> found;
  for (const ScenarioIssue& issue : Validate(s)) {
    if (issue.pointer == f.pointer && issue.message.starts_with("must be " + Describe(f.allowed)))
      found.push_back(issue.message);
  }
  return found;
}

// Every numeric field of the table, of every shape of reference and both controllers: the
// validation refuses the value just outside the table's allowed range with a message naming the
// range and the value, and the value just inside passes that check. A bound written in the
// validation that differs from the table's, or a field the validation does not check, fails.
TEST(ScenarioFields, TheValidationEnforcesTheTablesRanges) {
  std::set<std::string> bounded;
  for (const char* type : {"circle", "line", "figure_eight", "sinusoid"}) {
    Scenario base = PaperScenario();
    base.reference.type = type;
    ASSERT_TRUE(Validate(base).empty()) << type;
    for (const NumericField& f : NumericFields(base)) {
      const Probes probes = ProbesOf(f.allowed);
      if (!probes.outside.empty()) bounded.insert(f.pointer);
      for (const double v : probes.outside) {
        Scenario s = base;
        SetNumericField(s, f.pointer, v);
        const std::vector<std::string> found = RangeIssues(s, f);
        ASSERT_EQ(found.size(), 1u)
            << f.pointer << " = " << FormatNumber(v) << " passes " << Describe(f.allowed);
        EXPECT_THAT(found[0], HasSubstr("(got " + FormatNumber(v) + ")")) << f.pointer;
      }
      for (const double v : probes.inside) {
        Scenario s = base;
        SetNumericField(s, f.pointer, v);
        EXPECT_THAT(RangeIssues(s, f), ::testing::IsEmpty())
            << f.pointer << " = " << FormatNumber(v) << " is in " << Describe(f.allowed);
      }
    }
  }
  // The robot's plant and nominal, every shape, both controllers and the simulation.
  for (const char* pointer :
       {"/plant/m", "/plant/friction/2", "/nominal/R", "/reference/rate", "/reference/speed",
        "/reference/wavelength", "/controllers/0/Tbar", "/controllers/0/theta0/1",
        "/controllers/1/K4/1", "/simulation/duration", "/simulation/max_rhs_evals"}) {
    EXPECT_TRUE(bounded.contains(pointer)) << pointer;
  }
}

TEST(ScenarioFields, RangesReadAsTheMessagesWriteThem) {
  EXPECT_EQ(Describe(scenario_fields::kPositive), "> 0");
  EXPECT_EQ(Describe(scenario_fields::kNonNegative), ">= 0");
  EXPECT_EQ(Describe(scenario_fields::kNonZero), "!= 0");
  EXPECT_EQ(Describe({0.0, 3600.0, true}), "in (0, 3600]");
  EXPECT_EQ(Describe({0.0, 1.0, false, true}), "in [0, 1)");
  EXPECT_EQ(Describe({}), "finite");
  EXPECT_EQ(Describe({-std::numeric_limits<double>::infinity(), 2.0, false, true}), "< 2");
  EXPECT_FALSE(Allows({}, std::numeric_limits<double>::quiet_NaN()));
  EXPECT_TRUE(Allows({0.0, 1.0, false, true}, 0.0));
  EXPECT_FALSE(Allows({0.0, 1.0, false, true}, 1.0));
}

// The defaults served with each field are the members' initializers.
TEST(ScenarioFields, DefaultsAreTheMembersInitializers) {
  Scenario s = PaperScenario();
  s.plant.m = 7.0;
  s.initial.q.push_back(1.0);  // an entry a default scenario does not have
  const std::vector<NumericField> fields = NumericFields(s);
  const auto find = [&](std::string_view pointer) {
    return *std::find_if(fields.begin(), fields.end(),
                         [&](const NumericField& f) { return f.pointer == pointer; });
  };
  EXPECT_EQ(find("/plant/m").value, 7.0);
  EXPECT_EQ(find("/plant/m").default_value, PlantConfig{}.m);
  EXPECT_EQ(find("/controllers/0/K/1").default_value, SingleStageConfig{}.K[1]);
  EXPECT_EQ(find("/simulation/max_rhs_evals").default_value, SimulationConfig{}.max_rhs_evals);
  EXPECT_EQ(find("/initial/q/3").default_value, std::nullopt);
  EXPECT_EQ(find("/initial/q/3").unit, "");  // the robot's q has 3 units
}

}  // namespace
}  // namespace nonholo
