#pragma once
/// @file single_stage.h
/// The paper's single-stage adaptive controller, (10)-(15).

#include <memory>

#include "engine/controller.h"
#include "engine/plant.h"
#include "engine/scenario.h"

namespace nonholo {

/// With e_q = q - q_d, e_q' = q' - q_d', u = (S^T S)^-1 S^T q' (8), e_u = u - u_d and
/// xi = [e_u; e_q; e_q']:
///   delta = K e_u + S^T P e_q                                             (10)
///   tau   = Bhat^-1 (-delta - rho sat(e_u, eps))                          (11)
///   rho   = (th0 + th1 |xi| + gamma) / (1 - Tbar)                         (14)
///   th_l' = -alpha_l th_l + |e_u| |xi|^l,  l = 0, 1                        (15a)
///   gamma' = -(eps0 + eps1 |xi|^3) gamma + eps0 |e_u|                      (15b)
/// State z = [th0, th1, gamma]; diagnostics [rho]. Uses only q, q', the kinematics S(q) and the
/// nominal input matrix Bhat of the nominal model.
class SingleStageController final : public Controller {
 public:
  SingleStageController(const SingleStageConfig& config, std::unique_ptr<Plant> nominal_model);

  std::string type() const override { return "single_stage"; }
  int state_size() const override { return 3; }
  Vec initial_state() const override;
  std::vector<std::string> state_names() const override { return {"th0", "th1", "gamma"}; }
  std::vector<std::string> diagnostic_names() const override { return {"rho"}; }
  Mat NominalInputMatrix(const Vec& q, const Vec& qdot) const override;
  bool has_tbar() const override { return true; }
  double tbar() const override { return config_.Tbar; }
  void Evaluate(double t, const Measurement& y, const ReferenceSample& ref, const Vec& z,
                ControlOutput* out) const override;

 private:
  SingleStageConfig config_;
  std::unique_ptr<Plant> model_;
  Vec k_diag_;
  Vec p_diag_;
};

}  // namespace nonholo
