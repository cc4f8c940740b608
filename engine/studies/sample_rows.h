#pragma once
/// @file sample_rows.h
/// What a study keeps of each run: a sample row (scalars, no series) with the scalar metrics in
/// a fixed order, and the run of one sample's controllers that makes its rows.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/simulation/simulation.h"
#include "engine/studies/study.h"

namespace nonholo {

/// Number of scalar metrics of a sample row.
inline constexpr std::size_t kSampleMetricCount = 22;

/// One scalar metric of a sample row.
struct SampleMetric {
  std::string_view name;  ///< e.g. "e_q.table_norm", "tau.settling_time", "effort"
  std::string_view unit;  ///< e.g. "m, rad" (the units of the signal's components), "s"
};

/// The scalar metrics in their fixed order (SPEC section 5): for each signal e_q, e_u, tau (in
/// that order) "table_norm", "l2", "rms", "max", "final", "settling_time", "ultimate_bound"
/// (named "<signal>.<metric>"), then "effort" (integral |tau|^2 dt).
std::span<const SampleMetric, kSampleMetricCount> SampleMetrics();

/// Index of a metric by name in SampleMetrics(), or nullopt.
std::optional<std::size_t> FindSampleMetric(std::string_view name);

/// The scalars of a run's metrics in SampleMetrics() order. A signal that never settles has
/// settling time +infinity (longer than any settled one).
std::array<double, kSampleMetricCount> ScalarMetrics(const Metrics& m);

/// What a study keeps of one run: one controller on one sample.
struct SampleRow {
  std::uint64_t sample = 0;     ///< the sample index k
  std::size_t controller = 0;   ///< index of the controller in the base's controllers
  std::vector<double> numbers;  ///< the sample's parameter numbers x (Sample::numbers)
  std::vector<double> values;   ///< the values set in its scenario (Sample::values)
  RunStatus status = RunStatus::kSucceeded;
  FailureReason reason = FailureReason::kNone;
  std::string message;                               ///< why it failed; empty on success
  double t_reached = 0.0;                            ///< last simulated time (s)
  std::array<double, kSampleMetricCount> metrics{};  ///< ScalarMetrics (over [0, t_reached])
  double t_norm = 0.0;  ///< |T| = |Bbar Bhat^-1 - I| (max over the run)
  /// |T| <= Tbar (Assumption 2); nullopt for a controller without Tbar.
  std::optional<bool> assumption2;
  long rhs_evals = 0;      ///< right-hand-side evaluations
  double wall_time = 0.0;  ///< wall-clock time of the run (s)
  /// Design "optimize": J of this evaluation (HUGE_VAL when it failed); nullopt otherwise.
  std::optional<double> objective;
};

/// The row of controller `controller`'s run `result` on `sample`.
SampleRow MakeSampleRow(const Sample& sample, std::size_t controller, const RunResult& result);

/// Runs every controller of the base on sample k (Simulate on its materialized scenario, one
/// controller after the other, recording no series whatever `options` say) and returns their
/// rows in controller order. A cancelled run gives a row with status kCancelled (and the next
/// controllers are cancelled at once).
std::vector<SampleRow> RunSample(const StudyExpansion& expansion, std::uint64_t k,
                                 const RunOptions& options = {});
}  // namespace nonholo
