// Study expansion and statistics speed: one sample expanded and materialized, a 100,000-sample
// study validated, and the statistics of 10,000 samples of two controllers.
//   build/tests/bench/engine_study_bench
#include <benchmark/benchmark.h>

#include "engine/studies/study.h"
#include "engine/studies/study_statistics.h"
#include "tests/engine/paper_scenario.h"

namespace nonholo {
namespace {

const char* const kDesigns[] = {"monte_carlo", "latin_hypercube", "sobol"};

/// The paper scenario with mass, inertia and friction drawn within +-30 %: `samples` samples.
Study PlantStudy(const char* design, std::int64_t samples) {
  Study s;
  s.base = PaperScenario();
  s.design = {design, samples, 1, {}};
  for (const char* p :
       {"/plant/m", "/plant/Ic", "/plant/friction/0", "/plant/friction/1", "/plant/friction/2"}) {
    s.parameters.push_back({p, Distribution{"uniform", 0.7, 1.3, {}, {}, {}, {}}, p});
  }
  return s;
}

void BM_ExpandSample(benchmark::State& state) {
  const StudyExpansion e(PlantStudy(kDesigns[state.range(0)], 100000));
  std::uint64_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(e.Expand(k));
    k = (k + 7919) % e.size();
  }
  state.SetLabel(kDesigns[state.range(0)]);
}
BENCHMARK(BM_ExpandSample)->DenseRange(0, 2);

void BM_ExpandAndMaterialize(benchmark::State& state) {
  const StudyExpansion e(PlantStudy("monte_carlo", 100000));
  std::uint64_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(e.Materialize(e.Expand(k)));
    k = (k + 7919) % e.size();
  }
}
BENCHMARK(BM_ExpandAndMaterialize);

void BM_ValidateStudy(benchmark::State& state) {
  const Study study = PlantStudy(kDesigns[state.range(0)], 100000);
  for (auto _ : state) benchmark::DoNotOptimize(ValidateStudy(study));
  state.SetLabel(std::string(kDesigns[state.range(0)]) + ", 100000 samples");
}
BENCHMARK(BM_ValidateStudy)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);

void BM_Statistics(benchmark::State& state) {
  constexpr std::uint64_t kSamples = 10000;
  const StudyExpansion e(PlantStudy("monte_carlo", kSamples));
  std::vector<SampleRow> rows;
  for (std::uint64_t k = 0; k < kSamples; ++k) {
    const Sample sample = e.Expand(k);
    for (std::size_t c = 0; c < 2; ++c) {
      SampleRow row;
      row.sample = k;
      row.controller = c;
      row.numbers = sample.numbers;
      row.values = sample.values;
      for (std::size_t m = 0; m < kSampleMetricCount; ++m) {
        row.metrics[m] = sample.values[m % sample.values.size()] * (1.0 + 0.1 * c + 0.01 * m);
      }
      rows.push_back(std::move(row));
    }
  }
  for (auto _ : state) benchmark::DoNotOptimize(ComputeStatistics(e, rows));
  state.SetLabel("10000 samples x 2 controllers, 22 metrics");
}
BENCHMARK(BM_Statistics)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace nonholo

BENCHMARK_MAIN();
