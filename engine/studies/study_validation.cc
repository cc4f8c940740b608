/// @file study_validation.cc
/// The checks of a study before anything runs (ValidateStudy's three stages: the definition,
/// each parameter alone, every sample) and the warnings of a valid one.
#include <algorithm>
#include <bit>
#include <cmath>

#include "engine/format.h"
#include "engine/scenario/scenario_fields.h"
#include "engine/studies/sample_rows.h"
#include "engine/studies/study.h"
#include "engine/studies/study_distributions.h"

namespace nonholo {

namespace {

template <class T>
bool Contains(const std::vector<T>& list, const T& x) {
  return std::find(list.begin(), list.end(), x) != list.end();
}

/// "/parameters/3"
std::string At(std::size_t i) { return "/parameters/" + std::to_string(i); }

/// a b, or `cap` + 1 when that exceeds `cap` (so a product of counts cannot overflow).
std::uint64_t SaturatingProduct(std::uint64_t a, std::uint64_t b, std::uint64_t cap) {
  if (a == 0 || b == 0) return 0;
  if (a > cap / b) return cap + 1;
  return std::min(a * b, cap + 1);
}

// ---------------------------------------------------------------------------------------------
// Stage 1: the definition.

class Checker {
 public:
  explicit Checker(std::vector<StudyIssue>* issues) : issues_(issues) {}
  void Fail(std::string pointer, std::string message) {
    issues_->push_back({std::move(pointer), std::move(message), std::nullopt, {}});
  }
  bool Finite(const std::string& pointer, double v) {
    if (std::isfinite(v)) return true;
    Fail(pointer, "must be a finite number (got " + FormatNumber(v) + ")");
    return false;
  }
  std::size_t count() const { return issues_->size(); }

