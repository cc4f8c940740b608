#pragma once
/// @file registry.h
/// The registry of plants, references, controllers and integrators: names and factories.

#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "engine/simulation/closed_loop.h"
#include "engine/control/controller.h"
#include "engine/control/double_stage.h"
#include "engine/plants/plant.h"
#include "engine/simulation/reference.h"
#include "engine/scenario/scenario.h"
#include "engine/control/single_stage.h"
#include "engine/plants/wmr.h"

namespace nonholo {

/// Names accepted for the type fields (for validation messages and the API description).
std::vector<std::string> PlantTypes();       ///< {"wmr", "described"}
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
/// The same for any plant of a scenario: a described plant's nominal model is its description
/// with the nominal parameter values and no friction (SPEC 3.2, 9.1).
std::unique_ptr<Plant> MakeNominalPlant(const PlantConfig& plant, const NominalConfig& nominal);

/// The reference trajectory. Throws std::invalid_argument for an unknown type.
std::unique_ptr<Reference> MakeReference(const ReferenceConfig& config);

/// Controller `index` of the scenario, given only what it may know (nominal values, or the true
/// plant for double-stage "exact" knowledge). Throws std::invalid_argument on a bad pairing.
std::unique_ptr<Controller> MakeController(const Scenario& scenario, std::size_t index);

/// The robot's parameters: the true plant's, or the nominal ones (no friction) the controllers
/// are told.
WmrParameters WmrParametersOf(const PlantConfig& config);
WmrParameters NominalWmrParameters(const NominalConfig& nominal);

/// Builds the closed loop of controller `index` of a valid scenario and returns visit(loop).
/// With `compiled`, a pair of registered plant and controller types gets its compiled loop
/// (ClosedLoopT of the fixed-size plant model and the law instantiated for it: fixed-size
/// state, no virtual call on the hot path); otherwise, and for any pair without one, the loop
/// runs through the general Plant and Controller interfaces. Both share the physics and the
/// control laws and give the same numbers up to round-off.
template <class Visitor>
decltype(auto) VisitClosedLoop(const Scenario& s, std::size_t index, bool compiled,
                               Visitor&& visit) {
  const std::unique_ptr<Reference> reference = MakeReference(s.reference);
  const ControllerConfig& c = s.controllers.at(index);
  if (compiled && s.plant.type == WmrModel::type()) {
    const WmrModel plant(WmrParametersOf(s.plant));
    const WmrModel nominal(NominalWmrParameters(s.nominal));
    if (const auto* single = std::get_if<SingleStageConfig>(&c.params)) {
      const SingleStageLaw<WmrModel> law(*single, nominal);
      return visit(
          ClosedLoopT<WmrModel, SingleStageLaw<WmrModel>>(plant, *reference, law, s.disturbance));
    }
    const auto& dbl = std::get<DoubleStageConfig>(c.params);
    const DoubleStageLaw<WmrModel> law(dbl,
                                       dbl.knowledge == ModelKnowledge::kExact ? plant : nominal);
    return visit(
        ClosedLoopT<WmrModel, DoubleStageLaw<WmrModel>>(plant, *reference, law, s.disturbance));
  }
  const std::unique_ptr<Plant> plant = MakePlant(s.plant);
  const std::unique_ptr<Controller> controller = MakeController(s, index);
  return visit(ClosedLoop(*plant, *reference, *controller, s.disturbance));
}

}  // namespace nonholo
