#pragma once
/// @file sensitivity.h
/// Variance-based (Sobol) sensitivity indices of one output Y = f(X_1, ..., X_P) of independent
/// inputs, from the radial design of Saltelli et al. (2010): two independent sample matrices A
/// and B (n rows each) and, per input i, A_B^(i) = A with column i taken from B. With
/// V = Var(Y) and fbar = E[Y] estimated from the 2n values f(A) and f(B) (denominator 2n),
///   first order (Saltelli 2010):  S_i  = (1/n) sum_j (f(B)_j - fbar) (f(A_B^(i))_j - f(A)_j) / V,
///   total (Jansen 1999):          ST_i = (1/(2n)) sum_j (f(A)_j - f(A_B^(i))_j)^2 / V,
/// each with a bootstrap 95 % percentile interval over the n rows (resampled with replacement,
/// the same resamples for every index; mt19937_64 with a fixed seed: reproducible).

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "engine/studies/estimators.h"
#include "engine/studies/study.h"

namespace nonholo {

/// Resamples of the bootstrap intervals.
inline constexpr std::size_t kSobolBootstrap = 200;

/// The indices of one input.
struct SobolIndex {
  double first = 0.0;  ///< S_i (may fall outside [0, 1] by sampling error)
  double total = 0.0;  ///< ST_i
  Interval first_interval;
  Interval total_interval;
};

/// The indices of every input, from n rows.
struct SobolIndices {
  std::size_t n = 0;
  double variance = 0.0;  ///< V
  std::vector<SobolIndex> inputs;
};

/// The estimators above from f_a = f(A), f_b = f(B) and f_ab[i] = f(A_B^(i)) (all of n rows,
/// finite). nullopt when n < 2 or V = 0 (a constant output has no indices). Throws
/// std::invalid_argument when the sizes differ.
std::optional<SobolIndices> EstimateSobolIndices(std::span<const double> f_a,
                                                 std::span<const double> f_b,
                                                 const std::vector<std::vector<double>>& f_ab,
                                                 std::size_t bootstrap = kSobolBootstrap,
                                                 std::uint64_t seed = 0);

/// The indices of a study of design "sobol_indices" (engine/study.h) on one metric of one
/// controller: values[k] its value on sample k (NaN: the run failed or did not run), of size
/// expansion.size(). The inputs are expansion.random_parameters(); a row enters when all of its
/// P + 2 runs succeeded with a finite value (a failed run has no value to attribute). Seeded by
/// the study's seed. nullopt for another design, or as EstimateSobolIndices.
std::optional<SobolIndices> StudySobolIndices(const StudyExpansion& expansion,
                                              std::span<const double> values,
                                              std::size_t bootstrap = kSobolBootstrap);

}  // namespace nonholo
