#include "engine/integrator.h"

#include <algorithm>
#include <boost/numeric/odeint.hpp>
#include <cmath>

namespace nonholo {
namespace {

void IntegrateDopri5(const IntegratorSettings& s, const OdeSystem& f, const State& x0,
                     double grid_dt, std::size_t grid_last,
                     const std::function<void(double, const State&)>& on_step,
                     const std::function<void(std::size_t, const State&)>& on_grid) {
  namespace odeint = boost::numeric::odeint;
  auto stepper =
      odeint::make_dense_output(s.atol, s.rtol, s.max_step, odeint::runge_kutta_dopri5<State>());
  State x = x0;
  stepper.initialize(x, 0.0, std::min(grid_dt, 1e-4));
  on_grid(0, x);
  for (std::size_t k = 1; k <= grid_last; ++k) {
    const double t = static_cast<double>(k) * grid_dt;
    while (stepper.current_time() < t) {
      stepper.do_step(f);
      on_step(stepper.current_time(), stepper.current_state());
    }
    stepper.calc_state(t, x);
    on_grid(k, x);
  }
}

void IntegrateRk4(const IntegratorSettings& s, const OdeSystem& f, const State& x0, double t_end,
                  double grid_dt, std::size_t grid_last,
                  const std::function<void(double, const State&)>& on_step,
                  const std::function<void(std::size_t, const State&)>& on_grid) {
  boost::numeric::odeint::runge_kutta4<State> stepper;
  const double h = s.dt;
  const auto steps = static_cast<long>(std::ceil(t_end / h - 1e-9));
  State x = x0, x_old, f_old(x.size()), f_new(x.size()), x_grid(x.size());
  on_grid(0, x);
  std::size_t k = 1;
  for (long j = 0; j < steps && k <= grid_last; ++j) {
    const double t0 = static_cast<double>(j) * h;
    const double t1 = std::min(static_cast<double>(j + 1) * h, t_end);
    x_old = x;
    stepper.do_step(f, x, t0, t1 - t0);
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

}  // namespace

void IntegrateOnGrid(const IntegratorSettings& settings, const OdeSystem& f, const State& x0,
                     double t_end, double grid_dt, std::size_t grid_last,
                     const std::function<void(double, const State&)>& on_step,
                     const std::function<void(std::size_t, const State&)>& on_grid) {
  if (settings.adaptive) {
    IntegrateDopri5(settings, f, x0, grid_dt, grid_last, on_step, on_grid);
  } else {
    IntegrateRk4(settings, f, x0, t_end, grid_dt, grid_last, on_step, on_grid);
  }
}

}  // namespace nonholo
