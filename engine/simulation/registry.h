#pragma once
/// @file registry.h
/// The registry of plants, references, controllers and integrators: names and factories.

#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "engine/control/controller.h"
#include "engine/control/double_stage.h"
#include "engine/control/single_stage.h"
#include "engine/plants/plant.h"
#include "engine/plants/wmr.h"
#include "engine/scenario/scenario.h"
#include "engine/simulation/closed_loop.h"
#include "engine/simulation/plant_reference.h"
#include "engine/simulation/reference.h"

namespace nonholo {

/// Names accepted for the type fields (for validation messages and the API description).
std::vector<std::string> PlantTypes();  ///< {"wmr", "described"}
/// {"circle", "line", "figure_eight", "sinusoid", "kinematic"}: the planar shapes, then the
/// reference of any plant.
std::vector<std::string> ReferenceTypes();
std::vector<std::string> ControllerTypes();  ///< {"single_stage", "double_stage"}
std::vector<std::string> Integrators();      ///< {"dopri5", "rk4"}

/// Whether a reference type is a planar shape, which drives the plant's pose.
bool IsPlanarShape(const std::string& reference_type);

/// Whether a controller type can drive a plant: the single-stage law any plant, the double-stage
/// law one with a pose (Kanayama's kinematic law acts on it).
bool ControllerAcceptsPlant(const std::string& controller_type, const Plant& plant);
/// The same for a registered plant type (false for an unknown one; for "described" true only for
/// the single-stage law, since a described plant's pose is in its description).
bool ControllerAcceptsPlant(const std::string& controller_type, const std::string& plant_type);
/// Why ControllerAcceptsPlant is false, for a validation message.
std::string RefusalOf(const std::string& controller_type, const Plant& plant);

/// The plant models of one run: the true plant, simulated, and the model the controllers are
/// told about (nominal values, no friction).
struct PlantModels {
  std::shared_ptr<const Plant> plant;
  std::shared_ptr<const Plant> nominal;
};
/// The plant models of a scenario's registered plant type.
PlantModels MakePlantModels(const Scenario& scenario);

/// The true plant of a scenario. Throws std::invalid_argument for an unknown type.
std::unique_ptr<Plant> MakePlant(const PlantConfig& config);

/// The model a controller is told about: the nominal values, no friction, same plant type.
std::unique_ptr<Plant> MakeNominalPlant(const std::string& plant_type,
                                        const NominalConfig& nominal);
/// The same for any plant of a scenario: a described plant's nominal model is its description
/// with the nominal parameter values and no friction (SPEC 3.2, 9.1).
std::unique_ptr<Plant> MakeNominalPlant(const PlantConfig& plant, const NominalConfig& nominal);

/// The planar shape of a reference config. Throws std::invalid_argument for a type that is no
/// shape.
std::unique_ptr<Reference> MakeReference(const ReferenceConfig& config);

/// The reference of a scenario on `plant` (which must outlive it): the shape, if any, on the
/// pose; q_d(0) of the other coordinates from reference.initial, else initial.q; u_d from
/// `profiles` (r entries, null: 0; see MakeVelocityProfiles). Throws std::invalid_argument when
/// the plant does not fit the reference.
std::unique_ptr<PlantReference> MakePlantReference(
    const Scenario& scenario, const Plant& plant,
    std::vector<std::unique_ptr<VelocityProfile>> profiles);

/// The reference velocities of `config` on `plant`: r entries, at the index of velocity NAME the
/// expression reference.velocities.NAME of t, compiled, with its derivative in t by automatic
/// differentiation; null for a velocity without one (0). Throws std::invalid_argument for an
/// unknown name or an expression that does not parse.
std::vector<std::unique_ptr<VelocityProfile>> MakeVelocityProfiles(const ReferenceConfig& config,
                                                                   const Plant& plant);

/// Controller `index` of the scenario, given only what it may know (the nominal model, or the
/// true plant for double-stage "exact" knowledge). Throws std::invalid_argument on a bad pairing.
std::unique_ptr<Controller> MakeController(const Scenario& scenario, std::size_t index,
                                           const PlantModels& models);
/// The same with the models of the scenario's registered plant type.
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
/// Builds the general closed loop of controller `index` of a scenario that is valid for
/// models.plant (see Validate(scenario, plant)), with the reference velocities `profiles` (see
/// MakePlantReference), and returns visit(loop).
template <class Visitor>
decltype(auto) VisitGeneralLoop(const Scenario& s, std::size_t index, const PlantModels& models,
                                std::vector<std::unique_ptr<VelocityProfile>> profiles,
                                Visitor&& visit) {
  const std::unique_ptr<PlantReference> reference =
      MakePlantReference(s, *models.plant, std::move(profiles));
  const std::unique_ptr<Controller> controller = MakeController(s, index, models);
  return visit(ClosedLoop(*models.plant, *reference, *controller, s.disturbance));
}

template <class Visitor>
decltype(auto) VisitClosedLoop(const Scenario& s, std::size_t index, bool compiled,
                               Visitor&& visit) {
  const ControllerConfig& c = s.controllers.at(index);
  if (compiled && s.plant.type == WmrModel::type() && IsPlanarShape(s.reference.type)) {
    const std::unique_ptr<Reference> reference = MakeReference(s.reference);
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
  const PlantModels models = MakePlantModels(s);
  return VisitGeneralLoop(s, index, models, MakeVelocityProfiles(s.reference, *models.plant),
                          std::forward<Visitor>(visit));
}

}  // namespace nonholo
