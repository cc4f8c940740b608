// Design "optimize": NLopt over the tuned fields of each controller, replayable from stored J.
#include "engine/studies/tuning.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <nlopt.hpp>
#include <stdexcept>
#include <string>

#include "engine/scenario/scenario_fields.h"
#include "engine/studies/estimators.h"

namespace nonholo {

namespace {

nlopt::algorithm AlgorithmOf(const std::string& name) {
  if (name == "bobyqa") return nlopt::LN_BOBYQA;
  if (name == "sbplx") return nlopt::LN_SBPLX;
  if (name == "neldermead") return nlopt::LN_NELDERMEAD;
  if (name == "cobyla") return nlopt::LN_COBYLA;
  if (name == "crs2") return nlopt::GN_CRS2_LM;
  if (name == "isres") return nlopt::GN_ISRES;
  if (name == "direct_l") return nlopt::GN_DIRECT_L;
  throw std::invalid_argument("unknown tuning algorithm '" + name + "'");
}

using UnitObjective = std::function<double(const std::vector<double>&)>;

/// NLopt's objective: the UnitObjective behind `data`. NLopt's C++ wrapper turns an exception
/// thrown here into the end of the run (nlopt::forced_stop ends it as forced).
double CallObjective(const std::vector<double>& u, std::vector<double>&, void* data) {
  return (*static_cast<const UnitObjective*>(data))(u);
}

/// Step of the local algorithms' first simplex or trust region, in the unit box.
constexpr double kInitialStep = 0.1;
/// Tolerance on the point, in the unit box: below it a local algorithm has converged.
constexpr double kUnitTolerance = 1e-6;

}  // namespace

std::vector<std::size_t> TunedParameters(const Study& study, std::size_t controller) {
  const std::string prefix = "/controllers/" + std::to_string(controller) + "/";
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < study.parameters.size(); ++i) {
    if (study.parameters[i].pointer.starts_with(prefix)) out.push_back(i);
  }
  return out;
}

double FromUnit(const SearchRange& r, double u) {
  u = std::clamp(u, 0.0, 1.0);
  if (!r.log) return std::clamp(r.min + u * (r.max - r.min), r.min, r.max);
  const double a = std::log(r.min);
  return std::clamp(std::exp(a + u * (std::log(r.max) - a)), r.min, r.max);
}

double ToUnit(const SearchRange& r, double x) {
  const double u = r.log ? (std::log(x) - std::log(r.min)) / (std::log(r.max) - std::log(r.min))
                         : (x - r.min) / (r.max - r.min);
  return std::isfinite(u) ? std::clamp(u, 0.0, 1.0) : 0.0;
}

TuningTrace Tune(const Study& study, std::size_t controller, std::span<const double> known,
                 std::uint64_t max_new, const TuningEvaluator& evaluate) {
  const Optimization& o = study.design.optimize;
  const auto budget = static_cast<std::uint64_t>(o.evaluations);
  const std::vector<std::size_t> tuned = TunedParameters(study, controller);
  const std::size_t n = tuned.size();
  if (n == 0)
    throw std::invalid_argument("controller " + std::to_string(controller) + " has no tuned field");
  std::vector<SearchRange> ranges;
  std::vector<double> start;
  Scenario probe = study.base;
  for (std::size_t i : tuned) {
    ranges.push_back(std::get<SearchRange>(study.parameters[i].values));
    start.push_back(ToUnit(ranges.back(), GetNumericField(probe, study.parameters[i].pointer)));
  }
  const auto gains_of = [&](const std::vector<double>& u) {
    std::vector<double> x(n);
    for (std::size_t i = 0; i < n; ++i) x[i] = FromUnit(ranges[i], u[i]);
    return x;
  };

  TuningTrace trace;
  std::vector<double> best_u = start;
  bool stopped = false;
  std::exception_ptr error;  // what evaluate threw, rethrown after NLopt returns
  const UnitObjective objective = [&](const std::vector<double>& u) {
    const std::uint64_t e = trace.evaluations;
    if (e >= budget || stopped) throw nlopt::forced_stop();
    const std::vector<double> x = gains_of(u);
    double j = 0.0;
    if (e < known.size()) {
      j = known[e];
    } else {
      std::optional<double> answer;
      if (trace.new_evaluations < max_new) {
        try {
          answer = evaluate(e, x);
        } catch (...) {
          error = std::current_exception();
        }
      }
      if (!answer) {
        stopped = true;
        throw nlopt::forced_stop();
      }
      ++trace.new_evaluations;
      j = *answer;
    }
    if (!(j < HUGE_VAL)) j = HUGE_VAL;  // +inf and NaN alike
    ++trace.evaluations;
    if (j < trace.best) {
      trace.best = j;
      trace.best_evaluation = e;
      best_u = u;
    }
    return j;
  };

  while (trace.evaluations < budget && !stopped) {
    nlopt::opt opt(AlgorithmOf(o.algorithm), static_cast<unsigned>(n));
    opt.set_lower_bounds(std::vector<double>(n, 0.0));
    opt.set_upper_bounds(std::vector<double>(n, 1.0));
    opt.set_maxeval(static_cast<int>(budget - trace.evaluations));
    opt.set_xtol_abs(kUnitTolerance);
    opt.set_initial_step(kInitialStep);
    opt.set_min_objective(CallObjective, const_cast<UnitObjective*>(&objective));
    nlopt::srand(study.design.seed + static_cast<unsigned long>(trace.restarts));
    std::vector<double> u = trace.evaluations == 0 ? start : best_u;
    const std::uint64_t before = trace.evaluations;
    double value = 0.0;
    try {
      opt.optimize(u, value);
    } catch (const nlopt::forced_stop&) {
    } catch (const nlopt::roundoff_limited&) {
    } catch (const std::runtime_error&) {  // "nlopt failure": e.g. a model broken by HUGE_VAL
    }
    if (error) std::rethrow_exception(error);
    if (trace.evaluations == before) break;  // NLopt evaluates its start: cannot loop idle
    if (trace.evaluations < budget && !stopped) ++trace.restarts;
  }
  trace.best_gains = gains_of(best_u);
  return trace;
}

