#include "engine/simulation/registry.h"

#include <algorithm>
#include <stdexcept>

#include "engine/plants/described_plant.h"

namespace nonholo {

std::vector<std::string> PlantTypes() { return {"wmr", kDescribedPlantType}; }
std::vector<std::string> ReferenceTypes() {
  return {"circle", "line", "figure_eight", "sinusoid", "kinematic"};
}
std::vector<std::string> ControllerTypes() { return {"single_stage", "double_stage"}; }
std::vector<std::string> Integrators() { return {"dopri5", "rk4"}; }

bool IsPlanarShape(const std::string& reference_type) {
  return reference_type == "circle" || reference_type == "line" ||
         reference_type == "figure_eight" || reference_type == "sinusoid";
}

bool ControllerAcceptsPlant(const std::string& controller_type, const Plant& plant) {
  if (controller_type == "single_stage") return true;
  // Kanayama's kinematic law acts on the planar pose (x, y, heading; speed, turn_rate).
  if (controller_type == "double_stage") return plant.pose().has_value();
  return false;
}

bool ControllerAcceptsPlant(const std::string& controller_type, const std::string& plant_type) {
  const auto plants = PlantTypes();
  if (std::find(plants.begin(), plants.end(), plant_type) == plants.end()) return false;
  if (controller_type == "single_stage") return true;
  // A described plant's pose is in its description: only the Plant overload can tell.
  if (plant_type == kDescribedPlantType) return false;
  PlantConfig probe;
  probe.type = plant_type;
  return ControllerAcceptsPlant(controller_type, *MakePlant(probe));
}

std::string RefusalOf(const std::string& controller_type, const Plant& plant) {
  if (controller_type == "double_stage") {
    return "controller 'double_stage' (Fierro-Lewis on the pose) needs a plant with a pose (x, "
           "y, heading; speed, turn_rate), and plant '" +
           plant.type() + "' declares none; single_stage drives any plant";
  }
  return "controller '" + controller_type + "' cannot drive plant '" + plant.type() + "'";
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

PlantModels MakePlantModels(const Scenario& scenario) {
  return {MakePlant(scenario.plant), MakeNominalPlant(scenario.plant, scenario.nominal)};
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
  throw std::invalid_argument("reference type '" + c.type + "' is no planar shape");
}

std::unique_ptr<PlantReference> MakePlantReference(
    const Scenario& scenario, const Plant& plant,
    std::vector<std::unique_ptr<VelocityProfile>> profiles) {
  const ReferenceConfig& c = scenario.reference;
  std::unique_ptr<Reference> shape = IsPlanarShape(c.type) ? MakeReference(c) : nullptr;
  Vec initial = ToVec(scenario.initial.q);
  const std::vector<std::string> names = plant.coordinate_names();
  for (const auto& [name, value] : c.initial) {
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end()) {
      throw std::invalid_argument("reference.initial: plant '" + plant.type() +
                                  "' has no coordinate '" + name + "'");
    }
    initial(it - names.begin()) = value;
  }
  return std::make_unique<PlantReference>(plant, std::move(shape), initial, std::move(profiles));
}

std::vector<std::unique_ptr<VelocityProfile>> MakeVelocityProfiles(const ReferenceConfig& config,
                                                                   const Plant& plant) {
  const std::vector<std::string> names = plant.velocity_names();
  std::vector<std::unique_ptr<VelocityProfile>> profiles(names.size());
  for (const auto& [name, text] : config.velocities) {
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end()) {
      throw std::invalid_argument("reference.velocities: plant '" + plant.type() +
                                  "' has no velocity '" + name + "'");
    }
    profiles[static_cast<std::size_t>(it - names.begin())] =
        std::make_unique<ExpressionVelocity>(text);
  }
  return profiles;
}

std::unique_ptr<Controller> MakeController(const Scenario& scenario, std::size_t index,
                                           const PlantModels& models) {
  const ControllerConfig& c = scenario.controllers.at(index);
  const std::string type = ControllerType(c);
  if (!ControllerAcceptsPlant(type, *models.plant)) {
    throw std::invalid_argument(RefusalOf(type, *models.plant));
  }
  if (const auto* single = std::get_if<SingleStageConfig>(&c.params)) {
    return std::make_unique<SingleStageController>(*single, models.nominal);
  }
  const auto& dbl = std::get<DoubleStageConfig>(c.params);
  return std::make_unique<DoubleStageController>(
      dbl, dbl.knowledge == ModelKnowledge::kExact ? models.plant : models.nominal);
}

std::unique_ptr<Controller> MakeController(const Scenario& scenario, std::size_t index) {
  const auto plants = PlantTypes();
  if (std::find(plants.begin(), plants.end(), scenario.plant.type) == plants.end()) {
    throw std::invalid_argument("unknown plant type '" + scenario.plant.type + "'");
  }
  return MakeController(scenario, index, MakePlantModels(scenario));
}

}  // namespace nonholo
