// Integrators on a problem with a known solution: the harmonic oscillator x'' = -x,
// x(t) = [cos t, -sin t].
#include "engine/simulation/integrator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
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
      [&](std::size_t k, double t, const State& x) {
        EXPECT_EQ(k, expected++);
        EXPECT_EQ(t, static_cast<double>(k) * grid_dt);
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
                   [&seen](std::size_t, double, const State&) { ++seen; }),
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

TEST(Dopri5Interpolant, EqualsOdeintsDenseOutputToRounding) {
  // A nonlinear, fixed-size system (Lorenz, with the oscillator beside it): on every step the
  // fitted polynomial and Odeint's calc_state agree at many points to a few units of rounding.
  using Fixed = std::array<double, 5>;
  const auto f = [](const Fixed& x, Fixed& dxdt, double) {
    dxdt = {10.0 * (x[1] - x[0]), x[0] * (28.0 - x[2]) - x[1], x[0] * x[1] - 8.0 / 3.0 * x[2], x[4],
            -x[3]};
  };
  namespace odeint = boost::numeric::odeint;
  auto stepper = odeint::make_dense_output(1e-10, 1e-8, odeint::runge_kutta_dopri5<Fixed>());
  stepper.initialize(Fixed{1.0, 1.0, 1.0, 1.0, 0.0}, 0.0, 1e-3);
  Dopri5Interpolant<Fixed> interpolant;
  double worst = 0.0;
  int steps = 0;
  for (; stepper.current_time() < 2.0; ++steps) {
    stepper.do_step(f);
    ASSERT_TRUE(interpolant.Fit(stepper));
    const double t0 = stepper.previous_time(), h = stepper.current_time() - t0;
    for (int j = 0; j <= 40; ++j) {
      const double t = t0 + h * j / 40.0;
      Fixed expected{}, actual{};
      stepper.calc_state(t, expected);
      interpolant.Evaluate(t, actual);
      for (std::size_t i = 0; i < expected.size(); ++i) {
        const double scale = std::max(
            {std::abs(stepper.previous_state()[i]), std::abs(stepper.current_state()[i]), 1.0});
        worst = std::max(worst, std::abs(actual[i] - expected[i]) / scale);
      }
    }
  }
  EXPECT_GT(steps, 100);
  // calc_state rounds each value at about 8 eps times the size of its terms (eight of them); the
  // fit from four such values and its evaluation can grow that by a few times.
  EXPECT_LT(worst, 32 * std::numeric_limits<double>::epsilon());
}

TEST(Dopri5Interpolant, WorksOnAVectorState) {
  auto stepper = boost::numeric::odeint::make_dense_output(
      1e-10, 1e-8, boost::numeric::odeint::runge_kutta_dopri5<State>());
  stepper.initialize(State{1.0, 0.0}, 0.0, 0.1);
  stepper.do_step(kOscillator);
  Dopri5Interpolant<State> interpolant;
  ASSERT_TRUE(interpolant.Fit(stepper));
  const double t = 0.3 * stepper.current_time();
  State expected(2), actual(2);
  stepper.calc_state(t, expected);
  interpolant.Evaluate(t, actual);
  EXPECT_NEAR(actual[0], expected[0], 1e-15);
  EXPECT_NEAR(actual[1], expected[1], 1e-15);
}

/// A stand-in for Odeint's dense-output stepper with a step of 2 units of rounding at t0 = 1e6.
struct ShortStep {
  double previous_time() const { return 1e6; }
  double current_time() const { return std::nextafter(std::nextafter(1e6, 2e6), 2e6); }
  const State& previous_state() const { return y; }
  const State& current_state() const { return y; }
  void calc_state(double, State& x) const { x = y; }
  State y{1.0, 2.0};
};

TEST(Dopri5Interpolant, DeclinesAStepTooShortForDistinctNodes) {
  Dopri5Interpolant<State> interpolant;
  EXPECT_FALSE(interpolant.Fit(ShortStep{}));
}

}  // namespace
}  // namespace nonholo
