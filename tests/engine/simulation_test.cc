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

TEST(TableOne, Rk4AndDopri5AgreeOnEveryNorm) {
  Scenario rk4 = PaperScenario();
  rk4.simulation.integrator = "rk4";
  rk4.simulation.dt = 1e-4;
  for (std::size_t i = 0; i < 2; ++i) {
    const RunResult a = Simulate(PaperScenario(), i), b = Simulate(rk4, i);
    ASSERT_EQ(b.status, RunStatus::kSucceeded) << b.message;
    EXPECT_LT(RelDiff(a.metrics.e_q.table_norm, b.metrics.e_q.table_norm), 1e-4);
    EXPECT_LT(RelDiff(a.metrics.e_u.table_norm, b.metrics.e_u.table_norm), 1e-4);
    EXPECT_LT(RelDiff(a.metrics.tau.table_norm, b.metrics.tau.table_norm), 1e-4);
    EXPECT_EQ(b.stats.rhs_evals, 4 * 40000);
    EXPECT_LT(a.stats.rhs_evals * 20, b.stats.rhs_evals);  // the adaptive step pays off
  }
}

TEST(TableOne, TwentySecondDopri5RunMatchesRk4WithFewEvaluations) {
  Scenario dopri5 = PaperScenario();
  dopri5.simulation.duration = 20.0;
  Scenario rk4 = dopri5;
  rk4.simulation.integrator = "rk4";
  rk4.simulation.dt = 1e-4;
  for (std::size_t i = 0; i < 2; ++i) {
    const RunResult a = Simulate(dopri5, i), b = Simulate(rk4, i);
    EXPECT_LE(a.stats.rhs_evals, 20000);
    EXPECT_EQ(b.stats.rhs_evals, 800000);
    EXPECT_LT(RelDiff(a.metrics.e_q.table_norm, b.metrics.e_q.table_norm), 1e-6);
    EXPECT_LT(RelDiff(a.metrics.e_u.table_norm, b.metrics.e_u.table_norm), 1e-6);
    EXPECT_LT(RelDiff(a.metrics.tau.table_norm, b.metrics.tau.table_norm), 1e-6);
  }
}

TEST(Failure, Rk4WithTooLargeAStepDivergesAndKeepsItsSamples) {
  Scenario s = PaperScenario();
  s.simulation.integrator = "rk4";
  s.simulation.dt = 2e-3;
  const RunResult r = Simulate(s, 0);
  EXPECT_EQ(r.status, RunStatus::kFailed);
  EXPECT_EQ(r.reason, FailureReason::kDiverged);
  EXPECT_EQ(ToString(r.reason), "diverged");
  EXPECT_GT(r.t_reached, 0.0);
  EXPECT_LT(r.t_reached, 4.0);
  EXPECT_NE(r.message.find("t = "), std::string::npos) << r.message;
  ASSERT_GT(r.series.rows(), 1u);
  EXPECT_LE(r.series.columns[0].back(), r.t_reached);
  for (const auto& column : r.series.columns) {
    for (double v : column) ASSERT_TRUE(std::isfinite(v));
  }
  // Metrics cover the same stretch at ten times the rate.
  EXPECT_GE(r.metrics.samples, (r.series.rows() - 1) * 10 + 1);
  EXPECT_LT(r.metrics.samples, r.series.rows() * 10 + 1);
}

TEST(Failure, Rk4AtOneMillisecondIsStable) {
  Scenario s = PaperScenario();
  s.simulation.integrator = "rk4";
  s.simulation.dt = 1e-3;
  EXPECT_EQ(Simulate(s, 0).status, RunStatus::kSucceeded);
}

TEST(Failure, StepBudget) {
  Scenario s = PaperScenario();
  s.simulation.max_rhs_evals = 1000;
  const RunResult r = Simulate(s, 0);
  EXPECT_EQ(r.status, RunStatus::kFailed);
  EXPECT_EQ(r.reason, FailureReason::kStepBudget);
  EXPECT_LT(r.t_reached, 4.0);
}

TEST(Failure, WallTimeBudget) {
  Scenario s = PaperScenario();
  s.simulation.duration = 3000.0;
  s.simulation.wall_time_limit = 0.05;
  const RunResult r = Simulate(s, 0);
  EXPECT_EQ(r.status, RunStatus::kFailed);
  EXPECT_EQ(r.reason, FailureReason::kWallTime);
  EXPECT_LT(r.stats.wall_time, 1.0);
}

TEST(Failure, StateBound) {
  Scenario s = PaperScenario();
  s.simulation.state_bound = 2.0;  // x(0) already holds 2.5: the first step is out of bounds
  const RunResult r = Simulate(s, 1);
  EXPECT_EQ(r.reason, FailureReason::kDiverged);
}

TEST(RunApi, CancellationStopsTheRun) {
  Scenario s = PaperScenario();
  s.simulation.duration = 3000.0;
  std::atomic<bool> cancel{false};
  RunOptions options;
  options.cancel = &cancel;
  options.progress = [&cancel](double fraction) {
    if (fraction > 0.01) cancel = true;
  };
  const RunResult r = Simulate(s, 0, options);
  EXPECT_EQ(r.status, RunStatus::kCancelled);
  EXPECT_GT(r.t_reached, 30.0);
  EXPECT_LT(r.t_reached, 40.0);
}

