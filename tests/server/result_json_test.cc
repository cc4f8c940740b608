// What the engine reports, as the API and the CLI show it: a metric that is not a number is
// null, Assumption 2 is null where it does not apply, limits print their numbers exactly.
#include <gtest/gtest.h>

#include "engine/simulation/simulation.h"
#include "server/jobs/run_service.h"
#include "server/json/scenario_json.h"
#include "test_server.h"

namespace nonholo {
namespace {

using nlohmann::json;

Scenario PaperScenarioFromPreset() {
  DecodeResult decoded = DecodeScenario(json::parse(testing::PaperPreset()));
  EXPECT_TRUE(decoded.issues.empty());
  return decoded.scenario;
}

TEST(ResultJson, MetricsOverNonFiniteSamplesAreNull) {
  Scenario s = PaperScenarioFromPreset();
  s.reference.center = {1e300, 0.0};  // |e_q|^2 overflows, tau is [inf, NaN]
  const json m = json::parse(EncodeMetrics(Simulate(s, 0).metrics).dump());
  EXPECT_TRUE(m["tau"]["max"].is_null()) << m["tau"];
  EXPECT_TRUE(m["tau"]["table_norm"].is_null());
  EXPECT_TRUE(m["tau"]["max_abs"][0].is_null());
  EXPECT_TRUE(m["tau"]["max_abs"][1].is_null());
  EXPECT_TRUE(m["tau"]["l2"].is_null());
  EXPECT_TRUE(m["table1"]["tau"].is_null());
  EXPECT_TRUE(m["e_q"]["l2"].is_null());
  EXPECT_TRUE(m["effort"].is_null());
  EXPECT_EQ(m["e_q"]["max_abs"][1], 0.5);  // a finite metric stays a number
}

TEST(ResultJson, AssumptionTwoIsNullWithoutTbar) {
  const Scenario s = PaperScenarioFromPreset();
  const json single = EncodeAssumptions(Simulate(s, 0).assumptions);
  EXPECT_EQ(single["assumption2_holds"], false);
  EXPECT_EQ(single["tbar"], 0.3);
  const json dbl = EncodeAssumptions(Simulate(s, 1).assumptions);
  EXPECT_TRUE(dbl["assumption2_holds"].is_null());
  EXPECT_TRUE(dbl["tbar"].is_null());
}

TEST(ResultJson, LimitMessagesPrintNumbersExactly) {
  testing::TempDir dir;
  Store store((dir.path() / "runs.db").string());
  RunService service(store, ServiceOptions{});
  Scenario s = PaperScenarioFromPreset();
  s.simulation.max_rhs_evals = 500000001;
  const std::vector<ScenarioIssue> issues = service.CheckLimits(s);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].pointer, "/simulation/max_rhs_evals");
  EXPECT_NE(issues[0].message.find("500000001 right-hand-side evaluations exceeds the limit of "
                                   "500000000"),
            std::string::npos)
      << issues[0].message;
}

}  // namespace
}  // namespace nonholo
