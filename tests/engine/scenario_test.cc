// Validate() on scenario structs built in code (the JSON codec has its own tests).
#include "engine/scenario/scenario.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace nonholo {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

Scenario WithBothControllers() {
  Scenario s;
  s.controllers.push_back({"single", SingleStageConfig{}});
  s.controllers.push_back({"double", DoubleStageConfig{}});
  return s;
}

TEST(Validate, DefaultsAreThePaperScenarioAndValid) {
  EXPECT_TRUE(Validate(WithBothControllers()).empty());
}

TEST(Validate, ControllerTypeNames) {
  EXPECT_EQ(ControllerType({"", SingleStageConfig{}}), "single_stage");
  EXPECT_EQ(ControllerType({"", DoubleStageConfig{}}), "double_stage");
}

TEST(Validate, NeedsAController) {
  const std::vector<ScenarioIssue> issues = Validate(Scenario{});
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].pointer, "/controllers");
  EXPECT_THAT(issues[0].message, HasSubstr("single_stage, double_stage"));
}

TEST(Validate, ReportsEveryIssueWithItsPointer) {
  Scenario s = WithBothControllers();
  s.plant.friction[1] = std::numeric_limits<double>::quiet_NaN();
  s.nominal.L = 0.0;
  std::get<SingleStageConfig>(s.controllers[0].params).Tbar = 1.5;
  std::get<DoubleStageConfig>(s.controllers[1].params).K4 = {20.0};
  s.simulation.record_rate = 3000.0;
  const std::vector<ScenarioIssue> issues = Validate(s);
  ASSERT_EQ(issues.size(), 5u);
  EXPECT_EQ(issues[0].pointer, "/plant/friction/1");
  EXPECT_THAT(issues[0].message, HasSubstr("finite number (got nan)"));
  EXPECT_EQ(issues[1].pointer, "/nominal/L");
  EXPECT_THAT(issues[1].message, HasSubstr("singular"));
  EXPECT_EQ(issues[2].pointer, "/controllers/0/Tbar");
  EXPECT_EQ(issues[3].pointer, "/controllers/1/K4");
  EXPECT_THAT(issues[3].message, HasSubstr("must have 2 entries"));
  EXPECT_EQ(issues[4].pointer, "/simulation/metrics_rate");
  EXPECT_THAT(issues[4].message, HasSubstr("integer multiple of record_rate (3000)"));
}

TEST(Validate, MetricsRateMultipleToleratesRounding) {
  Scenario s = WithBothControllers();
  s.simulation.record_rate = 1000.0 / 3.0;
  s.simulation.metrics_rate = 10000.0 / 3.0;  // ratio 10 up to rounding
  EXPECT_TRUE(Validate(s).empty());
}

TEST(Validate, InitialVelocityAlongTheHeadingSatisfiesTheConstraint) {
  Scenario s = WithBothControllers();
  const double phi = s.initial.q[2];
  s.initial.qdot = {2.0 * std::cos(phi), 2.0 * std::sin(phi), 0.3};
  EXPECT_TRUE(Validate(s).empty());
  s.initial.qdot[1] += 1e-6;  // within 1e-6 |q'|: typed input, projected by the run
  EXPECT_TRUE(Validate(s).empty());
  s.initial.qdot[1] += 1e-5;
  ASSERT_EQ(Validate(s).size(), 1u);
  EXPECT_EQ(Validate(s)[0].pointer, "/initial/qdot");
  EXPECT_THAT(Validate(s)[0].message, HasSubstr("more than 1e-06 |q'|"));
}

TEST(Validate, InitialVelocityTypedToSixDigitsIsAccepted) {
  Scenario s = WithBothControllers();
  s.initial.qdot = {0.877583, 0.479426, 0.0};  // phi(0) = 0.5 to six digits
  EXPECT_TRUE(Validate(s).empty());
}

TEST(Validate, StepOnlyMattersForRk4) {
  Scenario s = WithBothControllers();
  s.simulation.duration = 0.5;
  s.simulation.dt = 1.0;  // unused by dopri5
  EXPECT_TRUE(Validate(s).empty());
  s.simulation.integrator = "rk4";
  ASSERT_EQ(Validate(s).size(), 1u);
  EXPECT_EQ(Validate(s)[0].pointer, "/simulation/dt");
  EXPECT_THAT(Validate(s)[0].message, HasSubstr("must be <= duration (0.5), got 1"));
}

TEST(Validate, EvaluationBudgetIsAnIntegerPrintedExactly) {
  Scenario s = WithBothControllers();
  s.simulation.max_rhs_evals = 1.5;
  ASSERT_EQ(Validate(s).size(), 1u);
  EXPECT_EQ(Validate(s)[0].pointer, "/simulation/max_rhs_evals");
  EXPECT_THAT(Validate(s)[0].message, HasSubstr("must be an integer (got 1.5)"));
  s.simulation.max_rhs_evals = 500000001;
  EXPECT_TRUE(Validate(s).empty());
  s.simulation.max_rhs_evals = 2e18;
  ASSERT_EQ(Validate(s).size(), 1u);
  EXPECT_THAT(Validate(s)[0].message, HasSubstr("must be in [1, 1e+18] (got 2e+18)"));
  s.simulation.max_rhs_evals = 3;  // rk4 needs 4 for one step
  s.simulation.integrator = "rk4";
  ASSERT_EQ(Validate(s).size(), 1u);
  EXPECT_THAT(Validate(s)[0].message, HasSubstr("must be >= 4 for rk4"));
}

TEST(Validate, RatesAreBoundedWithoutOverflow) {
  Scenario s = WithBothControllers();
  s.simulation.metrics_rate = 1e308;  // duration * metrics_rate overflows to inf
  s.simulation.record_rate = 1e307;
  ASSERT_EQ(Validate(s).size(), 1u);
  EXPECT_EQ(Validate(s)[0].pointer, "/simulation/metrics_rate");
  EXPECT_THAT(Validate(s)[0].message, HasSubstr("must be <= 25000000 Hz for duration 4 s"));
  EXPECT_THAT(Validate(s)[0].message, HasSubstr("got 1e+308"));
  EXPECT_THAT(Validate(s)[0].message, Not(HasSubstr("inf")));
  // metrics_rate / record_rate underflows to 0, which is a multiple of nothing.
  s.simulation.metrics_rate = 1e-20;
  s.simulation.record_rate = 1e305;
  ASSERT_EQ(Validate(s).size(), 1u);
  EXPECT_THAT(Validate(s)[0].message, HasSubstr("integer multiple of record_rate"));
}

}  // namespace
}  // namespace nonholo
