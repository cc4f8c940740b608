// Expansion of a study into samples (SPEC section 8): grids, random designs, inverse CDFs.
#include "engine/studies/study.h"

#include <algorithm>
#include <bit>
#include <boost/math/distributions/complement.hpp>
#include <boost/math/distributions/lognormal.hpp>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "engine/format.h"
#include "engine/scenario/scenario_fields.h"
#include "engine/studies/study_statistics.h"

namespace nonholo {

namespace {

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

bool IsRandomDesign(const std::string& type) {
  return type == "monte_carlo" || type == "latin_hypercube" || type == "sobol" ||
         type == "sobol_indices";
}
bool IsSobolIndices(const Study& study) { return study.design.type == "sobol_indices"; }

/// The distribution-valued parameters of a study: the inputs of its random design.
std::size_t CountDistributions(const Study& study) {
  return static_cast<std::size_t>(
      std::count_if(study.parameters.begin(), study.parameters.end(),
                    [](const Parameter& p) { return std::holds_alternative<Distribution>(p.values); }));
}
bool IsOptimize(const Study& study) { return study.design.type == "optimize"; }

template <class T>
bool Contains(const std::vector<T>& list, const T& x) {
  return std::find(list.begin(), list.end(), x) != list.end();
}

/// "/parameters/3"
std::string At(std::size_t i) { return "/parameters/" + std::to_string(i); }

/// Whether pointer `a` equals `b` or one contains the other ("/plant/friction", ".../0").
bool Overlaps(std::string_view a, std::string_view b) {
  if (a.size() > b.size()) std::swap(a, b);
  return b.starts_with(a) && (a.size() == b.size() || b[a.size()] == '/');
}

/// a b, or `cap` + 1 when that exceeds `cap` (so a product of counts cannot overflow).
std::uint64_t SaturatingProduct(std::uint64_t a, std::uint64_t b, std::uint64_t cap) {
  if (a == 0 || b == 0) return 0;
  if (a > cap / b) return cap + 1;
  return std::min(a * b, cap + 1);
}

// ---------------------------------------------------------------------------------------------
// Lists and inverse CDFs.

std::vector<double> SpacedValues(const Spacing& s) {
  const auto n = static_cast<std::size_t>(s.count);
  std::vector<double> out(n);
  const double a = s.geometric ? std::log10(s.first) : s.first;
  const double b = s.geometric ? std::log10(s.last) : s.last;
  const double step = n > 1 ? (b - a) / static_cast<double>(n - 1) : 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double y = static_cast<double>(i) * step + a;
    out[i] = s.geometric ? std::pow(10.0, y) : y;
  }
  out[0] = s.first;
  if (n > 1) out[n - 1] = s.last;
  return out;
}

/// Parameter i's list (values or spacing); empty for a distribution.
std::vector<double> ListOf(const Parameter& p) {
  if (const auto* values = std::get_if<std::vector<double>>(&p.values)) return *values;
  if (const auto* spacing = std::get_if<Spacing>(&p.values)) return SpacedValues(*spacing);
  return {};
}

/// A normal or lognormal distribution truncated to [a, b]. In the upper tail (F(a) > 1/2) it
/// works with the survival function S = 1 - F, whose small values keep their precision.
template <class D>
class Truncated {
 public:
  Truncated(D d, double a, double b) : d_(d), a_(a), b_(b), upper_(cdf(d, a) > 0.5) {
    using boost::math::complement;
    lo_ = upper_ ? cdf(complement(d, a)) : cdf(d, a);
    hi_ = upper_ ? cdf(complement(d, b)) : cdf(d, b);
  }

  /// P(a <= X <= b).
  double mass() const { return upper_ ? lo_ - hi_ : hi_ - lo_; }

  /// F^-1(F(a) + u (F(b) - F(a))), clamped to [a, b].
  double Quantile(double u) const {
    using boost::math::complement;
    constexpr double kTiny = std::numeric_limits<double>::min();
    constexpr double kBelowOne = 1.0 - std::numeric_limits<double>::epsilon() / 2;
    const double p =
        std::clamp(upper_ ? lo_ - u * (lo_ - hi_) : lo_ + u * (hi_ - lo_), kTiny, kBelowOne);
    const double x = upper_ ? quantile(complement(d_, p)) : quantile(d_, p);
    return std::clamp(x, a_, b_);
  }

