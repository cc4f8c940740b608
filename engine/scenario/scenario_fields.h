#pragma once
/// @file scenario_fields.h
/// The field table of the scenario document: for every struct of engine/scenario.h, the name of
/// each field in the document, the member it maps to and, for numbers, what the field means, its
/// unit, the values it allows (what the validation enforces) and how a range of values to offer
/// follows from its value. The default of a field is its member's default initializer in
/// engine/scenario.h, which the table reads through the member. The codec (server/json), the
/// validation (scenario.cc), /api/scenario-fields and, through it, the dashboard's forms read
/// these facts here; tests hold the OpenAPI document to them. On top of the table: the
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
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "engine/scenario/scenario.h"

namespace nonholo {

struct DescribedParameter;

/// How the range offered for a numeric field follows from its value v (see NumericFields).
enum class FieldScale {
  kNotNumeric,  ///< a string, a flag or a name: never a study parameter
  kLinear,      ///< a magnitude: [v/2, 2 v]; [0, span] when v = 0
  kLog,         ///< a magnitude spanning decades (gains, tolerances): [v/10, 10 v], geometric
  kOffset,      ///< a signed coordinate or angle: [v - span, v + span]
};

/// The values a number (or each entry of a vector of numbers) allows: finite, and
/// lo < v (lo_open) or lo <= v, v < hi (hi_open) or v <= hi, v != 0 when `nonzero`.
struct FieldRange {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;
  bool nonzero = false;
  std::string_view why = {};  ///< appended to the message of a value outside, e.g. "; it makes ..."
};

/// Whether `v` is finite and within `range`.
bool Allows(const FieldRange& range, double v);

/// The range as the validation's messages write it after "must be ": "> 0", ">= 0", "!= 0",
/// "in (0, 3600]", "in [1, 1e+18]"; "finite" when nothing else bounds it.
std::string Describe(const FieldRange& range);

/// What a field means, the values it allows and how to offer values for it.
struct FieldInfo {
  std::string_view description;             ///< a few words, e.g. "true mass"
  std::span<const std::string_view> units;  ///< one unit, or one per vector entry ("1": none)
  FieldScale scale = FieldScale::kNotNumeric;
  double span = 0.0;  ///< half width of a kOffset range; upper end of a range when v = 0
  double cap = std::numeric_limits<double>::infinity();  ///< largest value offered
  bool integer = false;     ///< a count: only whole numbers are meaningful (and allowed)
  FieldRange allowed = {};  ///< the values allowed (of each entry, for a vector)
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
/// The field allows `allowed` (besides being finite).
inline constexpr FieldInfo Within(FieldInfo info, FieldRange allowed) {
  info.allowed = allowed;
  return info;
}
inline constexpr double kInf = std::numeric_limits<double>::infinity();
/// v > 0, v >= 0 and v != 0.
inline constexpr FieldRange kPositive = {0.0, kInf, true};
inline constexpr FieldRange kNonNegative = {0.0, kInf};
inline constexpr FieldRange kNonZero = {-kInf, kInf, false, false, true};
inline constexpr FieldInfo Positive(FieldInfo info) { return Within(info, kPositive); }
inline constexpr FieldInfo NonNegative(FieldInfo info) { return Within(info, kNonNegative); }
/// A nominal Rhat or Lhat: > 0, else Bhat is singular.
inline constexpr FieldRange kBhatFactor = {
    0.0, kInf, true, false, false, "; it makes Bhat = (1/Rhat) [[1, 1], [Lhat, -Lhat]] singular"};

inline constexpr Field<PlantConfig> kPlant[] = {
    {"m", &PlantConfig::m, Positive(Linear("true mass m", kKg))},
    {"Ic", &PlantConfig::Ic,
     Positive(Linear("true moment of inertia I_c about the vertical axis at P_c", kKgM2))},
    {"d", &PlantConfig::d, NonNegative(Linear("true axle-to-mass-centre offset d", kM, 0.5))},
    {"R", &PlantConfig::R, Positive(Linear("true wheel radius R", kM))},
    {"L", &PlantConfig::L, Positive(Linear("true half axle length L", kM))},
    {"friction", &PlantConfig::friction,
     NonNegative(
         Linear("friction [cx, cy, cphi] of F = [cx (x' + sin x), cy y', cphi (phi' - sin phi)]",
                kFriction, 0.2))}};

inline constexpr Field<NominalConfig> kNominal[] = {
    {"m", &NominalConfig::m, Positive(Linear("nominal mass mhat", kKg))},
    {"Ic", &NominalConfig::Ic, Positive(Linear("nominal inertia Ihat", kKgM2))},
    {"d", &NominalConfig::d, NonNegative(Linear("nominal offset dhat", kM, 0.5))},
    {"R", &NominalConfig::R, Within(Linear("nominal wheel radius Rhat", kM), kBhatFactor)},
    {"L", &NominalConfig::L, Within(Linear("nominal half axle length Lhat", kM), kBhatFactor)}};

inline constexpr Field<InitialConfig> kInitial[] = {
    {"q", &InitialConfig::q, Offset("initial pose q(0)", kQ, 1.0)},
    {"qdot", &InitialConfig::qdot, Offset("initial velocity q'(0)", kQdot, 1.0)}};

inline constexpr Field<DisturbanceConfig> kDisturbance[] = {
    {"enabled", &DisturbanceConfig::enabled},
    {"amplitude", &DisturbanceConfig::amplitude, Linear("disturbance amplitudes a_i", kForce)},
    {"omega", &DisturbanceConfig::omega, Linear("disturbance rate w", kRadPerS, 0.01)},
    {"phase", &DisturbanceConfig::phase, Offset("disturbance phases p_i", kRad, 3.14159)}};

inline constexpr Field<SimulationConfig> kSimulation[] = {
    {"duration", &SimulationConfig::duration,
     Within(Capped(Linear("horizon T", kS), 3600.0), {0.0, 3600.0, true})},
    {"integrator", &SimulationConfig::integrator},
    {"rtol", &SimulationConfig::rtol,
     Within(Capped(Log("dopri5 relative tolerance", kOne), 0.1), {0.0, 0.1, true})},
    {"atol", &SimulationConfig::atol, Positive(Log("dopri5 absolute tolerance", kMixed))},
    {"dt", &SimulationConfig::dt, Positive(Log("rk4 step h", kS))},
    {"max_step", &SimulationConfig::max_step,
     NonNegative(Linear("dopri5 largest step (0: unbounded)", kS, 0.01))},
    {"record_rate", &SimulationConfig::record_rate,
     Positive(Linear("rate of the stored series", kHz))},
    {"metrics_rate", &SimulationConfig::metrics_rate,
     Positive(Linear("metric grid rate f_s", kHz))},
    {"settling_tol", &SimulationConfig::settling_tol,
     Positive(Linear("settling tube radius", kMixed))},
    {"state_bound", &SimulationConfig::state_bound,
     Positive(Log("divergence bound on the magnitude of each state entry", kMixed))},
    // The largest budget is far beyond any run, and every count up to it fits an int64.
    {"max_rhs_evals",
     &SimulationConfig::max_rhs_evals,
     {"right-hand-side evaluation budget", kOne, FieldScale::kLog, 1.0, kInf, true, {1.0, 1e18}}},
    {"wall_time_limit", &SimulationConfig::wall_time_limit,
     Positive(Linear("wall-clock budget", kS))}};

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
    {"radius", &ReferenceConfig::radius, Positive(Linear("circle radius rho", kM))},
    {"rate", &ReferenceConfig::rate,
     Within(Linear("circle angular rate w, negative for clockwise", kRadPerS), kNonZero)},
    kReferenceInitial,
    kReferenceVelocities};
inline constexpr Field<ReferenceConfig> kLine[] = {
    {"start", &ReferenceConfig::start, Offset("line start point", kM, 1.0)},
    {"heading", &ReferenceConfig::heading, Offset("line heading", kRad, 3.14159)},
    {"speed", &ReferenceConfig::speed, Positive(Linear("line speed", kMPerS))},
    kReferenceInitial,
    kReferenceVelocities};
inline constexpr Field<ReferenceConfig> kFigureEight[] = {
    {"center", &ReferenceConfig::center, Offset("figure-eight centre", kM, 1.0)},
    {"size", &ReferenceConfig::size, Positive(Linear("figure-eight half width a", kM))},
    {"period", &ReferenceConfig::period, Positive(Linear("figure-eight period T", kS))},
    kReferenceInitial,
    kReferenceVelocities};
inline constexpr Field<ReferenceConfig> kSinusoid[] = {
    {"amplitude", &ReferenceConfig::amplitude, NonNegative(Linear("sinusoid amplitude A", kM))},
    {"wavelength", &ReferenceConfig::wavelength,
     Positive(Linear("sinusoid wavelength lambda", kM))},
    {"speed", &ReferenceConfig::speed,
     Positive(Linear("sinusoid forward speed v along x", kMPerS))},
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
    {"K", &SingleStageConfig::K, Positive(Log("gain K (diagonal)", kGainK))},
    {"P", &SingleStageConfig::P, Positive(Log("gain P (diagonal)", kGainP))},
    {"alpha", &SingleStageConfig::alpha,
     Positive(Log("adaptation leakages alpha_0, alpha_1", kPerS))},
    {"eps0", &SingleStageConfig::eps0, Positive(Log("epsilon_0 of (15b)", kMixed))},
    {"eps1", &SingleStageConfig::eps1, Positive(Log("epsilon_1 of (15b)", kMixed))},
    {"eps", &SingleStageConfig::eps,
     Positive(Log("saturation width epsilon of sat(e_u, epsilon)", kMixed))},
    {"Tbar", &SingleStageConfig::Tbar,
     Within(Capped(Linear("known bound Tbar of Assumption 2", kOne, 0.5), 0.95),
            {0.0, 1.0, false, true})},
    {"theta0", &SingleStageConfig::theta0,
     NonNegative(Log("initial estimates th_0(0), th_1(0)", kMixed, 0.01))},
    {"gamma0", &SingleStageConfig::gamma0, NonNegative(Log("initial gamma(0)", kMixed, 0.01))}};

inline constexpr Field<DoubleStageConfig> kDoubleStage[] = {
    {"k", &DoubleStageConfig::k, Positive(Log("kinematic gains k1, k2, k3", kKinematic))},
    {"K4", &DoubleStageConfig::K4, Positive(Log("velocity gain K4 (diagonal)", kPerS))},
    {"kj", &DoubleStageConfig::kj, Positive(Log("joint gains kj, one per joint", kPerS))},
    {"knowledge", &DoubleStageConfig::knowledge}};

}  // namespace scenario_fields

