#include "engine/simulation/registry.h"

#include <algorithm>
#include <stdexcept>

#include "engine/plants/described_plant.h"

namespace nonholo {

std::vector<std::string> PlantTypes() { return {"wmr", kDescribedPlantType}; }
std::vector<std::string> ReferenceTypes() { return {"circle", "line", "figure_eight", "sinusoid"}; }
std::vector<std::string> ControllerTypes() { return {"single_stage", "double_stage"}; }
std::vector<std::string> Integrators() { return {"dopri5", "rk4"}; }

bool ControllerAcceptsPlant(const std::string& controller_type, const std::string& plant_type) {
  const auto plants = PlantTypes();
  if (std::find(plants.begin(), plants.end(), plant_type) == plants.end()) return false;
  if (controller_type == "single_stage") return true;
  // Kanayama's kinematic law is written for unicycle kinematics q = [x, y, phi]; a described
  // plant's pose is checked by Validate.
  if (controller_type == "double_stage") {
    return plant_type == "wmr" || plant_type == kDescribedPlantType;
  }
  return false;
}

namespace {

/// Mass and geometry (m, Ic, d, R, L) of a plant or nominal config; no friction.
template <class Config>
WmrParameters MassAndGeometry(const Config& c) {
  WmrParameters p;
  p.m = c.m;
  p.Ic = c.Ic;
  p.d = c.d;
  p.R = c.R;
  p.L = c.L;
  p.friction = {0.0, 0.0, 0.0};
  return p;
}

}  // namespace

WmrParameters WmrParametersOf(const PlantConfig& config) {
  if (config.friction.size() != 3) throw std::invalid_argument("plant.friction needs 3 entries");
  WmrParameters p = MassAndGeometry(config);
  std::copy(config.friction.begin(), config.friction.end(), p.friction.begin());
  return p;
}

WmrParameters NominalWmrParameters(const NominalConfig& nominal) {
  return MassAndGeometry(nominal);
}

std::unique_ptr<Plant> MakePlant(const PlantConfig& config) {
  if (config.type == kDescribedPlantType) {
    if (!config.model) throw std::invalid_argument("plant type 'described' needs its model");
    return std::make_unique<DescribedPlant>(config.model, config.parameters, true);
  }
  if (config.type != "wmr") throw std::invalid_argument("unknown plant type '" + config.type + "'");
  return std::make_unique<WheeledMobileRobot>(WmrParametersOf(config));
}

std::unique_ptr<Plant> MakeNominalPlant(const std::string& plant_type,
                                        const NominalConfig& nominal) {
  if (plant_type != "wmr") throw std::invalid_argument("unknown plant type '" + plant_type + "'");
  return std::make_unique<WheeledMobileRobot>(NominalWmrParameters(nominal));
}

std::unique_ptr<Plant> MakeNominalPlant(const PlantConfig& plant, const NominalConfig& nominal) {
  if (plant.type != kDescribedPlantType) return MakeNominalPlant(plant.type, nominal);
  if (!plant.model) throw std::invalid_argument("plant type 'described' needs its model");
  return std::make_unique<DescribedPlant>(plant.model, nominal.parameters, false);
}

std::unique_ptr<Reference> MakeReference(const ReferenceConfig& c) {
  if (c.type == "circle") {
    return std::make_unique<CircleReference>(c.center.at(0), c.center.at(1), c.radius, c.rate);
  }
  if (c.type == "line") {
    return std::make_unique<LineReference>(c.start.at(0), c.start.at(1), c.heading, c.speed);
  }
  if (c.type == "figure_eight") {
    return std::make_unique<FigureEightReference>(c.center.at(0), c.center.at(1), c.size, c.period);
  }
  if (c.type == "sinusoid") {
    return std::make_unique<SinusoidReference>(c.amplitude, c.wavelength, c.speed);
  }
  throw std::invalid_argument("unknown reference type '" + c.type + "'");
}

std::unique_ptr<Controller> MakeController(const Scenario& scenario, std::size_t index) {
  const ControllerConfig& c = scenario.controllers.at(index);
  const std::string type = ControllerType(c);
  if (!ControllerAcceptsPlant(type, scenario.plant.type)) {
    throw std::invalid_argument("controller '" + type + "' does not accept plant '" +
                                scenario.plant.type + "'");
  }
  if (const auto* single = std::get_if<SingleStageConfig>(&c.params)) {
    return std::make_unique<SingleStageController>(
        *single, MakeNominalPlant(scenario.plant, scenario.nominal));
  }
  const auto& dbl = std::get<DoubleStageConfig>(c.params);
  return std::make_unique<DoubleStageController>(
      dbl, dbl.knowledge == ModelKnowledge::kExact
               ? MakePlant(scenario.plant)
               : MakeNominalPlant(scenario.plant, scenario.nominal));
}

}  // namespace nonholo
