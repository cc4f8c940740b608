#pragma once
/// @file study_json.h
/// The study document (SPEC section 8) <-> engine/study.h structs, and the JSON (and CSV) bodies
/// of the study API: the only code that knows their field names.
///
///     {"name", "description",
///      "base": a scenario document | {"preset": NAME},
///      "design": {"type": "grid"} | {"type": "monte_carlo" | "latin_hypercube" | "sobol",
///                                    "samples": S, "seed": SEED},
///      "parameters": [{"pointer": "/plant/m", "relative_to": POINTER (optional),
///                      one of "values": [x...], "linspace": [a, b, n], "geomspace" (or
///                      "logspace"): [a, b, n], "distribution": {"type", "min", "max", "mean",
///                      "sd", "mu", "sigma"}}]}
///
/// Each design type has its own table of fields (DesignShape), so a new design (an optimiser
/// with its own fields) is one more entry.

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "engine/scenario/scenario_fields.h"
#include "engine/studies/study.h"
#include "engine/studies/study_statistics.h"
#include "server/jobs/study_comparison.h"
#include "server/jobs/study_executor.h"
#include "server/jobs/study_report.h"
#include "server/json/plant_json.h"
#include "server/json/preset_files.h"
#include "server/store/store.h"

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
/// (DecodeScenario, a described plant's model named in `plants`), its issues pointed into
/// "/base/...". The design defaults to "grid" and the seed of a random design to 0. Does not
/// validate the study itself (see DecodeStudy).
StudyDecodeResult ReadStudy(const nlohmann::json& doc, const PresetLookup& presets,
                            const PresetFiles& plants = PresetFiles(kDefaultPlantsDir));

/// ReadStudy, then, when it found nothing, ValidateStudy (the definition, each parameter alone
/// and every expanded sample, N bounded by `limits`).
StudyDecodeResult DecodeStudy(const nlohmann::json& doc, const PresetLookup& presets,
                              const StudyLimits& limits,
                              const PresetFiles& plants = PresetFiles(kDefaultPlantsDir));

/// The resolved study document: the base as a full scenario (EncodeScenario), the design with
/// its fields (samples and seed for the random designs), each parameter with its pointer, its
/// relative_to when it has one and its numbers as given. ReadStudy(EncodeStudy(s)) gives back s;
/// its dump() is canonical (object keys sorted), so equal studies have equal text.
nlohmann::json EncodeStudy(const Study& study);

// ---------------------------------------------------------------------------------------------
// API bodies.

/// The summary of a stored study (`study` is its decoded document): {"id", "name",
/// "description", "design", "status", "samples", "samples_done", "progress" (samples_done over
/// the samples it runs), "controllers": [{"index", "type", "label"}], "parameters": [{"pointer",
/// "unit", "relative_to" (null when none)}], "counts": {"succeeded", "failed", "by_reason"},
/// "created_at", "started_at", "finished_at", "error" (null or {"reason", "message"}),
/// "executor", "shard": {"index", "count"}}.
nlohmann::json EncodeStudySummary(const StudyRecord& record, const Study& study);

/// The shards of a study run on a cluster: [{"index", "state", "samples", "samples_done",
/// "job"}].
nlohmann::json EncodeShards(const std::vector<ShardStatus>& shards);

/// The summary of a stored study whose document cannot be read (`why`): no controllers, no
/// parameters, error {"reason": "unreadable", "message": why}.
nlohmann::json EncodeUnreadableStudySummary(const StudyRecord& record, const std::string& why);

/// The statistics object of GET /api/studies/{id} (README, "Studies"); `grid_metrics` (indices
/// into SampleMetrics()) are the metrics whose grid cells are included.
nlohmann::json EncodeStudyStatistics(const StudyReport& report, const Study& study,
                                     const std::vector<std::size_t>& grid_metrics);

/// GET /api/studies/compare: {"metric", "unit", "studies": [{"id", "name", "state", "design",
/// "samples", "samples_done", "controllers": [{"index", "label", "type", "n", "n_succeeded",
/// "n_failed", "median", "ecdf": {"x", "p"}}]}], "paired": [{"a": {"study", "controller"},
/// "b": {...}, "statistics": {"n", "wins", "losses", "ties", "win_rate", "lo", "hi", "n_ratio",
/// "median_ratio"}}] | null, "reason": why not paired | null}.
nlohmann::json EncodeStudyComparison(const StudyComparison& comparison);

/// One sample row: {"sample", "controller", "label", "status", "reason" (null unless failed),
/// "message" (null when empty), "t_reached", "parameters": [values], "metrics": {name:
/// value|null} (all null for a failed run), "partial_metrics" (a failed run: its metrics over
/// [0, t_reached], else null), "t_norm", "assumption2_holds" (null without Tbar), "rhs_evals",
/// "wall_time", "objective"}.
nlohmann::json EncodeSampleRow(const SampleRow& row, const Study& study);

/// A page of rows: {"parameters": [pointers], "metrics": [names], "samples": [rows],
/// "next_cursor"}.
nlohmann::json EncodeSamplePage(const std::vector<SampleRow>& rows, const Study& study,
                                const std::optional<std::string>& next_cursor);

/// The CSV header: sample, controller, label, status, reason, t_reached, the parameters'
/// pointers, every metric's name, t_norm, assumption2_holds, rhs_evals, wall_time.
std::string StudyCsvHeader(const Study& study);
/// Appends one CSV line of a row (non-finite numbers as nan, inf or -inf; a failed run's
/// metric cells empty: its t_reached says how far it got).
void AppendStudyCsvRow(std::string& out, const SampleRow& row, const Study& study);

/// One controller's points of a scatter plot.
struct ScatterSeries {
  std::vector<std::uint64_t> sample;
  std::vector<double> x;
  std::vector<double> y;
  std::vector<bool> failed;
  std::size_t n_succeeded = 0;  ///< succeeded runs, before thinning
  std::size_t n_failed = 0;     ///< failed runs, before thinning
};

/// {"x", "y", "controllers": [{"index", "label", "n_succeeded", "n_failed", "sample", "x", "y",
/// "failed"}]}.
nlohmann::json EncodeScatter(const std::string& x, const std::string& y, const Study& study,
                             const std::vector<ScatterSeries>& series);

/// The numeric fields of a scenario: [{"pointer", "description", "unit", "value", "default",
/// "min", "max" (the range offered to a study), "log_scale", "integer", "allowed": {"min",
/// "min_open", "max", "max_open", "nonzero", "text"} (the values the validation allows; null:
/// unbounded), and "nominal" for a described plant's true parameter}].
nlohmann::json EncodeNumericFields(const std::vector<NumericField>& fields);

}  // namespace nonholo
