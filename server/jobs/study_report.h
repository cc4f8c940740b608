#pragma once
/// @file study_report.h
/// What the study page shows of a study's stored rows: the engine's statistics with the thinned
/// ECDFs and the |T| = Tbar boundary (computed by the study service, encoded by study_json).

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "engine/studies/sensitivity.h"
#include "engine/studies/study_statistics.h"

namespace nonholo {

/// The empirical CDF of one metric of one controller, thinned: points (x_i, p_i) with p_i the
/// fraction of the controller's runs (that ran) whose value is <= x_i.
struct Ecdf {
  std::vector<double> x;
  std::vector<double> p;
};

/// Most points of a thinned ECDF.
inline constexpr std::size_t kEcdfPoints = 200;

/// Most evaluations of a tuning's convergence series that the study page gets.
inline constexpr std::size_t kConvergencePoints = 2000;

/// The tuning of one controller (design "optimize") from its stored evaluations.
struct TuningSeries {
  std::vector<std::size_t> parameters;  ///< its tuned fields (indices into the parameters)
  std::vector<double> start_gains;      ///< the base's gains of those fields
  /// The convergence, at most kConvergencePoints evaluations of it: evaluation[i] an evaluation
  /// number, objective[i] its J (HUGE_VAL: failed), best_so_far[i] the min of J over the
  /// evaluations 0..evaluation[i]. Every evaluation while there are at most that many; beyond,
  /// of each run of consecutive evaluations those of the lowest and of the highest J.
  std::vector<std::uint64_t> evaluation;
  std::vector<double> objective;
  std::vector<double> best_so_far;
  std::uint64_t evaluations = 0;   ///< the evaluations stored, all of them
  std::vector<double> best_gains;  ///< the gains of the lowest J (empty: none stored)
  double best_objective = HUGE_VAL;
  std::optional<std::uint64_t> best_evaluation;
};

/// The statistics of a study's stored rows, with what the study page draws.
struct StudyReport {
  std::int64_t samples_done = 0;  ///< the rows of this many samples went in
  StudyStatistics statistics;
  /// ecdf[c][m]: controller c, metric statistics.metrics[m]. Its points are the finite values
  /// of the succeeded runs; every run that ran counts in the fractions, so the curve ends at the
  /// fraction of runs that succeeded with a finite value (failed runs and settling times never
  /// reached are worse than any point).
  std::vector<std::vector<Ecdf>> ecdf;
  /// For a grid of two parameters and a controller with Tbar (not varied): the points where
  /// |T| = Tbar, interpolated linearly between neighbouring grid points along each axis, in
  /// the axes' numbers; empty otherwise.
  std::vector<std::array<double, 2>> tbar_boundary;
  /// Design "optimize": per controller, its tuning so far.
  std::vector<TuningSeries> tuning;
  /// Design "sobol_indices": sobol[c][m], controller c, metric statistics.metrics[m]
  /// (StudySobolIndices); empty for another design.
  std::vector<std::vector<std::optional<SobolIndices>>> sobol;
};

}  // namespace nonholo
