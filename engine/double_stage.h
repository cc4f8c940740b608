#pragma once
/// @file double_stage.h
/// The double-stage baseline of Fierro and Lewis (1997): Kanayama's kinematic tracking law,
/// backstepped into a computed-torque dynamic stage.

#include <memory>

#include "engine/controller.h"
#include "engine/plant.h"
#include "engine/scenario.h"

namespace nonholo {

/// With the robot-frame error e = Rot(phi)^T (q_d - q) = [e1, e2, e3]:
///   v_c  = [nu_d cos e3 + k1 e1, omega_d + k2 nu_d e2 + k3 nu_d sin e3]
///   e1'  = omega e2 - nu + nu_d cos e3,  e2' = -omega e1 + nu_d sin e3,  e3' = omega_d - omega
///   v_c' = analytic derivative of v_c through e', nu_d' and omega_d'
///   tau  = Bhat^-1 (Mhat (v_c' + K4 (v_c - u)) + Chat u + Ghat + Fhat)
/// where Mhat, Chat, Ghat, Fhat, Bhat are the reduced terms of the model the controller is given
/// (the nominal model without friction, or the true plant for "exact" knowledge).
/// No state; diagnostics [v_c.nu, v_c.omega]. Needs unicycle kinematics (q = [x, y, phi]).
class DoubleStageController final : public Controller {
 public:
  DoubleStageController(const DoubleStageConfig& config, std::unique_ptr<Plant> model);

  std::string type() const override { return "double_stage"; }
  int state_size() const override { return 0; }
  Vec initial_state() const override { return Vec::Zero(0); }
  std::vector<std::string> state_names() const override { return {}; }
  std::vector<std::string> diagnostic_names() const override { return {"v_c.nu", "v_c.omega"}; }
  Mat NominalInputMatrix(const Vec& q, const Vec& qdot) const override;
  void Evaluate(double t, const Measurement& y, const ReferenceSample& ref, const Vec& z,
                ControlOutput* out) const override;

 private:
  DoubleStageConfig config_;
  std::unique_ptr<Plant> model_;
  Vec k4_;
};

}  // namespace nonholo