 private:
  D d_;
  double a_;
  double b_;
  bool upper_;
  double lo_ = 0.0;  ///< F(a), or S(a) in the upper tail
  double hi_ = 0.0;  ///< F(b), or S(b) in the upper tail
};

Truncated<boost::math::normal> TruncatedNormal(const Distribution& d) {
  return {boost::math::normal(*d.mean, *d.sd), *d.min, *d.max};
}
Truncated<boost::math::lognormal> TruncatedLognormal(const Distribution& d) {
  return {boost::math::lognormal(*d.mu, *d.sigma), *d.min, *d.max};
}

/// The inverse CDF of a valid distribution at u in (0, 1).
double InverseCdf(const Distribution& d, double u) {
  const double a = *d.min;
  const double b = *d.max;
  if (d.type == "uniform") return std::clamp(a + u * (b - a), a, b);
  if (d.type == "loguniform") {
    return std::clamp(std::exp(std::log(a) + u * (std::log(b) - std::log(a))), a, b);
  }
  if (d.type == "normal") return TruncatedNormal(d).Quantile(u);
  return TruncatedLognormal(d).Quantile(u);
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
    c.Fail(at + "/type", "unknown distribution '" + d.type + "'; allowed: " + Join(types));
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
                          "; its fields: " + Join(taken));
    } else if (!e.taken && e.value->has_value()) {
      c.Fail(pointer, "not a field of a " + d.type + " distribution; its fields: " + Join(taken));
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
  const double mass = normal ? TruncatedNormal(d).mass() : TruncatedLognormal(d).mass();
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

std::vector<StudyIssue> DefinitionIssues(const Study& study, const StudyLimits& limits);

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
           "unknown algorithm '" + o.algorithm + "'; allowed: " + Join(algorithms));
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
           "unknown aggregate '" + o.aggregate + "'; allowed: " + Join(aggregates));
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
    c.Fail("/design/type", "unknown design '" + design.type + "'; allowed: " + Join(designs));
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
      if (Overlaps(study.parameters[i].pointer, issue.pointer)) {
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

std::vector<std::string> DesignTypes() {
  return {"grid", "monte_carlo", "latin_hypercube", "sobol", "sobol_indices", "optimize"};
}

std::vector<std::string> DistributionTypes() {
  return {"uniform", "loguniform", "normal", "lognormal"};
}

std::vector<std::string> TuningAlgorithms() {
  return {"bobyqa", "sbplx", "neldermead", "cobyla", "crs2", "isres", "direct_l"};
}

std::vector<std::string> TuningAggregates() { return {"mean", "p90", "max"}; }

bool IsControllerPointer(std::string_view pointer) { return pointer.starts_with("/controllers/"); }

std::string_view SpacingName(const Spacing& s) {
  if (!s.geometric) return "linspace";
  return s.logspace ? "logspace" : "geomspace";
}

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
      out.push_back({At(i) + "/pointer", "varies " + p.pointer + ", which no run reads: " +
                                             ignored + "; every sample's runs are the same",
                     {},
                     {}});
    }
  }
  const std::optional<std::int64_t> n = study.design.samples;
  if ((study.design.type == "sobol" || IsSobolIndices(study)) && n && *n > 0 &&
      !std::has_single_bit(static_cast<std::uint64_t>(*n))) {
    const std::uint64_t below = std::bit_floor(static_cast<std::uint64_t>(*n));
    out.push_back({"/design/samples", "Sobol points are balanced in powers of two; " +
                                          std::to_string(*n) + " is not one (take " +
                                          std::to_string(below) + " or " +
                                          std::to_string(2 * below) + ")",
                   {},
                   {}});
  }
  return out;
}

