#pragma once
/// @file integrator.h
/// Integration of x' = f(t, x) with outputs on a uniform grid, on top of Boost.Odeint:
/// "rk4" (classical Runge-Kutta, fixed step h) and "dopri5" (Dormand-Prince 5(4), adaptive
/// step with dense output). Outputs are taken only at grid points, never at trial stages.
/// Templates on the state type (a std::array for a compiled closed loop, a std::vector
/// otherwise) and on the callbacks, so that nothing on the way is a virtual or std::function call.

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "engine/format.h"

namespace nonholo {

/// Which method and its parameters.
struct IntegratorSettings {
  bool adaptive = true;   ///< true: dopri5, false: rk4
  double dt = 1e-4;       ///< rk4 step h (s)
  double rtol = 1e-8;     ///< dopri5 relative tolerance
  double atol = 1e-10;    ///< dopri5 absolute tolerance
  double max_step = 0.0;  ///< dopri5 largest step (s), 0 for none
};

/// The integration could not go on: a step that does not advance the time, or grid points left
/// when the horizon is reached. Never a silent early end.
class IntegrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Number of steps of at most h that cover [0, t_end], ceil(t_end / h) up to rounding: what rk4
/// takes (its last step may be shorter). A double, so that it cannot overflow.
inline double StepCount(double t_end, double h) { return std::ceil(t_end / h - 1e-9); }

/// The number of doubles in a state: N for a std::array<double, N>, Eigen::Dynamic otherwise.
template <class State>
struct StateSize : std::integral_constant<int, Eigen::Dynamic> {};
template <std::size_t N>
struct StateSize<std::array<double, N>> : std::integral_constant<int, static_cast<int>(N)> {};

/// Odeint's dopri5 continuous extension on its last step [t0, t1], h = t1 - t0, for evaluation at
/// many points. Per component it is a quintic in theta = (t - t0) / h (the cubic Hermite
/// polynomial of y0, y1, h y0', h y1' plus theta^2 (1 - theta)^2 times a linear term) with
/// y(0) = y0 and y(1) = y1, so that, with delta = y1 - y0 and a cubic p,
///   y(theta) = y0 + theta (delta + (1 - theta) p(theta)).
/// Fit() takes p from Odeint's own calc_state at the four points theta_j ~ j / 5, j = 1..4, as
/// p_j = (y(theta_j) - y0 - theta_j delta) / (theta_j (1 - theta_j)), in Newton's form
///   p(theta) = c_1 + (theta - theta_1) (c_2 + (theta - theta_2) (c_3 + (theta - theta_3) c_4))
/// with the divided differences c_j = p[theta_1..theta_j]. Evaluate() is then the polynomial of
/// calc_state up to rounding, at five products per component instead of calc_state's seven-term
/// sum over the stages after its seven divisions.
template <class State>
class Dopri5Interpolant {
 public:
  static constexpr std::size_t kNodes = 4;

  /// Fits the step that `stepper` (an Odeint dense-output dopri5) took last. False, and nothing
  /// to evaluate, for a step so short against t0 that the nodes t0 + theta_j h are not distinct
  /// times inside it (calc_state is then the way).
  template <class DenseStepper>
  bool Fit(const DenseStepper& stepper) {
    t0_ = stepper.previous_time();
    h_ = stepper.current_time() - t0_;
    const State& y0 = stepper.previous_state();
    const State& y1 = stepper.current_state();
    const std::size_t n = y0.size();
    y0_ = y0;
    delta_ = y0;
    for (std::size_t i = 0; i < n; ++i) delta_[i] = y1[i] - y0[i];
    for (std::size_t j = 0; j < kNodes; ++j) {
      const double t = t0_ + static_cast<double>(j + 1) / (kNodes + 1) * h_;
      theta_[j] = (t - t0_) / h_;  // as calc_state computes it
      if (!(theta_[j] > (j == 0 ? 0.0 : theta_[j - 1]) && theta_[j] < 1.0)) return false;
      c_[j] = y0;  // the size, for a std::vector
      stepper.calc_state(t, c_[j]);
      const double w = 1.0 / (theta_[j] * (1.0 - theta_[j]));
      for (std::size_t i = 0; i < n; ++i) c_[j][i] = (c_[j][i] - y0[i] - theta_[j] * delta_[i]) * w;
    }
    // Divided differences in place: c_j = p[theta_1..theta_j].
    for (std::size_t order = 1; order < kNodes; ++order) {
      for (std::size_t j = kNodes - 1; j >= order; --j) {
        const double span = theta_[j] - theta_[j - order];
        for (std::size_t i = 0; i < n; ++i) c_[j][i] = (c_[j][i] - c_[j - 1][i]) / span;
      }
    }
    return true;
  }

  /// x = y(theta) at t in [t0, t1] of the fitted step.
  void Evaluate(double t, State& x) const {
    const double theta = (t - t0_) / h_, w = 1.0 - theta;
    const double d1 = theta - theta_[0], d2 = theta - theta_[1], d3 = theta - theta_[2];
    const auto p = View(c_[0]) + d1 * (View(c_[1]) + d2 * (View(c_[2]) + d3 * View(c_[3])));
    View(x) = View(y0_) + theta * (View(delta_) + w * p);
  }

 private:
  /// The state's doubles as an Eigen array (of fixed size for a std::array), so that Evaluate()
  /// is one vectorised pass over the components.
  static constexpr int kSize = StateSize<State>::value;
  static Eigen::Map<Eigen::Array<double, kSize, 1>> View(State& x) {
    return {x.data(), static_cast<Eigen::Index>(x.size())};
  }
  static Eigen::Map<const Eigen::Array<double, kSize, 1>> View(const State& x) {
    return {x.data(), static_cast<Eigen::Index>(x.size())};
  }