// ---------------------------------------------------------------------------------------------
// The problem.

TuningProblem::TuningProblem(Study study) : study_(std::move(study)) {
  Scenario probe = study_.base;
  for (const Parameter& p : study_.parameters) {
    base_values_.push_back(GetNumericField(probe, p.pointer));
  }
  Study inner = InnerStudy(study_);
  if (!inner.parameters.empty()) inner_.emplace(std::move(inner), StudyLimits{UINT64_MAX - 1});
  for (std::size_t c = 0; c < study_.base.controllers.size(); ++c) {
    tuned_.push_back(TunedParameters(study_, c));
  }
  for (const ObjectiveTerm& t : study_.design.optimize.objective) {
    const std::optional<std::size_t> m = FindSampleMetric(t.metric);
    if (!m) throw std::invalid_argument("unknown objective metric '" + t.metric + "'");
    terms_.emplace_back(*m, t.weight);
  }
}

std::vector<double> TuningProblem::StartGains(std::size_t controller) const {
  std::vector<double> out;
  for (std::size_t i : tuned_.at(controller)) out.push_back(base_values_[i]);
  return out;
}

Scenario TuningProblem::WithGains(Scenario scenario, std::size_t controller,
                                  std::span<const double> gains) const {
  const std::vector<std::size_t>& tuned = tuned_.at(controller);
  for (std::size_t i = 0; i < tuned.size(); ++i) {
    SetNumericField(scenario, study_.parameters[tuned[i]].pointer, gains[i]);
  }
  return scenario;
}

double TuningProblem::RunObjective(const SampleRow& run) const {
  if (run.status != RunStatus::kSucceeded) return HUGE_VAL;
  double j = 0.0;
  for (const auto& [m, w] : terms_) j += w * run.metrics[m];
  return std::isfinite(j) ? j : HUGE_VAL;
}

double TuningProblem::Aggregate(std::vector<double> values) const {
  const std::string& a = study_.design.optimize.aggregate;
  if (a == "max") return *std::max_element(values.begin(), values.end());
  if (a == "p90") {
    std::sort(values.begin(), values.end());
    return Quantile(values, 0.9);
  }
  double sum = 0.0;
  for (double v : values) sum += v;
  return sum / static_cast<double>(values.size());
}

SampleRow TuningProblem::Evaluate(std::size_t controller, std::uint64_t e,
                                  std::span<const double> gains, const RunOptions& options) const {
  RunOptions quiet = options;
  quiet.record_series = false;
  quiet.progress = nullptr;
  Sample sample;
  sample.index = e;
  sample.numbers = base_values_;
  const std::vector<std::size_t>& tuned = tuned_.at(controller);
  for (std::size_t i = 0; i < tuned.size(); ++i) sample.numbers[tuned[i]] = gains[i];
  sample.values = sample.numbers;

  std::vector<SampleRow> runs;
  for (std::uint64_t j = 0; j < plants(); ++j) {
    Scenario plant = inner_ ? inner_->Materialize(inner_->Expand(j)) : study_.base;
    SampleRow run =
        MakeSampleRow(sample, controller,
                      Simulate(WithGains(std::move(plant), controller, gains), controller, quiet));
    if (run.status == RunStatus::kCancelled) return run;
    runs.push_back(std::move(run));
  }

  SampleRow row = runs.front();
  std::vector<double> objectives;
  for (const SampleRow& run : runs) objectives.push_back(RunObjective(run));
  row.objective = Aggregate(objectives);
  if (!(*row.objective < HUGE_VAL)) row.objective = HUGE_VAL;
  const auto failed = std::find_if(runs.begin(), runs.end(), [](const SampleRow& r) {
    return r.status != RunStatus::kSucceeded;
  });
  row.status = *row.objective < HUGE_VAL ? RunStatus::kSucceeded : RunStatus::kFailed;
  row.reason = FailureReason::kNone;
  row.message.clear();
  if (failed != runs.end() && row.status == RunStatus::kFailed) {
    row.reason = failed->reason;
    row.message = failed->message;
    row.t_reached = failed->t_reached;
  }
  std::vector<double> values(runs.size());
  for (std::size_t m = 0; m < kSampleMetricCount; ++m) {
    for (std::size_t j = 0; j < runs.size(); ++j) values[j] = runs[j].metrics[m];
    row.metrics[m] = Aggregate(values);
  }
  for (std::size_t j = 0; j < runs.size(); ++j) values[j] = runs[j].t_norm;
  row.t_norm = Aggregate(values);
  row.rhs_evals = 0;
  row.wall_time = 0.0;
  for (const SampleRow& run : runs) {
    row.rhs_evals += run.rhs_evals;
    row.wall_time += run.wall_time;
    if (run.assumption2) row.assumption2 = *row.assumption2 && *run.assumption2;
  }
  return row;
}

}  // namespace nonholo
