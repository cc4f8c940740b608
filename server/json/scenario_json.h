#pragma once
/// @file scenario_json.h
/// The JSON codec: the only code that knows the field names of the scenario document (SPEC
/// section 7) and of the result objects (README, API contract). Everything else works on the
/// engine's structs.

#include <cstddef>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/simulation/metrics.h"
#include "engine/scenario/scenario.h"
#include "engine/simulation/simulation.h"
#include "server/json/preset_files.h"

namespace nonholo {

/// The outcome of ParseJsonLimited: a value, or an error.
struct ParseResult {
  std::optional<nlohmann::json> value;  ///< the document; empty on error
  std::string error;                    ///< what is wrong, with line and column; empty on success
  /// Where a syntax error was found: the 1-based byte position (the input's length + 1 when it
  /// ends too early); 0 for the limits checked on values (nesting, duplicate keys), which name
  /// the value by `pointer` instead.
  std::size_t position = 0;
  /// JSON pointer of the value being read when the error occurred (e.g. "/plant/m" for a number
  /// out of double range); empty when the error is not inside a known value.
  std::string pointer;
};

/// Parses `body` as one JSON document. Rejects malformed JSON (with line, column and byte
/// offset), nesting deeper than `max_depth` arrays/objects, numbers out of double range (e.g.
/// 1e999, or 1e-400, which would read as 0; reported with their pointer and literal text) and
/// duplicate object keys. Never throws.
ParseResult ParseJsonLimited(std::string_view body, int max_depth = 32);

/// Most characters (Unicode code points) of the scenario's `name` and of a controller's `label`.
inline constexpr std::size_t kMaxNameChars = 200;
/// Most characters of the scenario's `description`.
inline constexpr std::size_t kMaxDescriptionChars = 2000;

/// The outcome of DecodeScenario. `scenario` is meaningful only when `issues` is empty.
struct DecodeResult {
  Scenario scenario;
  std::vector<ScenarioIssue> issues;
};

/// Reads a scenario document into a default-constructed Scenario (the defaults are those of
/// engine/scenario.h). Reports, each with its JSON pointer: wrong types, non-finite numbers,
/// a name or label longer than kMaxNameChars (a description longer than kMaxDescriptionChars),
/// unknown fields at every level (naming the allowed ones), missing required fields
/// (plant.type, reference.type, controllers), unknown controller and reference types, an
/// unknown `knowledge`. Then merges the issues of Validate() (MergeIssues). A controller without a
/// label gets its type name as label. The reference object may carry only the fields of its type, a
/// controller only those of its type.
DecodeResult DecodeScenario(const nlohmann::json& doc);
/// The same, with a described plant's `"model": "NAME"` looked up in `plants` (the one-argument
/// form: in kDefaultPlantsDir). A described plant is compiled and checked here (SPEC 9.3, 9.5):
/// its issues name their JSON pointers below /plant/model.
DecodeResult DecodeScenario(const nlohmann::json& doc, const PresetFiles& plants);

/// Appends to `issues` those of `more` whose pointer neither equals, contains nor lies inside the
/// pointer of an issue in `issues` as it was (so that no field is reported twice).
void MergeIssues(std::vector<ScenarioIssue>& issues, std::vector<ScenarioIssue> more);

/// The full resolved document: every field with its value (defaults applied). The reference
/// carries only the fields of its type; each controller carries "type", "label" and the fields
/// of its type. DecodeScenario(EncodeScenario(s)) gives back `s`.
nlohmann::json EncodeScenario(const Scenario& s);

/// Metrics in the README shape: {"rate", "samples", "table1": {"e_q", "e_u", "tau"},
/// "e_q": {...}, "e_u": {...}, "tau": {...}, "effort"}; each signal object has "table_norm",
/// "l2", "rms", "max", "final", "iae", "max_abs", "settling_time" (null when it never settles)
/// and "ultimate_bound".
nlohmann::json EncodeMetrics(const Metrics& m);

/// The assumption report in the README shape: {"t_norm", "tbar" (null when the controller has
/// none), "assumption2_holds", "bbar_rank", "r", "property3_residual", "constraint_residual",
/// "warnings"}.
nlohmann::json EncodeAssumptions(const AssumptionReport& a);

/// Run counters: {"rhs_evals", "steps", "rejected_steps", "wall_time"}.
nlohmann::json EncodeRunStats(const RunStats& s);

/// One finished run of controller `index` of `s`, as `nonholo simulate --json` prints it:
/// {"controller" (type), "label", "status", "reason" (null unless failed), "message" (null when
/// empty), "t_reached", "metrics", "assumptions", "stats"}.
nlohmann::json EncodeRunSummary(const Scenario& s, std::size_t index, const RunResult& r);

/// Issues as [{"pointer": "/plant/m", "message": "..."}, ...].
nlohmann::json EncodeIssues(const std::vector<ScenarioIssue>& issues);

}  // namespace nonholo