  double t0_ = 0.0, h_ = 1.0;
  std::array<double, kNodes> theta_{};
  State y0_{}, delta_{};
  std::array<State, kNodes> c_{};  ///< Newton coefficients c_1..c_4, per component
};

namespace integrator_detail {

template <class State, class System, class OnStep, class OnGrid>
void Dopri5(const IntegratorSettings& s, System& f, const State& x0, double grid_dt,
            std::size_t grid_last, OnStep& on_step, OnGrid& on_grid) {
  namespace odeint = boost::numeric::odeint;
  auto stepper =
      odeint::make_dense_output(s.atol, s.rtol, s.max_step, odeint::runge_kutta_dopri5<State>());
  State x = x0;
  stepper.initialize(x, 0.0, std::min(grid_dt, 1e-4));
  on_grid(std::size_t{0}, 0.0, x);
  Dopri5Interpolant<State> interpolant;
  std::optional<bool> fitted;  // whether `interpolant` holds the last step; empty until asked
  for (std::size_t k = 1; k <= grid_last; ++k) {
    const double t = static_cast<double>(k) * grid_dt;
    while (stepper.current_time() < t) {
      fitted.reset();
      const double before = stepper.current_time();
      stepper.do_step(std::ref(f));
      if (!(stepper.current_time() > before)) {
        throw IntegrationError(
            "the step size fell below the resolution of t at t = " + FormatNumber(before) + " s");
      }
      on_step(stepper.current_time(), stepper.current_state());
    }
    if (!fitted) fitted = interpolant.Fit(stepper);
    if (*fitted) {
      interpolant.Evaluate(t, x);
    } else {
      stepper.calc_state(t, x);
    }
    on_grid(k, t, x);
  }
}

template <class State, class System, class OnStep, class OnGrid>
void Rk4(const IntegratorSettings& s, System& f, const State& x0, double t_end, double grid_dt,
         std::size_t grid_last, OnStep& on_step, OnGrid& on_grid) {
  boost::numeric::odeint::runge_kutta4<State> stepper;
  const double h = s.dt;
  State x = x0, x_old = x0, f_old = x0, f_new = x0, x_grid = x0;
  on_grid(std::size_t{0}, 0.0, x);
  std::size_t k = 1;
  // Steps j = 0, 1, ... from t0 = j h to t1 = min((j + 1) h, t_end) until every grid point is
  // out: the loop cannot end early, and a step that does not advance the time is an error.
  for (std::int64_t j = 0; k <= grid_last; ++j) {
    const double t0 = static_cast<double>(j) * h;
    const double t1 = std::min(static_cast<double>(j + 1) * h, t_end);
    if (!(t1 > t0)) {
      throw IntegrationError("rk4 reached t = " + FormatNumber(t0) + " s with grid point " +
                             std::to_string(k) + " of " + std::to_string(grid_last) +
                             " still ahead; a step of h = " + FormatNumber(h) +
                             " s no longer advances the time");
    }
    x_old = x;
    stepper.do_step(std::ref(f), x, t0, t1 - t0);
    on_step(t1, x);
    bool have_slopes = false;
    for (; k <= grid_last; ++k) {
      const double t = static_cast<double>(k) * grid_dt;
      if (t > t1 + 1e-9 * h) break;
      if (std::abs(t - t1) <= 1e-9 * h) {
        on_grid(k, t, x);
        continue;
      }
      if (!have_slopes) {
        f(x_old, f_old, t0);
        f(x, f_new, t1);
        have_slopes = true;
      }
      const double dt = t1 - t0, u = (t - t0) / dt, u2 = u * u, u3 = u2 * u;
      const double h00 = 2 * u3 - 3 * u2 + 1, h10 = u3 - 2 * u2 + u, h01 = -2 * u3 + 3 * u2,
                   h11 = u3 - u2;
      for (std::size_t i = 0; i < x.size(); ++i) {
        x_grid[i] = h00 * x_old[i] + h10 * dt * f_old[i] + h01 * x[i] + h11 * dt * f_new[i];
      }
      on_grid(k, t, x_grid);
    }
  }
}

}  // namespace integrator_detail

/// Integrates from x(0) = x0 over [0, t_end], calling f(x, dxdt, t) for dxdt = f(t, x),
/// on_step(t, x) after every accepted step and on_grid(k, t_k, x) at each grid point t_k = k
/// grid_dt, k = 0..grid_last (in order, all of them, or an exception). rk4 grid points that fall
/// inside a step are interpolated by the cubic Hermite polynomial through x and f at both ends of
/// the step (two extra evaluations of f per such step); dopri5 uses its own dense output, through
/// Dopri5Interpolant. Either callback may throw to stop the integration; a failed dopri5 step-size
/// search throws boost::numeric::odeint::odeint_error, a step that cannot advance the time
/// IntegrationError.
template <class State, class System, class OnStep, class OnGrid>
void IntegrateOnGrid(const IntegratorSettings& settings, System&& f, const State& x0, double t_end,
                     double grid_dt, std::size_t grid_last, OnStep&& on_step, OnGrid&& on_grid) {
  if (settings.adaptive) {
    integrator_detail::Dopri5(settings, f, x0, grid_dt, grid_last, on_step, on_grid);
  } else {
    integrator_detail::Rk4(settings, f, x0, t_end, grid_dt, grid_last, on_step, on_grid);
  }
}

}  // namespace nonholo
