#include "engine/double_stage.h"

#include <cmath>
#include <utility>

namespace nonholo {

DoubleStageController::DoubleStageController(const DoubleStageConfig& config,
                                             std::unique_ptr<Plant> model)
    : config_(config), model_(std::move(model)), k4_(ToVec(config.K4)) {}

Mat DoubleStageController::NominalInputMatrix(const Vec& q, const Vec& /*qdot*/) const {
  return model_->ReducedInputMatrix(q);
}

void DoubleStageController::Evaluate(double /*t*/, const Measurement& y, const ReferenceSample& ref,
                                     const Vec& /*z*/, ControlOutput* out) const {
  const double k1 = config_.k[0], k2 = config_.k[1], k3 = config_.k[2];
  const double phi = y.q(2), c = std::cos(phi), s = std::sin(phi);
  const double dx = ref.q(0) - y.q(0), dy = ref.q(1) - y.q(1);
  const double e1 = c * dx + s * dy, e2 = -s * dx + c * dy, e3 = ref.q(2) - phi;
  const double nu_d = ref.u(0), w_d = ref.u(1), nu_dd = ref.udot(0), w_dd = ref.udot(1);

  const ReducedDynamics red = model_->Reduce(y.q, y.qdot);
  const Vec u = model_->InternalVelocity(red.S, y.qdot);
  const double nu = u(0), w = u(1);
  const double ce3 = std::cos(e3), se3 = std::sin(e3);
  const double e1dot = w * e2 - nu + nu_d * ce3;
  const double e2dot = -w * e1 + nu_d * se3;
  const double e3dot = w_d - w;

  Vec v_c(2), v_c_dot(2);
  v_c << nu_d * ce3 + k1 * e1, w_d + k2 * nu_d * e2 + k3 * nu_d * se3;
  v_c_dot << nu_dd * ce3 - nu_d * se3 * e3dot + k1 * e1dot,
      w_dd + k2 * (nu_dd * e2 + nu_d * e2dot) + k3 * (nu_dd * se3 + nu_d * ce3 * e3dot);

  const Vec rhs =
      red.Mbar * (v_c_dot + k4_.cwiseProduct(v_c - u)) + red.Cbar * u + red.Gbar + red.Fbar;
  out->tau = SolveSmall(red.Bbar, rhs);
  out->zdot.resize(0);
  out->diag = v_c;
}

}  // namespace nonholo
