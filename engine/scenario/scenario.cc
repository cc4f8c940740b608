// Validation of a scenario (SPEC section 7): ranges, sizes, type names and pairings.
#include "engine/scenario/scenario.h"

#include <cmath>
#include <limits>
#include <span>
#include <stdexcept>
#include <string_view>

#include "engine/format.h"
#include "engine/plants/described_plant.h"
#include "engine/scenario/scenario_fields.h"
#include "engine/simulation/integrator.h"
#include "engine/simulation/registry.h"

namespace nonholo {

namespace {

bool Contains(const std::vector<std::string>& names, const std::string& name) {
  for (const auto& n : names) {
    if (n == name) return true;
  }
  return false;
}

/// One object of the scenario with its field table, whose number fields are checked against the
/// values the table allows.
template <class T>
struct Part {
  std::string prefix;  ///< its pointer: "/plant", "/controllers/1"
  std::span<const Field<T>> fields;
  const T& object;
};

/// The field `name` of the part's table (a name the table lacks is a defect of this file).
template <class T>
const Field<T>& FieldOf(const Part<T>& part, std::string_view name) {
  for (const Field<T>& f : part.fields) {
    if (f.name == name) return f;
  }
  throw std::logic_error("the field table of " + part.prefix + " has no field '" +
                         std::string(name) + "'");
}

/// Collects issues; every check names the JSON pointer of the field it looks at.
class Checker {
 public:
  explicit Checker(std::vector<ScenarioIssue>* issues) : issues_(issues) {}

  void Fail(const std::string& pointer, std::string message) {
    issues_->push_back({pointer, std::move(message)});
  }

  /// Reports a non-finite value; returns whether `v` is finite.
  bool Finite(const std::string& pointer, double v) {
    if (std::isfinite(v)) return true;
    Fail(pointer, "must be a finite number (got " + FormatNumber(v) + ")");
    return false;
  }
  /// Reports a value outside the values the field allows (FieldInfo::allowed) or, for a count,
  /// not a whole number.
  void Allowed(const std::string& pointer, double v, const FieldInfo& info) {
    if (!Finite(pointer, v)) return;
    if (!Allows(info.allowed, v)) {
      Fail(pointer, "must be " + Describe(info.allowed) + " (got " + FormatNumber(v) + ")" +
                        std::string(info.allowed.why));
    } else if (info.integer && v != std::floor(v)) {
      Fail(pointer, "must be an integer (got " + FormatNumber(v) + ")");
    }
  }

  /// The number field `name` of `part`, against its table's allowed values.
  template <class T>
  void Number(const Part<T>& part, std::string_view name) {
    const Field<T>& f = FieldOf(part, name);
    Allowed(part.prefix + "/" + std::string(name), part.object.*std::get<double T::*>(f.member),
            f.info);
  }

  /// The vector field `name` of `part`: its size (when known, i.e. >= 0; `what` its entries)
  /// and every entry against the table's allowed values.
  template <class T>
  void Numbers(const Part<T>& part, std::string_view name, int size, std::string_view what) {
    const Field<T>& f = FieldOf(part, name);
    Vector(part.prefix + "/" + std::string(name),
           part.object.*std::get<std::vector<double> T::*>(f.member), size, what,
           [&](const std::string& p, double x) { Allowed(p, x, f.info); });
  }

  /// Checks the size of `v` (when `size` is known, i.e. >= 0) and applies `each` to every entry
  /// with its own pointer ("/initial/q/2").
  template <class Check>
  void Vector(const std::string& pointer, const std::vector<double>& v, int size,
              std::string_view what, Check each) {
    if (size >= 0 && v.size() != static_cast<std::size_t>(size)) {
      Fail(pointer, "must have " + std::to_string(size) + " entries (" + std::string(what) +
                        "), got " + std::to_string(v.size()));
      return;
    }
    for (std::size_t i = 0; i < v.size(); ++i) each(pointer + "/" + std::to_string(i), v[i]);
  }
  /// Reports a name that is not in `allowed`; returns whether it is allowed.
  bool Name(const std::string& pointer, const std::string& name,
            const std::vector<std::string>& allowed, std::string_view what = "type") {
    if (Contains(allowed, name)) return true;
    Fail(pointer,
         "unknown " + std::string(what) + " '" + name + "'; allowed: " + JoinNames(allowed));
    return false;
  }

