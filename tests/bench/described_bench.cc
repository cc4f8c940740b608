// Described plants: loading a built-in description (decode, parse, tape, checks), one Reduce()
// (the reduced dynamics of one right-hand side) on each built-in, the paper preset run on the
// robot written as a description against the compiled robot, and the tractor-trailer preset
// (whole runs in process, metrics only, both controllers) with one closed-loop right-hand side.
//   build/tests/bench/described_bench
#include <benchmark/benchmark.h>

#include <fstream>
#include <sstream>
#include <string>

#include "engine/plants/plant_checks.h"
#include "engine/simulation/registry.h"
#include "engine/simulation/simulation.h"
#include "server/json/plant_json.h"
#include "server/json/scenario_json.h"
#include "tests/bench/rhs_loop.h"

namespace nonholo {
namespace {

const char* const kBuiltIns[] = {"wmr", "tractor-trailer", "mobile-manipulator"};

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(std::string(NONHOLO_SOURCE_DIR) + "/" + path);
  std::stringstream text;
  text << in.rdbuf();
  return nlohmann::json::parse(text.str());
}

void BM_LoadDescription(benchmark::State& state) {
  const char* name = kBuiltIns[state.range(0)];
  const nlohmann::json doc = ReadJson(std::string("data/plants/") + name + ".json");
  for (auto _ : state) {
    PlantDecodeResult decoded = DecodePlantDescription(doc, "");
    benchmark::DoNotOptimize(LoadDescribedModel(std::move(decoded.description)));
  }
  state.SetLabel(name);
}
BENCHMARK(BM_LoadDescription)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);

void BM_Reduce(benchmark::State& state) {
  const char* name = kBuiltIns[state.range(0)];
  const auto model = LoadDescribedModel(
      DecodePlantDescription(ReadJson(std::string("data/plants/") + name + ".json"), "")
          .description);
  const DescribedPlant plant = DescribedPlant::True(model);
  Vec q(plant.n()), u(plant.r());
  for (int i = 0; i < plant.n(); ++i) q(i) = 0.1 * (i + 1);
  for (int i = 0; i < plant.r(); ++i) u(i) = 0.5;
  const Vec qdot = plant.S(q) * u;
  for (auto _ : state) {
    benchmark::DoNotOptimize(plant.Reduce(q, qdot));
    q(0) += 1e-9;
  }
  state.SetLabel(std::string(name) + ", tape " + std::to_string(model->tape().size()) +
                 " instructions, per Reduce " + std::to_string(model->rhs_cost_ad().total()) +
                 " AutoDiff + " + std::to_string(model->rhs_cost_double().total()) + " double");
}
BENCHMARK(BM_Reduce)->DenseRange(0, 2);

/// Runs controller `index` of the scenario `doc` (metrics only, whole run in process) in the
/// benchmark loop, labelled `what`.
void RunPreset(benchmark::State& state, const nlohmann::json& doc, std::size_t index,
               const std::string& what) {
  const DecodeResult decoded =
      DecodeScenario(doc, PresetFiles(std::string(NONHOLO_SOURCE_DIR) + "/data/plants"));
  if (!decoded.issues.empty()) {
    state.SkipWithError(decoded.issues[0].message.c_str());
    return;
  }
  RunOptions options;
  options.record_series = false;
  for (auto _ : state) benchmark::DoNotOptimize(Simulate(decoded.scenario, index, options));
  state.SetLabel(ControllerType(decoded.scenario.controllers[index]) + " " + what);
}

/// The paper preset, controller range(0), on the compiled robot (range(1) = 0) or on the robot
/// written as a description (range(1) = 1).
void BM_PaperRun(benchmark::State& state) {
  nlohmann::json doc = ReadJson("data/presets/paper-cdc2022.json");
  const bool described = state.range(1) == 1;
  if (described) {
    doc["plant"] = {{"type", "described"}, {"model", "wmr"}};
    doc.erase("nominal");
  }
  RunPreset(state, doc, static_cast<std::size_t>(state.range(0)),
            described ? "described" : "compiled");
}
BENCHMARK(BM_PaperRun)->ArgsProduct({{0, 1}, {0, 1}})->Unit(benchmark::kMillisecond);

/// The tractor-trailer preset (4 s), controller range(0).
void BM_TractorTrailerRun(benchmark::State& state) {
  RunPreset(state, ReadJson("data/presets/tractor-trailer.json"),
            static_cast<std::size_t>(state.range(0)), "tractor-trailer");
}
BENCHMARK(BM_TractorTrailerRun)->DenseRange(0, 1)->Unit(benchmark::kMillisecond);

/// One closed-loop right-hand side x' = f(t, x) of the tractor-trailer preset (the plant's
/// reduction, the controller range(0), the reference and its integrated coordinate), at x(0).
void BM_TractorTrailerRhs(benchmark::State& state) {
  const DecodeResult decoded =
      DecodeScenario(ReadJson("data/presets/tractor-trailer.json"),
                     PresetFiles(std::string(NONHOLO_SOURCE_DIR) + "/data/plants"));
  const Scenario& s = decoded.scenario;
  const auto index = static_cast<std::size_t>(state.range(0));
  VisitClosedLoop(s, index, false, [&](const auto& loop) {
    TimeRightHandSide(state, loop, s.initial);
    return 0;
  });
  state.SetLabel(ControllerType(s.controllers[index]) + " tractor-trailer");
}
BENCHMARK(BM_TractorTrailerRhs)->DenseRange(0, 1);

}  // namespace
}  // namespace nonholo

BENCHMARK_MAIN();
