// Expressions of plants described as data: parsing and compiling the tractor-trailer of SPEC 9.6
// (M derived from T, F, B, A, S, the trailer axle and the jack-knife domain on one tape), and
// evaluating that tape as a right-hand side would: a double pass for everything, an AutoDiff
// pass with 4 partials (d/dq) for M and S, and both together.
//   build/tests/bench/engine_expression_bench
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "engine/plants/expression.h"
#include "engine/plants/tape.h"

namespace nonholo {
namespace {

const char* const kCoordinates[] = {"x", "y", "th0", "th1"};
const char* const kParameters[] = {"m", "d",  "Ic", "R",  "L",  "m1",   "I1",
                                   "a", "L1", "c1", "cx", "cy", "cphi", "ct"};
const double kValues[] = {2.5, -1.5, 0.5,   0.4,                              // q
                          0.3, -0.2, 0.6,   0.1,                              // q'
                          3.0, 0.2,  5.625, 0.13,  0.75, 1.5, 0.1, 0.0, 0.5,  // parameters
                          0.5, 0.05, 0.08,  0.065, 0.02};

/// The tractor-trailer compiled: outputs M (16, row-major), F (4), B (8), A (8), S (8), the
/// trailer axle (2) and the jack-knife angle (1).
struct TractorTrailer {
  ExpressionGraph graph;
  std::vector<NodeId> outputs;
  int m_and_s_outputs = 0;  // the first outputs: M then S

