#pragma once
/// @file double_stage.h
/// The double-stage baseline of Fierro and Lewis (1997): Kanayama's kinematic tracking law,
/// backstepped into a computed-torque dynamic stage.

#include <cmath>
#include <string>
#include <vector>

#include "engine/control/controller.h"
#include "engine/plants/plant.h"
#include "engine/scenario/scenario.h"

namespace nonholo {

/// With the robot-frame error e = Rot(phi)^T (q_d - q) = [e1, e2, e3]:
///   v_c  = [nu_d cos e3 + k1 e1, omega_d + k2 nu_d e2 + k3 nu_d sin e3]
///   e1'  = omega e2 - nu + nu_d cos e3,  e2' = -omega e1 + nu_d sin e3,  e3' = omega_d - omega
///   v_c' = analytic derivative of v_c through e', nu_d' and omega_d'
///   tau  = Bhat^-1 (Mhat (v_c' + K4 (v_c - u)) + Chat u + Ghat + Fhat)
/// where Mhat, Chat, Ghat, Fhat, Bhat are the reduced terms of the model the controller is given,
/// of type `Model` (the nominal model without friction, or the true plant for "exact" knowledge;
/// the general Plant interface, or a fixed-size plant model for the compiled closed loop).
/// No state; diagnostics [v_c.nu, v_c.omega]. Needs unicycle kinematics (q = [x, y, phi]).
template <class Model>
class DoubleStageLaw {
 public:
  using Config = DoubleStageConfig;
  static constexpr int kN = Model::kN;
  static constexpr int kR = Model::kR;
  static constexpr int kStates = 0;
  static constexpr int kDiagnostics = 2;

  /// `model` must outlive the law.
  DoubleStageLaw(const DoubleStageConfig& config, const Model& model)
      : model_(model),
        k1_(config.k[0]),
        k2_(config.k[1]),
        k3_(config.k[2]),
        k4_(ToVec(config.K4)) {}

  std::string type() const { return "double_stage"; }
  int state_size() const { return kStates; }
  VecT<0> initial_state() const { return {}; }
  std::vector<std::string> state_names() const { return {}; }
  std::vector<std::string> diagnostic_names() const { return {"v_c.nu", "v_c.omega"}; }
  /// Bhat = S^T B of the controller's model.
  MatT<kR, kR> NominalInputMatrix(const VecT<kN>& q, const VecT<kN>& /*qdot*/) const {
    return model_.ReducedInputMatrix(q);
  }
  bool has_tbar() const { return false; }
  double tbar() const { return 0.0; }

  template <class Z, class Out>
  void Evaluate(double /*t*/, const MeasurementT<kN>& y, const ReferenceSampleT<kN, kR>& ref,
                const Z& /*z*/, Out* out) const {
    const double phi = y.q(2), c = std::cos(phi), s = std::sin(phi);
    const double dx = ref.q(0) - y.q(0), dy = ref.q(1) - y.q(1);
    const double e1 = c * dx + s * dy, e2 = -s * dx + c * dy, e3 = ref.q(2) - phi;
    const double nu_d = ref.u(0), w_d = ref.u(1), nu_dd = ref.udot(0), w_dd = ref.udot(1);

    const auto red = model_.Reduce(y.q, y.qdot);
    const VecT<kR> u = model_.InternalVelocity(red.S, y.qdot);
    const double nu = u(0), w = u(1);
    const double ce3 = std::cos(e3), se3 = std::sin(e3);
    const double e1dot = w * e2 - nu + nu_d * ce3;
    const double e2dot = -w * e1 + nu_d * se3;
    const double e3dot = w_d - w;

    VecT<2> v_c, v_c_dot;
    v_c << nu_d * ce3 + k1_ * e1, w_d + k2_ * nu_d * e2 + k3_ * nu_d * se3;
    v_c_dot << nu_dd * ce3 - nu_d * se3 * e3dot + k1_ * e1dot,
        w_dd + k2_ * (nu_dd * e2 + nu_d * e2dot) + k3_ * (nu_dd * se3 + nu_d * ce3 * e3dot);

    const VecT<kR> rhs =
        red.Mbar * (v_c_dot + k4_.cwiseProduct(v_c - u)) + red.Cbar * u + red.Gbar + red.Fbar;
    out->tau = model_.ReducedInputSolver(y.q).Solve(rhs);
    out->zdot.resize(0);
    out->diag = v_c;
  }

 private:
  const Model& model_;
  double k1_, k2_, k3_;  ///< kinematic gains
  VecT<kR> k4_;          ///< diagonal of K4
};

/// The double-stage law behind the general Controller interface.
using DoubleStageController = LawController<DoubleStageLaw<Plant>>;

}  // namespace nonholo
