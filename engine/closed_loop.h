#pragma once
/// @file closed_loop.h
/// The closed loop as one pure function x' = f(t, x) over x = [q (n), u (r), z (controller)].

#include <vector>

#include "engine/controller.h"
#include "engine/plant.h"
#include "engine/reference.h"
#include "engine/scenario.h"

namespace nonholo {

/// Everything observable at one (t, x), for recording and metrics.
struct LoopSample {
  double t = 0.0;
  Vec q, qdot, u;           ///< plant state: q, q' = S(q) u, u
  ReferenceSample ref;      ///< q_d, q_d', u_d, u_d'
  Vec e_q, e_qdot, e_u;     ///< q - q_d, q' - q_d', u - u_d
  double xi_norm = 0.0;     ///< |xi| = |[e_u; e_q; e_q']|
  ControlOutput control;    ///< tau, z', diagnostics
  Vec z;                    ///< controller state
  Vec tau_d;                ///< disturbance tau_d(t)
  double constraint = 0.0;  ///< |A(q) q'| (m/s), zero up to round-off
};

/// The plant, reference, controller and disturbance wired together:
///   q' = S(q) u,
///   u' = Mbar^-1 (Bbar tau + S^T tau_d - Cbar u - Gbar - Fbar),
///   z' = controller z',  with tau = controller(t, q, q', reference(t), z).
/// All references are non-owning; the closed loop holds no mutable state.
class ClosedLoop {
 public:
  ClosedLoop(const Plant& plant, const Reference& reference, const Controller& controller,
             const DisturbanceConfig& disturbance);

  /// Dimension of x: n + r + controller state size.
  int state_size() const { return n_ + r_ + nz_; }
  /// x(0) from q(0), q'(0) (u(0) by (8)) and the controller's z(0).
  std::vector<double> InitialState(const InitialConfig& initial) const;
  /// tau_d(t), the disturbance on the right-hand side of (1): a_i sin(w t + p_i), or 0.
  Vec Disturbance(double t) const;
  /// x' = f(t, x). x and dxdt point to state_size() doubles. No heap allocation.
  void Derivative(double t, const double* x, double* dxdt) const;
  /// Evaluates the observable quantities at (t, x): with `all` false only what the metrics need
  /// (q, q', u, the reference, e_q, e_q', e_u, |xi|, the control output and z), with `all` true
  /// also tau_d and the constraint residual.
  void Observe(double t, const double* x, bool all, LoopSample* s) const;

  const Plant& plant() const { return plant_; }
  const Controller& controller() const { return controller_; }

 private:
  const Plant& plant_;
  const Reference& reference_;
  const Controller& controller_;
  bool disturbed_;
  Vec amplitude_, cos_phase_, sin_phase_;
  double omega_;
  int n_, r_, nz_;
};

}  // namespace nonholo
