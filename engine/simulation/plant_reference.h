#pragma once
/// @file plant_reference.h
/// References on any plant (SPEC 9.4): q_d, q_d' of n entries and u_d, u_d' of r, where a planar
/// shape (if any) drives the plant's pose and every other coordinate is integrated from
/// q_d' = S(q_d) u_d as part of the simulated state.

#include <Eigen/Core>  // before the AutoDiff module, which needs it
#include <array>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <unsupported/Eigen/AutoDiff>
#include <vector>

#include "engine/plants/plant.h"
#include "engine/plants/tape.h"
#include "engine/simulation/reference.h"
#include "engine/types.h"

namespace nonholo {

/// A reference velocity and its time derivative at one time.
struct VelocityValue {
  double value = 0.0;  ///< u_d,i(t), in the velocity's unit
  double rate = 0.0;   ///< u_d,i'(t), in the velocity's unit per second
};

/// One reference velocity u_d,i(t) as an analytic function of the time t (s), with its exact
/// derivative (never a difference quotient). Const and allocation-free to evaluate.
class VelocityProfile {
 public:
  virtual ~VelocityProfile() = default;
  /// u_d,i(t) and u_d,i'(t).
  virtual VelocityValue Evaluate(double t) const = 0;
};

/// A reference velocity written as an expression of the time `t` (s) in the grammar of
/// engine/plants/expression.h: u_d,i(t) and u_d,i'(t) from one evaluation of its tape on a
/// forward-mode AutoDiff scalar with the one partial d/dt. Holds its workspace: one per run
/// (Evaluate is const and allocation-free, but not for concurrent calls).
class ExpressionVelocity final : public VelocityProfile {
 public:
  /// Throws ExpressionError (message with the column) for a text that does not parse.
  explicit ExpressionVelocity(std::string_view text);
  VelocityValue Evaluate(double t) const override;

 private:
  using Ad = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;
  Tape tape_;
  mutable std::vector<Ad> workspace_;
};

/// Why `text` is no expression of t (the parser's message with its column), or nothing.
std::optional<std::string> VelocityExpressionError(std::string_view text);

/// The reference of a plant with n coordinates and r velocities:
///   u_d,i(t) = the shape's speed / turn rate for the pose velocities (with a shape), else
///              profile_i(t) (0 without one);
///   q_d,j(t) = the shape's x, y, heading for the pose coordinates (with a shape), else the
///              integrated state: q_d,j(0) = initial_j, q_d,j' = (S(q_d) u_d)_j;
///   q_d'     = S(q_d) u_d, with the pose rows from the shape.
/// The integrated coordinates are those the shape does not give (all n without a shape). They
/// are part of the closed loop's state; Evaluate reads them from it and Derivative writes their
/// derivatives, so that the loop's integrator advances them with the plant. Holds no mutable
/// state; Evaluate and Derivative do not allocate.
class PlantReference {
 public:
  /// `plant` (the true plant, for S(q_d)) must outlive this. `shape` drives the pose (it needs
  /// plant.pose()); null for a kinematic reference. `initial` has n entries (those of the pose
  /// are ignored with a shape); `velocities` has r entries, null for a velocity that is 0 or that
  /// the shape gives. Throws std::invalid_argument on a size mismatch, a shape without a pose, a
  /// profile for a pose velocity, or a plant whose S does not move its pose as a unicycle along
  /// the shape at t = 0.
  PlantReference(const Plant& plant, std::unique_ptr<Reference> shape, const Vec& initial,
                 std::vector<std::unique_ptr<VelocityProfile>> velocities);

  /// Number of integrated coordinates (the reference's share of the closed-loop state).
  int state_size() const { return integrated_count_; }
  /// The integrated coordinates at t = 0, into xr[0 .. state_size()).
  void InitialState(double* xr) const;
  /// The sample at t (s), given the integrated coordinates xr (state_size() entries).
  ReferenceSample Evaluate(double t, const double* xr) const;
  /// The derivatives of the integrated coordinates, (S(q_d) u_d)_j, taken from `sample`
  /// (Evaluate's at the same t and xr), into dxr.
  void Derivative(const ReferenceSample& sample, double* dxr) const;

  /// The planar shape, or null for a kinematic reference.
  const Reference* shape() const { return shape_.get(); }
  /// The plant the reference is written for.
  const Plant& plant() const { return plant_; }

 private:
  const Plant& plant_;
  std::unique_ptr<Reference> shape_;
  std::vector<std::unique_ptr<VelocityProfile>> velocities_;
  PoseIndices pose_;
  int n_, r_;
  int integrated_count_ = 0;
  std::array<int, kMaxDof> integrated_{};  ///< indices into q of the integrated coordinates
  Vec initial_;
};

}  // namespace nonholo
