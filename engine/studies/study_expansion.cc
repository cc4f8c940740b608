/// @file study_expansion.cc
/// The expansion of a study into samples (SPEC section 8): sample k's grid point, inner sample
/// and draws, and its scenario.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "engine/scenario/scenario_fields.h"
#include "engine/studies/study.h"
#include "engine/studies/study_distributions.h"

namespace nonholo {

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
