#pragma once
/// @file integrator.h
/// Integration of x' = f(t, x) with outputs on a uniform grid, on top of Boost.Odeint:
/// "rk4" (classical Runge-Kutta, fixed step h) and "dopri5" (Dormand-Prince 5(4), adaptive
/// step with dense output). Outputs are taken only at grid points, never at trial stages.
/// Templates on the state type (a std::array for a compiled closed loop, a std::vector
/// otherwise) and on the callbacks, so that nothing on the way is a virtual or std::function call.

#include <algorithm>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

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

namespace integrator_detail {

template <class State, class System, class OnStep, class OnGrid>
void Dopri5(const IntegratorSettings& s, System& f, const State& x0, double grid_dt,
            std::size_t grid_last, OnStep& on_step, OnGrid& on_grid) {
  namespace odeint = boost::numeric::odeint;
  auto stepper =
      odeint::make_dense_output(s.atol, s.rtol, s.max_step, odeint::runge_kutta_dopri5<State>());
  State x = x0;
  stepper.initialize(x, 0.0, std::min(grid_dt, 1e-4));
  on_grid(std::size_t{0}, x);
  for (std::size_t k = 1; k <= grid_last; ++k) {
    const double t = static_cast<double>(k) * grid_dt;
    while (stepper.current_time() < t) {
      const double before = stepper.current_time();
      stepper.do_step(std::ref(f));
      if (!(stepper.current_time() > before)) {
        throw IntegrationError(
            "the step size fell below the resolution of t at t = " + FormatNumber(before) + " s");
      }
      on_step(stepper.current_time(), stepper.current_state());
    }
    stepper.calc_state(t, x);
    on_grid(k, x);
  }
}

template <class State, class System, class OnStep, class OnGrid>
void Rk4(const IntegratorSettings& s, System& f, const State& x0, double t_end, double grid_dt,
         std::size_t grid_last, OnStep& on_step, OnGrid& on_grid) {
  boost::numeric::odeint::runge_kutta4<State> stepper;
  const double h = s.dt;
  State x = x0, x_old = x0, f_old = x0, f_new = x0, x_grid = x0;
  on_grid(std::size_t{0}, x);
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
        on_grid(k, x);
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
      on_grid(k, x_grid);
    }
  }
}

}  // namespace integrator_detail

/// Integrates from x(0) = x0 over [0, t_end], calling f(x, dxdt, t) for dxdt = f(t, x),
/// on_step(t, x) after every accepted step and on_grid(k, x) at each grid point t_k = k grid_dt,
/// k = 0..grid_last (in order, all of them, or an exception). rk4 grid points that fall inside a
/// step are interpolated by the cubic Hermite polynomial through x and f at both ends of the step
/// (two extra evaluations of f per such step); dopri5 uses its own dense output. Either callback
/// may throw to stop the integration; a failed dopri5 step-size search throws
/// boost::numeric::odeint::odeint_error, a step that cannot advance the time IntegrationError.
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