 private:
  std::vector<StudyIssue>* issues_;
};

void CheckDistribution(const Distribution& d, const std::string& at, Checker& c) {
  const std::vector<std::string> types = DistributionTypes();
  if (std::find(types.begin(), types.end(), d.type) == types.end()) {
    c.Fail(at + "/type", "unknown distribution '" + d.type + "'; allowed: " + JoinNames(types));
    return;
  }
  const bool normal = d.type == "normal";
  const bool lognormal = d.type == "lognormal";
  struct Entry {
    const char* name;
    const std::optional<double>* value;
    bool taken;
  };
  const Entry entries[] = {{"mean", &d.mean, normal}, {"sd", &d.sd, normal},
                           {"mu", &d.mu, lognormal},  {"sigma", &d.sigma, lognormal},
                           {"min", &d.min, true},     {"max", &d.max, true}};
  std::vector<std::string> taken;
  for (const Entry& e : entries) {
    if (e.taken) taken.emplace_back(e.name);
  }
  const std::size_t before = c.count();
  for (const Entry& e : entries) {
    const std::string pointer = at + "/" + e.name;
    if (e.taken && !e.value->has_value()) {
      const bool bound = e.name == std::string_view("min") || e.name == std::string_view("max");
      c.Fail(pointer, "required for a " + d.type + " distribution" +
                          (bound && (normal || lognormal)
                               ? std::string(" (it is truncated to [min, max]; both are required)")
                               : std::string()) +
                          "; its fields: " + JoinNames(taken));
    } else if (!e.taken && e.value->has_value()) {
      c.Fail(pointer,
             "not a field of a " + d.type + " distribution; its fields: " + JoinNames(taken));
    } else if (e.taken) {
      c.Finite(pointer, **e.value);
    }
  }
  if (c.count() != before) return;
  if (!(*d.min < *d.max)) {
    c.Fail(at + "/min",
           "must be < max (" + FormatNumber(*d.max) + "), got " + FormatNumber(*d.min));
  }
  if (normal && !(*d.sd > 0)) c.Fail(at + "/sd", "must be > 0 (got " + FormatNumber(*d.sd) + ")");
  if (lognormal && !(*d.sigma > 0)) {
    c.Fail(at + "/sigma", "must be > 0 (got " + FormatNumber(*d.sigma) + ")");
  }
  if ((lognormal || d.type == "loguniform") && !(*d.min > 0)) {
    c.Fail(at + "/min",
           "must be > 0 for a " + d.type + " distribution (got " + FormatNumber(*d.min) + ")");
  }
  if (c.count() != before || !(normal || lognormal)) return;
  const double mass = TruncationMass(d);
  if (!(mass >= 1e-12)) {
    c.Fail(at, "the truncation interval [" + FormatNumber(*d.min) + ", " + FormatNumber(*d.max) +
                   "] holds a probability of only " + FormatNumber(mass) +
                   " of the distribution; at least 1e-12 is needed");
  }
}

void CheckList(const Parameter& p, const std::string& at, const StudyLimits& limits, Checker& c) {
  if (const auto* values = std::get_if<std::vector<double>>(&p.values)) {
    if (values->empty()) c.Fail(at + "/values", "must hold at least one value");
    for (std::size_t j = 0; j < values->size(); ++j) {
      c.Finite(at + "/values/" + std::to_string(j), (*values)[j]);
    }
    return;
  }
  const Spacing& s = std::get<Spacing>(p.values);
  const std::string list = at + "/" + std::string(SpacingName(s));
  const bool first = c.Finite(list + "/0", s.first);
  const bool last = c.Finite(list + "/1", s.last);
  if (s.count < 1 || static_cast<std::uint64_t>(s.count) > limits.max_samples) {
    c.Fail(list + "/2", "the count must be in [1, " + std::to_string(limits.max_samples) +
                            "] (got " + std::to_string(s.count) + ")");
  }
  if (!s.geometric) return;
  // Ends <= 0 under "logspace" are most likely NumPy's exponents (logspace(-2, 1, n) is 10^-2
  // to 10^1): refused with both readings rather than read as something else.
  const std::string why =
      s.logspace ? ": logspace [first, last, count] here is geomspace, count values from first "
                   "to last geometrically, not NumPy's logspace from 10^first to 10^last; for "
                   "10^" +
                       FormatNumber(s.first) + " to 10^" + FormatNumber(s.last) +
                       " write geomspace [" + FormatNumber(std::pow(10.0, s.first)) + ", " +
                       FormatNumber(std::pow(10.0, s.last)) + ", " + std::to_string(s.count) + "]"
                 : ": geomspace spaces values geometrically from first to last";
  if (first && !(s.first > 0)) {
    c.Fail(list + "/0", "must be > 0" + why + " (got " + FormatNumber(s.first) + ")");
  }
  if (last && !(s.last > 0)) {
    c.Fail(list + "/1", "must be > 0" + why + " (got " + FormatNumber(s.last) + ")");
  }
}

void CheckPointers(const Study& study, Checker& c) {
  Scenario base = study.base;
  const auto& params = study.parameters;
  for (std::size_t i = 0; i < params.size(); ++i) {
    const NumericLeaf leaf = FindNumericLeaf(base, params[i].pointer);
    if (!leaf.value) {
      c.Fail(At(i) + "/pointer", "must name a numeric field of the base scenario: " + leaf.error);
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (params[j].pointer == params[i].pointer) {
        c.Fail(At(i) + "/pointer", "'" + params[i].pointer + "' is varied already by " + At(j) +
                                       "; a field is varied by one parameter");
        break;
      }
    }
    const std::string& ref = params[i].relative_to;
    if (ref.empty()) continue;
    const NumericLeaf target = FindNumericLeaf(base, ref);
    if (!target.value) {
      c.Fail(At(i) + "/relative_to",
             "must name a numeric field of the base scenario: " + target.error);
      continue;
    }
    for (std::size_t j = i + 1; j < params.size(); ++j) {
      if (params[j].pointer == ref) {
        c.Fail(At(i) + "/relative_to",
               "'" + ref + "' is varied by " + At(j) +
                   ", which comes later; relative_to names this parameter's own pointer (its "
                   "base value), an earlier parameter's or a field that is not varied");
      }
    }
  }
}

/// The inner study's issues pointed into the optimize study: /parameters/j of the inner study
/// is /parameters/outer[j], its design fields the design's inner_* fields.
void AddInnerIssues(std::vector<StudyIssue> inner, const Study& study, Checker& c,
                    std::vector<StudyIssue>* out) {
  std::vector<std::size_t> outer;
  for (std::size_t i = 0; i < study.parameters.size(); ++i) {
    if (!IsControllerPointer(study.parameters[i].pointer)) outer.push_back(i);
  }
  for (StudyIssue& issue : inner) {
    std::string& p = issue.pointer;
    if (p.starts_with("/parameters/")) {
      const std::size_t end = p.find('/', 12);
      const std::size_t j = std::stoul(p.substr(12, end - 12));
      p = At(outer.at(j)) + (end == std::string::npos ? "" : p.substr(end));
    } else if (p == "/design/samples") {
      p = "/design/inner_samples";
    } else if (p == "/design/type") {
      p = "/design/inner";
    }
    if (out) {
      out->push_back(std::move(issue));
    } else {
      c.Fail(std::move(issue.pointer), "inner plants: " + issue.message);
    }
  }
}

/// Stage 1 of ValidateStudy for design "optimize".
void CheckOptimize(const Study& study, const StudyLimits& limits, Checker& c) {
  const Optimization& o = study.design.optimize;
  const std::vector<std::string> algorithms = TuningAlgorithms();
  if (!Contains(algorithms, o.algorithm)) {
    c.Fail("/design/algorithm",
           "unknown algorithm '" + o.algorithm + "'; allowed: " + JoinNames(algorithms));
  }
  if (o.evaluations < 1 || static_cast<std::uint64_t>(o.evaluations) > limits.max_samples) {
    c.Fail("/design/evaluations", "the budget of evaluations per controller must be in [1, " +
                                      std::to_string(limits.max_samples) + "] (got " +
                                      std::to_string(o.evaluations) + ")");
  }
  if (o.objective.empty()) {
    c.Fail("/design/objective",
           "at least one term {\"metric\": NAME, \"weight\": w} is required, e.g. "
           "e_q.table_norm");
  }
  for (std::size_t t = 0; t < o.objective.size(); ++t) {
    const std::string at = "/design/objective/" + std::to_string(t);
    if (!FindSampleMetric(o.objective[t].metric)) {
      c.Fail(at + "/metric", "unknown metric '" + o.objective[t].metric +
                                 "'; allowed: the scalar sample metrics, e.g. e_q.table_norm, "
                                 "tau.table_norm, e_q.ultimate_bound, tau.max, effort");
    }
    c.Finite(at + "/weight", o.objective[t].weight);
  }
  const std::vector<std::string> aggregates = TuningAggregates();
  if (!Contains(aggregates, o.aggregate)) {
    c.Fail("/design/aggregate",
           "unknown aggregate '" + o.aggregate + "'; allowed: " + JoinNames(aggregates));
  }
  if (!IsRandomDesign(o.inner) || o.inner == "sobol_indices") {
    c.Fail("/design/inner",
           "unknown inner design '" + o.inner + "'; allowed: monte_carlo, latin_hypercube, sobol");
  }
  if (o.validation_samples < 1 ||
      static_cast<std::uint64_t>(o.validation_samples) > limits.max_samples) {
    c.Fail("/design/validation_samples", "must be in [1, " + std::to_string(limits.max_samples) +
                                             "] (got " + std::to_string(o.validation_samples) +
                                             ")");
  }
  if (study.design.samples) {
    c.Fail("/design/samples",
           "design 'optimize' takes no samples: its budget is evaluations, its inner plants "
           "inner_samples");
  }
  const auto& params = study.parameters;
  std::vector<bool> tuned(study.base.controllers.size(), false);
  bool any_distribution = false;
  for (std::size_t i = 0; i < params.size(); ++i) {
    const Parameter& p = params[i];
    const auto* range = std::get_if<SearchRange>(&p.values);
    any_distribution = any_distribution || std::holds_alternative<Distribution>(p.values);
    if (!IsControllerPointer(p.pointer)) {
      if (range) {
        c.Fail(At(i) + "/pointer",
               "only controller fields (/controllers/...) are tuned; a field of the plant, "
               "reference or simulation takes values, linspace, geomspace or a distribution "
               "(the inner plants the objective is evaluated on)");
      }
      continue;
    }
    if (!range) {
      c.Fail(At(i),
             "a controller field of design 'optimize' is tuned: give min and max (and "
             "scale \"linear\" or \"log\") instead of values or a distribution");
      continue;
    }
    if (!p.relative_to.empty()) {
      c.Fail(At(i) + "/relative_to", "a tuned field takes no relative_to: min and max are gains");
    }
    const bool finite_min = c.Finite(At(i) + "/min", range->min);
    const bool finite = c.Finite(At(i) + "/max", range->max) && finite_min;
    if (finite && !(range->min < range->max)) {
      c.Fail(At(i) + "/min",
             "must be < max (" + FormatNumber(range->max) + "), got " + FormatNumber(range->min));
    }
    if (finite && range->log && !(range->min > 0)) {
      c.Fail(At(i) + "/min", "must be > 0 on the log scale (got " + FormatNumber(range->min) +
                                 "); use scale \"linear\" for a range that reaches 0");
    }
    const std::size_t controller = std::strtoul(p.pointer.c_str() + 13, nullptr, 10);
    if (controller < tuned.size()) tuned[controller] = true;
  }
  for (std::size_t k = 0; k < tuned.size(); ++k) {
    if (!tuned[k]) {
      c.Fail("/parameters", "controller " + std::to_string(k) + " ('" +
                                study.base.controllers[k].label +
                                "') has no tuned field: every controller is tuned, give at least "
                                "one /controllers/" +
                                std::to_string(k) + "/... with min and max");
    }
  }
  if (o.inner_samples && !any_distribution) {
    c.Fail("/design/inner_samples",
           "the inner plants are drawn only for a plant parameter with a distribution; without "
           "one they are the grid of the lists (or the base alone)");
  }
  if (any_distribution && !o.inner_samples) {
    c.Fail("/design/inner_samples",
           "required with a distribution-valued plant parameter: the "
           "number of inner plants drawn, >= 1");
  }
  if (c.count() > 0) return;  // the base, the pointers or the settings are wrong already
  const Study inner = InnerStudy(study);
  if (!inner.parameters.empty()) AddInnerIssues(DefinitionIssues(inner, limits), study, c, nullptr);
}

/// Stage 1 of ValidateStudy.
void CheckDefinition(const Study& study, const StudyLimits& limits, Checker& c) {
  for (ScenarioIssue& issue : Validate(study.base)) {
    c.Fail("/base" + issue.pointer, std::move(issue.message));
  }
  const Design& design = study.design;
  const std::vector<std::string> designs = DesignTypes();
  const bool known = std::find(designs.begin(), designs.end(), design.type) != designs.end();
  if (!known) {
    c.Fail("/design/type", "unknown design '" + design.type + "'; allowed: " + JoinNames(designs));
  }
  const bool random = known && IsRandomDesign(design.type);
  if (known && !random && design.samples && design.type != "optimize") {
    c.Fail("/design/samples",
           "design 'grid' takes no samples: its samples are the points of the parameters' lists");
  }
  if (random && !design.samples) {
    c.Fail("/design/samples", "required for design '" + design.type +
                                  "': the number of samples (per grid point), >= 1");
  }
  if (random && design.samples && *design.samples < 1) {
    c.Fail("/design/samples", "must be >= 1 (got " + std::to_string(*design.samples) + ")");
  }
  const auto& params = study.parameters;
  if (params.empty()) {
    c.Fail("/parameters", "at least one parameter is required");
    return;
  }
  if (params.size() > kMaxStudyParameters) {
    c.Fail("/parameters", "at most " + std::to_string(kMaxStudyParameters) + " parameters (got " +
                              std::to_string(params.size()) + ")");
    return;
  }
  CheckPointers(study, c);
  if (known && design.type == "optimize") return CheckOptimize(study, limits, c);
  bool any_distribution = false;
  for (std::size_t i = 0; i < params.size(); ++i) {
    if (std::holds_alternative<SearchRange>(params[i].values)) {
      c.Fail(At(i) + "/min",
             "min, max and scale are the search range of a tuned field: only "
             "design 'optimize' takes them; give values, linspace, geomspace or "
             "a distribution");
    } else if (const auto* d = std::get_if<Distribution>(&params[i].values)) {
      any_distribution = true;
      if (known && !random) {
        c.Fail(At(i) + "/distribution",
               "design 'grid' takes values, linspace or geomspace; a distribution needs a random "
               "design (monte_carlo, latin_hypercube or sobol)");
      }
      CheckDistribution(*d, At(i) + "/distribution", c);
    } else {
      if (known && IsSobolIndices(study)) {
        c.Fail(At(i),
               "design 'sobol_indices' varies distributions only: its samples are the rows of "
               "the matrices A, B and A_B^(i) of the inputs, which a grid would split");
      }
      CheckList(params[i], At(i), limits, c);
    }
  }
  if (random && !any_distribution) {
    c.Fail("/parameters", "design '" + design.type +
                              "' needs at least one parameter with a distribution (the lists "
                              "form a grid around it)");
  }
}

/// N = G S, saturated at max_samples + 1, for a study whose lists are valid.
std::uint64_t SampleCount(const Study& study, const StudyLimits& limits) {
  const std::uint64_t cap = limits.max_samples;
  if (IsOptimize(study)) return static_cast<std::uint64_t>(study.design.optimize.evaluations);
  std::uint64_t n = IsRandomDesign(study.design.type)
                        ? std::min<std::uint64_t>(study.design.samples.value_or(1), cap + 1)
                        : 1;
  if (IsSobolIndices(study)) n = SaturatingProduct(n, CountDistributions(study) + 2, cap);
  for (const Parameter& p : study.parameters) {
    if (const auto* values = std::get_if<std::vector<double>>(&p.values)) {
      n = SaturatingProduct(n, values->size(), cap);
    } else if (const auto* spacing = std::get_if<Spacing>(&p.values)) {
      n = SaturatingProduct(n, static_cast<std::uint64_t>(spacing->count), cap);
    }
  }
  return n;
}
}  // namespace

/// Stage 1 with the bound on N.
std::vector<StudyIssue> DefinitionIssues(const Study& study, const StudyLimits& limits) {
  std::vector<StudyIssue> issues;
  Checker c(&issues);
  CheckDefinition(study, limits, c);
  if (!issues.empty()) return issues;
  if (SampleCount(study, limits) > limits.max_samples) {
    const bool random = IsRandomDesign(study.design.type);
    c.Fail(random ? "/design/samples" : "/parameters",
           std::string(random ? "the grid points times the samples" : "the grid's points") +
               " exceed the limit of " + std::to_string(limits.max_samples) + " samples");
  }
  return issues;
}

namespace {

// ---------------------------------------------------------------------------------------------
// Stages 2 and 3: the scenarios.

/// "/plant/m: must be > 0 (got 0); /nominal/R: ..."
std::string Describe(const std::vector<ScenarioIssue>& issues) {
  std::string out;
  for (const ScenarioIssue& issue : issues) {
    out += (out.empty() ? "" : "; ") + issue.pointer + ": " + issue.message;
  }
  return out;
}

/// Stage 2: every list entry and distribution bound of each parameter, the others at the base.
void CheckAlone(const Study& study, std::vector<StudyIssue>* issues) {
  const auto& params = study.parameters;
  for (std::size_t i = 0; i < params.size(); ++i) {
    const Parameter& p = params[i];
    const double reference =
        p.relative_to.empty() ? 1.0 : GetNumericField(study.base, p.relative_to);
    const bool integer = [&] {
      Scenario probe = study.base;
      return FindNumericLeaf(probe, p.pointer).info->integer;
    }();
    // (pointer of the number in the study document, the number)
    std::vector<std::pair<std::string, double>> numbers;
    if (const auto* d = std::get_if<Distribution>(&p.values)) {
      numbers = {{At(i) + "/distribution/min", *d->min}, {At(i) + "/distribution/max", *d->max}};
    } else if (const auto* range = std::get_if<SearchRange>(&p.values)) {
      numbers = {{At(i) + "/min", range->min}, {At(i) + "/max", range->max}};
    } else if (const auto* values = std::get_if<std::vector<double>>(&p.values)) {
      for (std::size_t j = 0; j < values->size(); ++j) {
        numbers.emplace_back(At(i) + "/values/" + std::to_string(j), (*values)[j]);
      }
    } else {  // its ends: the points between them are samples, checked in stage 3
      const Spacing& s = std::get<Spacing>(p.values);
      const std::string list = At(i) + "/" + std::string(SpacingName(s));
      numbers = {{list + "/0", s.first}, {list + "/1", s.last}};
    }
    for (const auto& [where, x] : numbers) {
      Scenario s = study.base;
      const double value = integer ? std::round(x * reference) : x * reference;
      SetNumericField(s, p.pointer, value);
      const std::vector<ScenarioIssue> invalid = Validate(s);
      if (invalid.empty()) continue;
      issues->push_back({where,
                         "with " + p.pointer + " = " + FormatNumber(value) +
                             " the scenario is invalid: " + Describe(invalid),
                         std::nullopt, invalid[0].pointer});
      break;  // one bad number per parameter is enough to say what is wrong
    }
  }
}

/// Stage 3: every sample.
void CheckSamples(const StudyExpansion& expansion, std::vector<StudyIssue>* issues) {
  const Study& study = expansion.study();
  std::uint64_t invalid = 0;
  std::optional<Sample> first;
  std::vector<ScenarioIssue> first_issues;
  for (std::uint64_t k = 0; k < expansion.size(); ++k) {
    Sample sample = expansion.Expand(k);
    std::vector<ScenarioIssue> found = Validate(expansion.Materialize(sample));
    if (found.empty()) continue;
    if (invalid++ == 0) {
      first = std::move(sample);
      first_issues = std::move(found);
    }
  }
  if (invalid == 0) return;
  std::string values;
  for (std::size_t i = 0; i < study.parameters.size(); ++i) {
    values +=
        (i ? ", " : "") + study.parameters[i].pointer + " = " + FormatNumber(first->values[i]);
  }
  for (const ScenarioIssue& issue : first_issues) {
    std::string pointer = "/parameters";
    for (std::size_t i = 0; i < study.parameters.size(); ++i) {
      if (PointersOverlap(study.parameters[i].pointer, issue.pointer)) {
        pointer = At(i);
        break;
      }
    }
    issues->push_back({pointer,
                       "sample " + std::to_string(first->index) + " (" + values +
                           ") is an invalid scenario: " + issue.pointer + ": " + issue.message +
                           " (" + std::to_string(invalid) + " of " +
                           std::to_string(expansion.size()) + " samples are invalid)",
                       first->index, issue.pointer});
  }
}

}  // namespace

std::vector<StudyIssue> StudyWarnings(const Study& study) {
  std::vector<StudyIssue> out;
  const SimulationConfig& sim = study.base.simulation;
  const bool rk4 = sim.integrator == "rk4";
  for (std::size_t i = 0; i < study.parameters.size(); ++i) {
    const Parameter& p = study.parameters[i];
    if (const auto* s = std::get_if<Spacing>(&p.values); s && s->logspace) {
      out.push_back({At(i) + "/logspace",
                     "read as geomspace: " + std::to_string(s->count) + " values from " +
                         FormatNumber(s->first) + " to " + FormatNumber(s->last) +
                         " geometrically, not NumPy's logspace from 10^" + FormatNumber(s->first) +
                         " to 10^" + FormatNumber(s->last) + "; write geomspace to say so",
                     {},
                     {}});
    }
    std::string ignored;
    if (p.pointer.starts_with("/disturbance/") && !study.base.disturbance.enabled) {
      ignored = "the base's disturbance is disabled (/disturbance/enabled is false)";
    } else if (p.pointer == "/simulation/dt" && !rk4) {
      ignored = "dt is the step of rk4 and the base integrates with " + sim.integrator;
    } else if (rk4 && (p.pointer == "/simulation/rtol" || p.pointer == "/simulation/atol" ||
                       p.pointer == "/simulation/max_step")) {
      ignored = p.pointer.substr(12) +
                " sets dopri5's step control and the base integrates "
                "with rk4 (fixed step dt)";
    }
    if (!ignored.empty()) {
      out.push_back({At(i) + "/pointer",
                     "varies " + p.pointer + ", which no run reads: " + ignored +
                         "; every sample's runs are the same",
                     {},
                     {}});
    }
  }
  const std::optional<std::int64_t> n = study.design.samples;
  if ((study.design.type == "sobol" || IsSobolIndices(study)) && n && *n > 0 &&
      !std::has_single_bit(static_cast<std::uint64_t>(*n))) {
    const std::uint64_t below = std::bit_floor(static_cast<std::uint64_t>(*n));
    out.push_back({"/design/samples",
                   "Sobol points are balanced in powers of two; " + std::to_string(*n) +
                       " is not one (take " + std::to_string(below) + " or " +
                       std::to_string(2 * below) + ")",
                   {},
                   {}});
  }
  return out;
}

std::vector<StudyIssue> ValidateStudy(const Study& study, const StudyLimits& limits) {
  std::vector<StudyIssue> issues = DefinitionIssues(study, limits);
  if (!issues.empty()) return issues;
  CheckAlone(study, &issues);
  if (!issues.empty()) return issues;
  if (!IsOptimize(study)) {
    CheckSamples(StudyExpansion(study, limits), &issues);
    return issues;
  }
  const Study inner = InnerStudy(study);
  if (inner.parameters.empty()) return issues;
  std::vector<StudyIssue> found;
  CheckSamples(StudyExpansion(inner, limits), &found);
  Checker c(&issues);
  AddInnerIssues(std::move(found), study, c, &issues);
  return issues;
}

}  // namespace nonholo
