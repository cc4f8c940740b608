#include "engine/closed_loop.h"

#include <cmath>

namespace nonholo {

ClosedLoop::ClosedLoop(const Plant& plant, const Reference& reference, const Controller& controller,
                       const DisturbanceConfig& disturbance)
    : plant_(plant),
      reference_(reference),
      controller_(controller),
      disturbed_(disturbance.enabled),
      amplitude_(ToVec(disturbance.amplitude)),
      cos_phase_(ToVec(disturbance.phase).array().cos().matrix()),
      sin_phase_(ToVec(disturbance.phase).array().sin().matrix()),
      omega_(disturbance.omega),
      n_(plant.n()),
      r_(plant.r()),
      nz_(controller.state_size()) {}

std::vector<double> ClosedLoop::InitialState(const InitialConfig& initial) const {
  const Vec q = ToVec(initial.q);
  const Vec u = plant_.InternalVelocity(plant_.S(q), ToVec(initial.qdot));
  const Vec z = controller_.initial_state();
  std::vector<double> x(static_cast<std::size_t>(state_size()));
  Eigen::Map<Eigen::VectorXd> xm(x.data(), state_size());
  xm << q, u, z;
  return x;
}

Vec ClosedLoop::Disturbance(double t) const {
  if (!disturbed_) return Vec::Zero(n_);
  // a_i sin(w t + p_i) = a_i (sin(w t) cos p_i + cos(w t) sin p_i): one sin and one cos.
  const double s = std::sin(omega_ * t), c = std::cos(omega_ * t);
  return amplitude_.cwiseProduct(s * cos_phase_ + c * sin_phase_);
}

void ClosedLoop::Derivative(double t, const double* x, double* dxdt) const {
  const Vec q = Eigen::Map<const Eigen::VectorXd>(x, n_);
  const Vec u = Eigen::Map<const Eigen::VectorXd>(x + n_, r_);
  const Vec z = Eigen::Map<const Eigen::VectorXd>(x + n_ + r_, nz_);
  const Vec qdot = plant_.S(q) * u;
  const ReducedDynamics red = plant_.Reduce(q, qdot);

  ControlOutput control;
  controller_.Evaluate(t, Measurement{q, qdot}, reference_.Evaluate(t), z, &control);
  const Vec force = red.Bbar * control.tau + red.S.transpose() * Disturbance(t) - red.Cbar * u -
                    red.Gbar - red.Fbar;
  Eigen::Map<Eigen::VectorXd> dx(dxdt, state_size());
  dx << qdot, SolveSmall(red.Mbar, force), control.zdot;
}

void ClosedLoop::Observe(double t, const double* x, bool all, LoopSample* s) const {
  s->t = t;
  s->q = Eigen::Map<const Eigen::VectorXd>(x, n_);
  s->u = Eigen::Map<const Eigen::VectorXd>(x + n_, r_);
  s->z = Eigen::Map<const Eigen::VectorXd>(x + n_ + r_, nz_);
  s->qdot = plant_.S(s->q) * s->u;
  s->ref = reference_.Evaluate(t);
  s->e_q = s->q - s->ref.q;
  s->e_qdot = s->qdot - s->ref.qdot;
  s->e_u = s->u - s->ref.u;
  s->xi_norm = std::sqrt(s->e_u.squaredNorm() + s->e_q.squaredNorm() + s->e_qdot.squaredNorm());
  controller_.Evaluate(t, Measurement{s->q, s->qdot}, s->ref, s->z, &s->control);
  if (!all) return;
  s->tau_d = Disturbance(t);
  s->constraint = (plant_.A(s->q) * s->qdot).norm();
}

}  // namespace nonholo
