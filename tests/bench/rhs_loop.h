#pragma once
/// @file rhs_loop.h
/// The benchmark loop of one closed-loop right-hand side, shared by the benchmark binaries.

#include <benchmark/benchmark.h>

#include "engine/scenario/scenario.h"

namespace nonholo {

/// Times loop.Derivative(t, x, x') at the state x(0) of `initial`, t advancing by 1 us a call.
template <class Loop>
void TimeRightHandSide(benchmark::State& state, const Loop& loop, const InitialConfig& initial) {
  auto x = loop.InitialState(initial), dxdt = x;
  double t = 0.0;
  for (auto _ : state) {
    loop.Derivative(t, x.data(), dxdt.data());
    benchmark::DoNotOptimize(dxdt.data());
    t += 1e-6;
  }
}

}  // namespace nonholo
