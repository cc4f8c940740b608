#pragma once
/// @file simulation.h
/// Running one controller of a scenario: the run API (progress, cancellation, budgets), the
/// recorded series and the result with metrics and the assumption report.

#include <atomic>
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/scenario/scenario.h"
#include "engine/simulation/metrics.h"
#include "engine/simulation/registry.h"

namespace nonholo {

/// How a run ended.
enum class RunStatus { kSucceeded, kFailed, kCancelled };

/// Why a run failed (kNone unless status is kFailed).
/// kDiverged: the state became non-finite or left the state bound; kStepBudget: more
/// right-hand-side evaluations than allowed; kWallTime: the wall-clock budget ran out;
/// kStepSize: the adaptive step-size control found no acceptable step, or a step no longer
/// advances the time; kDomain: a value the plant declares as a domain left its [min, max].
enum class FailureReason { kNone, kDiverged, kStepBudget, kWallTime, kStepSize, kDomain };

/// Stable machine names: "succeeded", "failed", "cancelled"; "", "diverged", "step_budget",
/// "wall_time", "step_size", "domain".
std::string ToString(RunStatus s);
std::string ToString(FailureReason r);

/// Columnar time series on a uniform grid t_k = k / rate. Column 0 is "t" (s).
struct Series {
  double rate = 0.0;                         ///< samples per simulated second (Hz)
  std::vector<std::string> names;            ///< column names, e.g. "t", "e_q.x", "tau.r"
  std::vector<std::string> units;            ///< unit of each column, e.g. "s", "m", "N m"
  std::vector<std::vector<double>> columns;  ///< columns[c][k]
  std::size_t rows() const { return columns.empty() ? 0 : columns[0].size(); }
};

/// Counters and timings of one run.
struct RunStats {
  long rhs_evals = 0;       ///< right-hand-side evaluations (all integrator stages)
  long steps = 0;           ///< accepted integrator steps
  long rejected_steps = 0;  ///< rejected dopri5 steps
  double wall_time = 0.0;   ///< wall-clock time of the run (s)
};

/// The result of one run. On failure or cancellation the series and metrics cover [0, t_reached].
struct RunResult {
  RunStatus status = RunStatus::kSucceeded;
  FailureReason reason = FailureReason::kNone;
  std::string message;     ///< human-readable reason (empty on success)
  double t_reached = 0.0;  ///< last simulated time that was recorded (s)
  Series series;
  Metrics metrics;
  AssumptionReport assumptions;
  RunStats stats;
};

/// Hooks and choices a caller gives a run; all are optional.
struct RunOptions {
  /// Set to true (from any thread) to stop the run; it ends as kCancelled within one grid step.
  const std::atomic<bool>* cancel = nullptr;
  /// Called with the fraction of simulated time done, in [0, 1], at least every 1 % of the
  /// horizon and at most every record-grid sample; runs on the simulating thread.
  std::function<void(double)> progress;
  /// Whether to keep the series (RunResult::series). Without it the run computes the same
  /// metrics and assumption report and leaves the series empty (no rate, names or units).
  bool record_series = true;
  /// With record_series, called on the simulating thread with the series each time its row
  /// count reaches a multiple of series_block_rows (> 0), so that a caller can process the rows
  /// so far while the run goes on.
  std::size_t series_block_rows = 0;
  std::function<void(const Series&)> on_series_block;
  /// Whether to integrate the closed loop compiled for the scenario's plant and controller types
  /// (see VisitClosedLoop); false runs the same equations through the general Plant and
  /// Controller interfaces, slower, with the same numbers up to round-off.
  bool compiled = true;
};

/// Simulates controller `controller_index` of a valid scenario (see Validate) from t = 0 to
/// simulation.duration. Throws std::invalid_argument for an invalid scenario; numerical failure
/// is reported in the result, never thrown.
RunResult Simulate(const Scenario& scenario, std::size_t controller_index,
                   const RunOptions& options = {});

/// Simulates controller `controller_index` of a scenario on the given plant models, through the
/// general interfaces: the scenario's plant and nominal sections are not read, everything else
/// must be valid for models.plant (see Validate(scenario, plant)); the reference velocities are
/// `profiles` (r entries, null: 0) instead of reference.velocities. Throws std::invalid_argument
/// for an invalid scenario; numerical failure is reported in the result, never thrown.
RunResult Simulate(const Scenario& scenario, std::size_t controller_index,
                   const PlantModels& models,
                   std::vector<std::unique_ptr<VelocityProfile>> profiles,
                   const RunOptions& options = {});

}  // namespace nonholo
