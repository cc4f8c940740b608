// Studies compared sample by sample: when two studies share their samples, and the paired
// counts of runs across them.
#include "engine/studies/study_comparison.h"

#include <gtest/gtest.h>

#include <limits>

#include "tests/engine/paper_scenario.h"

namespace nonholo {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// 6 Monte Carlo draws of the mass (+-20 %) of the paper scenario, seed `seed`.
Study MassStudy(std::uint64_t seed, std::int64_t samples = 6) {
  Study s;
  s.base = PaperScenario();
  s.design.type = "monte_carlo";
  s.design.samples = samples;
  s.design.seed = seed;
  s.parameters = {{"/plant/m", Distribution{"uniform", 0.8, 1.2, {}, {}, {}, {}}, "/plant/m"}};
  return s;
}

TEST(SampleMismatch, TheSameDrawsWithAnotherTreatmentShare) {
  Study without = MassStudy(3);
  without.base.disturbance.enabled = false;                      // the treatment differs
  std::get<SingleStageConfig>(without.base.controllers[0].params).K = {20, 200};
  without.base.nominal.m = 2.5;
  without.base.simulation.integrator = "rk4";
  const StudyExpansion a(MassStudy(3));
  const StudyExpansion b(without);
  EXPECT_EQ(SampleMismatch(a, b), std::nullopt);
}

TEST(SampleMismatch, OtherDrawsNameTheSampleAndTheField) {
  const StudyExpansion a(MassStudy(3));
  const StudyExpansion b(MassStudy(4));
  const std::optional<std::string> why = SampleMismatch(a, b);
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->find("sample 0 differs in /plant/m"), std::string::npos) << *why;
}

TEST(SampleMismatch, AnotherHorizonInitialStateOrSizeIsAnotherExperiment) {
  const StudyExpansion a(MassStudy(3));
  Study longer = MassStudy(3);
  longer.base.simulation.duration = 8;
  EXPECT_NE(SampleMismatch(a, StudyExpansion(longer))->find("/simulation/duration"),
            std::string::npos);
  Study moved = MassStudy(3);
  moved.base.initial.q[1] = 0;
  EXPECT_NE(SampleMismatch(a, StudyExpansion(moved))->find("/initial/q"), std::string::npos);
  EXPECT_NE(SampleMismatch(a, StudyExpansion(MassStudy(3, 5)))->find("has 6 samples"),
            std::string::npos);
}

TEST(SampleMismatch, ATuningSharesWithNoStudy) {
  Study tuning;
  tuning.base = PaperScenario();
  tuning.design.type = "optimize";
  tuning.design.optimize.evaluations = 6;
  tuning.design.optimize.objective = {{"e_q.table_norm", 1.0}};
  tuning.parameters = {{"/controllers/0/K/0", SearchRange{1, 100, true}, ""},
                       {"/controllers/1/k/0", SearchRange{0.1, 1, false}, ""}};
  ASSERT_TRUE(ValidateStudy(tuning).empty());
  const std::optional<std::string> why =
      SampleMismatch(StudyExpansion(MassStudy(3)), StudyExpansion(tuning));
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->find("tuning"), std::string::npos);
}

TEST(ComparePaired, CountsAsThePairedStatisticsDo) {
  // k:      0    1    2     3     4     5      6
  // a:      1    4    fail  2     fail  inf    (did not run)
  // b:      2    2    3     fail  fail  inf    5
  const std::vector<PairedOutcome> a = {{true, true, 1},  {true, true, 4},   {true, false, 0},
                                        {true, true, 2},  {true, false, 0},  {true, true, kInf},
                                        {false, false, 0}};
  const std::vector<PairedOutcome> b = {{true, true, 2},  {true, true, 2},    {true, true, 3},
                                        {true, false, 0}, {true, false, 0},   {true, true, kInf},
                                        {true, true, 5}};
  const PairedMetric pm = ComparePaired(a, b);
  EXPECT_EQ(pm.n, 6u);       // k = 6 did not run for a
  EXPECT_EQ(pm.wins, 2u);    // k = 0 (1 < 2), k = 3 (b failed)
  EXPECT_EQ(pm.losses, 2u);  // k = 1 (4 > 2), k = 2 (a failed)
  EXPECT_EQ(pm.ties, 2u);    // k = 4 (both failed), k = 5 (neither settled: inf = inf)
  EXPECT_EQ(pm.win_rate.rate, 0.5);
  EXPECT_EQ(pm.n_ratio, 2u);  // 1/2 and 4/2; inf / inf left out
  EXPECT_DOUBLE_EQ(*pm.median_ratio, 1.25);
  EXPECT_THROW(ComparePaired(a, std::vector<PairedOutcome>(2)), std::invalid_argument);
}

}  // namespace
}  // namespace nonholo
