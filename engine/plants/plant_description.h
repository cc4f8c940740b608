#pragma once
/// @file plant_description.h
/// A nonholonomic Euler-Lagrange plant described as data (SPEC 9.1): names and units of q, u and
/// tau, named parameters, and the expression strings of its terms. Plain structs: the JSON codec
/// (server/json/plant_json.*) fills them, DescribedPlant compiles them.

#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace nonholo {

/// Bounds of a description (SPEC 9.1).
inline constexpr std::size_t kMaxDescriptionBytes = 64 * 1024;  ///< the whole JSON document
inline constexpr std::size_t kMaxExpressionChars = 2000;        ///< one expression

/// A named quantity with its unit: a coordinate, a velocity or an input.
struct DescribedVariable {
  std::string name;  ///< e.g. "x", "v", "tau_r"
  std::string unit;  ///< e.g. "m", "m/s", "N m"
};

/// A named physical constant of the plant.
struct DescribedParameter {
  std::string name;           ///< usable in every expression
  double value = 0.0;         ///< the true plant's value (SI, in `unit`)
  std::string unit;           ///< e.g. "kg"
  std::optional<double> min;  ///< smallest allowed value (inclusive)
  std::optional<double> max;  ///< largest allowed value (inclusive)
  std::string doc;            ///< what it is
};

/// The planar unicycle part of the plant: names of the coordinates x, y, heading and of the
/// velocities speed, turn_rate with x' = speed cos heading, y' = speed sin heading,
/// heading' = turn_rate in S.
struct DescribedPose {
  std::string x, y, heading;     ///< coordinate names
  std::string speed, turn_rate;  ///< velocity names
};

/// A velocity that drives one coordinate (row `coordinate` of S is the unit vector of `velocity`).
struct DescribedJoint {
  std::string velocity;    ///< velocity name, e.g. "w1"
  std::string coordinate;  ///< coordinate name, e.g. "th1"
};

/// A named planar point drawn with the path (m).
struct DescribedPoint {
  std::string name;
  std::string x, y;  ///< expressions of q and the parameters
};

/// A region of the state a run must stay in: min <= expression(q, q') <= max.
struct DescribedDomain {
  std::string name;
  std::string expression;
  std::optional<double> min, max;
};

/// A matrix of expressions, row by row.
using ExpressionMatrix = std::vector<std::vector<std::string>>;

/// The whole description. Sizes: n coordinates, r velocities, r inputs, m = n - r constraint rows.
struct PlantDescription {
  std::string name;
  std::string description;
  std::vector<DescribedVariable> coordinates;  ///< q (n)
  std::vector<DescribedVariable> velocities;   ///< u (r)
  std::vector<DescribedVariable> inputs;       ///< tau (r)
  std::vector<DescribedParameter> parameters;
  /// Values the controllers are told where they differ from the true ones (name, value).
  std::vector<std::pair<std::string, double>> nominal;
  std::string kinetic_energy;   ///< T(q, q') (J); empty when `inertia` is given
  ExpressionMatrix inertia;     ///< M(q) (n x n, symmetric); empty when `kinetic_energy` is given
  std::string potential = "0";  ///< V(q) (J)
  std::vector<std::string> friction;  ///< F(q, q') (n; empty: zero)
  ExpressionMatrix input_matrix;      ///< B(q) (n x r)
  ExpressionMatrix constraints;       ///< A(q) (m x n)
  ExpressionMatrix null_space;        ///< S(q) (n x r)
  std::optional<DescribedPose> pose;
  std::vector<DescribedJoint> joints;
  std::vector<DescribedPoint> points;
  std::vector<DescribedDomain> domain;

  int n() const { return static_cast<int>(coordinates.size()); }
  int r() const { return static_cast<int>(velocities.size()); }
  int m() const { return n() - r(); }
};

/// Which part of a description a problem is in, and where (the codec turns it into a JSON
/// pointer). `row` and `col` are the indices into the field when it has them (-1 otherwise).
struct DescriptionLocation {
  enum class Field {
    kDescription,  ///< the description as a whole
    kCoordinates,
    kVelocities,
    kInputs,
    kParameters,
    kNominal,
    kKineticEnergy,
    kInertia,
    kPotential,
    kFriction,
    kInputMatrix,
    kConstraints,
    kNullSpace,
    kPose,
    kJoints,
    kPoints,
    kDomain,
  };
  Field field = Field::kDescription;
  int row = -1;
  int col = -1;
  std::string member;  ///< a member's name within the entry (a point's "x", a pose's "speed")
};

/// One problem in a description: where, and what is wrong and what is allowed.
struct DescriptionIssue {
  DescriptionLocation where;
  std::string message;
  /// An expression that does not parse: the 1-based column of the offending character; 0 when
  /// the issue has no position.
  int column = 0;
};

/// The structural checks of SPEC 9.1, before any expression is parsed: 1 <= r <= n <= kMaxDof
/// (engine/types.h); r inputs; m = n - r rows of `constraints` with n entries each, n rows of
/// `input_matrix` and `null_space` with r entries each; exactly one of `kinetic_energy` and
/// `inertia` (n x n); `friction` empty or of n entries; every name a unique identifier
/// ([A-Za-z_][A-Za-z0-9_]*, at most 64 characters) among coordinates, `NAME_dot`, velocities,
/// parameters and `pi`; every expression at most kMaxExpressionChars characters; parameter
/// values within their min/max; `nominal` naming parameters, within their min/max; the pose
/// and joints naming coordinates and velocities (joints not the pose's, each once); names of
/// points and domains non-empty, a domain with min <= max and at least one of them.
/// Returns every issue found (empty: valid).
std::vector<DescriptionIssue> ValidateDescription(const PlantDescription& d);

/// The index of the variable `name` in `vars`, or -1.
int VariableIndex(const std::vector<DescribedVariable>& vars, const std::string& name);

/// The value of parameter `name` in `d` (nullptr when there is none).
const DescribedParameter* FindParameter(const PlantDescription& d, const std::string& name);

}  // namespace nonholo
