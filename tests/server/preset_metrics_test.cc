// Every metric of every preset and controller stays what it was: preset_metrics.golden.json holds
// the metrics (`nonholo simulate FILE --json`), step counts and |T| computed before the engine
// was made faster (the robot's presets) or when the preset was added (the described plants'), and
// each must be reproduced to 1e-10 relative.
//
// A new preset is pinned by adding {"preset": FILE, "integrator": NAME, "runs": []} to the golden
// file's cases and running this test once with NONHOLO_RECORD_PRESET_METRICS=1: it fills in the
// cases whose runs are empty and rewrites the file (the cases already pinned are left as they
// are, and still checked).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "engine/simulation/simulation.h"
#include "server/json/preset_files.h"
#include "server/json/scenario_json.h"

namespace nonholo {
namespace {

using nlohmann::json;

const std::filesystem::path kSource(NONHOLO_SOURCE_DIR);

json ReadJson(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  ParseResult parsed = ParseJsonLimited(text.str());
  EXPECT_TRUE(parsed.value) << path << ": " << parsed.error;
  return parsed.value.value_or(json());
}

/// Expects `actual` to have the shape of `expected` with every number within 1e-10 relative.
void ExpectClose(const json& actual, const json& expected, const std::string& where) {
  if (expected.is_number()) {
    ASSERT_TRUE(actual.is_number()) << where << ": " << actual;
    const double a = actual.get<double>(), e = expected.get<double>();
    EXPECT_LE(std::abs(a - e), 1e-10 * std::abs(e)) << where << ": " << a << " vs " << e;
  } else if (expected.is_object()) {
    ASSERT_TRUE(actual.is_object()) << where;
    ASSERT_EQ(actual.size(), expected.size()) << where << ": " << actual;
    for (const auto& [key, value] : expected.items()) {
      ASSERT_TRUE(actual.contains(key)) << where << "/" << key;
      ExpectClose(actual[key], value, where + "/" + key);
    }
  } else if (expected.is_array()) {
    ASSERT_TRUE(actual.is_array()) << where;
    ASSERT_EQ(actual.size(), expected.size()) << where;
    for (std::size_t i = 0; i < expected.size(); ++i) {
      ExpectClose(actual[i], expected[i], where + "/" + std::to_string(i));
    }
  } else {
    EXPECT_EQ(actual, expected) << where;
  }
}

/// The golden file's runs of one case, as the engine computes them now.
json RecordRuns(Scenario& s) {
  json runs = json::array();
  for (std::size_t i = 0; i < s.controllers.size(); ++i) {
    const RunResult r = Simulate(s, i, RunOptions{});
    runs.push_back({{"controller", ControllerType(s.controllers[i])},
                    {"metrics", EncodeMetrics(r.metrics)},
                    {"rhs_evals", r.stats.rhs_evals},
                    {"steps", r.stats.steps},
                    {"t_norm", r.assumptions.t_norm}});
  }
  return runs;
}

/// Runs every golden case; with `record_series` false the metrics must not change either.
void CheckGolden(bool record_series) {
  const std::filesystem::path golden_path = kSource / "tests/server/preset_metrics.golden.json";
  json golden = ReadJson(golden_path);
  ASSERT_GE(golden.at("cases").size(), 8u);
  const bool record = std::getenv("NONHOLO_RECORD_PRESET_METRICS") != nullptr;
  const PresetFiles plants((kSource / "data/plants").string());
  for (json& c : golden.at("cases")) {
    DecodeResult decoded =
        DecodeScenario(ReadJson(kSource / "data/presets" / c.at("preset")), plants);
    ASSERT_TRUE(decoded.issues.empty()) << c.at("preset");
    Scenario& s = decoded.scenario;
    s.simulation.integrator = c.at("integrator");
    s.simulation.dt = 1e-4;
    if (record && c.at("runs").empty()) c["runs"] = RecordRuns(s);
    const json& runs = c.at("runs");
    ASSERT_EQ(runs.size(), s.controllers.size());
    for (std::size_t i = 0; i < runs.size(); ++i) {
      const std::string where = c.at("preset").get<std::string>() + " " +
                                c.at("integrator").get<std::string>() + " " +
                                runs[i].at("controller").get<std::string>();
      RunOptions options;
      options.record_series = record_series;
      const RunResult r = Simulate(s, i, options);
      ASSERT_EQ(r.status, RunStatus::kSucceeded) << where << ": " << r.message;
      EXPECT_EQ(r.stats.rhs_evals, runs[i].at("rhs_evals").get<long>()) << where;
      EXPECT_EQ(r.stats.steps, runs[i].at("steps").get<long>()) << where;
      ExpectClose(EncodeMetrics(r.metrics), runs[i].at("metrics"), where + " metrics");
      ExpectClose(json(r.assumptions.t_norm), runs[i].at("t_norm"), where + " t_norm");
      EXPECT_EQ(r.series.rows(), record_series ? r.metrics.samples / 10 + 1 : 0u) << where;
    }
  }
  if (record) std::ofstream(golden_path) << golden.dump(1) << '\n';
}

TEST(PresetMetrics, StayWithin1e10OfTheRecordedValues) { CheckGolden(true); }

TEST(PresetMetrics, AreTheSameWithoutTheSeries) { CheckGolden(false); }

}  // namespace
}  // namespace nonholo
