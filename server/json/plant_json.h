#pragma once
/// @file plant_json.h
/// The codec of a plant description (SPEC 9.1): the only code that knows its field names. Reads
/// `data/plants/NAME.json` or a scenario's inline `model` into a PlantDescription, reporting every
/// problem with its JSON pointer, and writes it back.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "engine/plants/plant_description.h"
#include "engine/scenario/scenario.h"

namespace nonholo {

/// The outcome of DecodePlantDescription; `description` is meaningful only when `issues` is
/// empty.
struct PlantDecodeResult {
  PlantDescription description;
  std::vector<ScenarioIssue> issues;
};

/// Reads a description found at JSON pointer `pointer` of its document ("" for a file of
/// data/plants, "/plant/model" inline in a scenario). Reports, each with its pointer: a document
/// over kMaxDescriptionBytes (serialized), wrong types, non-finite numbers, missing required
/// fields (name, coordinates, velocities, inputs, input_matrix, constraints, null_space and one of
/// kinetic_energy, inertia), unknown fields naming the allowed ones, and every issue of
/// ValidateDescription (sizes, names, bounds) at its pointer.
PlantDecodeResult DecodePlantDescription(const nlohmann::json& doc, const std::string& pointer);

/// The JSON pointer of `where` below the description's own pointer `base`, e.g.
/// "/plant/model/null_space/3/0" or "/plant/model/parameters/2/value".
std::string DescriptionPointer(const std::string& base, const DescriptionLocation& where);

/// `issues` (of ValidateDescription or of loading a DescribedPlant) as scenario issues with
/// pointers below `base`.
std::vector<ScenarioIssue> DescriptionIssues(const std::string& base,
                                             const std::vector<DescriptionIssue>& issues);

/// The description as a document; DecodePlantDescription(EncodePlantDescription(d), "") gives
/// back `d`. Optional members are written only when set (pose, min, max), lists only when not
/// empty (friction, joints, points, domain).
nlohmann::json EncodePlantDescription(const PlantDescription& d);

}  // namespace nonholo
