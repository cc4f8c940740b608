#pragma once
/// @file registry.h
/// The registry of plants, references, controllers and integrators: names and factories.

#include <memory>
#include <string>
#include <vector>

#include "engine/controller.h"
#include "engine/plant.h"
#include "engine/reference.h"
#include "engine/scenario.h"

namespace nonholo {

/// Names accepted for the type fields (for validation messages and the API description).
std::vector<std::string> PlantTypes();       ///< {"wmr"}
std::vector<std::string> ReferenceTypes();   ///< {"circle", "line", "figure_eight", "sinusoid"}
std::vector<std::string> ControllerTypes();  ///< {"single_stage", "double_stage"}
std::vector<std::string> Integrators();      ///< {"dopri5", "rk4"}

/// Whether a controller type can drive a plant type (the double-stage law needs unicycle
/// kinematics; the single-stage law accepts any plant).
bool ControllerAcceptsPlant(const std::string& controller_type, const std::string& plant_type);

/// The true plant of a scenario. Throws std::invalid_argument for an unknown type.
std::unique_ptr<Plant> MakePlant(const PlantConfig& config);

/// The model a controller is told about: the nominal values, no friction, same plant type.
std::unique_ptr<Plant> MakeNominalPlant(const std::string& plant_type,
                                        const NominalConfig& nominal);

/// The reference trajectory. Throws std::invalid_argument for an unknown type.
std::unique_ptr<Reference> MakeReference(const ReferenceConfig& config);

/// Controller `index` of the scenario, given only what it may know (nominal values, or the true
/// plant for double-stage "exact" knowledge). Throws std::invalid_argument on a bad pairing.
std::unique_ptr<Controller> MakeController(const Scenario& scenario, std::size_t index);

}  // namespace nonholo