/// The shape of a reference type; null for an unknown type.
const scenario_fields::ReferenceShape* FindReferenceShape(std::string_view type);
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
  bool integer = false;    ///< a count: only whole numbers are meaningful (and allowed)
  /// The values allowed (the table's; a described plant's parameter: its declared min and
  /// max, both inclusive).
  FieldRange allowed;
  /// Its value in a scenario of the same plant, reference type and controller types that gives
  /// nothing else (the member's initializer; a described plant's parameter: the description's
  /// value or nominal); none for an entry such a scenario does not have.
  std::optional<double> default_value;
  /// A described plant's /plant/parameters/NAME: the scenario's /nominal/parameters/NAME.
  std::optional<double> nominal;
};

/// The values a described plant's parameter allows: [min, max] as the description declares
/// them (inclusive; an end not declared is open to infinity).
FieldRange RangeOf(const DescribedParameter& p);

/// Every numeric leaf of `s` in document order: for a described plant its parameters (true,
/// then nominal), else the plant and nominal fields; then the initial, reference (of its type),
/// disturbance, each controller (of its type) and simulation fields.
std::vector<NumericField> NumericFields(const Scenario& s);

/// The parameters of a described plant as NumericFields lists them (/plant/parameters/NAME with
/// its nominal, then /nominal/parameters/NAME); empty for any other plant.
std::vector<NumericField> PlantParameterFields(const Scenario& s);

}  // namespace nonholo
