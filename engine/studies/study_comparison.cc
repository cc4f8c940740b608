// Studies compared sample by sample.
#include "engine/studies/study_comparison.h"

#include <stdexcept>
#include <vector>

namespace nonholo {

namespace {

/// The pointer of the first field of the experimental unit (plant, initial state, reference,
/// horizon) where `a` and `b` differ, or nullopt.
std::optional<std::string> FirstUnitDifference(const Scenario& a, const Scenario& b) {
  std::optional<std::string> first;
  const auto check = [&](const char* pointer, const auto& x, const auto& y) {
    if (!first && !(x == y)) first = pointer;
  };
  check("/plant/type", a.plant.type, b.plant.type);
  check("/plant/m", a.plant.m, b.plant.m);
  check("/plant/Ic", a.plant.Ic, b.plant.Ic);
  check("/plant/d", a.plant.d, b.plant.d);
  check("/plant/R", a.plant.R, b.plant.R);
  check("/plant/L", a.plant.L, b.plant.L);
  check("/plant/friction", a.plant.friction, b.plant.friction);
  check("/initial/q", a.initial.q, b.initial.q);
  check("/initial/qdot", a.initial.qdot, b.initial.qdot);
  const ReferenceConfig& ra = a.reference;
  const ReferenceConfig& rb = b.reference;
  check("/reference/type", ra.type, rb.type);
  check("/reference/center", ra.center, rb.center);
  check("/reference/radius", ra.radius, rb.radius);
  check("/reference/rate", ra.rate, rb.rate);
  check("/reference/start", ra.start, rb.start);
  check("/reference/heading", ra.heading, rb.heading);
  check("/reference/speed", ra.speed, rb.speed);
  check("/reference/size", ra.size, rb.size);
  check("/reference/period", ra.period, rb.period);
  check("/reference/amplitude", ra.amplitude, rb.amplitude);
  check("/reference/wavelength", ra.wavelength, rb.wavelength);
  check("/simulation/duration", a.simulation.duration, b.simulation.duration);
  return first;
}

bool IsTuning(const StudyExpansion& e) { return e.study().design.type == "optimize"; }

}  // namespace

std::optional<std::string> SampleMismatch(const StudyExpansion& a, const StudyExpansion& b) {
  if (IsTuning(a) || IsTuning(b)) {
    return std::string("a tuning (design optimize) shares its samples with no study: its "
                       "samples are the optimiser's evaluations, not draws");
  }
  if (a.size() != b.size()) {
    return "the first has " + std::to_string(a.size()) + " samples, the second " +
           std::to_string(b.size());
  }
  for (std::uint64_t k = 0; k < a.size(); ++k) {
    const Scenario sa = a.Materialize(a.Expand(k));
    const Scenario sb = b.Materialize(b.Expand(k));
    if (const std::optional<std::string> field = FirstUnitDifference(sa, sb)) {
      return "sample " + std::to_string(k) + " differs in " + *field +
             " (the plant, initial state, reference and horizon of every sample must be equal)";
    }
  }
  return std::nullopt;
}

PairedMetric ComparePaired(std::span<const PairedOutcome> a, std::span<const PairedOutcome> b) {
  if (a.size() != b.size()) throw std::invalid_argument("ComparePaired: sizes differ");
  PairedMetric pm;
  std::vector<double> ratios;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (!a[k].ran || !b[k].ran) continue;
    CountPair(a[k].succeeded, a[k].value, b[k].succeeded, b[k].value, pm, ratios);
  }
  FinishPair(pm, ratios);
  return pm;
}

}  // namespace nonholo