  TractorTrailer() {
    for (const char* q : kCoordinates) graph.DeclareVariable(q);
    for (const char* q : kCoordinates) graph.DeclareVariable(std::string(q) + "_dot");
    for (const char* p : kParameters) graph.DeclareVariable(p);
    const NodeId T = graph.Parse(
        "0.5*m*(x_dot^2 + y_dot^2) + m*d*th0_dot*(x_dot*sin(th0) - y_dot*cos(th0))"
        " + 0.5*Ic*th0_dot^2"
        " + 0.5*m1*((x_dot + a*sin(th0)*th0_dot + c1*sin(th1)*th1_dot)^2"
        "          + (y_dot - a*cos(th0)*th0_dot - c1*cos(th1)*th1_dot)^2)"
        " + 0.5*I1*th1_dot^2");
    for (int i = 0; i < 4; ++i) {
      const NodeId dT = graph.Derivative(T, 4 + i);
      for (int j = 0; j < 4; ++j) outputs.push_back(graph.Derivative(dT, 4 + j));
    }
    for (const char* s : {"cos(th0)", "0", "sin(th0)", "0", "0", "1", "sin(th0 - th1)/L1",
                          "-a*cos(th0 - th1)/L1"}) {
      outputs.push_back(graph.Parse(s));
    }
    m_and_s_outputs = static_cast<int>(outputs.size());
    for (const char* s : {"cx*(x_dot + sin(x))",
                          "cy*y_dot",
                          "cphi*(th0_dot - sin(th0))",
                          "ct*th1_dot",
                          "cos(th0)/R",
                          "cos(th0)/R",
                          "sin(th0)/R",
                          "sin(th0)/R",
                          "L/R",
                          "-L/R",
                          "0",
                          "0",
                          "-sin(th0)",
                          "cos(th0)",
                          "0",
                          "0",
                          "-sin(th1)",
                          "cos(th1)",
                          "-a*cos(th0 - th1)",
                          "-L1",
                          "x - a*cos(th0) - L1*cos(th1)",
                          "y - a*sin(th0) - L1*sin(th1)",
                          "abs(th0 - th1)"}) {
      outputs.push_back(graph.Parse(s));
    }
  }
};

void BM_ParseAndCompileTractorTrailer(benchmark::State& state) {
  int size = 0;
  for (auto _ : state) {
    TractorTrailer plant;
    const Tape tape(plant.graph, plant.outputs);
    size = tape.size();
    benchmark::DoNotOptimize(size);
  }
  state.counters["instructions"] = size;
}
BENCHMARK(BM_ParseAndCompileTractorTrailer);

/// Runs body(tape, m_and_s_group) on the compiled tractor-trailer; labels the sizes.
template <class Body>
void WithTape(benchmark::State& state, Body&& body) {
  const TractorTrailer plant;
  Tape tape(plant.graph, plant.outputs);
  std::vector<int> m_and_s(static_cast<std::size_t>(plant.m_and_s_outputs));
  for (int i = 0; i < plant.m_and_s_outputs; ++i) m_and_s[static_cast<std::size_t>(i)] = i;
  const int group = tape.AddGroup(m_and_s);
  state.counters["instructions"] = tape.size();
  state.counters["M_S_instructions"] = tape.size(group);
  state.counters["transcendental"] = tape.cost().transcendental;
  body(tape, group);
}

void BM_TapeDouble(benchmark::State& state) {
  WithTape(state, [&state](const Tape& tape, int) {
    std::vector<double> ws(static_cast<std::size_t>(tape.workspace_size()));
    const std::vector<double> in(std::begin(kValues), std::end(kValues));
    for (auto _ : state) {
      tape.Evaluate<double>(Tape::kAll, in, ws);
      benchmark::DoNotOptimize(ws.data());
    }
  });
}
BENCHMARK(BM_TapeDouble);

using Ad4 = Eigen::AutoDiffScalar<Eigen::Matrix<double, 4, 1>>;

/// The inputs as AutoDiff scalars with d/dq seeded (q is the first 4 inputs).
std::vector<Ad4> SeededInputs() {
  std::vector<Ad4> in;
  for (std::size_t i = 0; i < std::size(kValues); ++i) {
    in.push_back(i < 4 ? Ad4(kValues[i], 4, static_cast<Eigen::Index>(i)) : Ad4(kValues[i]));
  }
  return in;
}

void BM_TapeAutoDiffMandS(benchmark::State& state) {
  WithTape(state, [&state](const Tape& tape, int group) {
    std::vector<Ad4> ws(static_cast<std::size_t>(tape.workspace_size()));
    const std::vector<Ad4> in = SeededInputs();
    for (auto _ : state) {
      tape.Evaluate<Ad4>(group, in, ws);
      benchmark::DoNotOptimize(ws.data());
    }
  });
}
BENCHMARK(BM_TapeAutoDiffMandS);

void BM_TapeAutoDiffAll(benchmark::State& state) {
  WithTape(state, [&state](const Tape& tape, int) {
    std::vector<Ad4> ws(static_cast<std::size_t>(tape.workspace_size()));
    const std::vector<Ad4> in = SeededInputs();
    for (auto _ : state) {
      tape.Evaluate<Ad4>(Tape::kAll, in, ws);
      benchmark::DoNotOptimize(ws.data());
    }
  });
}
BENCHMARK(BM_TapeAutoDiffAll);

/// What a right-hand side needs: the double pass for F, B (and the rest) plus the AutoDiff pass
/// for M and S.
void BM_TapeRightHandSide(benchmark::State& state) {
  WithTape(state, [&state](const Tape& tape, int group) {
    std::vector<double> ws(static_cast<std::size_t>(tape.workspace_size()));
    std::vector<Ad4> ad_ws(ws.size());
    const std::vector<double> in(std::begin(kValues), std::end(kValues));
    const std::vector<Ad4> ad_in = SeededInputs();
    for (auto _ : state) {
      tape.Evaluate<double>(Tape::kAll, in, ws);
      tape.Evaluate<Ad4>(group, ad_in, ad_ws);
      benchmark::DoNotOptimize(ws.data());
      benchmark::DoNotOptimize(ad_ws.data());
    }
  });
}
BENCHMARK(BM_TapeRightHandSide);

}  // namespace
}  // namespace nonholo

BENCHMARK_MAIN();
