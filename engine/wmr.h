#pragma once
/// @file wmr.h
/// The wheeled mobile robot of the paper's Section V (after Fierro and Lewis): q = [x, y, phi],
/// u = [nu, omega], inputs tau = [tau_r, tau_l], one constraint y' cos phi - x' sin phi = 0 (16).

#include <array>

#include "engine/plant.h"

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

/// The robot as a nonholonomic Euler-Lagrange plant:
///   M = [[m, 0, m d sin phi], [0, m, -m d cos phi], [m d sin phi, -m d cos phi, Ic]],
///   C = [[0, 0, m d phi' cos phi], [0, 0, m d phi' sin phi], [0, 0, 0]],  G = 0,
///   B = (1/R) [[cos phi, cos phi], [sin phi, sin phi], [L, -L]],  A = [-sin phi, cos phi, 0],
///   S = [[cos phi, 0], [sin phi, 0], [0, 1]].
/// Reduce() returns the closed forms Mbar = diag(m, Ic), Cbar = [[0, m d phi'], [-m d phi', 0]],
/// Bbar = (1/R) [[1, 1], [L, -L]], Fbar = S^T F.
class WheeledMobileRobot final : public Plant {
 public:
  explicit WheeledMobileRobot(const WmrParameters& p) : p_(p) {}

  int n() const override { return 3; }
  int m() const override { return 1; }
  std::string type() const override { return "wmr"; }
  std::vector<std::string> coordinate_names() const override { return {"x", "y", "phi"}; }
  std::vector<std::string> velocity_names() const override { return {"nu", "omega"}; }
  std::vector<std::string> input_names() const override { return {"r", "l"}; }
  std::vector<std::string> coordinate_units() const override { return {"m", "m", "rad"}; }
  std::vector<std::string> velocity_units() const override { return {"m/s", "rad/s"}; }
  std::vector<std::string> input_units() const override { return {"N m", "N m"}; }

  Mat M(const Vec& q) const override;
  Mat Mdot(const Vec& q, const Vec& qdot) const override;
  Mat C(const Vec& q, const Vec& qdot) const override;
  Vec G(const Vec& q) const override;
  Vec F(const Vec& q, const Vec& qdot) const override;
  Mat B(const Vec& q) const override;
  Mat A(const Vec& q) const override;
  Mat S(const Vec& q) const override;
  Mat Sdot(const Vec& q, const Vec& qdot) const override;
  ReducedDynamics Reduce(const Vec& q, const Vec& qdot) const override;
  Mat ReducedInputMatrix(const Vec& q) const override;
  /// u = [x' cos phi + y' sin phi, phi'] (S^T S = I).
  Vec InternalVelocity(const Mat& S, const Vec& qdot) const override;

  const WmrParameters& parameters() const { return p_; }

 private:
  WmrParameters p_;
};

}  // namespace nonholo
