// Engine speed: the closed-loop right-hand side, one RK4 step, one metric-grid sample, whole runs
// of the paper scenario (4 s per controller, 20 s single-stage), each for the compiled loop and
// for the general interfaces, and the hand-fused yardstick (paper_kernel.h) they are set against.
//   build/tests/bench/engine_bench
#include <benchmark/benchmark.h>

#include <boost/numeric/odeint.hpp>

#include "engine/simulation/integrator.h"
#include "engine/simulation/metrics.h"
#include "engine/simulation/registry.h"
#include "engine/simulation/simulation.h"
#include "tests/bench/paper_kernel.h"
#include "tests/bench/rhs_loop.h"
#include "tests/engine/paper_scenario.h"

namespace nonholo {
namespace {

/// Runs body(loop) on the closed loop of the paper scenario's controller `index`: the compiled
/// loop when `compiled`, the general one otherwise; labels the benchmark.
template <class Body>
void WithPaperLoop(benchmark::State& state, Body&& body) {
  const Scenario s = PaperScenario();
  const auto index = static_cast<std::size_t>(state.range(0));
  const bool compiled = state.range(1) == 1;
  VisitClosedLoop(s, index, compiled, [&](const auto& loop) {
    body(loop, s);
    return 0;
  });
  state.SetLabel(ControllerType(s.controllers[index]) + (compiled ? " compiled" : " interfaces"));
}

void BM_RightHandSide(benchmark::State& state) {
  WithPaperLoop(state, [&state](const auto& loop, const Scenario& s) {
    TimeRightHandSide(state, loop, s.initial);
  });
}
BENCHMARK(BM_RightHandSide)->ArgsProduct({{0, 1}, {1, 0}});

void BM_Rk4Step(benchmark::State& state) {
  WithPaperLoop(state, [&state](const auto& loop, const Scenario& s) {
    using State = typename std::decay_t<decltype(loop)>::State;
    boost::numeric::odeint::runge_kutta4<State> stepper;
    const auto sys = [&loop](const State& x, State& dxdt, double t) {
      loop.Derivative(t, x.data(), dxdt.data());
    };
    State x = loop.InitialState(s.initial);
    double t = 0.0;
    for (auto _ : state) {
      stepper.do_step(sys, x, t, 1e-4);
      t += 1e-4;
      if (t > 4.0) {  // stay on the paper's trajectory
        t = 0.0;
        x = loop.InitialState(s.initial);
      }
    }
  });
}
BENCHMARK(BM_Rk4Step)->ArgsProduct({{0, 1}, {1, 0}});

/// What a run does at each metric grid point between two recorded ones: the dopri5 dense output
/// at t_k (the step's interpolant, fitted once per step), the observation (reference, q', errors,
/// controller) and the three norm accumulators. The grid points (1e-4 s apart) are those of the
/// dopri5 step of the paper run that ends past t = 10 s, where sin and cos take glibc's path for
/// large angles as most of a run does.
void BM_MetricSample(benchmark::State& state) {
  WithPaperLoop(state, [&state](const auto& loop, const Scenario& s) {
    using Loop = std::decay_t<decltype(loop)>;
    using State = typename Loop::State;
    namespace odeint = boost::numeric::odeint;
    auto stepper = odeint::make_dense_output(1e-10, 1e-8, odeint::runge_kutta_dopri5<State>());
    const auto sys = [&loop](const State& x, State& dxdt, double t) {
      loop.Derivative(t, x.data(), dxdt.data());
    };
    State x = loop.InitialState(s.initial);
    stepper.initialize(x, 0.0, 1e-4);
    while (stepper.current_time() < 10.0) stepper.do_step(sys);
    // Grid points t_k = k dt inside the step, from the first one on again once past its end.
    const double dt = 1e-4;
    const auto k0 = static_cast<std::size_t>(std::ceil(stepper.previous_time() / dt));
    const double t1 = stepper.current_time();
    Dopri5Interpolant<State> interpolant;
    if (!interpolant.Fit(stepper)) {
      state.SkipWithError("the step is too short to fit");
      return;
    }
    typename Loop::Sample sample;
    LoopGridReference grid(loop, dt);
    SignalRecorder e_q(3, dt, 0.05, 0), e_u(2, dt, 0.05, 0), tau(2, dt, 0.05, 0);
    std::size_t k = k0;
    for (auto _ : state) {
      const double t = static_cast<double>(k) * dt;
      interpolant.Evaluate(t, x);
      loop.template Observe<false>(t, x.data(), grid.At(k, x.data()), &sample);
      e_q.Add(sample.e_q);
      e_u.Add(sample.e_u);
      tau.Add(sample.control.tau);
      k = static_cast<double>(k + 1) * dt > t1 ? k0 : k + 1;
    }
    benchmark::DoNotOptimize(tau.Compute());
  });
}
BENCHMARK(BM_MetricSample)->ArgsProduct({{0, 1}, {1, 0}});

/// A whole paper run of `duration` seconds for controller range(0), compiled (range(1) = 1) or
/// through the interfaces; with range(2) = 1 by rk4 at h = 1e-4 instead of dopri5.
void PaperRun(benchmark::State& state, double duration) {
  Scenario s = PaperScenario();
  s.simulation.duration = duration;
  const bool rk4 = state.range(2) == 1;
  if (rk4) s.simulation.integrator = "rk4";
  const auto index = static_cast<std::size_t>(state.range(0));
  RunOptions options;
  options.compiled = state.range(1) == 1;
  RunResult r;
  for (auto _ : state) {
    r = Simulate(s, index, options);
    benchmark::DoNotOptimize(r);
  }
  state.counters["rhs_evals"] = static_cast<double>(r.stats.rhs_evals);
  state.counters["norm_e_q"] = r.metrics.e_q.table_norm;
  state.counters["norm_e_u"] = r.metrics.e_u.table_norm;
  state.counters["norm_tau"] = r.metrics.tau.table_norm;
  state.SetLabel(ControllerType(s.controllers[index]) +
                 (options.compiled ? " compiled" : " interfaces") +
                 (rk4 ? " rk4 h=1e-4" : " dopri5 rtol=1e-8"));
}

void BM_PaperRun4s(benchmark::State& state) { PaperRun(state, 4.0); }
BENCHMARK(BM_PaperRun4s)
    ->ArgsProduct({{0, 1}, {1, 0}, {0}})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(1.0);

void BM_PaperRun20s(benchmark::State& state) { PaperRun(state, 20.0); }
BENCHMARK(BM_PaperRun20s)
    ->ArgsProduct({{0, 1}, {1}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

/// What a study pays per run besides the simulation: Validate, and a run of one metric step
/// without the series (setup, two grid samples, the metrics).
void BM_Validate(benchmark::State& state) {
  const Scenario s = PaperScenario();
  for (auto _ : state) benchmark::DoNotOptimize(Validate(s));
}
BENCHMARK(BM_Validate);

void BM_RunSetup(benchmark::State& state) {
  Scenario s = PaperScenario();
  s.simulation.duration = 1e-4;
  RunOptions options;
  options.record_series = false;
  for (auto _ : state) benchmark::DoNotOptimize(Simulate(s, 0, options));
}
BENCHMARK(BM_RunSetup);

/// The yardstick: hand-fused single-stage RK4 at h = 1e-4 over 20 s, norms at every step.
void BM_PaperKernel20s(benchmark::State& state) {
  bench::KernelResult r;
  for (auto _ : state) {
    r = bench::RunPaperKernel(20.0, 1e-4);
    benchmark::DoNotOptimize(r);
  }
  state.counters["rhs_evals"] = static_cast<double>(r.rhs_evals);
  state.counters["norm_e_q"] = r.e_q;
  state.counters["norm_e_u"] = r.e_u;
  state.counters["norm_tau"] = r.tau;
}
BENCHMARK(BM_PaperKernel20s)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace
}  // namespace nonholo

BENCHMARK_MAIN();
