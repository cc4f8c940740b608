#pragma once
/// @file study_comparison.h
/// Two or more studies compared sample by sample (SPEC section 8.1's paired statistics across
/// studies). Two studies share their samples when they run the same experimental units: the
/// same number of samples N and, for every k, sample k of each has the same true plant, the
/// same initial state, the same reference and the same horizon T (bit for bit). What may
/// differ is the treatment being compared: the controllers and their gains, the nominal model,
/// the disturbance and the solver (e.g. paper gains against tuned gains on the same draws, or
/// the same draws with and without the disturbance).

#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "engine/studies/study.h"
#include "engine/studies/study_statistics.h"

namespace nonholo {

/// One run of one controller on one sample, as a paired comparison sees it.
struct PairedOutcome {
  bool ran = false;        ///< it ran (succeeded or failed); false: no row, or cancelled
  bool succeeded = false;  ///< it succeeded
  double value = 0.0;      ///< its metric J (meaningful when it succeeded)
};

/// Why `a` and `b` do not share their samples (a sentence naming the first difference: the
/// sample counts, a tuning, or sample k and the scenario field by JSON pointer), or nullopt
/// when they do. A tuning (design "optimize") shares with no study: its samples are the
/// optimiser's evaluations. Expands and materializes every sample of both (O(N)).
std::optional<std::string> SampleMismatch(const StudyExpansion& a, const StudyExpansion& b);

/// Runs a[k] against b[k] over the samples k where both ran, counted by CountPair and completed
/// by FinishPair. Throws std::invalid_argument when the sizes differ.
PairedMetric ComparePaired(std::span<const PairedOutcome> a, std::span<const PairedOutcome> b);

}  // namespace nonholo
