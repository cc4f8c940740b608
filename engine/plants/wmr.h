#pragma once
/// @file wmr.h
/// The wheeled mobile robot of the paper's Section V (after Fierro and Lewis): q = [x, y, phi],
/// u = [nu, omega], inputs tau = [tau_r, tau_l], one constraint y' cos phi - x' sin phi = 0 (16).

#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "engine/plants/plant.h"

namespace nonholo {

/// Physical parameters of the robot (SI units).
struct WmrParameters {
  double m = 3.0;     ///< mass (kg)
  double Ic = 5.625;  ///< inertia about the vertical axis at P_c (kg m^2)
  double d = 0.2;     ///< offset from the axle centre P to the mass centre P_c (m)
  double R = 0.13;    ///< wheel radius (m)
  double L = 0.75;    ///< half axle length (m)
  /// [cx, cy, cphi] of F = [cx (x' + sin x), cy y', cphi (phi' - sin phi)].
  std::array<double, 3> friction = {0.05, 0.08, 0.065};
};

/// The robot's terms of (1)-(5) with fixed sizes n = 3, m = 1, r = 2, as printed in Section V:
///   M = [[m, 0, m d sin phi], [0, m, -m d cos phi], [m d sin phi, -m d cos phi, Ic]],
///   C = [[0, 0, m d phi' cos phi], [0, 0, m d phi' sin phi], [0, 0, 0]],  G = 0,
///   B = (1/R) [[cos phi, cos phi], [sin phi, sin phi], [L, -L]],  A = [-sin phi, cos phi, 0],
///   S = [[cos phi, 0], [sin phi, 0], [0, 1]].
/// Reduce() gives the closed forms Mbar = diag(m, Ic), Cbar = [[0, m d phi'], [-m d phi', 0]],
/// Bbar = (1/R) [[1, 1], [L, -L]], Fbar = S^T F. Everything is inline: WheeledMobileRobot (the
/// Plant interface) and the compiled closed loop both call these functions.
class WmrModel {
 public:
  using Parameters = WmrParameters;
  static constexpr int kN = 3;
  static constexpr int kM = 1;
  static constexpr int kR = 2;
  using Q = VecT<3>;  ///< q or q'
  using U = VecT<2>;  ///< u or tau
  using SMat = MatT<3, 2>;

  explicit WmrModel(const WmrParameters& p) : p_(p) {
    bbar_ << 1.0, 1.0, p_.L, -p_.L;
    bbar_ /= p_.R;
    bbar_solver_ = SmallSolver<2>(bbar_);
  }

  int n() const { return kN; }
  int r() const { return kR; }

  static std::string type() { return "wmr"; }
  static std::vector<std::string> coordinate_names() { return {"x", "y", "phi"}; }
  static std::vector<std::string> velocity_names() { return {"nu", "omega"}; }
  static std::vector<std::string> input_names() { return {"r", "l"}; }
  static std::vector<std::string> coordinate_units() { return {"m", "m", "rad"}; }
  static std::vector<std::string> velocity_units() { return {"m/s", "rad/s"}; }
  static std::vector<std::string> input_units() { return {"N m", "N m"}; }
  /// The robot is its own pose: x, y, phi; nu, omega.
  static constexpr std::optional<PoseIndices> pose() { return PoseIndices{0, 1, 2, 0, 1}; }
  /// No joints.
  static std::vector<Joint> joints() { return {}; }

  MatT<3, 3> M(const Q& q) const {
    const double s = std::sin(q(2)), c = std::cos(q(2)), md = p_.m * p_.d;
    MatT<3, 3> M;
    M << p_.m, 0.0, md * s, 0.0, p_.m, -md * c, md * s, -md * c, p_.Ic;
    return M;
  }
  MatT<3, 3> Mdot(const Q& q, const Q& qdot) const {
    const double s = std::sin(q(2)), c = std::cos(q(2)), md = p_.m * p_.d * qdot(2);
    MatT<3, 3> Md;
    Md << 0.0, 0.0, md * c, 0.0, 0.0, md * s, md * c, md * s, 0.0;
    return Md;
  }
  MatT<3, 3> C(const Q& q, const Q& qdot) const {
    const double s = std::sin(q(2)), c = std::cos(q(2)), md = p_.m * p_.d * qdot(2);
    MatT<3, 3> C = MatT<3, 3>::Zero();
    C(0, 2) = md * c;
    C(1, 2) = md * s;
    return C;
  }
  Q G(const Q& /*q*/) const { return Q::Zero(); }
  Q F(const Q& q, const Q& qdot) const {
    return {p_.friction[0] * (qdot(0) + std::sin(q(0))), p_.friction[1] * qdot(1),
            p_.friction[2] * (qdot(2) - std::sin(q(2)))};
  }
  SMat B(const Q& q) const {
    const double s = std::sin(q(2)), c = std::cos(q(2));
    SMat B;
    B << c, c, s, s, p_.L, -p_.L;
    return B / p_.R;
  }
  MatT<1, 3> A(const Q& q) const { return {-std::sin(q(2)), std::cos(q(2)), 0.0}; }
  SMat S(const Q& q) const {
    const double s = std::sin(q(2)), c = std::cos(q(2));
    SMat S;
    S << c, 0.0, s, 0.0, 0.0, 1.0;
    return S;
  }
  SMat Sdot(const Q& q, const Q& qdot) const {
    SMat Sd = SMat::Zero();
    Sd(0, 0) = -std::sin(q(2)) * qdot(2);
    Sd(1, 0) = std::cos(q(2)) * qdot(2);
    return Sd;
  }
  ReducedDynamicsT<3, 2> Reduce(const Q& q, const Q& qdot) const {
    ReducedDynamicsT<3, 2> red;
    const double s = std::sin(q(2)), c = std::cos(q(2)), mdw = p_.m * p_.d * qdot(2);
    red.S << c, 0.0, s, 0.0, 0.0, 1.0;
    red.Mbar << p_.m, 0.0, 0.0, p_.Ic;
    red.Cbar << 0.0, mdw, -mdw, 0.0;
    red.Gbar.setZero();
    // cx (x' + sin x), without the sin for a model with cx = 0 (a controller's frictionless one).
    const double fx = p_.friction[0] == 0.0 ? 0.0 : p_.friction[0] * (qdot(0) + std::sin(q(0)));
    red.Fbar << fx * c + p_.friction[1] * qdot(1) * s, p_.friction[2] * (qdot(2) - s);
    red.Bbar = ReducedInputMatrix(q);
    return red;
  }
  /// Bbar = (1/R) [[1, 1], [L, -L]], independent of q.
  const MatT<2, 2>& ReducedInputMatrix(const Q& /*q*/) const { return bbar_; }
  /// Bbar, constant, with its 1 / det taken once.
  const SmallSolver<2>& ReducedInputSolver(const Q& /*q*/) const { return bbar_solver_; }
  /// u = [x' cos phi + y' sin phi, phi'] (S^T S = I).
  U InternalVelocity(const SMat& S, const Q& qdot) const {
    return {qdot(0) * S(0, 0) + qdot(1) * S(1, 0), qdot(2)};
  }

  const WmrParameters& parameters() const { return p_; }

 private:
  WmrParameters p_;
  MatT<2, 2> bbar_;             ///< Bbar, computed once
  SmallSolver<2> bbar_solver_;  ///< Bbar prepared for solving
};

/// The robot behind the general Plant interface.
using WheeledMobileRobot = FixedPlant<WmrModel>;

}  // namespace nonholo
