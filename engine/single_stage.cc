#include "engine/single_stage.h"

#include <cmath>
#include <utility>

namespace nonholo {
SingleStageController::SingleStageController(const SingleStageConfig& config,
                                             std::unique_ptr<Plant> nominal_model)
    : config_(config),
      model_(std::move(nominal_model)),
      k_diag_(ToVec(config.K)),
      p_diag_(ToVec(config.P)) {}

Vec SingleStageController::initial_state() const {
  Vec z(3);
  z << config_.theta0[0], config_.theta0[1], config_.gamma0;
  return z;
}

Mat SingleStageController::NominalInputMatrix(const Vec& q, const Vec& /*qdot*/) const {
  return model_->ReducedInputMatrix(q);
}

void SingleStageController::Evaluate(double /*t*/, const Measurement& y, const ReferenceSample& ref,
                                     const Vec& z, ControlOutput* out) const {
  const Mat S = model_->S(y.q);
  const Vec u = model_->InternalVelocity(S, y.qdot);
  const Vec e_u = u - ref.u;
  const Vec e_q = y.q - ref.q;
  const Vec e_qdot = y.qdot - ref.qdot;
  const double eu_norm = e_u.norm();
  const double xi = std::sqrt(e_u.squaredNorm() + e_q.squaredNorm() + e_qdot.squaredNorm());

  const Vec delta = k_diag_.cwiseProduct(e_u) + S.transpose() * p_diag_.cwiseProduct(e_q);
  const double th0 = z(0), th1 = z(1), gamma = z(2);
  const double rho = (th0 + th1 * xi + gamma) / (1.0 - config_.Tbar);
  const Vec sat = eu_norm >= config_.eps ? Vec(e_u / eu_norm) : Vec(e_u / config_.eps);
  out->tau = SolveSmall(model_->ReducedInputMatrix(y.q), -delta - rho * sat);

  out->zdot.resize(3);
  out->zdot << -config_.alpha[0] * th0 + eu_norm, -config_.alpha[1] * th1 + eu_norm * xi,
      -(config_.eps0 + config_.eps1 * xi * xi * xi) * gamma + config_.eps0 * eu_norm;
  out->diag.resize(1);
  out->diag << rho;
}

}  // namespace nonholo
