#pragma once
/// @file scenario.h
/// The scenario as plain structs: what the engine simulates. The JSON codec (server/) maps the
/// scenario document onto these structs; the default member initializers below are the one
/// place where defaults are defined, and they are the paper's Section V values.

#include <array>
#include <cstddef>
#include <map>
#include <memory>
#include <string>
#include <variant>
#include <vector>

namespace nonholo {

class DescribedModel;

/// The plant type of a plant described as data (SPEC 9).
inline constexpr const char* kDescribedPlantType = "described";

/// The true plant, used only to simulate: the wheeled mobile robot of Section V (type "wmr",
/// the fields below), or a plant described as data (type "described": `model` and `parameters`).
struct PlantConfig {
  std::string type = "wmr";  ///< plant type; required in the document
  double m = 3.0;            ///< mass (kg)
  double Ic = 5.625;         ///< moment of inertia about the vertical axis at P_c (kg m^2)
  double d = 0.2;            ///< distance from the wheel axle centre P to the mass centre P_c (m)
  double R = 0.13;           ///< wheel radius (m)
  double L = 0.75;           ///< half of the axle length (m)
  /// Friction coefficients [cx, cy, cphi] of F = [cx (x' + sin x), cy y', cphi (phi' - sin phi)]
  /// (N s/m, N s/m, N m s/rad).
  std::vector<double> friction = {0.05, 0.08, 0.065};
  /// Type "described": the compiled description, shared by every plant built from it.
  std::shared_ptr<const DescribedModel> model;
  /// Type "described": the true value of every parameter of the description, in its order.
  std::vector<double> parameters;
};

/// What the controllers are told about the plant (nominal values; never the true plant).
struct NominalConfig {
  double m = 3.0;     ///< nominal mass mhat (kg)
  double Ic = 5.625;  ///< nominal inertia Ihat (kg m^2)
  double d = 0.2;     ///< nominal mass-centre offset dhat (m)
  double R = 0.15;    ///< nominal wheel radius Rhat (m)
  double L = 0.6;     ///< nominal half axle length Lhat (m)
  /// Plant type "described": the value the controllers are told of every parameter of the
  /// description, in its order.
  std::vector<double> parameters;
};

/// Initial conditions; q' must satisfy the constraint A(q) q' = 0.
struct InitialConfig {
  std::vector<double> q = {2.5, -1.5, 0.5};    ///< q(0) (m, m, rad)
  std::vector<double> qdot = {0.0, 0.0, 0.6};  ///< q'(0) (m/s, m/s, rad/s)
};

/// Reference trajectory. Fields used depend on type:
/// - "circle": centre, radius, rate: q_d = [cx + rho sin(w t), cy - rho cos(w t), w t].
/// - "line": start, heading, speed: p_d = start + speed t [cos heading, sin heading].
/// - "figure_eight": centre, size, period: p_d = c + [a sin(w t), (a/2) sin(2 w t)], w = 2 pi/T.
/// - "sinusoid": amplitude, wavelength, speed: p_d = [v t, A sin(2 pi v t / lambda)].
/// - "kinematic": any plant; q_d from q_d' = S(q_d) u_d(t), q_d(0) from `initial`, u_d(t) from
///   `velocities`.
/// A shape (the first four) drives the plant's pose; the plant's other coordinates are integrated
/// from q_d' = S(q_d) u_d starting at `initial` (default: initial.q), its other velocities follow
/// `velocities` (default "0").
struct ReferenceConfig {
  std::string type = "circle";              ///< reference type; required in the document
  std::vector<double> center = {0.0, 0.0};  ///< circle / figure-eight centre (m)
  double radius = 2.0;                      ///< circle radius rho (m)
  double rate = 1.0;                        ///< circle angular rate w (rad/s)
  std::vector<double> start = {0.0, 0.0};   ///< line start point (m)
  double heading = 0.0;                     ///< line heading (rad)
  double speed = 1.0;                       ///< line speed, sinusoid forward speed along x (m/s)
  double size = 2.0;                        ///< figure-eight half width a (m)
  double period = 20.0;                     ///< figure-eight period T (s)
  double amplitude = 1.0;                   ///< sinusoid amplitude A (m)
  double wavelength = 10.0;                 ///< sinusoid wavelength lambda (m)
  /// q_d,j(0) by coordinate name, for the coordinates the shape does not give (unit of q_j).
  std::map<std::string, double> initial;
  /// u_d,i(t) by velocity name, as an expression of t (s), for the velocities the shape does
  /// not give (unit of u_i).
  std::map<std::string, std::string> velocities;
};

/// External disturbance on the right-hand side of (1): tau_d,i = a_i sin(w t + p_i) (N, N, N m).
struct DisturbanceConfig {
  bool enabled = true;
  std::vector<double> amplitude = {0.1, 0.3, 0.01};                           ///< a_i
  double omega = 0.002;                                                       ///< w (rad/s)
  std::vector<double> phase = {0.0, 1.5707963267948966, 1.5707963267948966};  ///< p_i (rad)
};

/// The proposed single-stage adaptive controller (10)-(15).
struct SingleStageConfig {
  std::vector<double> K = {14.5, 145.0};        ///< diagonal of K (r entries)
  std::vector<double> P = {14.5, 14.5, 145.0};  ///< diagonal of P (n entries)
  std::vector<double> alpha = {35.0, 25.0};     ///< alpha_0, alpha_1 (1/s)
  double eps0 = 0.0625;                         ///< epsilon_0 of (15b)
  double eps1 = 25.0;                           ///< epsilon_1 of (15b)
  double eps = 1.0;                             ///< saturation width epsilon of sat(e_u, eps)
  double Tbar = 0.3;                            ///< known bound Tbar of Assumption 2, in [0, 1)
  std::vector<double> theta0 = {0.005, 0.005};  ///< th_0(0), th_1(0)
  double gamma0 = 0.005;                        ///< gamma(0)
};

/// How much the double-stage controller knows of the plant.
enum class ModelKnowledge { kNominal, kExact };

/// The Fierro-Lewis double-stage backstepping controller (kinematic + computed torque).
struct DoubleStageConfig {
  std::vector<double> k = {0.4, 0.2, 2.0};  ///< kinematic gains k1 (1/s), k2 (1/m^2), k3 (1/m)
  std::vector<double> K4 = {20.0, 20.0};    ///< diagonal of the velocity gain K4 (1/s)
  /// Joint gains kj (1/s), one per joint of the plant, in the plant's joint order; empty: 2 each.
  std::vector<double> kj;
  ModelKnowledge knowledge = ModelKnowledge::kNominal;  ///< "nominal" or "exact"
};

/// One controller of the scenario; the simulation runs once per controller.
struct ControllerConfig {
  std::string label;  ///< display name; defaults to the type
  std::variant<SingleStageConfig, DoubleStageConfig> params;
};

/// Integration and output settings.
struct SimulationConfig {
  double duration = 4.0;              ///< simulated horizon T (s)
  std::string integrator = "dopri5";  ///< "dopri5" (adaptive) or "rk4" (fixed step)
  double rtol = 1e-8;                 ///< dopri5 relative tolerance
  double atol = 1e-10;                ///< dopri5 absolute tolerance
  double dt = 1e-4;                   ///< rk4 fixed step h (s)
  double max_step = 0.0;              ///< dopri5 largest step (s); 0 means unbounded
  double record_rate = 1000.0;        ///< rate of the stored series (Hz); divides metrics_rate
  double metrics_rate = 10000.0;      ///< rate of the metric grid f_s (Hz)
  double settling_tol = 0.05;         ///< tube radius for settling times (units of the signal)
  double state_bound = 1e6;           ///< a state entry beyond this magnitude means divergence
  double max_rhs_evals = 5e7;         ///< right-hand-side evaluation budget
  double wall_time_limit = 600.0;     ///< wall-clock budget (s)
};

/// Most controllers one scenario may hold (one run each).
inline constexpr std::size_t kMaxControllers = 16;

/// A whole scenario document.
struct Scenario {
  std::string name = "unnamed";
  std::string description;
  PlantConfig plant;
  NominalConfig nominal;
  InitialConfig initial;
  ReferenceConfig reference;
  DisturbanceConfig disturbance;
  std::vector<ControllerConfig> controllers;
  SimulationConfig simulation;
};

/// Type name of a controller config ("single_stage" or "double_stage").
std::string ControllerType(const ControllerConfig& c);

/// One problem found in a scenario: the JSON pointer of the field and what is wrong with it.
struct ScenarioIssue {
  std::string pointer;  ///< e.g. "/plant/m" or "/controllers/1/K4/0"
  std::string message;  ///< what is wrong and what is allowed
};

/// Checks ranges, sizes and pairings (SPEC section 7). Returns every issue found (empty: valid).
std::vector<ScenarioIssue> Validate(const Scenario& s);

class Plant;
/// The same checks for a run on `plant`, without the plant and nominal sections (the plant
/// replaces them): sizes, names and pairings against plant's.
std::vector<ScenarioIssue> Validate(const Scenario& s, const Plant& plant);

}  // namespace nonholo
