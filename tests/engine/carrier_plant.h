#pragma once
// A small general test plant, written out by hand: a unicycle carrying an arm that swings about a
// horizontal axis, driven by its own joint velocity. n = 4, m = 1, r = 3:
//   q = [x, y, phi, th],  u = [v, w, w1],  q' = S(q) u,
//   S = [[cos phi, 0, 0], [sin phi, 0, 0], [0, 1, 0], [0, 0, 1]],  A = [-sin phi, cos phi, 0, 0],
//   M = diag(m, m, I, J) (so C = 0),  G = [0, 0, 0, g sin th],  F = 0,
//   B = [[cos phi / R, cos phi / R, 0], [sin phi / R, sin phi / R, 0], [L/R, -L/R, 0], [0, 0, 1]].
// Then Mbar = diag(m, I, J), Cbar = 0, Gbar = [0, 0, g sin th], Bbar = [[1/R, 1/R, 0],
// [L/R, -L/R, 0], [0, 0, 1]]. Pose (x, y, phi; v, w), joint w1 -> th, point "tip" at
// (x + l cos th cos phi, y + l cos th sin phi), domain "arm" on th, within [-th_max, th_max].
#include <cmath>
#include <span>

#include "engine/plants/plant.h"
#include "engine/simulation/registry.h"
#include "tests/engine/paper_scenario.h"

namespace nonholo::testing {

class CarrierPlant final : public Plant {
 public:
  struct Parameters {
    double m = 3.0;       // kg
    double I = 5.0;       // kg m^2
    double J = 0.5;       // kg m^2
    double g = 1.0;       // N m, gravity torque on the arm at th = pi/2
    double R = 0.13;      // m
    double L = 0.75;      // m
    double l = 0.4;       // m, arm length
    double th_max = 2.0;  // rad, the domain's bound
  };
  explicit CarrierPlant(const Parameters& p, bool with_pose = true)
      : p_(p), with_pose_(with_pose) {}

  int n() const override { return 4; }
  int m() const override { return 1; }
  std::string type() const override { return "carrier"; }
  std::vector<std::string> coordinate_names() const override { return {"x", "y", "phi", "th"}; }
  std::vector<std::string> velocity_names() const override { return {"v", "w", "w1"}; }
  std::vector<std::string> input_names() const override { return {"r", "l", "arm"}; }
  std::vector<std::string> coordinate_units() const override { return {"m", "m", "rad", "rad"}; }
  std::vector<std::string> velocity_units() const override { return {"m/s", "rad/s", "rad/s"}; }
  std::vector<std::string> input_units() const override { return {"N m", "N m", "N m"}; }

  Mat M(const Vec& /*q*/) const override {
    Mat M = Mat::Zero(4, 4);
    M.diagonal() << p_.m, p_.m, p_.I, p_.J;
    return M;
  }
  Mat Mdot(const Vec& /*q*/, const Vec& /*qdot*/) const override { return Mat::Zero(4, 4); }
  Mat C(const Vec& /*q*/, const Vec& /*qdot*/) const override { return Mat::Zero(4, 4); }
  Vec G(const Vec& q) const override {
    Vec G = Vec::Zero(4);
    G(3) = p_.g * std::sin(q(3));
    return G;
  }
  Vec F(const Vec& /*q*/, const Vec& /*qdot*/) const override { return Vec::Zero(4); }
  Mat B(const Vec& q) const override {
    const double c = std::cos(q(2)), s = std::sin(q(2));
    Mat B(4, 3);
    B << c / p_.R, c / p_.R, 0.0, s / p_.R, s / p_.R, 0.0, p_.L / p_.R, -p_.L / p_.R, 0.0, 0.0, 0.0,
        1.0;
    return B;
  }
  Mat A(const Vec& q) const override {
    Mat A(1, 4);
    A << -std::sin(q(2)), std::cos(q(2)), 0.0, 0.0;
    return A;
  }
  Mat S(const Vec& q) const override {
    Mat S = Mat::Zero(4, 3);
    S(0, 0) = std::cos(q(2));
    S(1, 0) = std::sin(q(2));
    S(2, 1) = 1.0;
    S(3, 2) = 1.0;
    return S;
  }
  Mat Sdot(const Vec& q, const Vec& qdot) const override {
    Mat Sd = Mat::Zero(4, 3);
    Sd(0, 0) = -std::sin(q(2)) * qdot(2);
    Sd(1, 0) = std::cos(q(2)) * qdot(2);
    return Sd;
  }

  std::optional<PoseIndices> pose() const override {
    if (!with_pose_) return std::nullopt;
    return PoseIndices{0, 1, 2, 0, 1};
  }
  std::vector<Joint> joints() const override { return {{2, 3}}; }
  std::vector<std::string> point_names() const override { return {"tip"}; }
  void PointPositions(const Vec& q, std::span<double> xy) const override {
    const double reach = p_.l * std::cos(q(3));
    xy[0] = q(0) + reach * std::cos(q(2));
    xy[1] = q(1) + reach * std::sin(q(2));
  }
  std::vector<PlantDomain> domains() const override { return {{"arm", -p_.th_max, p_.th_max}}; }
  void DomainValues(const Vec& q, const Vec& /*qdot*/, std::span<double> values) const override {
    values[0] = q(3);
  }

  const Parameters& parameters() const { return p_; }

 private:
  Parameters p_;
  bool with_pose_;
};

/// The true carrier and its nominal model (the paper's Rhat, Lhat; the rest true).
inline PlantModels CarrierModels(bool with_pose = true, double th_max = 2.0) {
  CarrierPlant::Parameters truth;
  truth.th_max = th_max;
  CarrierPlant::Parameters nominal = truth;
  nominal.R = 0.15;
  nominal.L = 0.6;
  return {std::make_shared<CarrierPlant>(truth, with_pose),
          std::make_shared<CarrierPlant>(nominal, with_pose)};
}

/// The paper scenario sized for the carrier: the base on the paper's circle, the arm's
/// reference th_d = 0.2 + 0.3 sin t (th_d' = w1_d = 0.3 cos t), the arm starting at 0.
inline Scenario CarrierScenario() {
  Scenario s = PaperScenario();
  s.initial.q = {2.5, -1.5, 0.5, 0.0};
  s.initial.qdot = {0.0, 0.0, 0.6, 0.0};
  s.reference.initial = {{"th", 0.2}};
  s.reference.velocities = {{"w1", "0.3*cos(t)"}};
  s.disturbance.amplitude = {0.1, 0.3, 0.01, 0.0};
  s.disturbance.phase = {0.0, 1.5707963267948966, 1.5707963267948966, 0.0};
  auto& single = std::get<SingleStageConfig>(s.controllers[0].params);
  single.K = {14.5, 145.0, 14.5};
  single.P = {14.5, 14.5, 145.0, 14.5};
  std::get<DoubleStageConfig>(s.controllers[1].params).K4 = {20.0, 20.0, 20.0};
  return s;
}

}  // namespace nonholo::testing
