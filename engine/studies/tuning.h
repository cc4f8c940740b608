#pragma once
/// @file tuning.h
/// Design "optimize" (Optimization in engine/study.h): every controller of the base is tuned,
/// independently, over its own tuned fields (SearchRange parameters /controllers/i/...) by the
/// same NLopt algorithm, evaluation budget, seed and objective, so that a comparison of the tuned
/// controllers is fair.
///
/// Evaluation e of controller c at gains x: controller c runs on every inner plant j (the
/// non-controller parameters as a study of their own, InnerStudy; the base alone without them)
/// with its tuned fields at x, and
///   J(x) = A_j( sum_t w_t m_t(x, j) ),   A = mean, p90 (NumPy's linear quantile) or max,
/// a failed run (diverged, step budget, ...) counting J_j = +infinity, so a mean or max over a
/// failure is HUGE_VAL, an infinitely bad evaluation the optimiser survives.
///
/// Determinism and resume: the optimiser runs in the unit box u in [0, 1]^n, x_i = min_i +
/// u_i (max_i - min_i) (scale "linear") or x_i = exp(ln min_i + u_i (ln max_i - ln min_i))
/// ("log"), from the base's gains (clamped into the box), with NLopt's generator seeded by
/// nlopt::srand(seed + restart). Given the same objective values it visits the same points, so
/// a tuning resumes by running it again from the start and answering the evaluations stored
/// already from their stored objectives: the same trajectory, the budget used exactly.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "engine/simulation/simulation.h"
#include "engine/studies/sample_rows.h"
#include "engine/studies/study.h"

namespace nonholo {

/// The tuned fields of controller c: indices into study.parameters, in list order.
std::vector<std::size_t> TunedParameters(const Study& study, std::size_t controller);

/// The gain x_i of unit coordinate u in [0, 1] (see the file comment).
double FromUnit(const SearchRange& range, double u);
/// The unit coordinate of gain x, clamped to [0, 1].
double ToUnit(const SearchRange& range, double x);

/// What Tune asks its caller for evaluation e (0-based) at `gains` (one per tuned field):
/// J, or nullopt to stop the tuning here (cancelled).
using TuningEvaluator =
    std::function<std::optional<double>(std::uint64_t e, std::span<const double> gains)>;

/// Where a tuning got to.
struct TuningTrace {
  std::uint64_t evaluations = 0;      ///< evaluations done: the known ones and the new ones
  std::uint64_t new_evaluations = 0;  ///< of which evaluate answered
  int restarts = 0;                   ///< times the algorithm stopped early and was restarted
  std::vector<double> best_gains;     ///< the gains of the lowest J so far (the start if none)
  double best = HUGE_VAL;             ///< the lowest J so far
  std::optional<std::uint64_t> best_evaluation;  ///< the evaluation that gave it
};

/// Runs the tuning of controller c of a valid "optimize" study from the start. Evaluation
/// e < known.size() is answered by known[e] without calling `evaluate`; later ones by
/// `evaluate`, at most max_new of them. A J that is not finite counts as HUGE_VAL. When the
/// algorithm ends before the budget (its tolerance, 1e-6 of the box, reached or its model
/// broken by a failed evaluation), it restarts from the best point so far with seed + restart:
/// exactly `evaluations` evaluations make a finished tuning. Returns where it stopped: the
/// budget, max_new or a nullopt of `evaluate`.
TuningTrace Tune(const Study& study, std::size_t controller, std::span<const double> known,
                 std::uint64_t max_new, const TuningEvaluator& evaluate);

/// The simulations behind J. Immutable: one problem serves any number of threads.
class TuningProblem {
 public:
  /// `study`: a valid "optimize" study (ValidateStudy).
  explicit TuningProblem(Study study);

  const Study& study() const { return study_; }
  /// The inner plants: the inner study's samples, 1 (the base) without them.
  std::uint64_t plants() const { return inner_ ? inner_->size() : 1; }
  /// The base's gains of controller c's tuned fields (the optimiser's start, before clamping).
  std::vector<double> StartGains(std::size_t controller) const;
  /// `scenario` with controller c's tuned fields set to `gains`.
  Scenario WithGains(Scenario scenario, std::size_t controller,
                     std::span<const double> gains) const;
  /// J of a row's metrics: sum_t w_t m_t, +infinity when the run did not succeed or the sum is
  /// not finite.
  double RunObjective(const SampleRow& run) const;

  /// Evaluation e of controller c: the row of sample e (its parameter values: the gains in the
  /// tuned fields, the base's values elsewhere), status failed when J is not finite (the
  /// first failed run's reason, message and t_reached), metrics and t_norm aggregated over the
  /// plants as J is (A of each metric over the runs), assumption2 whether it held on every
  /// plant, rhs_evals and wall_time summed, objective = J. A cancelled run gives a row with
  /// status kCancelled at once.
  SampleRow Evaluate(std::size_t controller, std::uint64_t e, std::span<const double> gains,
                     const RunOptions& options = {}) const;

 private:
  double Aggregate(std::vector<double> values) const;

  Study study_;
  std::vector<double> base_values_;  ///< per parameter, the base's value
  std::optional<StudyExpansion> inner_;
  std::vector<std::vector<std::size_t>> tuned_;        ///< per controller
  std::vector<std::pair<std::size_t, double>> terms_;  ///< (metric index, weight)
};

}  // namespace nonholo
