// Whole runs of the paper scenario: Table I, failure as a result, cancellation, progress.
#include "engine/simulation/simulation.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <string>
#include <vector>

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

TEST(Series, BlocksAreHandedOverAsTheyFill) {
  RunOptions options;
  std::vector<std::size_t> seen;
  options.series_block_rows = 1000;
  options.on_series_block = [&seen](const Series& s) { seen.push_back(s.rows()); };
  const RunResult r = Simulate(PaperScenario(), 0, options);  // 4 s at 1 kHz: 4,001 rows
  EXPECT_EQ(r.series.rows(), 4001u);
  EXPECT_EQ(seen, (std::vector<std::size_t>{1000, 2000, 3000, 4000}));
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
  EXPECT_EQ(r.stats.rhs_evals, 1000);  // exactly the budget, not the next multiple of 64
  EXPECT_NE(r.message.find("budget of 1000 "), std::string::npos) << r.message;
}

TEST(Failure, Rk4NeverSucceedsWithoutStepping) {
  // A step so small that duration / dt overflows any integer: refused up front, naming the
  // smallest step the evaluation budget allows, never a success with 0 steps.
  for (double dt : {1e-19, 1e-20, 1e-100, 5e-324}) {
    Scenario s = PaperScenario();
    s.simulation.integrator = "rk4";
    s.simulation.dt = dt;
    const std::vector<ScenarioIssue> issues = Validate(s);
    ASSERT_EQ(issues.size(), 1u) << dt;
    EXPECT_EQ(issues[0].pointer, "/simulation/dt");
    EXPECT_NE(issues[0].message.find("must be >= 3.2e-07 s"), std::string::npos)
        << issues[0].message;
    EXPECT_THROW(Simulate(s, 0), std::invalid_argument) << dt;
  }
  Scenario fits = PaperScenario();
  fits.simulation.integrator = "rk4";
  fits.simulation.dt = 3.2e-7;  // the smallest step: exactly the budget of 4 evaluations a step
  EXPECT_TRUE(Validate(fits).empty());
  fits.simulation.dt = 3.1e-7;
  EXPECT_EQ(Validate(fits).size(), 1u);
}

TEST(Failure, Dopri5WithATinyLargestStepIsRefusedUpFront) {
  Scenario s = PaperScenario();
  s.simulation.max_step = 1e-9;  // 4e9 steps of 6 evaluations: beyond the default budget
  const std::vector<ScenarioIssue> issues = Validate(s);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].pointer, "/simulation/max_step");
  // 4 s / floor(5e7 / 6) steps
  EXPECT_NE(issues[0].message.find("must be >= 4.80000019"), std::string::npos)
      << issues[0].message;
}

