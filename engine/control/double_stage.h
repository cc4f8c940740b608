#pragma once
/// @file double_stage.h
/// The double-stage baseline of Fierro and Lewis (1997): Kanayama's kinematic tracking law,
/// backstepped into a computed-torque dynamic stage.

#include <array>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/control/controller.h"
#include "engine/plants/plant.h"
#include "engine/scenario/scenario.h"

namespace nonholo {

/// Fierro-Lewis on the pose (SPEC 3.2, 9.4). With the plant's pose (x, y, heading phi; speed
/// nu, turn rate omega) and the robot-frame error e = Rot(phi)^T (q_d - q) = [e1, e2, e3] of it:
///   u_c,speed = nu_d cos e3 + k1 e1,  u_c,turn_rate = omega_d + k2 nu_d e2 + k3 nu_d sin e3
///   e1' = omega e2 - nu + nu_d cos e3,  e2' = -omega e1 + nu_d sin e3,  e3' = omega_d - omega
///   u_c,i = u_d,i + kj (q_d,j - q_j) for a joint velocity i driving coordinate j, with
///   u_c,i' = u_d,i' + kj (q_d,j' - q_j'), and u_c,i = u_d,i for any other velocity;
///   u_c' analytic: through e', nu_d', omega_d' for the pose (never a difference quotient)
///   tau = Bhat^-1 (Mhat (u_c' + K4 (u_c - u)) + Chat u + Ghat + Fhat)
/// where Mhat, Chat, Ghat, Fhat, Bhat are the reduced terms of the model the controller is given,
/// of type `Model` (the nominal model without friction, or the true plant for "exact" knowledge;
/// the general Plant interface, or a fixed-size plant model for the compiled closed loop). For
/// the robot this is Fierro and Lewis's law itself. Other coordinates (a trailer) are not fed
/// back. No state; diagnostics [u_c,speed, u_c,turn_rate]. The model must have a pose.
template <class Model>
class DoubleStageLaw {
 public:
  using Config = DoubleStageConfig;
  static constexpr int kN = Model::kN;
  static constexpr int kR = Model::kR;
  static constexpr int kStates = 0;
  static constexpr int kDiagnostics = 2;
  /// A joint gain not given in the config (1/s).
  static constexpr double kDefaultJointGain = 2.0;

  /// `model` must outlive the law. Throws std::invalid_argument for a model without a pose, or a
  /// config whose kj does not have one entry per joint.
  DoubleStageLaw(const DoubleStageConfig& config, const Model& model)
      : model_(model), k1_(config.k[0]), k2_(config.k[1]), k3_(config.k[2]), k4_(ToVec(config.K4)) {
    const std::optional<PoseIndices> pose = model.pose();
    if (!pose) {
      throw std::invalid_argument("the double-stage law needs a plant with a pose, and plant '" +
                                  model.type() + "' declares none");
    }
    pose_ = *pose;
    const std::vector<Joint> joints = model.joints();
    if (!config.kj.empty() && config.kj.size() != joints.size()) {
      throw std::invalid_argument("kj needs one gain per joint (" + std::to_string(joints.size()) +
                                  "), got " + std::to_string(config.kj.size()));
    }
    for (std::size_t i = 0; i < joints.size(); ++i) {
      joints_[i] = joints[i];
      kj_[i] = config.kj.empty() ? kDefaultJointGain : config.kj[i];
    }
    joint_count_ = joints.size();
  }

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
    const PoseIndices p = Pose();
    const double phi = y.q(p.heading), c = std::cos(phi), s = std::sin(phi);
    const double dx = ref.q(p.x) - y.q(p.x), dy = ref.q(p.y) - y.q(p.y);
    const double e1 = c * dx + s * dy, e2 = -s * dx + c * dy, e3 = ref.q(p.heading) - phi;
    const double nu_d = ref.u(p.speed), w_d = ref.u(p.turn_rate);
    const double nu_dd = ref.udot(p.speed), w_dd = ref.udot(p.turn_rate);

    const auto red = model_.Reduce(y.q, y.qdot);
    const VecT<kR> u = model_.InternalVelocity(red.S, y.qdot);
    const double nu = u(p.speed), w = u(p.turn_rate);
    const double ce3 = std::cos(e3), se3 = std::sin(e3);
    const double e1dot = w * e2 - nu + nu_d * ce3;
    const double e2dot = -w * e1 + nu_d * se3;
    const double e3dot = w_d - w;

    VecT<kR> u_c = ref.u, u_c_dot = ref.udot;
    u_c(p.speed) = nu_d * ce3 + k1_ * e1;
    u_c(p.turn_rate) = w_d + k2_ * nu_d * e2 + k3_ * nu_d * se3;
    u_c_dot(p.speed) = nu_dd * ce3 - nu_d * se3 * e3dot + k1_ * e1dot;
    u_c_dot(p.turn_rate) =
        w_dd + k2_ * (nu_dd * e2 + nu_d * e2dot) + k3_ * (nu_dd * se3 + nu_d * ce3 * e3dot);
    for (std::size_t i = 0; i < joint_count_; ++i) {
      const Joint& joint = joints_[i];
      u_c(joint.velocity) += kj_[i] * (ref.q(joint.coordinate) - y.q(joint.coordinate));
      u_c_dot(joint.velocity) += kj_[i] * (ref.qdot(joint.coordinate) - y.qdot(joint.coordinate));
    }

    const VecT<kR> rhs =
        red.Mbar * (u_c_dot + k4_.cwiseProduct(u_c - u)) + red.Cbar * u + red.Gbar + red.Fbar;
    out->tau = Solver(y.q, red.Bbar).Solve(rhs);
    out->zdot.resize(0);
    out->diag.resize(2);
    out->diag << u_c(p.speed), u_c(p.turn_rate);
  }

 private:
  /// The pose: a compile-time constant for a fixed-size model.
  PoseIndices Pose() const {
    if constexpr (kN != kDynamic) {
      constexpr PoseIndices kPose = *Model::pose();
      return kPose;
    } else {
      return pose_;
    }
  }

  /// Bhat(q) prepared for solving: a fixed-size model's own (the robot's is constant), else from
  /// the Bbar of the reduction just computed (a general model would evaluate S and B again).
  decltype(auto) Solver(const VecT<kN>& q, const MatT<kR, kR>& bbar) const {
    if constexpr (kN != kDynamic) {
      return model_.ReducedInputSolver(q);
    } else {
      return SmallSolver<kR>(bbar);
    }
  }

  const Model& model_;
  double k1_, k2_, k3_;  ///< kinematic gains
  VecT<kR> k4_;          ///< diagonal of K4
  PoseIndices pose_;
  std::array<Joint, kMaxDof> joints_{};
  std::array<double, kMaxDof> kj_{};  ///< joint gains, one per joint
  std::size_t joint_count_ = 0;
};

/// The double-stage law behind the general Controller interface.
using DoubleStageController = LawController<DoubleStageLaw<Plant>>;

}  // namespace nonholo
