#pragma once
/// @file study_statistics.h
/// The statistics of SPEC section 8.1 aggregated from a study's sample rows (sample_rows.h) with
/// the generic estimators (estimators.h): per controller, per pair of controllers and per grid
/// point. Failed runs are never dropped: they count in the failure rates and lose every paired
/// comparison against a run that succeeded.

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "engine/simulation/simulation.h"
#include "engine/studies/estimators.h"
#include "engine/studies/sample_rows.h"
#include "engine/studies/study.h"

namespace nonholo {

/// One metric over the succeeded runs of one controller. Every optional is empty when n = 0.
struct MetricSummary {
  std::size_t n = 0;  ///< succeeded runs
  /// Of those, the runs whose value is +infinity: a settling time never reached within T (the
  /// run did not settle; it is data, not a missing value).
  std::size_t n_infinite = 0;
  std::optional<double> mean;  ///< +infinity when a value is (a settling time never reached)
  std::optional<Interval> mean_interval;                      ///< MeanInterval
  std::optional<double> min, p5, p25, median, p75, p95, max;  ///< Quantile at 0, .05, ..., 1
  std::optional<std::uint64_t> argmin;  ///< sample of the min (the lowest k among equal ones)
  std::optional<std::uint64_t> argmax;  ///< sample of the max (the lowest k among equal ones)
};

/// Everything about one controller.
struct ControllerStatistics {
  std::size_t n = 0;  ///< runs that ran: succeeded + failed
  std::size_t n_succeeded = 0;
  std::size_t n_failed = 0;
  std::size_t n_cancelled = 0;  ///< rows of cancelled runs: not counted in n
  /// Failed runs by reason (reasons with at least one run, in FailureReason order).
  std::vector<std::pair<FailureReason, std::size_t>> failed_by_reason;
  Proportion failure_rate;             ///< n_failed of n
  std::vector<MetricSummary> metrics;  ///< per metric of StudyStatistics::metrics
  /// Runs (that ran) with |T| <= Tbar of those with a Tbar; nullopt for a controller with none.
  std::optional<Proportion> assumption2;
  /// spearman[p][m]: Spearman's correlation, over succeeded runs, between parameter p's
  /// numbers x and metric m.
  std::vector<std::vector<std::optional<double>>> spearman;
};

/// Controller a against controller b on one metric J, over the samples where both ran.
struct PairedMetric {
  std::size_t n = 0;       ///< samples where both ran
  std::size_t wins = 0;    ///< J_a < J_b, or a succeeded and b failed
  std::size_t losses = 0;  ///< J_a > J_b, or a failed and b succeeded
  /// Both failed, or J_a = J_b (both succeeded): neither is better, so ties are left out of the
  /// win rate.
  std::size_t ties = 0;
  Proportion win_rate;      ///< wins of wins + losses: P(a beats b) with Wilson's interval
  std::size_t n_ratio = 0;  ///< samples where both succeeded and J_a / J_b is defined
  std::optional<double> median_ratio;  ///< median of J_a / J_b (0/0 and inf/inf left out)
};

/// Counts one sample into `pm`: run a (succeeded: `a_ok`, metric value `ja`) against run b, both
/// of which ran. Both succeeded: a win when J_a < J_b, a loss when J_a > J_b, else a tie, and
/// J_a / J_b goes into `ratios` unless it is NaN (0/0, inf/inf); one failed: it loses; both
/// failed: a tie.
void CountPair(bool a_ok, double ja, bool b_ok, double jb, PairedMetric& pm,
               std::vector<double>& ratios);

/// Completes the counts of CountPair: win_rate = wins of wins + losses with Wilson's interval,
/// n_ratio and median_ratio of `ratios` (reordered).
void FinishPair(PairedMetric& pm, std::vector<double>& ratios);

/// Controllers a < b compared on every metric.
struct PairStatistics {
  std::size_t a = 0;
  std::size_t b = 0;
  std::vector<PairedMetric> metrics;  ///< per metric of StudyStatistics::metrics
};

/// One grid point of one controller.
struct GridCell {
  std::size_t n = 0;  ///< runs that ran at this point (1 for a grid design)
  std::size_t n_failed = 0;
  /// Per metric, the median over the succeeded runs at this point (the value itself in a grid
  /// design); nullopt when none succeeded.
  std::vector<std::optional<double>> median;
};

/// J per grid point, for a study whose list-valued parameters are one or two.
struct GridTable {
  std::vector<std::size_t> parameters;       ///< the list-valued parameters, the first slowest
  std::vector<std::vector<double>> axes;     ///< their lists
  std::vector<std::vector<GridCell>> cells;  ///< cells[c][g], g = i_0 n_1 + i_1
};

/// The statistics of a study.
struct StudyStatistics {
  std::vector<std::size_t> metrics;               ///< indices into SampleMetrics() summarised
  std::size_t samples = 0;                        ///< samples added
  std::vector<ControllerStatistics> controllers;  ///< per controller of the base
  std::vector<PairStatistics> pairs;              ///< every pair a < b of controllers
  std::optional<GridTable> grid;  ///< when the study has one or two list-valued parameters
};

/// Accumulates sample rows one sample at a time and computes the statistics. Counts and paired
/// wins are streamed; quantiles, medians and ranks need the values, so it keeps, per succeeded
/// run, its sample index and its selected metrics and parameter numbers (8 bytes each), and per
/// pair of controllers and selected metric the ratios J_a / J_b (8 bytes a sample).
class StudyStatisticsBuilder {
 public:
  /// For the samples of `expansion` (it must outlive the builder). `metrics` selects what to
  /// summarise (indices into SampleMetrics()); empty: all of them.
  explicit StudyStatisticsBuilder(const StudyExpansion& expansion,
                                  std::vector<std::size_t> metrics = {});

  /// Adds the rows of one sample: rows of one sample index, at most one per controller (a
  /// controller with no row, or a cancelled one, did not run), each sample once. Throws
  /// std::invalid_argument otherwise, or for a sample or controller out of range.
  void Add(std::span<const SampleRow> rows);

  /// The statistics of the rows added so far.
  StudyStatistics Finish() const;

 private:
  /// What is kept of one controller's runs.
  struct Runs {
    std::size_t succeeded = 0;
    std::size_t cancelled = 0;
    std::map<FailureReason, std::size_t> failed;  ///< by reason
    std::size_t with_tbar = 0;                    ///< runs (that ran) of a controller with a Tbar
    std::size_t holds = 0;                        ///< of those, |T| <= Tbar
    std::vector<std::uint64_t> samples;           ///< succeeded runs' sample indices
    std::vector<std::vector<double>> values;      ///< [metric][run], succeeded runs
    std::vector<std::vector<double>> numbers;     ///< [parameter][run], succeeded runs
    std::vector<std::size_t> point_ran;           ///< per grid point (with a grid table)
    std::vector<std::size_t> point_failed;        ///< per grid point (with a grid table)
  };

  const StudyExpansion& expansion_;
  std::vector<std::size_t> metrics_;
  std::size_t samples_ = 0;
  std::vector<Runs> runs_;
  std::vector<PairedMetric> paired_;         ///< [pair][metric], pairs in (a, b) order
  std::vector<std::vector<double>> ratios_;  ///< [pair * metrics + metric]
  std::vector<bool> added_;                  ///< per sample: added already
};

/// Statistics of rows in any order (grouped by sample here).
StudyStatistics ComputeStatistics(const StudyExpansion& expansion, std::span<const SampleRow> rows,
                                  std::vector<std::size_t> metrics = {});

}  // namespace nonholo