TEST(Failure, CompiledAndInterfaceLoopsFailAlike) {
  Scenario s = PaperScenario();
  s.simulation.integrator = "rk4";
  s.simulation.dt = 2e-3;
  RunOptions interfaces;
  interfaces.compiled = false;
  const RunResult a = Simulate(s, 0), b = Simulate(s, 0, interfaces);
  EXPECT_EQ(a.reason, FailureReason::kDiverged);
  EXPECT_EQ(b.reason, FailureReason::kDiverged);
  EXPECT_EQ(a.t_reached, b.t_reached);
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

TEST(RunApi, ARunShorterThanOneMetricSampleReportsFiniteProgress) {
  Scenario s = PaperScenario();
  s.simulation.duration = 1e-5;  // duration * metrics_rate = 0.1: the grid is t = 0 alone
  std::vector<double> seen;
  RunOptions options;
  options.progress = [&seen](double f) { seen.push_back(f); };
  const RunResult r = Simulate(s, 0, options);
  ASSERT_EQ(r.status, RunStatus::kSucceeded) << r.message;
  EXPECT_EQ(r.metrics.samples, 1u);
  ASSERT_FALSE(seen.empty());
  for (double f : seen) EXPECT_TRUE(std::isfinite(f));
  EXPECT_EQ(seen.back(), 1.0);
}

TEST(RunApi, ARecordRateFarBelowOneRowPerRunKeepsTheFirstRow) {
  Scenario s = PaperScenario();
  s.simulation.record_rate = 1e-300;  // metrics_rate / record_rate = 1e304, an integer
  const RunResult r = Simulate(s, 0);
  ASSERT_EQ(r.status, RunStatus::kSucceeded) << r.message;
  EXPECT_EQ(r.series.rows(), 1u);
  EXPECT_EQ(r.metrics.samples, 40001u);
  EXPECT_EQ(r.metrics.e_q.table_norm, Simulate(PaperScenario(), 0).metrics.e_q.table_norm);
}

TEST(RunApi, SeriesCanBeLeftOut) {
  RunOptions options;
  options.record_series = false;
  const RunResult r = Simulate(PaperScenario(), 0, options);
  ASSERT_EQ(r.status, RunStatus::kSucceeded);
  EXPECT_EQ(r.series.rows(), 0u);
  EXPECT_TRUE(r.series.names.empty());
  EXPECT_EQ(r.metrics.samples, 40001u);
  EXPECT_EQ(r.assumptions.t_norm, Simulate(PaperScenario(), 0).assumptions.t_norm);
}

TEST(RunApi, CompiledLoopAndGeneralInterfacesGiveTheSameRun) {
  RunOptions interfaces;
  interfaces.compiled = false;
  for (std::size_t i = 0; i < 2; ++i) {
    const RunResult a = Simulate(PaperScenario(), i), b = Simulate(PaperScenario(), i, interfaces);
    ASSERT_EQ(b.status, RunStatus::kSucceeded) << b.message;
    EXPECT_EQ(a.stats.rhs_evals, b.stats.rhs_evals);
    EXPECT_LT(RelDiff(a.metrics.e_q.table_norm, b.metrics.e_q.table_norm), 1e-12);
    EXPECT_LT(RelDiff(a.metrics.e_u.table_norm, b.metrics.e_u.table_norm), 1e-12);
    EXPECT_LT(RelDiff(a.metrics.tau.table_norm, b.metrics.tau.table_norm), 1e-12);
    EXPECT_LT(RelDiff(a.metrics.effort, b.metrics.effort), 1e-12);
    EXPECT_LT(RelDiff(a.assumptions.t_norm, b.assumptions.t_norm), 1e-12);
    EXPECT_EQ(a.series.names, b.series.names);
    ASSERT_EQ(a.series.rows(), b.series.rows());
    for (std::size_t c = 0; c < a.series.columns.size(); ++c) {
      for (std::size_t k = 0; k < a.series.rows(); k += 97) {
        EXPECT_NEAR(a.series.columns[c][k], b.series.columns[c][k],
                    1e-9 * (1 + std::abs(b.series.columns[c][k])))
            << a.series.names[c] << " row " << k;
      }
    }
  }
}

TEST(Metrics, NonFiniteSamplesNeverGiveANumber) {
  // Errors of 1e300 m: |e_q|^2 overflows, tau is infinite or NaN at t = 0, and the state is not
  // finite after the first step. Every metric over those samples is NaN or infinite (null in
  // JSON), never 0.
  Scenario s = PaperScenario();
  s.reference.center = {1e300, 0.0};
  for (std::size_t i = 0; i < 2; ++i) {
    const RunResult r = Simulate(s, i);
    EXPECT_EQ(r.reason, FailureReason::kDiverged);
    ASSERT_EQ(r.metrics.samples, 1u);
    const SignalMetrics& tau = r.metrics.tau;
    for (double v :
         {tau.table_norm, tau.l2, tau.rms, tau.max, tau.final, tau.ultimate_bound, r.metrics.effort,
          r.metrics.e_q.table_norm, r.metrics.e_q.l2, r.metrics.e_q.max}) {
      EXPECT_FALSE(std::isfinite(v)) << v;
    }
    EXPECT_FALSE(tau.settling_time.has_value() && std::isfinite(*tau.settling_time));
  }
  const SignalMetrics tau = Simulate(s, 0).metrics.tau;  // tau = [inf, NaN]
  EXPECT_TRUE(std::isnan(tau.max));
  EXPECT_TRUE(std::isnan(tau.max_abs[1]));
  EXPECT_TRUE(std::isnan(tau.iae[1]));
}

TEST(Initial, VelocityTypedToSixDigitsIsProjectedWithAWarning) {
  Scenario s = PaperScenario();
  s.initial.qdot = {0.877583, 0.479426, 0.0};  // phi(0) = 0.5 to six digits
  ASSERT_TRUE(Validate(s).empty());
  const RunResult r = Simulate(s, 0);
  ASSERT_EQ(r.status, RunStatus::kSucceeded) << r.message;
  bool warned = false;
  for (const std::string& w : r.assumptions.warnings) {
    warned = warned || w.find("projection S(q) u(0)") != std::string::npos;
  }
  EXPECT_TRUE(warned);
  // The constraint holds from the first sample on.
  EXPECT_LT(r.assumptions.constraint_residual, 1e-12);
  EXPECT_NEAR(r.series.columns[10][0], 0.877583 * std::cos(0.5) + 0.479426 * std::sin(0.5), 1e-15);
  // An exact q'(0) is not mentioned.
  for (const std::string& w : Simulate(PaperScenario(), 0).assumptions.warnings) {
    EXPECT_EQ(w.find("projection"), std::string::npos) << w;
  }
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
  EXPECT_EQ(single.assumptions.assumption2_holds, false);
  ASSERT_EQ(single.assumptions.warnings.size(), 1u);
  EXPECT_NE(single.assumptions.warnings[0].find("Assumption 2"), std::string::npos);
  EXPECT_EQ(single.assumptions.bbar_rank, 2);
  EXPECT_LT(single.assumptions.property3_residual, 1e-12);
  const RunResult dbl = Simulate(PaperScenario(), 1);
  EXPECT_FALSE(dbl.assumptions.tbar.has_value());
  EXPECT_FALSE(dbl.assumptions.assumption2_holds.has_value());  // not applicable: no Tbar
  EXPECT_TRUE(dbl.assumptions.warnings.empty());
}

TEST(Assumptions, AssumptionTwoHoldsWithALargeEnoughTbar) {
  Scenario s = PaperScenario();
  std::get<SingleStageConfig>(s.controllers[0].params).Tbar = 0.5;  // |T| = 0.442
  const RunResult r = Simulate(s, 0);
  EXPECT_EQ(r.assumptions.assumption2_holds, true);
  EXPECT_TRUE(r.assumptions.warnings.empty());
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