TEST(RunApi, ProgressIsMonotoneAndEndsAtOne) {
  std::vector<double> seen;
  RunOptions options;
  options.progress = [&seen](double f) { seen.push_back(f); };
  ASSERT_EQ(Simulate(PaperScenario(), 0, options).status, RunStatus::kSucceeded);
  ASSERT_GE(seen.size(), 100u);  // at least every 1 %
  for (std::size_t i = 1; i < seen.size(); ++i) EXPECT_GT(seen[i], seen[i - 1]);
  EXPECT_DOUBLE_EQ(seen.back(), 1.0);
}

TEST(RunApi, InvalidScenarioThrowsAtSetup) {
  Scenario s = PaperScenario();
  s.simulation.dt = -1.0;
  EXPECT_THROW(Simulate(s, 0), std::invalid_argument);
  EXPECT_THROW(Simulate(PaperScenario(), 2), std::invalid_argument);
}

TEST(Series, RecordsEveryChannelOnTheRecordGrid) {
  const RunResult r = Simulate(PaperScenario(), 0);
  ASSERT_EQ(r.series.rows(), 4001u);
  EXPECT_EQ(r.series.rate, 1000.0);
  ASSERT_EQ(r.series.names.size(), r.series.columns.size());
  ASSERT_EQ(r.series.units.size(), r.series.columns.size());
  const std::vector<std::string> expected = {
      "t",       "q.x",        "q.y",     "q.phi", "q_d.x",   "q_d.y",   "q_d.phi",
      "e_q.x",   "e_q.y",      "e_q.phi", "u.nu",  "u.omega", "u_d.nu",  "u_d.omega",
      "e_u.nu",  "e_u.omega",  "tau.r",   "tau.l", "tau_d.x", "tau_d.y", "tau_d.phi",
      "xi_norm", "constraint", "th0",     "th1",   "gamma",   "rho"};
  EXPECT_EQ(r.series.names, expected);
  EXPECT_EQ(r.series.units[1], "m");
  EXPECT_EQ(r.series.units[3], "rad");
  EXPECT_EQ(r.series.units[10], "m/s");
  EXPECT_EQ(r.series.units[16], "N m");
  EXPECT_DOUBLE_EQ(r.series.columns[0][1234], 1.234);
  EXPECT_NEAR(r.series.columns[16][0], -2.2800, 5e-5);  // the hand check, recorded
}

TEST(Constraint, HoldsAlongAWholeRun) {
  for (std::size_t i = 0; i < 2; ++i) {
    const RunResult r = Simulate(PaperScenario(), i);
    EXPECT_LT(r.assumptions.constraint_residual, 1e-12);
    const auto& column = r.series.columns[22];
    for (double v : column) ASSERT_LT(v, 1e-12);
  }
}

TEST(Assumptions, PaperScenarioBreaksAssumptionTwo) {
  const RunResult single = Simulate(PaperScenario(), 0);
  EXPECT_NEAR(single.assumptions.t_norm, 0.442, 5e-4);
  ASSERT_TRUE(single.assumptions.tbar.has_value());
  EXPECT_FALSE(single.assumptions.assumption2_holds);
  ASSERT_EQ(single.assumptions.warnings.size(), 1u);
  EXPECT_NE(single.assumptions.warnings[0].find("Assumption 2"), std::string::npos);
  EXPECT_EQ(single.assumptions.bbar_rank, 2);
  EXPECT_LT(single.assumptions.property3_residual, 1e-12);
  const RunResult dbl = Simulate(PaperScenario(), 1);
  EXPECT_FALSE(dbl.assumptions.tbar.has_value());
  EXPECT_TRUE(dbl.assumptions.warnings.empty());
}

TEST(Metrics, AreConsistentWithEachOther) {
  const RunResult r = Simulate(PaperScenario(), 0);
  const Metrics& m = r.metrics;
  const double dt = 1e-4;
  // sum_k |e_k|^2 dt approximates the integral: l2 ~ table_norm sqrt(dt).
  EXPECT_NEAR(m.e_q.l2, m.e_q.table_norm * std::sqrt(dt), 1e-3 * m.e_q.l2);
  EXPECT_NEAR(m.e_q.rms, m.e_q.table_norm / std::sqrt(40001.0), 1e-12);
  EXPECT_NEAR(m.e_q.max, std::sqrt(2.5 * 2.5 + 0.5 * 0.5 + 0.5 * 0.5), 1e-9);  // at t = 0
  EXPECT_LE(m.e_q.ultimate_bound, m.e_q.max);
  EXPECT_LE(m.e_q.final, m.e_q.ultimate_bound);
  ASSERT_EQ(m.e_q.iae.size(), 3u);
  ASSERT_EQ(m.tau.max_abs.size(), 2u);
  EXPECT_NEAR(m.effort, m.tau.l2 * m.tau.l2, 1e-9 * m.effort);
  // The single-stage law is UUB: in 4 s |e_q| does not enter the default 0.05 tube ...
  EXPECT_FALSE(m.e_q.settling_time.has_value());
  // ... but it does enter a 0.5 tube, and stays there.
  Scenario wide = PaperScenario();
  wide.simulation.settling_tol = 0.5;
  const auto settling = Simulate(wide, 0).metrics.e_q.settling_time;
  ASSERT_TRUE(settling.has_value());
  EXPECT_GT(*settling, 0.0);
  EXPECT_LT(*settling, 4.0);
}

}  // namespace
}  // namespace nonholo
