// Sobol indices by the Saltelli 2010 and Jansen estimators, with bootstrap intervals.
#include "engine/studies/sensitivity.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "engine/studies/random.h"

namespace nonholo {

namespace {

/// Mean of f(A) and f(B) over `rows`.
double Mean(std::span<const double> f_a, std::span<const double> f_b,
            std::span<const std::size_t> rows) {
  double sum = 0.0;
  for (const std::size_t j : rows) sum += f_a[j] + f_b[j];
  return sum / (2.0 * static_cast<double>(rows.size()));
}

/// S_i and ST_i over the rows `rows` (indices into the n rows, repeats allowed). f(B) enters the
/// first-order sum centred by the mean of f(A) and f(B): the estimator's expectation is the same
/// (the mean of f(A_B) - f(A) is zero), but an offset of the output no longer multiplies every
/// term, which on few rows made indices far outside [0, 1] (SALib centres its outputs too).
std::pair<double, double> Indices(std::span<const double> f_a, std::span<const double> f_b,
                                  const std::vector<double>& f_abi, double variance,
                                  std::span<const std::size_t> rows) {
  const double mean = Mean(f_a, f_b, rows);
  double first = 0.0;
  double total = 0.0;
  for (const std::size_t j : rows) {
    const double d = f_abi[j] - f_a[j];
    first += (f_b[j] - mean) * d;
    total += d * d;
  }
  const auto n = static_cast<double>(rows.size());
  return {first / n / variance, total / (2 * n) / variance};
}

/// V from f(A) and f(B) over `rows` (denominator 2n).
double Variance(std::span<const double> f_a, std::span<const double> f_b,
                std::span<const std::size_t> rows) {
  const double mean = Mean(f_a, f_b, rows);
  double squares = 0.0;
  for (const std::size_t j : rows) {
    squares += (f_a[j] - mean) * (f_a[j] - mean) + (f_b[j] - mean) * (f_b[j] - mean);
  }
  return squares / (2.0 * static_cast<double>(rows.size()));
}

}  // namespace

std::optional<SobolIndices> EstimateSobolIndices(std::span<const double> f_a,
                                                 std::span<const double> f_b,
                                                 const std::vector<std::vector<double>>& f_ab,
                                                 std::size_t bootstrap, std::uint64_t seed) {
  const std::size_t n = f_a.size();
  if (f_b.size() != n ||
      std::any_of(f_ab.begin(), f_ab.end(), [&](const auto& f) { return f.size() != n; })) {
    throw std::invalid_argument("EstimateSobolIndices: f(A), f(B) and f(A_B) sizes differ");
  }
  if (n < 2) return std::nullopt;
  std::vector<std::size_t> all(n);
  for (std::size_t j = 0; j < n; ++j) all[j] = j;
  SobolIndices out;
  out.n = n;
  out.variance = Variance(f_a, f_b, all);
  if (!(out.variance > 0)) return std::nullopt;
  for (const std::vector<double>& f : f_ab) {
    const auto [first, total] = Indices(f_a, f_b, f, out.variance, all);
    out.inputs.push_back({first, total, {first, first}, {total, total}});
  }
  if (bootstrap < 2) return out;

  // The same resamples for every input: per resample its V and every index.
  RandomEngine engine(StreamSeed(seed, 0));
  std::vector<std::vector<double>> firsts(f_ab.size()), totals(f_ab.size());
  std::vector<std::size_t> rows(n);
  for (std::size_t b = 0; b < bootstrap; ++b) {
    for (std::size_t& j : rows) j = static_cast<std::size_t>(engine() % n);
    const double v = Variance(f_a, f_b, rows);
    if (!(v > 0)) continue;
    for (std::size_t i = 0; i < f_ab.size(); ++i) {
      const auto [first, total] = Indices(f_a, f_b, f_ab[i], v, rows);
      firsts[i].push_back(first);
      totals[i].push_back(total);
    }
  }
  for (std::size_t i = 0; i < f_ab.size(); ++i) {
    if (firsts[i].size() < 2) continue;
    std::sort(firsts[i].begin(), firsts[i].end());
    std::sort(totals[i].begin(), totals[i].end());
    out.inputs[i].first_interval = {Quantile(firsts[i], 0.025), Quantile(firsts[i], 0.975)};
    out.inputs[i].total_interval = {Quantile(totals[i], 0.025), Quantile(totals[i], 0.975)};
  }
  return out;
}

std::optional<SobolIndices> StudySobolIndices(const StudyExpansion& expansion,
                                              std::span<const double> values,
                                              std::size_t bootstrap) {
  if (expansion.study().design.type != "sobol_indices") return std::nullopt;
  if (values.size() != expansion.size()) {
    throw std::invalid_argument("StudySobolIndices: a value per sample is needed");
  }
  const std::size_t inputs = expansion.random_parameters().size();
  const std::size_t per_row = inputs + 2;
  std::vector<double> f_a, f_b;
  std::vector<std::vector<double>> f_ab(inputs);
  for (std::size_t row = 0; (row + 1) * per_row <= values.size(); ++row) {
    const std::span<const double> runs = values.subspan(row * per_row, per_row);
    if (!std::all_of(runs.begin(), runs.end(), [](double v) { return std::isfinite(v); })) {
      continue;
    }
    f_a.push_back(runs[0]);
    f_b.push_back(runs[1]);
    for (std::size_t i = 0; i < inputs; ++i) f_ab[i].push_back(runs[2 + i]);
  }
  return EstimateSobolIndices(f_a, f_b, f_ab, bootstrap, expansion.study().design.seed);
}

}  // namespace nonholo
