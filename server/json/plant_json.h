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
#include "server/json/json_reader.h"
#include "server/json/preset_files.h"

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

/// Where a scenario's `"model": "NAME"` is looked up, relative to the working directory as the
/// presets are.
inline constexpr const char* kDefaultPlantsDir = "data/plants";

/// A scenario's described plant as read, before it is compiled (SPEC 9.5): the description and
/// the parameter values the scenario gives by name for the true plant and the nominal model.
struct DescribedPlantSection {
  bool present = false;          ///< whether the plant's type is "described"
  PlantDescription description;  ///< valid when `present` and no issue was reported
  std::vector<std::pair<std::string, double>> parameters;  ///< /plant/parameters
  std::vector<std::pair<std::string, double>> nominal;     ///< /nominal/parameters
};

/// Reads the members of `"plant": {"type": "described", "model": NAME or {...}, "parameters":
/// {NAME: value}}` (type already read): a NAME of `plants` (an unknown one lists the available
/// ones; a problem in the file is reported at /plant/model, naming the file and the pointer in
/// it) or an inline description (problems at their pointers below /plant/model).
void ReadDescribedPlant(ObjectReader& plant, const PresetFiles& plants, DescribedPlantSection* out);
/// Reads `"nominal": {"parameters": {NAME: value}}` of a described plant.
void ReadDescribedNominal(ObjectReader& nominal, DescribedPlantSection* out);
/// Compiles the description, checks it (SPEC 9.3) with the scenario's true and nominal values
/// at q(0) = initial.q, and fills s->plant.model, s->plant.parameters (the description's values,
/// then the scenario's) and s->nominal.parameters (the true values, then the description's
/// `nominal`, then the scenario's). Unknown parameter names are reported naming the allowed ones.
void ResolveDescribedPlant(const DescribedPlantSection& section, Scenario* s, Issues* issues);
/// The plant and nominal objects of a scenario with a described plant: the whole description
/// inline and every parameter's value, so that the stored scenario does not depend on a file.
void EncodeDescribedPlant(const Scenario& s, nlohmann::json* plant, nlohmann::json* nominal);

}  // namespace nonholo
