// Integrators on a problem with a known solution: the harmonic oscillator x'' = -x,
// x(t) = [cos t, -sin t].
#include "engine/integrator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace nonholo {
namespace {

using State = std::vector<double>;

const auto kOscillator = [](const State& x, State& dxdt, double) {
  dxdt[0] = x[1];
  dxdt[1] = -x[0];
};

/// Largest error against the exact solution over the grid t_k = k grid_dt on [0, t_end].
double MaxGridError(const IntegratorSettings& settings, double t_end, double grid_dt,
                    long* steps = nullptr) {
  const auto last = static_cast<std::size_t>(std::llround(t_end / grid_dt));
  double worst = 0.0;
  long count = 0;
  std::size_t expected = 0;
  IntegrateOnGrid(
      settings, kOscillator, State{1.0, 0.0}, t_end, grid_dt, last,
      [&count](double, const State&) { ++count; },
      [&](std::size_t k, const State& x) {
        EXPECT_EQ(k, expected++);
        const double t = static_cast<double>(k) * grid_dt;
        worst = std::max(worst, std::hypot(x[0] - std::cos(t), x[1] + std::sin(t)));
      });
  EXPECT_EQ(expected, last + 1);
  if (steps != nullptr) *steps = count;
  return worst;
}

TEST(Rk4, ConvergesWithOrderFour) {
  IntegratorSettings s;
  s.adaptive = false;
  double previous = 0.0;
  for (double h : {0.1, 0.05, 0.025, 0.0125}) {
    s.dt = h;
    const double error = MaxGridError(s, 10.0, h);
    if (previous > 0.0) {
      const double order = std::log2(previous / error);
      EXPECT_NEAR(order, 4.0, 0.1) << "h = " << h;
    }
    previous = error;
  }
}

TEST(Rk4, InterpolatesGridPointsInsideAStep) {
  IntegratorSettings s;
  s.adaptive = false;
  s.dt = 0.05;  // twenty grid points per step
  const double coarse = MaxGridError(s, 10.0, 0.0025);
  const double on_steps = MaxGridError(s, 10.0, 0.05);
  EXPECT_LT(coarse, 2.0 * on_steps);  // Hermite interpolation keeps the step's accuracy
}

TEST(Rk4, LastStepLandsOnTheHorizon) {
  IntegratorSettings s;
  s.adaptive = false;
  s.dt = 0.3;  // 10 / 0.3 is not whole: the last step is shorter
  long steps = 0;
  EXPECT_LT(MaxGridError(s, 10.0, 0.5, &steps), 1e-3);
  EXPECT_EQ(steps, 34);
}

TEST(Rk4, NeverEndsWithGridPointsLeft) {
  // Grid points beyond the horizon cannot be reached: an error, never an early return.
  IntegratorSettings s;
  s.adaptive = false;
  s.dt = 0.1;
  std::size_t seen = 0;
  EXPECT_THROW(IntegrateOnGrid(
                   s, kOscillator, State{1.0, 0.0}, 1.0, 0.1, 15, [](double, const State&) {},
                   [&seen](std::size_t, const State&) { ++seen; }),
               IntegrationError);
  EXPECT_EQ(seen, 11u);  // t = 0, 0.1, ..., 1
}

TEST(StepCount, CoversTheHorizonWithoutOverflow) {
  EXPECT_EQ(StepCount(4.0, 1e-4), 40000.0);
  EXPECT_EQ(StepCount(10.0, 0.3), 34.0);
  EXPECT_EQ(StepCount(4.0, 5e-324), std::numeric_limits<double>::infinity());
}

TEST(Dopri5, MeetsItsTolerance) {
  for (double rtol : {1e-6, 1e-8, 1e-10}) {
    IntegratorSettings s;
    s.rtol = rtol;
    s.atol = rtol * 1e-2;
    long steps = 0;
    const double error = MaxGridError(s, 10.0, 1e-3, &steps);
    // Local error per step is held below rtol; over this many steps the global error stays
    // within a small multiple of rtol.
    EXPECT_LT(error, 10.0 * rtol) << "rtol = " << rtol;
    EXPECT_LT(steps, 2000) << "rtol = " << rtol;
  }
}

TEST(Dopri5, RespectsTheLargestStep) {
  IntegratorSettings s;
  s.rtol = 1e-4;
  s.max_step = 0.01;
  long steps = 0;
  MaxGridError(s, 10.0, 0.1, &steps);
  EXPECT_GE(steps, 1000);
}

}  // namespace
}  // namespace nonholo
