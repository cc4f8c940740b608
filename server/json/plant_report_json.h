#pragma once
/// @file plant_report_json.h
/// The API's views of plant descriptions: the list entry of GET /api/plants and the check report
/// of POST /api/plants/check (and `nonholo plant check --json`).

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "engine/plants/plant_checks.h"
#include "engine/plants/plant_description.h"

namespace nonholo {

/// {name, description, n, m, r, coordinates, velocities, inputs ([{name, unit}]), parameters
/// ([{name, value, nominal, unit, min?, max?, doc}]), pose (bool), points ([names])}. `name` is
/// the file's stem, the name a scenario's "model" takes.
nlohmann::json EncodePlantSummary(const std::string& name, const PlantDescription& d);

/// The check report of SPEC 9.3 of a description that passed every check: {name, sizes: {n, m,
/// r}, points (the sample points: q(0) and kCheckPoints more), checks: [{name, condition, worst,
/// tolerance, bound ("max": worst <= tolerance, "min": worst >= tolerance), passed, at: {point
/// (0: q(0)), q, q_dot}}], mbar: {eigenvalue_min, eigenvalue_max, condition} (over the points),
/// tape: {instructions, rhs_autodiff_instructions, rhs_double_instructions, rhs_seconds}}.
nlohmann::json EncodePlantCheck(const PlantDescription& d, const PlantCheckReport& report);

/// One problem of a checked description: at its JSON pointer, what is wrong and what is allowed,
/// and for an expression that does not parse the 1-based column of the offending character (0:
/// none).
struct PlantIssue {
  std::string pointer;
  std::string message;
  int column = 0;
};

/// What checking one description document gives: its report, or every issue.
struct PlantCheckResult {
  PlantDescription description;            ///< as read (meaningful when it was read)
  std::optional<PlantCheckReport> report;  ///< when every check passed
  /// Every problem at its JSON pointer below the document: of reading it, of compiling it (an
  /// expression that does not parse with its column), or of the checks (with the point).
  std::vector<PlantIssue> issues;
  std::string summary;  ///< what kind of problem, e.g. "2 check(s) of the description fail"
};

/// Reads `doc` as a description (DecodePlantDescription), compiles it and checks its true plant
/// at q(0) = 0 (CompileAndCheck, SPEC 9.3): the one path of `POST /api/plants/check` and
/// `nonholo plant check`.
PlantCheckResult CheckPlantDocument(const nlohmann::json& doc);

/// The value the controllers are told for parameter `p` of `d`: its `nominal` entry, else its
/// true value.
double NominalValue(const PlantDescription& d, const DescribedParameter& p);

}  // namespace nonholo
