// Sample rows and study statistics, against values worked out by hand.
#include "engine/studies/study_statistics.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "tests/engine/paper_scenario.h"

namespace nonholo {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------------------------------------
// Elementary statistics.

TEST(WilsonInterval, SevenOfTen) {
  // p = 0.7, z^2/n = 0.384146: centre 0.892073 / 1.384146 = 0.644488, half width
  // 1.959964 / 1.384146 sqrt(0.021 + 0.009604) = 0.247716.
  const std::optional<Interval> ci = WilsonInterval(7, 10);
  ASSERT_TRUE(ci.has_value());
  EXPECT_NEAR(ci->low, 0.3968, 5e-5);
  EXPECT_NEAR(ci->high, 0.8922, 5e-5);
}

TEST(WilsonInterval, EndsAndEmpty) {
  // x = 0: [0, z^2 / (n + z^2)]; x = n: [n / (n + z^2), 1].
  const double z2 = kZ95 * kZ95;
  EXPECT_NEAR(WilsonInterval(0, 10)->low, 0.0, 1e-15);
  EXPECT_NEAR(WilsonInterval(0, 10)->high, z2 / (10 + z2), 1e-12);
  EXPECT_NEAR(WilsonInterval(10, 10)->low, 10 / (10 + z2), 1e-12);
  EXPECT_NEAR(WilsonInterval(10, 10)->high, 1.0, 1e-15);
  EXPECT_FALSE(WilsonInterval(0, 0).has_value());
  const Proportion none = MakeProportion(0, 0);
  EXPECT_FALSE(none.rate.has_value());
  EXPECT_FALSE(none.interval.has_value());
}

TEST(WilsonInterval, ExactlyZeroAtNoneAndOneAtAll) {
  // Rounding left 8.7e-19 for 0 of 100 (centre - half width, equal in exact arithmetic).
  for (const std::size_t n : {1u, 3u, 7u, 10u, 100u, 1000u, 12345u}) {
    EXPECT_EQ(WilsonInterval(0, n)->low, 0.0) << n;
    EXPECT_EQ(WilsonInterval(n, n)->high, 1.0) << n;
  }
}

TEST(MeanInterval, StudentT) {
  // 1..5: mean 3, s = sqrt(2.5), t(0.975, 4) = 2.776445: half width 2.776445 sqrt(2.5 / 5).
  const std::vector<double> v = {1, 2, 3, 4, 5};
  const std::optional<Interval> ci = MeanInterval(v);
  ASSERT_TRUE(ci.has_value());
  EXPECT_NEAR(ci->low, 3 - 1.963243, 1e-6);
  EXPECT_NEAR(ci->high, 3 + 1.963243, 1e-6);
  EXPECT_FALSE(MeanInterval(std::vector<double>{1.0}).has_value());
  EXPECT_FALSE(MeanInterval(std::vector<double>{1.0, kInf}).has_value());
}

TEST(Quantile, AsNumPysLinearMethod) {
  // numpy.quantile([1, 2, 4, 7, 11], q): h = 4 q.
  const std::vector<double> a = {1, 2, 4, 7, 11};
  EXPECT_DOUBLE_EQ(Quantile(a, 0.05), 1.2);  // h = 0.2
  EXPECT_DOUBLE_EQ(Quantile(a, 0.25), 2.0);  // h = 1
  EXPECT_DOUBLE_EQ(Quantile(a, 0.5), 4.0);
  EXPECT_DOUBLE_EQ(Quantile(a, 0.75), 7.0);
  EXPECT_DOUBLE_EQ(Quantile(a, 0.95), 10.2);  // h = 3.8: 11 - 0.2 x 4
  EXPECT_EQ(Quantile(a, 0.0), 1.0);
  EXPECT_EQ(Quantile(a, 1.0), 11.0);
  // numpy.quantile([1, 1, 3, 4], q): h = 3 q.
  const std::vector<double> b = {1, 1, 3, 4};
  EXPECT_EQ(Quantile(b, 0.25), 1.0);          // h = 0.75 between equal values
  EXPECT_DOUBLE_EQ(Quantile(b, 0.5), 2.0);    // h = 1.5
  EXPECT_DOUBLE_EQ(Quantile(b, 0.75), 3.25);  // h = 2.25
  EXPECT_DOUBLE_EQ(Quantile(b, 0.95), 3.85);  // h = 2.85
  EXPECT_EQ(Quantile(std::vector<double>{5.0}, 0.3), 5.0);
  // Settling times never reached are infinite, and stay so.
  const std::vector<double> c = {1, kInf, kInf};
  EXPECT_EQ(Quantile(c, 0.5), kInf);
  EXPECT_EQ(Quantile(c, 0.25), kInf);
  EXPECT_EQ(Quantile(c, 0.0), 1.0);
  EXPECT_THROW(Quantile(std::vector<double>{}, 0.5), std::invalid_argument);
}

TEST(Median, MiddleValueOrMeanOfTheMiddleTwoAndNaNForNone) {
  EXPECT_EQ(Median({3, 1, 2}), 2);
  EXPECT_EQ(Median({4, 1, 3, 2}), 2.5);
  EXPECT_EQ(Median({1, HUGE_VAL}), HUGE_VAL);
  EXPECT_TRUE(std::isnan(Median({})));
}

TEST(Spearman, AverageRanksForTies) {
  EXPECT_EQ(AverageRanks(std::vector<double>{10, 20, 10, 30, 20, 20}),
            (std::vector<double>{1.5, 4, 1.5, 6, 4, 4}));
}

TEST(Spearman, WithTiesByHand) {
  // Ranks of x: 1, 2.5, 2.5, 4, 5; of y: 2, 1, 4, 3, 5. Deviations from 3: (-2, -.5, -.5, 1, 2)
  // and (-1, -2, 1, 0, 2): rho = 6.5 / sqrt(9.5 x 10).
  const std::vector<double> x = {1, 2, 2, 3, 4};
  const std::vector<double> y = {2, 1, 4, 3, 5};
  ASSERT_TRUE(SpearmanCorrelation(x, y).has_value());
  EXPECT_NEAR(*SpearmanCorrelation(x, y), 6.5 / std::sqrt(95.0), 1e-12);
  // Monotone transforms: +-1; a constant side: undefined.
  const std::vector<double> up = {0.1, 5, 7, 100};
  const std::vector<double> down = {9, 8, 1, -3};
  EXPECT_DOUBLE_EQ(*SpearmanCorrelation(up, std::vector<double>{1, 2, 3, 4}), 1.0);
  EXPECT_DOUBLE_EQ(*SpearmanCorrelation(up, down), -1.0);
  EXPECT_FALSE(SpearmanCorrelation(up, std::vector<double>{2, 2, 2, 2}).has_value());
  EXPECT_FALSE(SpearmanCorrelation(std::vector<double>{1}, std::vector<double>{2}).has_value());
}

// ---------------------------------------------------------------------------------------------
// Metric names.

TEST(SampleMetrics, FixedOrderAndNames) {
  const auto metrics = SampleMetrics();
  EXPECT_EQ(metrics[0].name, "e_q.table_norm");
  EXPECT_EQ(metrics[5].name, "e_q.settling_time");
  EXPECT_EQ(metrics[7].name, "e_u.table_norm");
  EXPECT_EQ(metrics[14].name, "tau.table_norm");
  EXPECT_EQ(metrics[21].name, "effort");
  EXPECT_EQ(FindSampleMetric("tau.ultimate_bound"), 20u);
  EXPECT_FALSE(FindSampleMetric("tau.iae").has_value());
  Metrics m;
  m.e_q.table_norm = 209.17;
  m.e_u.settling_time = 1.5;
  m.tau.ultimate_bound = 3.0;
  m.effort = 42.0;
  const auto scalars = ScalarMetrics(m);
  EXPECT_EQ(scalars[0], 209.17);
  EXPECT_EQ(scalars[5], kInf);  // never settles
  EXPECT_EQ(scalars[12], 1.5);
  EXPECT_EQ(scalars[20], 3.0);
  EXPECT_EQ(scalars[21], 42.0);
}

// ---------------------------------------------------------------------------------------------
// Study statistics from rows built by hand.

Study TwoControllerStudy(std::string design, std::vector<Parameter> parameters,
                         std::optional<std::int64_t> samples) {
  Study s;
  s.base = PaperScenario();
  s.design = {std::move(design), samples, 1, {}};
  s.parameters = std::move(parameters);
  return s;
}

Parameter UniformMass() { return {"/plant/m", Distribution{"uniform", 2, 4, {}, {}, {}, {}}, {}}; }

/// A row of controller c on sample k with e_q.table_norm J (NaN: failed for `reason`).
SampleRow Row(std::uint64_t k, std::size_t c, double j,
              FailureReason reason = FailureReason::kDiverged) {
  SampleRow row;
  row.sample = k;
  row.controller = c;
  row.numbers = {static_cast<double>(k)};
  row.values = row.numbers;
  row.metrics.fill(1.0);
  row.metrics[0] = j;
  if (std::isnan(j)) {
    row.status = RunStatus::kFailed;
    row.reason = reason;
    row.message = "failed";
  }
  return row;
}

constexpr double F = std::numeric_limits<double>::quiet_NaN();  // a failed run

class HandRows : public ::testing::Test {
 protected:
  HandRows() : expansion_(TwoControllerStudy("monte_carlo", {UniformMass()}, 11)) {
    const std::vector<double> a = {5, 3, F, 8, 2, 7, F, 1, 4, 6};
    const std::vector<double> b = {4, 6, 9, F, 3, 7, F, 2, 5, F};
    StudyStatisticsBuilder builder(expansion_, {0, 21});  // e_q.table_norm and effort
    for (std::uint64_t k = 0; k < 10; ++k) {
      SampleRow ra =
          Row(k, 0, a[k], k == 6 ? FailureReason::kStepBudget : FailureReason::kDiverged);
      ra.assumption2 = k % 2 == 0;  // the single-stage controller has a Tbar
      const SampleRow rb = Row(k, 1, b[k], FailureReason::kWallTime);
      rows_.push_back(rb);  // any order within a sample
      rows_.push_back(ra);
      builder.Add(std::vector<SampleRow>{rb, ra});
    }
    // Sample 10 was cancelled: it did not run.
    SampleRow cancelled = Row(10, 0, 1.0);
    cancelled.status = RunStatus::kCancelled;
    rows_.push_back(cancelled);
    builder.Add(std::vector<SampleRow>{cancelled});
    stats_ = builder.Finish();
  }
  StudyExpansion expansion_;
  std::vector<SampleRow> rows_;
  StudyStatistics stats_;
};

TEST_F(HandRows, CountsAndFailureRates) {
  EXPECT_EQ(stats_.samples, 11u);
  EXPECT_EQ(stats_.metrics, (std::vector<std::size_t>{0, 21}));
  ASSERT_EQ(stats_.controllers.size(), 2u);
  const ControllerStatistics& a = stats_.controllers[0];
  EXPECT_EQ(a.n, 10u);
  EXPECT_EQ(a.n_succeeded, 8u);
  EXPECT_EQ(a.n_failed, 2u);
  EXPECT_EQ(a.n_cancelled, 1u);
  EXPECT_EQ(a.failed_by_reason,
            (std::vector<std::pair<FailureReason, std::size_t>>{{FailureReason::kDiverged, 1},
                                                                {FailureReason::kStepBudget, 1}}));
  EXPECT_EQ(a.failure_rate.count, 2u);
  EXPECT_EQ(a.failure_rate.n, 10u);
  EXPECT_EQ(a.failure_rate.rate, 0.2);
  EXPECT_EQ(a.failure_rate.interval, WilsonInterval(2, 10));
  const ControllerStatistics& b = stats_.controllers[1];
  EXPECT_EQ(b.n, 10u);
  EXPECT_EQ(b.n_failed, 3u);
  EXPECT_EQ(b.n_cancelled, 0u);
  EXPECT_EQ(b.failed_by_reason,
            (std::vector<std::pair<FailureReason, std::size_t>>{{FailureReason::kWallTime, 3}}));
}

TEST_F(HandRows, SummaryOverSucceededRuns) {
  // Controller 0 succeeded with 5, 3, 8, 2, 7, 1, 4, 6 at k = 0, 1, 3, 4, 5, 7, 8, 9.
  const MetricSummary& s = stats_.controllers[0].metrics[0];
  EXPECT_EQ(s.n, 8u);
  EXPECT_DOUBLE_EQ(*s.mean, 4.5);
  // s = sqrt(6), t(0.975, 7) = 2.364624: half width 2.364624 sqrt(6 / 8) = 2.047825.
  EXPECT_NEAR(s.mean_interval->low, 4.5 - 2.047825, 1e-6);
  EXPECT_NEAR(s.mean_interval->high, 4.5 + 2.047825, 1e-6);
  EXPECT_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(*s.p5, 1.35);   // h = 0.35
  EXPECT_DOUBLE_EQ(*s.p25, 2.75);  // h = 1.75
  EXPECT_DOUBLE_EQ(*s.median, 4.5);
  EXPECT_DOUBLE_EQ(*s.p75, 6.25);  // h = 5.25
  EXPECT_DOUBLE_EQ(*s.p95, 7.65);  // h = 6.65
  EXPECT_EQ(s.max, 8.0);
  EXPECT_EQ(s.argmin, 7u);
  EXPECT_EQ(s.argmax, 3u);
  // Effort is 1 everywhere: the lowest sample index wins the ties.
  EXPECT_EQ(stats_.controllers[0].metrics[1].argmin, 0u);
  EXPECT_EQ(stats_.controllers[0].metrics[1].argmax, 0u);
}

TEST_F(HandRows, AssumptionTwoOnlyForControllersWithTbar) {
  ASSERT_TRUE(stats_.controllers[0].assumption2.has_value());
  EXPECT_EQ(stats_.controllers[0].assumption2->count, 5u);  // even k, failed runs included
  EXPECT_EQ(stats_.controllers[0].assumption2->n, 10u);
  EXPECT_FALSE(stats_.controllers[1].assumption2.has_value());
}

TEST_F(HandRows, PairedWinRatesCountAFailureAsALoss) {
  // k:      0  1  2  3  4  5  6  7  8  9
  // a:      5  3  F  8  2  7  F  1  4  6
  // b:      4  6  9  F  3  7  F  2  5  F
  // a wins: -  W  -  W  W  =  =  W  W  W  (losses at 0 and 2; 5 equal, 6 both failed)
  ASSERT_EQ(stats_.pairs.size(), 1u);
  EXPECT_EQ(stats_.pairs[0].a, 0u);
  EXPECT_EQ(stats_.pairs[0].b, 1u);
  const PairedMetric& p = stats_.pairs[0].metrics[0];
  EXPECT_EQ(p.n, 10u);  // sample 10 did not run
  EXPECT_EQ(p.wins, 6u);
  EXPECT_EQ(p.losses, 2u);
  EXPECT_EQ(p.ties, 2u);
  EXPECT_EQ(p.win_rate.rate, 0.75);
  EXPECT_EQ(p.win_rate.interval, WilsonInterval(6, 8));
  // Ratios where both succeeded: 5/4, 3/6, 2/3, 7/7, 1/2, 4/5: median (2/3 + 4/5) / 2.
  EXPECT_EQ(p.n_ratio, 6u);
  EXPECT_DOUBLE_EQ(*p.median_ratio, (2.0 / 3 + 0.8) / 2);
}

TEST_F(HandRows, SpearmanBetweenParameterAndMetric) {
  // Controller 0: x = k = 0, 1, 3, 4, 5, 7, 8, 9 (ranks 1..8) against J ranks 5, 3, 8, 2, 7, 1,
  // 4, 6: sum d^2 = 88, rho = 1 - 6 x 88 / (8 x 63) = -1/21.
  ASSERT_EQ(stats_.controllers[0].spearman.size(), 1u);
  EXPECT_NEAR(*stats_.controllers[0].spearman[0][0], -1.0 / 21, 1e-12);
  EXPECT_FALSE(stats_.controllers[0].spearman[0][1].has_value());  // effort is constant
}

TEST_F(HandRows, AllRowsAtOnceInAnyOrderGiveTheSame) {
  std::vector<SampleRow> shuffled = rows_;
  std::mt19937 shuffle(3);
  std::shuffle(shuffled.begin(), shuffled.end(), shuffle);
  const StudyStatistics again = ComputeStatistics(expansion_, shuffled, {0, 21});
  EXPECT_EQ(again.samples, stats_.samples);
  EXPECT_EQ(again.controllers[0].metrics[0].p95, stats_.controllers[0].metrics[0].p95);
  EXPECT_EQ(again.controllers[0].metrics[0].argmin, stats_.controllers[0].metrics[0].argmin);
  EXPECT_EQ(again.pairs[0].metrics[0].wins, 6u);
  EXPECT_EQ(again.pairs[0].metrics[0].median_ratio, stats_.pairs[0].metrics[0].median_ratio);
  EXPECT_EQ(again.controllers[1].spearman, stats_.controllers[1].spearman);
  EXPECT_FALSE(again.grid.has_value());  // no list-valued parameter
}

TEST_F(HandRows, RefusesMalformedSamples) {
  StudyStatisticsBuilder builder(expansion_);
  EXPECT_THROW(builder.Add(std::vector<SampleRow>{}), std::invalid_argument);
  EXPECT_THROW(builder.Add(std::vector<SampleRow>{Row(0, 0, 1), Row(1, 1, 1)}),
               std::invalid_argument);
  EXPECT_THROW(builder.Add(std::vector<SampleRow>{Row(0, 0, 1), Row(0, 0, 1)}),
               std::invalid_argument);
  EXPECT_THROW(builder.Add(std::vector<SampleRow>{Row(0, 2, 1)}), std::invalid_argument);
  EXPECT_THROW(builder.Add(std::vector<SampleRow>{Row(11, 0, 1)}), std::invalid_argument);
  builder.Add(std::vector<SampleRow>{Row(0, 0, 1)});
  EXPECT_THROW(builder.Add(std::vector<SampleRow>{Row(0, 1, 1)}), std::invalid_argument);
  EXPECT_THROW(StudyStatisticsBuilder(expansion_, {22}), std::invalid_argument);
}

TEST_F(HandRows, InfiniteSettlingTimes) {
  // Settling times never reached (+inf) are the largest values and tie with each other.
  StudyStatisticsBuilder builder(expansion_, {5});
  const double times[][2] = {{1.0, kInf}, {kInf, kInf}, {2.0, 3.0}};
  for (std::uint64_t k = 0; k < 3; ++k) {
    SampleRow a = Row(k, 0, 1);
    SampleRow b = Row(k, 1, 1);
    a.metrics[5] = times[k][0];
    b.metrics[5] = times[k][1];
    builder.Add(std::vector<SampleRow>{a, b});
  }
  const StudyStatistics s = builder.Finish();
  const MetricSummary& a = s.controllers[0].metrics[0];
  EXPECT_EQ(a.mean, kInf);
  EXPECT_FALSE(a.mean_interval.has_value());
  EXPECT_EQ(a.median, 2.0);
  EXPECT_EQ(a.max, kInf);
  EXPECT_EQ(a.argmax, 1u);
  EXPECT_EQ(s.pairs[0].metrics[0].wins, 2u);
  EXPECT_EQ(s.pairs[0].metrics[0].ties, 1u);
  EXPECT_EQ(s.pairs[0].metrics[0].n_ratio, 2u);  // inf / inf left out; 1 / inf = 0 kept
  EXPECT_DOUBLE_EQ(*s.pairs[0].metrics[0].median_ratio, (0.0 + 2.0 / 3) / 2);
}

// ---------------------------------------------------------------------------------------------
// Grid tables.

TEST(GridTable, OneValuePerPointOfATwoParameterGrid) {
  const StudyExpansion e(
      TwoControllerStudy("grid",
                         {{"/nominal/R", std::vector<double>{0.1, 0.2}, {}},
                          {"/nominal/L", std::vector<double>{0.5, 0.6, 0.7}, {}}},
                         std::nullopt));
  StudyStatisticsBuilder builder(e, {0});
  for (std::uint64_t k = 0; k < 6; ++k) {
    SampleRow a = Row(k, 0, 10.0 + k);
    a.numbers = e.Expand(k).numbers;
    SampleRow b = Row(k, 1, k == 4 ? F : 20.0 + k);
    b.numbers = a.numbers;
    builder.Add(std::vector<SampleRow>{a, b});
  }
  const StudyStatistics s = builder.Finish();
  ASSERT_TRUE(s.grid.has_value());
  EXPECT_EQ(s.grid->parameters, (std::vector<std::size_t>{0, 1}));
  EXPECT_EQ(s.grid->axes, (std::vector<std::vector<double>>{{0.1, 0.2}, {0.5, 0.6, 0.7}}));
  ASSERT_EQ(s.grid->cells.size(), 2u);
  ASSERT_EQ(s.grid->cells[0].size(), 6u);
  for (std::size_t g = 0; g < 6; ++g) {
    EXPECT_EQ(s.grid->cells[0][g].n, 1u);
    EXPECT_EQ(s.grid->cells[0][g].n_failed, 0u);
    EXPECT_EQ(s.grid->cells[0][g].median[0], 10.0 + g);
  }
  EXPECT_EQ(s.grid->cells[1][4].n_failed, 1u);
  EXPECT_FALSE(s.grid->cells[1][4].median[0].has_value());
  EXPECT_EQ(s.grid->cells[1][5].median[0], 25.0);
}

TEST(GridTable, MedianOverTheInnerSamplesOfEachPoint) {
  const StudyExpansion e(TwoControllerStudy(
      "monte_carlo",
      {{"/disturbance/amplitude/1", std::vector<double>{0.1, 0.5}, {}}, UniformMass()}, 3));
  ASSERT_EQ(e.size(), 6u);
  const double j[] = {3, 1, 2, 7, F, 9};  // grid point 0: k = 0..2, point 1: k = 3..5
  std::vector<SampleRow> rows;
  for (std::uint64_t k = 0; k < 6; ++k) {
    rows.push_back(Row(k, 0, j[k]));
    rows.back().numbers = e.Expand(k).numbers;
    rows.push_back(Row(k, 1, 1.0));
    rows.back().numbers = e.Expand(k).numbers;
  }
  const StudyStatistics s = ComputeStatistics(e, rows, {0});
  ASSERT_TRUE(s.grid.has_value());
  EXPECT_EQ(s.grid->parameters, (std::vector<std::size_t>{0}));
  const std::vector<GridCell>& cells = s.grid->cells[0];
  ASSERT_EQ(cells.size(), 2u);
  EXPECT_EQ(cells[0].n, 3u);
  EXPECT_EQ(cells[0].median[0], 2.0);
  EXPECT_EQ(cells[1].n, 3u);
  EXPECT_EQ(cells[1].n_failed, 1u);
  EXPECT_EQ(cells[1].median[0], 8.0);
}

// ---------------------------------------------------------------------------------------------
// Rows of real runs.

TEST(RunSample, EveryControllerOnTheSampleScenario) {
  Study study =
      TwoControllerStudy("grid",
                         {{"/plant/m", std::vector<double>{2.5, 3.5}, {}},
                          {"/simulation/max_rhs_evals", std::vector<double>{5e7, 200}, {}}},
                         std::nullopt);
  study.base.simulation.duration = 0.5;
  study.base.simulation.record_rate = 100;
  study.base.simulation.metrics_rate = 1000;
  ASSERT_TRUE(ValidateStudy(study).empty());
  const StudyExpansion e(study);
  const std::vector<SampleRow> rows = RunSample(e, 2);  // m = 3.5, the full budget
  ASSERT_EQ(rows.size(), 2u);
  const Scenario scenario = e.Materialize(e.Expand(2));
  EXPECT_EQ(scenario.plant.m, 3.5);
  for (std::size_t c = 0; c < 2; ++c) {
    EXPECT_EQ(rows[c].sample, 2u);
    EXPECT_EQ(rows[c].controller, c);
    EXPECT_EQ(rows[c].numbers, (std::vector<double>{3.5, 5e7}));
    EXPECT_EQ(rows[c].status, RunStatus::kSucceeded);
    EXPECT_EQ(rows[c].t_reached, 0.5);
    EXPECT_GT(rows[c].rhs_evals, 0);
    // Re-simulating the sample gives the same numbers, bit for bit.
    const RunResult again = Simulate(scenario, c);
    EXPECT_EQ(rows[c].metrics, ScalarMetrics(again.metrics));
    EXPECT_EQ(rows[c].rhs_evals, again.stats.rhs_evals);
  }
  // |T| of the paper's nominal values is 0.442 > Tbar = 0.3 (single-stage only has a Tbar).
  EXPECT_NEAR(rows[0].t_norm, 0.442, 1e-3);
  EXPECT_EQ(rows[0].assumption2, false);
  EXPECT_FALSE(rows[1].assumption2.has_value());

  // A budget of 200 right-hand-side evaluations: both runs fail, and say why.
  const std::vector<SampleRow> failed = RunSample(e, 3);
  for (const SampleRow& row : failed) {
    EXPECT_EQ(row.status, RunStatus::kFailed);
    EXPECT_EQ(row.reason, FailureReason::kStepBudget);
    EXPECT_FALSE(row.message.empty());
    EXPECT_LT(row.t_reached, 0.5);
  }
  std::vector<SampleRow> all = rows;
  all.insert(all.end(), failed.begin(), failed.end());
  const StudyStatistics s = ComputeStatistics(e, all);
  EXPECT_EQ(s.controllers[0].n_failed, 1u);
  EXPECT_EQ(s.controllers[0].metrics[0].argmin, 2u);
  EXPECT_EQ(s.pairs[0].metrics[0].ties, 1u);  // both failed on sample 3
  ASSERT_TRUE(s.grid.has_value());  // two lists: a grid table, of the samples added so far
  EXPECT_EQ(s.grid->cells[0][0].n, 0u);
  EXPECT_EQ(s.grid->cells[0][2].median[0], rows[0].metrics[0]);
  EXPECT_EQ(s.grid->cells[1][3].n_failed, 1u);
}

}  // namespace
}  // namespace nonholo
