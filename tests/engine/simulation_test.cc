// Whole runs of the paper scenario: Table I, failure as a result, cancellation, progress.
#include "engine/simulation.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>

#include "tests/engine/paper_scenario.h"

namespace nonholo {
namespace {

double RelDiff(double a, double b) { return std::abs(a - b) / std::abs(b); }

TEST(TableOne, SingleStageReproducesThePaper) {
  const RunResult r = Simulate(PaperScenario(), 0);
  ASSERT_EQ(r.status, RunStatus::kSucceeded) << r.message;
  EXPECT_EQ(r.metrics.samples, 40001u);
  EXPECT_LT(RelDiff(r.metrics.e_q.table_norm, 209.17), 0.015) << r.metrics.e_q.table_norm;
  EXPECT_LT(RelDiff(r.metrics.e_u.table_norm, 172.52), 0.015) << r.metrics.e_u.table_norm;
  EXPECT_LT(RelDiff(r.metrics.tau.table_norm, 63.50), 0.10) << r.metrics.tau.table_norm;
}

TEST(TableOne, DoubleStageReproducesThePaper) {
  const RunResult r = Simulate(PaperScenario(), 1);
  ASSERT_EQ(r.status, RunStatus::kSucceeded) << r.message;
  EXPECT_LT(RelDiff(r.metrics.e_q.table_norm, 298.06), 0.05) << r.metrics.e_q.table_norm;
  EXPECT_LT(RelDiff(r.metrics.e_u.table_norm, 116.18), 0.05) << r.metrics.e_u.table_norm;
  EXPECT_LT(RelDiff(r.metrics.tau.table_norm, 294.17), 0.05) << r.metrics.tau.table_norm;
}

}  // namespace
}  // namespace nonholo
