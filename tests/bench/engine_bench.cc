// Engine speed: the closed-loop right-hand side, one RK4 step, and the full 20 s paper run with
// RK4 (h = 1e-4) and dopri5 (rtol 1e-8), metrics at 10 kHz included.
//   build/tests/bench/engine_bench
#include <benchmark/benchmark.h>

#include <boost/numeric/odeint.hpp>

#include "engine/closed_loop.h"
#include "engine/registry.h"
#include "engine/simulation.h"
#include "tests/engine/paper_scenario.h"

namespace nonholo {
namespace {

/// The paper scenario's closed loop for controller `index`, with everything it points to.
struct Loop {
  explicit Loop(std::size_t index)
      : scenario(PaperScenario()),
        plant(MakePlant(scenario.plant)),
        reference(MakeReference(scenario.reference)),
        controller(MakeController(scenario, index)),
        loop(*plant, *reference, *controller, scenario.disturbance),
        x(loop.InitialState(scenario.initial)),
        dxdt(x.size()) {}
  Scenario scenario;
  std::unique_ptr<Plant> plant;
  std::unique_ptr<Reference> reference;
  std::unique_ptr<Controller> controller;
  ClosedLoop loop;
  std::vector<double> x, dxdt;
};

void BM_RightHandSide(benchmark::State& state) {
  Loop l(static_cast<std::size_t>(state.range(0)));
  double t = 0.0;
  for (auto _ : state) {
    l.loop.Derivative(t, l.x.data(), l.dxdt.data());
    benchmark::DoNotOptimize(l.dxdt.data());
    t += 1e-6;
  }
  state.SetLabel(l.controller->type());
}
BENCHMARK(BM_RightHandSide)->Arg(0)->Arg(1);

void BM_Rk4Step(benchmark::State& state) {
  Loop l(static_cast<std::size_t>(state.range(0)));
  boost::numeric::odeint::runge_kutta4<std::vector<double>> stepper;
  const auto sys = [&l](const std::vector<double>& x, std::vector<double>& dxdt, double t) {
    l.loop.Derivative(t, x.data(), dxdt.data());
  };
  double t = 0.0;
  for (auto _ : state) {
    stepper.do_step(sys, l.x, t, 1e-4);
    t += 1e-4;
    if (t > 4.0) {  // stay on the paper's trajectory
      t = 0.0;
      l.x = l.loop.InitialState(l.scenario.initial);
    }
  }
  state.SetLabel(l.controller->type());
}
BENCHMARK(BM_Rk4Step)->Arg(0)->Arg(1);

void BM_PaperRun20s(benchmark::State& state) {
  Scenario s = PaperScenario();
  s.simulation.duration = 20.0;
  const bool rk4 = state.range(1) == 1;
  if (rk4) {
    s.simulation.integrator = "rk4";
    s.simulation.dt = 1e-4;
  }
  const auto index = static_cast<std::size_t>(state.range(0));
  RunResult r;
  for (auto _ : state) {
    r = Simulate(s, index);
    benchmark::DoNotOptimize(r);
  }
  state.counters["rhs_evals"] = static_cast<double>(r.stats.rhs_evals);
  state.counters["steps"] = static_cast<double>(r.stats.steps);
  state.counters["norm_e_q"] = r.metrics.e_q.table_norm;
  state.counters["norm_e_u"] = r.metrics.e_u.table_norm;
  state.counters["norm_tau"] = r.metrics.tau.table_norm;
  state.SetLabel(ControllerType(s.controllers[index]) +
                 (rk4 ? " rk4 h=1e-4" : " dopri5 rtol=1e-8"));
}
BENCHMARK(BM_PaperRun20s)
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

}  // namespace
}  // namespace nonholo

BENCHMARK_MAIN();
