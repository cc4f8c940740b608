#pragma once
/// @file study_json.h
/// The study document (SPEC section 8) <-> engine/study.h structs: the only code that knows the
/// study document's field names.
///
///     {"name", "description",
///      "base": a scenario document | {"preset": NAME},
///      "design": {"type": "grid"} | {"type": "monte_carlo" | "latin_hypercube" | "sobol",
///                                    "samples": S, "seed": SEED},
///      "parameters": [{"pointer": "/plant/m", "relative_to": POINTER (optional),
///                      one of "values": [x...], "linspace": [a, b, n], "logspace": [a, b, n],
///                      "distribution": {"type", "min", "max", "mean", "sd", "mu", "sigma"}}]}
///
/// Each design type has its own table of fields (DesignShape), so a new design (an optimiser
/// with its own fields) is one more entry.

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "engine/study.h"

namespace nonholo {

/// Finds a scenario preset by name: its document, or nothing when there is none.
using PresetLookup = std::function<std::optional<nlohmann::json>(const std::string& name)>;

/// Largest seed: 2^53 - 1, so that a seed survives any JSON reader (JavaScript's numbers).
inline constexpr std::int64_t kMaxStudySeed = (std::int64_t{1} << 53) - 1;

/// The outcome of ReadStudy and DecodeStudy. `study` is meaningful only when `issues` is empty.
struct StudyDecodeResult {
  Study study;
  std::vector<StudyIssue> issues;
};

/// Reads a study document into a Study: wrong types, non-finite numbers, unknown fields at every
/// level (naming the allowed ones), missing required fields (base, parameters, each
/// parameter's pointer and its numbers), an unknown design, more than one of values, linspace,
/// logspace and distribution, a linspace/logspace that is not [first, last, count], seeds and
/// counts that are not whole numbers, an unknown preset. The base is decoded as a scenario
/// (DecodeScenario), its issues pointed into "/base/...". The design defaults to "grid" and the
/// seed of a random design to 0. Does not validate the study itself (see DecodeStudy).
StudyDecodeResult ReadStudy(const nlohmann::json& doc, const PresetLookup& presets);

/// ReadStudy, then, when it found nothing, ValidateStudy (the definition, each parameter alone
/// and every expanded sample, N bounded by `limits`).
StudyDecodeResult DecodeStudy(const nlohmann::json& doc, const PresetLookup& presets,
                              const StudyLimits& limits);

/// The resolved study document: the base as a full scenario (EncodeScenario), the design with
/// its fields (samples and seed for the random designs), each parameter with its pointer, its
/// relative_to when it has one and its numbers as given. ReadStudy(EncodeStudy(s)) gives back s;
/// its dump() is canonical (object keys sorted), so equal studies have equal text.
nlohmann::json EncodeStudy(const Study& study);

}  // namespace nonholo
