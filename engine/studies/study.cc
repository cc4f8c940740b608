/// @file study.cc
/// The study document's vocabulary: the names its fields accept, the predicates on its design
/// and the inner study of a tuning (design "optimize").
#include "engine/studies/study.h"

#include <algorithm>

namespace nonholo {

bool IsRandomDesign(const std::string& type) {
  return type == "monte_carlo" || type == "latin_hypercube" || type == "sobol" ||
         type == "sobol_indices";
}
bool IsSobolIndices(const Study& study) { return study.design.type == "sobol_indices"; }
std::size_t CountDistributions(const Study& study) {
  return static_cast<std::size_t>(std::count_if(
      study.parameters.begin(), study.parameters.end(),
      [](const Parameter& p) { return std::holds_alternative<Distribution>(p.values); }));
}
bool IsOptimize(const Study& study) { return study.design.type == "optimize"; }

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

}  // namespace nonholo