  /// Number of issues found so far.
  std::size_t count() const { return issues_->size(); }

 private:
  std::vector<ScenarioIssue>* issues_;
};

/// Sizes of the plant: n coordinates, r inputs; -1 when the plant type is unknown.
struct Dimensions {
  int n = -1;
  int r = -1;
  int joints = -1;
};

/// The parameter values of a described plant: one per parameter of the description, each
/// finite and within the parameter's min and max, named /PREFIX/parameters/NAME.
void CheckParameterValues(const std::string& prefix, const PlantDescription& d,
                          const std::vector<double>& values, Checker& c) {
  const std::string at = prefix + "/parameters";
  if (values.size() != d.parameters.size()) {
    c.Fail(at, "must give " + std::to_string(d.parameters.size()) +
                   " parameter values, one per parameter of the description (got " +
                   std::to_string(values.size()) + ")");
    return;
  }
  for (std::size_t i = 0; i < values.size(); ++i) {
    const DescribedParameter& p = d.parameters[i];
    const std::string pointer = at + "/" + p.name;
    if (!c.Finite(pointer, values[i])) continue;
    if (const FieldRange range = RangeOf(p); !Allows(range, values[i])) {
      c.Fail(pointer, "must be " + Describe(range) + " (" + p.doc + ", " + p.unit + "), got " +
                          FormatNumber(values[i]));
    }
  }
}

/// A described plant: its model and the true and nominal values of its parameters.
void CheckDescribedPlant(const Scenario& s, Checker& c) {
  if (!s.plant.model) {
    c.Fail("/plant/model",
           "required for plant type 'described': a name of data/plants or a whole description");
    return;
  }
  const PlantDescription& d = s.plant.model->description();
  CheckParameterValues("/plant", d, s.plant.parameters, c);
  CheckParameterValues("/nominal", d, s.nominal.parameters, c);
}

void CheckPlant(const Scenario& s, Checker& c) {
  const PlantConfig& p = s.plant;
  c.Name("/plant/type", p.type, PlantTypes());
  if (p.type == kDescribedPlantType) {
    CheckDescribedPlant(s, c);
    return;
  }
  const Part<PlantConfig> plant{"/plant", scenario_fields::kPlant, p};
  for (const char* name : {"m", "Ic", "d", "R", "L"}) c.Number(plant, name);
  c.Numbers(plant, "friction", 3, "cx, cy, cphi");
  const Part<NominalConfig> nominal{"/nominal", scenario_fields::kNominal, s.nominal};
  for (const char* name : {"m", "Ic", "d", "R", "L"}) c.Number(nominal, name);
}

/// How far q'(0) may be off the constraint, relative to |q'(0)|: typed input of six significant
/// digits is within it. The run starts from the projection of q'(0) onto the constraint.
constexpr double kConstraintTolerance = 1e-6;

/// Initial conditions: sizes, finiteness and the constraint A(q) q' = 0.
void CheckInitial(const Scenario& s, const Plant* plant, Checker& c) {
  const InitialConfig& init = s.initial;
  const int n = plant ? plant->n() : -1;
  const std::size_t before = c.count();
  const Part<InitialConfig> initial{"/initial", scenario_fields::kInitial, init};
  c.Numbers(initial, "q", n, "generalized coordinates q");
  c.Numbers(initial, "qdot", n, "generalized velocities q'");
  if (!plant || c.count() != before) return;

  const Vec q = ToVec(init.q), qdot = ToVec(init.qdot);
  const double residual = (plant->A(q) * qdot).norm();
  if (!(residual <= kConstraintTolerance * qdot.norm())) {
    c.Fail(
        "/initial/qdot",
        "violates the nonholonomic constraint A(q) q' = 0 at q(0) (|A(q) q'| = " +
            FormatNumber(residual) + ", more than " + FormatNumber(kConstraintTolerance) +
            " |q'|)" +
            (plant->type() == "wmr" ? "; for the wmr, qdot_y cos(phi) - qdot_x sin(phi) must be 0"
                                    : "; q' = S(q) u for some u satisfies it"));
  }
}

/// The index of `name` in `names`, or -1.
int IndexOf(const std::vector<std::string>& names, const std::string& name) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

/// reference.initial and reference.velocities against the plant: known names, none of the pose
/// with a shape, every one for a kinematic reference, finite values, expressions that parse.
void CheckReferenceNames(const ReferenceConfig& ref, const Plant& plant, Checker& c) {
  const bool shape = IsPlanarShape(ref.type);
  const std::optional<PoseIndices> pose = plant.pose();
  if (shape && !pose) {
    c.Fail("/reference/type", "the planar shape '" + ref.type + "' drives a plant's pose (x, y, " +
                                  "heading; speed, turn_rate), and plant '" + plant.type() +
                                  "' declares none; use type 'kinematic'");
    return;
  }
  const std::vector<std::string> coordinates = plant.coordinate_names();
  const std::vector<std::string> velocities = plant.velocity_names();
  for (const auto& [name, value] : ref.initial) {
    const std::string at = "/reference/initial/" + EscapeToken(name);
    const int j = IndexOf(coordinates, name);
    if (j < 0) {
      c.Fail(at, "unknown coordinate '" + name + "'; allowed: " + JoinNames(coordinates));
    } else if (shape && (j == pose->x || j == pose->y || j == pose->heading)) {
      c.Fail(at, "coordinate '" + name + "' is the pose's; the shape '" + ref.type + "' gives it");
    } else {
      c.Finite(at, value);
    }
  }
  for (const auto& [name, text] : ref.velocities) {
    const std::string at = "/reference/velocities/" + EscapeToken(name);
    const int i = IndexOf(velocities, name);
    if (i < 0) {
      c.Fail(at, "unknown velocity '" + name + "'; allowed: " + JoinNames(velocities));
    } else if (shape && (i == pose->speed || i == pose->turn_rate)) {
      c.Fail(at, "velocity '" + name + "' is the pose's; the shape '" + ref.type + "' gives it");
    } else if (const std::optional<std::string> error = VelocityExpressionError(text)) {
      c.Fail(at, *error);
    }
  }
  if (shape) return;
  for (const std::string& name : coordinates) {
    if (!ref.initial.contains(name)) {
      c.Fail("/reference/initial", "a kinematic reference needs q_d(0) of every coordinate (" +
                                       JoinNames(coordinates) + "); '" + name + "' is missing");
    }
  }
  for (const std::string& name : velocities) {
    if (!ref.velocities.contains(name)) {
      c.Fail("/reference/velocities", "a kinematic reference needs u_d(t) of every velocity (" +
                                          JoinNames(velocities) + "); '" + name + "' is missing");
    }
  }
}

void CheckReference(const ReferenceConfig& ref, const Plant* plant, Checker& c) {
  if (!c.Name("/reference/type", ref.type, ReferenceTypes())) return;
  if (plant) CheckReferenceNames(ref, *plant, c);
  const Part<ReferenceConfig> shape{"/reference", ReferenceFields(ref.type), ref};
  if (ref.type == "circle") {
    c.Numbers(shape, "center", 2, "x, y");
    c.Number(shape, "radius");
    c.Number(shape, "rate");
  } else if (ref.type == "line") {
    c.Numbers(shape, "start", 2, "x, y");
    c.Number(shape, "heading");
    c.Number(shape, "speed");
  } else if (ref.type == "figure_eight") {
    c.Numbers(shape, "center", 2, "x, y");
    c.Number(shape, "size");
    c.Number(shape, "period");
  } else if (ref.type == "sinusoid") {
    for (const char* name : {"amplitude", "wavelength", "speed"}) c.Number(shape, name);
  }
}

void CheckDisturbance(const DisturbanceConfig& dist, int n, Checker& c) {
  const Part<DisturbanceConfig> part{"/disturbance", scenario_fields::kDisturbance, dist};
  c.Numbers(part, "amplitude", n, "one per coordinate");
  c.Number(part, "omega");
  c.Numbers(part, "phase", n, "one per coordinate");
}

void CheckController(const std::string& at, const SingleStageConfig& g, Dimensions dim,
                     Checker& c) {
  const Part<SingleStageConfig> part{at, scenario_fields::kSingleStage, g};
  c.Numbers(part, "K", dim.r, "diagonal of K, one per input");
  c.Numbers(part, "P", dim.n, "diagonal of P, one per coordinate");
  c.Numbers(part, "alpha", 2, "alpha_0, alpha_1");
  for (const char* name : {"eps0", "eps1", "eps", "Tbar"}) c.Number(part, name);
  c.Numbers(part, "theta0", 2, "th_0(0), th_1(0)");
  c.Number(part, "gamma0");
}

void CheckController(const std::string& at, const DoubleStageConfig& g, Dimensions dim,
                     Checker& c) {
  const Part<DoubleStageConfig> part{at, scenario_fields::kDoubleStage, g};
  c.Numbers(part, "k", 3, "k1, k2, k3");
  c.Numbers(part, "K4", dim.r, "diagonal of K4, one per input");
  if (!g.kj.empty()) c.Numbers(part, "kj", dim.joints, "one gain per joint of the plant");
}

void CheckControllers(const Scenario& s, const Plant* plant, Dimensions dim, Checker& c) {
  if (s.controllers.empty()) {
    c.Fail("/controllers",
           "at least one controller is required; allowed types: " + JoinNames(ControllerTypes()));
    return;
  }
  if (s.controllers.size() > kMaxControllers) {
    c.Fail("/controllers", "at most " + std::to_string(kMaxControllers) + " controllers (got " +
                               std::to_string(s.controllers.size()) + ")");
    return;
  }
  for (std::size_t i = 0; i < s.controllers.size(); ++i) {
    const ControllerConfig& ctl = s.controllers[i];
    const std::string at = "/controllers/" + std::to_string(i);
    const std::string type = ControllerType(ctl);
    if (!c.Name(at + "/type", type, ControllerTypes())) continue;
    if (plant && !ControllerAcceptsPlant(type, *plant))
      c.Fail(at + "/type", RefusalOf(type, *plant));
    std::visit([&](const auto& params) { CheckController(at, params, dim, c); }, ctl.params);
  }
}

/// Most metric grid samples of a run, duration * metrics_rate.
constexpr double kMaxMetricSamples = 1e8;

/// The step of the integrator against the evaluation budget: rk4 takes ceil(T / dt) steps of 4
/// evaluations, dopri5 at least ceil(T / max_step) steps of 6 (when max_step bounds them).
void CheckStepBudget(const SimulationConfig& sim, Checker& c) {
  const bool rk4 = sim.integrator == "rk4";
  const double step = rk4 ? sim.dt : sim.max_step;
  if (!rk4 && sim.max_step == 0) return;
  const double per_step = rk4 ? 4.0 : 6.0;
  const double most_steps = std::floor(sim.max_rhs_evals / per_step);
  const std::string pointer = rk4 ? "/simulation/dt" : "/simulation/max_step";
  if (most_steps < 1) {
    c.Fail("/simulation/max_rhs_evals", "must be >= " + FormatNumber(per_step) + " for " +
                                            sim.integrator + " (one step), got " +
                                            FormatNumber(sim.max_rhs_evals));
  } else if (!(StepCount(sim.duration, step) <= most_steps)) {
    // The smallest step that fits, up to rounding of duration / step.
    double smallest = sim.duration / most_steps;
    while (StepCount(sim.duration, smallest) > most_steps) {
      smallest = std::nextafter(smallest, std::numeric_limits<double>::infinity());
    }
    c.Fail(pointer, "must be >= " + FormatNumber(smallest) + " s for duration " +
                        FormatNumber(sim.duration) + " s: max_rhs_evals = " +
                        FormatNumber(sim.max_rhs_evals) + " allows at most " +
                        FormatNumber(most_steps) + " steps of " + FormatNumber(per_step) +
                        " right-hand-side evaluations (got " + FormatNumber(step) + ")");
  }
}

void CheckSimulation(const SimulationConfig& sim, Checker& c) {
  const std::size_t before = c.count();
  const Part<SimulationConfig> part{"/simulation", scenario_fields::kSimulation, sim};
  c.Number(part, "duration");
  c.Name("/simulation/integrator", sim.integrator, Integrators(), "integrator");
  for (const char* name : {"rtol", "atol", "dt"}) c.Number(part, name);
  const bool rk4 = sim.integrator == "rk4";
  if (rk4 && std::isfinite(sim.dt) && std::isfinite(sim.duration) && sim.dt > sim.duration &&
      sim.duration > 0) {
    c.Fail("/simulation/dt",
           "must be <= duration (" + FormatNumber(sim.duration) + "), got " + FormatNumber(sim.dt));
  }
  for (const char* name : {"max_step", "record_rate", "metrics_rate"}) c.Number(part, name);
  if (std::isfinite(sim.record_rate) && std::isfinite(sim.metrics_rate) && sim.record_rate > 0 &&
      sim.metrics_rate > 0) {
    // k = metrics_rate / record_rate must be an integer >= 1 (it is the record stride; a ratio
    // that underflows to 0 or overflows to inf is none).
    const double ratio = sim.metrics_rate / sim.record_rate;
    if (!(std::isfinite(ratio) && std::round(ratio) >= 1) ||
        std::abs(ratio - std::round(ratio)) > 1e-9 * ratio) {
      c.Fail("/simulation/metrics_rate", "must be an integer multiple of record_rate (" +
                                             FormatNumber(sim.record_rate) + "), got " +
                                             FormatNumber(sim.metrics_rate));
    } else if (sim.duration > 0 && std::isfinite(sim.duration) &&
               sim.metrics_rate > kMaxMetricSamples / sim.duration) {
      c.Fail("/simulation/metrics_rate",
             "must be <= " + FormatNumber(kMaxMetricSamples / sim.duration) + " Hz for duration " +
                 FormatNumber(sim.duration) + " s (duration * metrics_rate at most " +
                 FormatNumber(kMaxMetricSamples) + " metric samples), got " +
                 FormatNumber(sim.metrics_rate));
    }
  }
  for (const char* name : {"settling_tol", "state_bound", "max_rhs_evals", "wall_time_limit"}) {
    c.Number(part, name);
  }
  if (c.count() == before) CheckStepBudget(sim, c);
}

/// Everything but the plant section, against the plant's sizes and names (null: unknown plant).
void CheckForPlant(const Scenario& s, const Plant* plant, Checker& c) {
  const Dimensions dim =
      plant ? Dimensions{plant->n(), plant->r(), static_cast<int>(plant->joints().size())}
            : Dimensions{};
  CheckInitial(s, plant, c);
  CheckReference(s.reference, plant, c);
  CheckDisturbance(s.disturbance, dim.n, c);
  CheckControllers(s, plant, dim, c);
  CheckSimulation(s.simulation, c);
}

}  // namespace

std::string ControllerType(const ControllerConfig& c) {
  return std::holds_alternative<SingleStageConfig>(c.params) ? "single_stage" : "double_stage";
}

std::vector<ScenarioIssue> Validate(const Scenario& s) {
  std::vector<ScenarioIssue> issues;
  Checker c(&issues);
  CheckPlant(s, c);

  // The dimensions come from the plant type alone (its parameters may still be invalid).
  std::unique_ptr<Plant> plant;
  if (s.plant.type == kDescribedPlantType) {
    // A described plant's sizes come from its description; its values are checked above.
    if (s.plant.model && c.count() == 0) plant = MakePlant(s.plant);
  } else if (Contains(PlantTypes(), s.plant.type)) {
    PlantConfig probe;
    probe.type = s.plant.type;
    plant = MakePlant(probe);
  }
  CheckForPlant(s, plant.get(), c);
  return issues;
}

std::vector<ScenarioIssue> Validate(const Scenario& s, const Plant& plant) {
  std::vector<ScenarioIssue> issues;
  Checker c(&issues);
  CheckForPlant(s, &plant, c);
  return issues;
}

}  // namespace nonholo
