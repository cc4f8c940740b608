// The metric accumulator on hand-made signals: every definition, and NaN that never turns into a
// number.
#include "engine/simulation/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace nonholo {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// A recorder of 2 components at dt = 0.5 s, tube 1, the ultimate bound from sample 3 on, fed
/// with the samples `e`.
SignalMetrics Metrics(std::initializer_list<std::array<double, 2>> e) {
  SignalRecorder r(2, 0.5, 1.0, 3);
  for (const auto& v : e) r.Add(VecT<2>(v[0], v[1]));
  return r.Compute();
}

TEST(SignalRecorder, ComputesEveryDefinition) {
  // |e_k| = 5, 0, 1, 2, 0.5
  const SignalMetrics m = Metrics({{3, 4}, {0, 0}, {0, -1}, {2, 0}, {0.5, 0}});
  EXPECT_DOUBLE_EQ(m.table_norm, std::sqrt(25.0 + 0 + 1 + 4 + 0.25));
  EXPECT_DOUBLE_EQ(m.l2, std::sqrt(0.5 * (25.0 + 1 + 4 + 0.25 - 0.5 * (25 + 0.25))));
  EXPECT_DOUBLE_EQ(m.rms, std::sqrt((25.0 + 1 + 4 + 0.25) / 5));
  EXPECT_DOUBLE_EQ(m.max, 5.0);
  EXPECT_DOUBLE_EQ(m.final, 0.5);
  ASSERT_EQ(m.iae.size(), 2u);
  EXPECT_DOUBLE_EQ(m.iae[0], 0.25 * (3 + 0) + 0.25 * 0 + 0.25 * 2 + 0.25 * 2.5);
  EXPECT_DOUBLE_EQ(m.iae[1], 0.25 * 4 + 0.25 * 1 + 0.25 * 1 + 0);
  EXPECT_DOUBLE_EQ(m.max_abs[0], 3.0);
  EXPECT_DOUBLE_EQ(m.max_abs[1], 4.0);
  ASSERT_TRUE(m.settling_time.has_value());
  EXPECT_DOUBLE_EQ(*m.settling_time, 2.0);  // sample 3 (|e| = 2) is the last outside the tube
  EXPECT_DOUBLE_EQ(m.ultimate_bound, 2.0);  // max over samples 3 and 4
}

TEST(SignalRecorder, NeverSettlesWhenTheLastSampleIsOutside) {
  EXPECT_FALSE(Metrics({{0, 0}, {0, 0}, {2, 0}}).settling_time.has_value());
  EXPECT_DOUBLE_EQ(*Metrics({{0.5, 0}, {0, 0}}).settling_time, 0.0);
}

TEST(SignalRecorder, UltimateBoundNeedsTheLastFifthOfTheHorizon) {
  EXPECT_TRUE(std::isnan(Metrics({{1, 0}, {1, 0}, {1, 0}}).ultimate_bound));
}

TEST(SignalRecorder, NanIsKeptWhereverItComes) {
  // NaN after a larger value: std::max(peak, NaN) would keep the peak.
  const SignalMetrics late = Metrics({{3, 4}, {kNaN, 0}, {0, 0}, {0, 0}});
  EXPECT_TRUE(std::isnan(late.max));
  EXPECT_TRUE(std::isnan(late.table_norm));
  EXPECT_TRUE(std::isnan(late.l2));
  EXPECT_TRUE(std::isnan(late.rms));
  EXPECT_TRUE(std::isnan(late.max_abs[0]));
  EXPECT_DOUBLE_EQ(late.max_abs[1], 4.0);  // the other component has no NaN
  EXPECT_TRUE(std::isnan(late.iae[0]));
  ASSERT_TRUE(late.settling_time.has_value());
  EXPECT_TRUE(std::isnan(*late.settling_time));
  EXPECT_DOUBLE_EQ(late.final, 0.0);
  // NaN in the last fifth and at the end.
  const SignalMetrics end = Metrics({{0, 0}, {0, 0}, {0, 0}, {1, 0}, {kNaN, kNaN}});
  EXPECT_TRUE(std::isnan(end.ultimate_bound));
  EXPECT_TRUE(std::isnan(end.final));
  EXPECT_TRUE(std::isnan(end.max_abs[1]));
}

TEST(SignalRecorder, NanMaxKeepsNanInEitherPlace) {
  EXPECT_TRUE(std::isnan(NanMax(kNaN, 1.0)));
  EXPECT_TRUE(std::isnan(NanMax(1.0, kNaN)));
  EXPECT_EQ(NanMax(1.0, 2.0), 2.0);
  EXPECT_EQ(NanMax(3.0, 2.0), 3.0);
}

}  // namespace
}  // namespace nonholo
