#pragma once
/// @file integrator.h
/// Integration of x' = f(t, x) with outputs on a uniform grid, on top of Boost.Odeint:
/// "rk4" (classical Runge-Kutta, fixed step h) and "dopri5" (Dormand-Prince 5(4), adaptive
/// step with dense output). Outputs are taken only at grid points, never at trial stages.

#include <cstddef>
#include <functional>
#include <vector>

namespace nonholo {

using State = std::vector<double>;
/// The right-hand side f: (x, dxdt, t) -> dxdt = f(t, x).
using OdeSystem = std::function<void(const State& x, State& dxdt, double t)>;

/// Which method and its parameters.
struct IntegratorSettings {
  bool adaptive = true;   ///< true: dopri5, false: rk4
  double dt = 1e-4;       ///< rk4 step h (s)
  double rtol = 1e-8;     ///< dopri5 relative tolerance
  double atol = 1e-10;    ///< dopri5 absolute tolerance
  double max_step = 0.0;  ///< dopri5 largest step (s), 0 for none
};

/// Integrates from x(0) = x0 over [0, t_end], calling on_step(t, x) after every accepted step
/// and on_grid(k, x) at each grid point t_k = k grid_dt, k = 0..grid_last (in order). rk4
/// grid points that fall inside a step are interpolated by the cubic Hermite polynomial through
/// x and f at both ends of the step (two extra evaluations of f per such step); dopri5 uses its
/// own dense output. Either callback may throw to stop the integration; a failed dopri5 step-size
/// search throws boost::numeric::odeint::odeint_error.
void IntegrateOnGrid(const IntegratorSettings& settings, const OdeSystem& f, const State& x0,
                     double t_end, double grid_dt, std::size_t grid_last,
                     const std::function<void(double, const State&)>& on_step,
                     const std::function<void(std::size_t, const State&)>& on_grid);

}  // namespace nonholo
