#pragma once
/// @file scenario_fields.h
/// The field table of the scenario document: for every struct of engine/scenario.h, the name of
/// each field in the document, the member it maps to and, for numbers, what the field means, its
/// unit and how a range of values to offer follows from its value. On top of the table: the
/// numeric leaves of a scenario addressed by JSON pointer (RFC 6901), "/plant/m",
/// "/plant/friction/0", "/controllers/0/K/1", read and written by pointer (what a study varies),
/// and the list of every numeric leaf of a scenario with its unit and an offered range.
///
/// The "type" fields of the plant, the reference and the controllers and the controllers'
/// "label" are not in the tables: they are names that select the other fields.
/// Units are those of the wheeled mobile robot ("wmr", the one plant type): q = [x, y, phi].

#include <cstddef>
#include <limits>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "engine/scenario/scenario.h"

namespace nonholo {

/// How the range offered for a numeric field follows from its value v (see NumericFields).
enum class FieldScale {
  kNotNumeric,  ///< a string, a flag or a name: never a study parameter
  kLinear,      ///< a magnitude: [v/2, 2 v]; [0, span] when v = 0
  kLog,         ///< a magnitude spanning decades (gains, tolerances): [v/10, 10 v], geometric
  kOffset,      ///< a signed coordinate or angle: [v - span, v + span]
};

/// What a field means and how to offer values for it.
struct FieldInfo {
  std::string_view description;             ///< a few words, e.g. "true mass"
  std::span<const std::string_view> units;  ///< one unit, or one per vector entry ("1": none)
  FieldScale scale = FieldScale::kNotNumeric;
  double span = 0.0;  ///< half width of a kOffset range; upper end of a range when v = 0
  double cap = std::numeric_limits<double>::infinity();  ///< largest value offered
  bool integer = false;  ///< a count: only whole numbers are meaningful
};

/// The member a field maps to.
template <class T>
using FieldMember = std::variant<double T::*, std::vector<double> T::*, std::string T::*, bool T::*,
                                 ModelKnowledge T::*, std::map<std::string, double> T::*,
                                 std::map<std::string, std::string> T::*>;

/// One field of a struct: its name in the document, its member and what it means.
template <class T>
struct Field {
  std::string_view name;
  FieldMember<T> member;
  FieldInfo info = {};
};

/// The field tables, one per struct, in document order.
namespace scenario_fields {

inline constexpr std::string_view kOne[] = {"1"};
inline constexpr std::string_view kMixed[] = {""};  ///< the paper's adaptive laws mix units
inline constexpr std::string_view kKg[] = {"kg"};
inline constexpr std::string_view kKgM2[] = {"kg m^2"};
inline constexpr std::string_view kM[] = {"m"};
inline constexpr std::string_view kS[] = {"s"};
inline constexpr std::string_view kHz[] = {"Hz"};
inline constexpr std::string_view kRad[] = {"rad"};
inline constexpr std::string_view kRadPerS[] = {"rad/s"};
inline constexpr std::string_view kMPerS[] = {"m/s"};
inline constexpr std::string_view kPerS[] = {"1/s"};
inline constexpr std::string_view kQ[] = {"m", "m", "rad"};
inline constexpr std::string_view kQdot[] = {"m/s", "m/s", "rad/s"};
inline constexpr std::string_view kFriction[] = {"N s/m", "N s/m", "N m s/rad"};
inline constexpr std::string_view kForce[] = {"N", "N", "N m"};
/// K maps e_u = [nu, omega] to the reduced input [N, N m]; P maps e_q through S^T.
inline constexpr std::string_view kGainK[] = {"N s/m", "N m s/rad"};
inline constexpr std::string_view kGainP[] = {"N/m", "N/m", "N m/rad"};
inline constexpr std::string_view kKinematic[] = {"1/s", "1/m^2", "1/m"};

inline constexpr FieldInfo Linear(std::string_view what, std::span<const std::string_view> units,
                                  double span = 1.0) {
  return {what, units, FieldScale::kLinear, span};
}
inline constexpr FieldInfo Log(std::string_view what, std::span<const std::string_view> units,
                               double span = 1.0) {
  return {what, units, FieldScale::kLog, span};
}
inline constexpr FieldInfo Offset(std::string_view what, std::span<const std::string_view> units,
                                  double span) {
  return {what, units, FieldScale::kOffset, span};
}
inline constexpr FieldInfo Capped(FieldInfo info, double cap) {
  info.cap = cap;
  return info;
}

inline constexpr Field<PlantConfig> kPlant[] = {
    {"m", &PlantConfig::m, Linear("true mass m", kKg)},
    {"Ic", &PlantConfig::Ic, Linear("true inertia I_c", kKgM2)},
    {"d", &PlantConfig::d, Linear("true axle-to-mass-centre offset d", kM, 0.5)},
    {"R", &PlantConfig::R, Linear("true wheel radius R", kM)},
    {"L", &PlantConfig::L, Linear("true half axle length L", kM)},
    {"friction", &PlantConfig::friction, Linear("friction [cx, cy, cphi]", kFriction, 0.2)}};

inline constexpr Field<NominalConfig> kNominal[] = {
    {"m", &NominalConfig::m, Linear("nominal mass mhat", kKg)},
    {"Ic", &NominalConfig::Ic, Linear("nominal inertia Ihat", kKgM2)},
    {"d", &NominalConfig::d, Linear("nominal offset dhat", kM, 0.5)},
    {"R", &NominalConfig::R, Linear("nominal wheel radius Rhat", kM)},
    {"L", &NominalConfig::L, Linear("nominal half axle length Lhat", kM)}};

inline constexpr Field<InitialConfig> kInitial[] = {
    {"q", &InitialConfig::q, Offset("initial pose q(0)", kQ, 1.0)},
    {"qdot", &InitialConfig::qdot, Offset("initial velocity q'(0)", kQdot, 1.0)}};

inline constexpr Field<DisturbanceConfig> kDisturbance[] = {
    {"enabled", &DisturbanceConfig::enabled},
    {"amplitude", &DisturbanceConfig::amplitude, Linear("disturbance amplitude a", kForce)},
    {"omega", &DisturbanceConfig::omega, Linear("disturbance rate w", kRadPerS, 0.01)},
    {"phase", &DisturbanceConfig::phase, Offset("disturbance phase p", kRad, 3.14159)}};

inline constexpr Field<SimulationConfig> kSimulation[] = {
    {"duration", &SimulationConfig::duration, Capped(Linear("horizon T", kS), 3600.0)},
    {"integrator", &SimulationConfig::integrator},
    {"rtol", &SimulationConfig::rtol, Capped(Log("dopri5 relative tolerance", kOne), 0.1)},
    {"atol", &SimulationConfig::atol, Log("dopri5 absolute tolerance", kMixed)},
    {"dt", &SimulationConfig::dt, Log("rk4 step h", kS)},
    {"max_step", &SimulationConfig::max_step, Linear("dopri5 largest step (0: none)", kS, 0.01)},
    {"record_rate", &SimulationConfig::record_rate, Linear("rate of the stored series", kHz)},
    {"metrics_rate", &SimulationConfig::metrics_rate, Linear("metric grid rate f_s", kHz)},
    {"settling_tol", &SimulationConfig::settling_tol, Linear("settling tube radius", kMixed)},
    {"state_bound", &SimulationConfig::state_bound, Log("divergence bound on the state", kMixed)},
    {"max_rhs_evals",
     &SimulationConfig::max_rhs_evals,
     {"right-hand-side evaluation budget", kOne, FieldScale::kLog, 1.0,
      std::numeric_limits<double>::infinity(), true}},
    {"wall_time_limit", &SimulationConfig::wall_time_limit, Linear("wall-clock budget", kS)}};

/// reference.initial (q_d(0) by coordinate, /reference/initial/NAME, in the coordinate's unit)
/// and reference.velocities (expressions of t), the same for every reference type.
inline constexpr Field<ReferenceConfig> kReferenceInitial = {
    "initial", &ReferenceConfig::initial,
    Offset("reference initial coordinate q_d(0)", kMixed, 1.0)};
inline constexpr Field<ReferenceConfig> kReferenceVelocities = {"velocities",
                                                                &ReferenceConfig::velocities};
inline constexpr Field<ReferenceConfig> kKinematicReference[] = {kReferenceInitial,
                                                                 kReferenceVelocities};

inline constexpr Field<ReferenceConfig> kCircle[] = {
    {"center", &ReferenceConfig::center, Offset("circle centre", kM, 1.0)},
    {"radius", &ReferenceConfig::radius, Linear("circle radius rho", kM)},
    {"rate", &ReferenceConfig::rate, Linear("circle angular rate w", kRadPerS)},
    kReferenceInitial,
    kReferenceVelocities};
inline constexpr Field<ReferenceConfig> kLine[] = {
    {"start", &ReferenceConfig::start, Offset("line start point", kM, 1.0)},
    {"heading", &ReferenceConfig::heading, Offset("line heading", kRad, 3.14159)},
    {"speed", &ReferenceConfig::speed, Linear("line speed", kMPerS)},
    kReferenceInitial,
    kReferenceVelocities};
inline constexpr Field<ReferenceConfig> kFigureEight[] = {
    {"center", &ReferenceConfig::center, Offset("figure-eight centre", kM, 1.0)},
    {"size", &ReferenceConfig::size, Linear("figure-eight half width a", kM)},
    {"period", &ReferenceConfig::period, Linear("figure-eight period T", kS)},
    kReferenceInitial,
    kReferenceVelocities};
inline constexpr Field<ReferenceConfig> kSinusoid[] = {
    {"amplitude", &ReferenceConfig::amplitude, Linear("sinusoid amplitude A", kM)},
    {"wavelength", &ReferenceConfig::wavelength, Linear("sinusoid wavelength lambda", kM)},
    {"speed", &ReferenceConfig::speed, Linear("sinusoid forward speed", kMPerS)},
    kReferenceInitial,
    kReferenceVelocities};

/// The fields of one reference type (besides "type").
struct ReferenceShape {
  std::string_view type;
  std::span<const Field<ReferenceConfig>> fields;
};
inline constexpr ReferenceShape kReferenceShapes[] = {{"circle", kCircle},
                                                      {"line", kLine},
                                                      {"figure_eight", kFigureEight},
                                                      {"sinusoid", kSinusoid},
                                                      {"kinematic", kKinematicReference}};

inline constexpr Field<SingleStageConfig> kSingleStage[] = {
    {"K", &SingleStageConfig::K, Log("gain K (diagonal)", kGainK)},
    {"P", &SingleStageConfig::P, Log("gain P (diagonal)", kGainP)},
    {"alpha", &SingleStageConfig::alpha, Log("adaptation leakage alpha", kPerS)},
    {"eps0", &SingleStageConfig::eps0, Log("epsilon_0 of (15b)", kMixed)},
    {"eps1", &SingleStageConfig::eps1, Log("epsilon_1 of (15b)", kMixed)},
    {"eps", &SingleStageConfig::eps, Log("saturation width epsilon", kMixed)},
    {"Tbar", &SingleStageConfig::Tbar, Capped(Linear("Assumption 2 bound Tbar", kOne, 0.5), 0.95)},
    {"theta0", &SingleStageConfig::theta0, Log("initial th_0, th_1", kMixed, 0.01)},
    {"gamma0", &SingleStageConfig::gamma0, Log("initial gamma", kMixed, 0.01)}};

inline constexpr Field<DoubleStageConfig> kDoubleStage[] = {
    {"k", &DoubleStageConfig::k, Log("kinematic gains k1, k2, k3", kKinematic)},
    {"K4", &DoubleStageConfig::K4, Log("velocity gain K4 (diagonal)", kPerS)},
    {"kj", &DoubleStageConfig::kj, Log("joint gains kj, one per joint", kPerS)},
    {"knowledge", &DoubleStageConfig::knowledge}};

}  // namespace scenario_fields

/// The fields of a reference type (besides "type"); empty for an unknown type.
std::span<const Field<ReferenceConfig>> ReferenceFields(std::string_view type);
/// The fields of a controller's parameters (besides "type" and "label").
std::span<const Field<SingleStageConfig>> ControllerFields(const SingleStageConfig&);
std::span<const Field<DoubleStageConfig>> ControllerFields(const DoubleStageConfig&);

/// Where a JSON pointer leads in a scenario: a numeric leaf, or why not.
struct NumericLeaf {
  double* value = nullptr;          ///< the leaf; null when the pointer leads to no number
  const FieldInfo* info = nullptr;  ///< its field (for a vector, the vector's field)
  std::string unit;                 ///< unit of this leaf
  std::string error;                ///< what the pointer leads to instead, when value is null
};

/// Resolves an RFC 6901 pointer ("/plant/friction/0"; "~1" and "~0" unescape to "/" and "~")
/// to a numeric leaf of `s`: a number field, or an entry of a vector of numbers. Anything else
/// (an object, an array, a string, a flag, an unknown or out-of-range name or index, a field of
/// another reference or controller type) gives a null value and an error that says what is
/// there and what could be named instead.
NumericLeaf FindNumericLeaf(Scenario& s, std::string_view pointer);

/// The value at `pointer`. Throws std::invalid_argument (with FindNumericLeaf's error) when the
/// pointer does not lead to a number.
double GetNumericField(const Scenario& s, std::string_view pointer);

/// Sets the value at `pointer`. Throws std::invalid_argument like GetNumericField.
void SetNumericField(Scenario& s, std::string_view pointer, double value);

/// Whether JSON pointer `a` equals `b` or one contains the other ("/plant" and "/plant/m",
/// not "/plant/m" and "/plant/mu").
bool PointersOverlap(std::string_view a, std::string_view b);

/// One numeric leaf of a scenario with what to offer for it.
struct NumericField {
  std::string pointer;      ///< e.g. "/controllers/0/K/1"
  std::string description;  ///< e.g. "gain K (diagonal)"
  std::string unit;         ///< e.g. "N m s/rad"; "1": dimensionless; "": mixed units
  double value = 0.0;       ///< its value in the scenario
  /// The range offered, from the value v: kLinear [v/2, 2 v], kLog [v/10, 10 v], kOffset
  /// [v - span, v + span], [0, span] for a magnitude v = 0; clipped to the field's cap and
  /// rounded outwards to whole numbers for integer fields.
  double min = 0.0;
  double max = 0.0;
  bool log_scale = false;  ///< geometric spacing suits it (kLog and v > 0)
  bool integer = false;    ///< a count: only whole numbers are meaningful
};

/// Every numeric leaf of `s` in document order: the plant, nominal, initial, reference (of its
/// type), disturbance, each controller (of its type) and simulation fields.
std::vector<NumericField> NumericFields(const Scenario& s);

}  // namespace nonholo
