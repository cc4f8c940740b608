#pragma once
/// @file plant_report_json.h
/// The API's views of plant descriptions: the list entry of GET /api/plants and the check report
/// of POST /api/plants/check (and `nonholo plant check --json`).

#include <nlohmann/json.hpp>
#include <string>

#include "engine/plants/description_terms.h"
#include "engine/plants/plant_description.h"

namespace nonholo {

/// {name, description, n, m, r, coordinates, velocities, inputs ([{name, unit}]), parameters
/// ([{name, value, nominal, unit, min?, max?, doc}]), pose (bool), points ([names])}. `name` is
/// the file's stem, the name a scenario's "model" takes.
nlohmann::json EncodePlantSummary(const std::string& name, const PlantDescription& d);

/// The check report: {name, sizes: {n, m, r}, expressions, variables, graph_nodes,
/// tape: {operations, arithmetic, transcendental}} of a description whose terms all compiled.
nlohmann::json EncodePlantCheck(const PlantDescription& d, const TermsReport& terms);

/// The value the controllers are told for parameter `p` of `d`: its `nominal` entry, else its
/// true value.
double NominalValue(const PlantDescription& d, const DescribedParameter& p);

}  // namespace nonholo