Study InnerStudy(const Study& study, bool validation) {
  const Optimization& o = study.design.optimize;
  Study inner;
  inner.name = study.name + (validation ? " (validation)" : " (inner plants)");
  inner.base = study.base;
  bool any_distribution = false;
  for (const Parameter& p : study.parameters) {
    if (IsControllerPointer(p.pointer)) continue;
    inner.parameters.push_back(p);
    any_distribution = any_distribution || std::holds_alternative<Distribution>(p.values);
  }
  if (any_distribution) {
    inner.design.type = o.inner;
    inner.design.samples = validation ? std::optional(o.validation_samples) : o.inner_samples;
    inner.design.seed = validation ? o.validation_seed : o.inner_seed;
  }
  return inner;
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

// ---------------------------------------------------------------------------------------------
// Expansion.

StudyExpansion::StudyExpansion(Study study, const StudyLimits& limits) : study_(std::move(study)) {
  const std::vector<StudyIssue> issues = DefinitionIssues(study_, limits);
  if (!issues.empty()) {
    throw std::invalid_argument("invalid study: " + issues[0].pointer + ": " + issues[0].message);
  }
  const auto& params = study_.parameters;
  Scenario probe = study_.base;
  if (IsOptimize(study_)) {
    for (const Parameter& p : params) base_values_.push_back(GetNumericField(probe, p.pointer));
    lists_.resize(params.size());
    samples_ = static_cast<std::uint64_t>(study_.design.optimize.evaluations);
    return;
  }
  for (std::size_t i = 0; i < params.size(); ++i) {
    lists_.push_back(ListOf(params[i]));
    (lists_[i].empty() ? random_parameters_ : grid_parameters_).push_back(i);
    grid_points_ *= std::max<std::size_t>(lists_[i].size(), 1);
    integer_.push_back(FindNumericLeaf(probe, params[i].pointer).info->integer);
    int source = -1;
    for (std::size_t j = 0; j < i; ++j) {
      if (params[j].pointer == params[i].relative_to) source = static_cast<int>(j);
    }
    relative_source_.push_back(source);
    base_reference_.push_back(
        params[i].relative_to.empty() ? 1.0 : GetNumericField(probe, params[i].relative_to));
  }
  const std::string& type = study_.design.type;
  if (!IsRandomDesign(type)) return;
  samples_ = static_cast<std::uint64_t>(*study_.design.samples);
  RandomEngine design(StreamSeed(study_.design.seed, kDesignStream));
  if (type == "sobol_indices") {
    samples_ *= random_parameters_.size() + 2;  // per row: A, B and each A_B^(i)
    sobol_.emplace(2 * random_parameters_.size(), design);
    return;
  }
  if (type == "latin_hypercube") {
    for (std::size_t p = 0; p < random_parameters_.size(); ++p) {
      strata_.push_back(RandomRanks(samples_, design));
    }
  } else if (type == "sobol") {
    sobol_.emplace(random_parameters_.size(), design);
  }
}

std::vector<double> StudyExpansion::Draws(std::uint64_t j) const {
  const std::size_t count = random_parameters_.size();
  std::vector<double> u(count);
  if (IsSobolIndices(study_)) {
    // Row j / (P + 2) of A (the point's first P coordinates) and B (its last P); draw
    // j mod (P + 2) is A, B, then A_B^(i): A with input i from B.
    const std::uint64_t per_row = count + 2;
    const std::uint64_t r = j % per_row;
    std::vector<std::uint64_t> point(2 * count);
    sobol_->Point(j / per_row, point);
    for (std::size_t p = 0; p < count; ++p) {
      const bool from_b = r == 1 || (r >= 2 && p == r - 2);
      u[p] = ToUnitInterval(point[from_b ? count + p : p]);
    }
  } else if (sobol_) {
    std::vector<std::uint64_t> point(count);
    sobol_->Point(j, point);
    for (std::size_t p = 0; p < count; ++p) u[p] = ToUnitInterval(point[p]);
  } else {
    RandomEngine stream(StreamSeed(study_.design.seed, j));
    for (std::size_t p = 0; p < count; ++p) {
      u[p] = ToUnitInterval(stream());
      if (!strata_.empty()) u[p] = (strata_[p][j] + u[p]) / static_cast<double>(samples_);
    }
  }
  for (std::size_t p = 0; p < count; ++p) {
    const auto& d = std::get<Distribution>(study_.parameters[random_parameters_[p]].values);
    u[p] = InverseCdf(d, u[p]);
  }
  return u;
}

Sample StudyExpansion::Expand(std::uint64_t k) const {
  if (k >= size()) {
    throw std::out_of_range("sample " + std::to_string(k) + " of a study of " +
                            std::to_string(size()) + " samples");
  }
  Sample s;
  s.index = k;
  s.grid_point = k / samples_;
  s.draw = k % samples_;
  if (IsOptimize(study_)) {
    s.numbers = s.values = base_values_;
    return s;
  }
  const std::size_t n = study_.parameters.size();
  s.numbers.resize(n);
  std::uint64_t g = s.grid_point;
  for (auto it = grid_parameters_.rbegin(); it != grid_parameters_.rend(); ++it) {
    const std::vector<double>& list = lists_[*it];
    s.numbers[*it] = list[g % list.size()];
    g /= list.size();
  }
  if (!random_parameters_.empty()) {
    const std::vector<double> draws = Draws(s.draw);
    for (std::size_t p = 0; p < draws.size(); ++p) s.numbers[random_parameters_[p]] = draws[p];
  }
  s.values.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const int source = relative_source_[i];
    const double reference = source >= 0 ? s.values[source] : base_reference_[i];
    const double value = s.numbers[i] * reference;
    s.values[i] = integer_[i] ? std::round(value) : value;
  }
  return s;
}

Scenario StudyExpansion::Materialize(const Sample& sample) const {
  Scenario s = study_.base;
  for (std::size_t i = 0; i < study_.parameters.size(); ++i) {
    SetNumericField(s, study_.parameters[i].pointer, sample.values[i]);
  }
  return s;
}

Sample ExpandSample(const Study& study, std::uint64_t k, const StudyLimits& limits) {
  return StudyExpansion(study, limits).Expand(k);
}

}  // namespace nonholo
