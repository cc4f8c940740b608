#pragma once
/// @file single_stage.h
/// The paper's single-stage adaptive controller, (10)-(15).

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "engine/control/controller.h"
#include "engine/plants/plant.h"
#include "engine/scenario/scenario.h"

namespace nonholo {

/// With e_q = q - q_d, e_q' = q' - q_d', u = (S^T S)^-1 S^T q' (8), e_u = u - u_d and
/// xi = [e_u; e_q; e_q']:
///   delta = K e_u + S^T P e_q                                             (10)
///   tau   = Bhat^-1 (-delta - rho sat(e_u, eps)),                         (11)
///   sat(e_u, eps) = e_u / max(|e_u|, eps)
///   rho   = (th0 + th1 |xi| + gamma) / (1 - Tbar)                         (14)
///   th_l' = -alpha_l th_l + |e_u| |xi|^l,  l = 0, 1                        (15a)
///   gamma' = -(eps0 + eps1 |xi|^3) gamma + eps0 |e_u|                      (15b)
/// State z = [th0, th1, gamma]; diagnostics [rho]. Uses only q, q', the kinematics S(q) and the
/// nominal input matrix Bhat of the nominal model, of type `Model` (the general Plant interface,
/// or a fixed-size plant model for the compiled closed loop).
template <class Model>
class SingleStageLaw {
 public:
  using Config = SingleStageConfig;
  static constexpr int kN = Model::kN;
  static constexpr int kR = Model::kR;
  static constexpr int kStates = 3;
  static constexpr int kDiagnostics = 1;

  /// `nominal_model` must outlive the law.
  SingleStageLaw(const SingleStageConfig& config, const Model& nominal_model)
      : model_(nominal_model),
        k_diag_(ToVec(config.K)),
        p_diag_(ToVec(config.P)),
        alpha0_(config.alpha[0]),
        alpha1_(config.alpha[1]),
        eps0_(config.eps0),
        eps1_(config.eps1),
        eps_(config.eps),
        tbar_(config.Tbar),
        rho_gain_(1.0 / (1.0 - config.Tbar)),
        z0_{config.theta0[0], config.theta0[1], config.gamma0} {}

  std::string type() const { return "single_stage"; }
  int state_size() const { return kStates; }
  VecT<3> initial_state() const { return z0_; }
  std::vector<std::string> state_names() const { return {"th0", "th1", "gamma"}; }
  std::vector<std::string> diagnostic_names() const { return {"rho"}; }
  /// Bhat = S^T B of the nominal model.
  MatT<kR, kR> NominalInputMatrix(const VecT<kN>& q, const VecT<kN>& /*qdot*/) const {
    return model_.ReducedInputMatrix(q);
  }
  bool has_tbar() const { return true; }
  double tbar() const { return tbar_; }

  template <class Z, class Out>
  void Evaluate(double /*t*/, const MeasurementT<kN>& y, const ReferenceSampleT<kN, kR>& ref,
                const Z& z, Out* out) const {
    const MatT<kN, kR> S = model_.S(y.q);
    const VecT<kR> u = model_.InternalVelocity(S, y.qdot);
    const VecT<kR> e_u = u - ref.u;
    const VecT<kN> e_q = y.q - ref.q;
    const VecT<kN> e_qdot = y.qdot - ref.qdot;
    const double eu_norm = e_u.norm();
    const double xi = std::sqrt(e_u.squaredNorm() + e_q.squaredNorm() + e_qdot.squaredNorm());

    const VecT<kR> delta = k_diag_.cwiseProduct(e_u) + S.transpose() * p_diag_.cwiseProduct(e_q);
    const double th0 = z(0), th1 = z(1), gamma = z(2);
    const double rho = rho_gain_ * (th0 + th1 * xi + gamma);
    // rho sat(e_u, eps) = (rho / max(|e_u|, eps)) e_u
    const VecT<kR> rho_sat = (rho / std::max(eu_norm, eps_)) * e_u;
    out->tau = model_.ReducedInputSolver(y.q).Solve(-delta - rho_sat);

    out->zdot.resize(3);
    out->zdot << -alpha0_ * th0 + eu_norm, -alpha1_ * th1 + eu_norm * xi,
        -(eps0_ + eps1_ * xi * xi * xi) * gamma + eps0_ * eu_norm;
    out->diag.resize(1);
    out->diag << rho;
  }

 private:
  const Model& model_;
  VecT<kR> k_diag_;  ///< diagonal of K
  VecT<kN> p_diag_;  ///< diagonal of P
  double alpha0_, alpha1_, eps0_, eps1_, eps_, tbar_;
  double rho_gain_;  ///< 1 / (1 - Tbar)
  VecT<3> z0_;       ///< [th0(0), th1(0), gamma(0)]
};

/// The single-stage law behind the general Controller interface.
using SingleStageController = LawController<SingleStageLaw<Plant>>;

}  // namespace nonholo
