#pragma once
/// @file reference.h
/// Reference trajectories that satisfy the constraint, A(q_d) q_d' = 0 (9), for unicycle
/// kinematics q = [x, y, phi], q' = S(q) u, u = [nu, omega].

#include <cmath>
#include <cstddef>
#include <string>

#include "engine/types.h"

namespace nonholo {

/// The reference at one time: q_d (m, m, rad), q_d' (m/s, m/s, rad/s), u_d (m/s, rad/s), u_d'.
/// N = n and R = r when known at compile time, kDynamic otherwise.
template <int N, int R>
struct ReferenceSampleT {
  VecT<N> q;
  VecT<N> qdot;
  VecT<R> u;
  VecT<R> udot;

  ReferenceSampleT() = default;
  /// The same sample with other (fixed or dynamic) sizes.
  template <int N2, int R2>
  ReferenceSampleT(const ReferenceSampleT<N2, R2>& o)  // NOLINT: implicit on purpose
      : q(o.q), qdot(o.qdot), u(o.u), udot(o.udot) {}
};
/// What every reference below gives: a unicycle sample, n = 3 and r = 2.
using UnicycleSample = ReferenceSampleT<3, 2>;
/// A sample of run-time size, as the general Controller interface takes it.
using ReferenceSample = ReferenceSampleT<kDynamic, kDynamic>;

/// sin(w t) and cos(w t) of a reference's angular rate w (rad/s) at one time t.
struct Phase {
  double sin = 0.0;
  double cos = 1.0;

  /// The phase of the angle a = w t (rad): [sin a, cos a].
  static Phase Of(double a) { return {std::sin(a), std::cos(a)}; }
  /// The phase of a + b, given this one of a and `step` of b:
  ///   sin(a + b) = sin a cos b + cos a sin b,  cos(a + b) = cos a cos b - sin a sin b.
  Phase Rotated(Phase step) const {
    return {sin * step.cos + cos * step.sin, cos * step.cos - sin * step.sin};
  }
};

/// A reference is a const, analytic function of time t and of its phase: it depends on t through
/// t itself and through sin(w t) and cos(w t) of one angular rate w (none for w = 0).
class Reference {
 public:
  virtual ~Reference() = default;
  /// Short machine name ("circle", "line", "figure_eight", "sinusoid").
  virtual std::string type() const = 0;
  /// The angular rate w (rad/s) of the phase; 0 when the reference has none.
  virtual double angular_rate() const = 0;
  /// Evaluates q_d(t), q_d'(t), u_d(t), u_d'(t) at time t (s), given phase = [sin(w t), cos(w t)].
  virtual UnicycleSample Evaluate(double t, Phase phase) const = 0;
  /// Evaluates q_d(t), q_d'(t), u_d(t), u_d'(t) at time t (s).
  UnicycleSample Evaluate(double t) const { return Evaluate(t, Phase::Of(angular_rate() * t)); }
};

/// A reference on the uniform grid t_k = k dt, for k = 0, 1, 2, ... in order. The phase at t_k
/// follows from the one at t_(k-1) by the rotation through w dt (Phase::Rotated), and is computed
/// afresh every kExactEvery points (and at a k that is not the next one). The phase then differs
/// from sin and cos of w t_k computed directly by about the rounding of w t_k itself (4e-15 for w
/// t_k up to 20 rad); the samples of the flat references, whose derivatives amplify it, agree to
/// 1e-13 relative. It holds the phase: one per run.
class GridReference {
 public:
  /// Points from one phase computed afresh to the next.
  static constexpr std::size_t kExactEvery = 32;

  /// `reference` must outlive this; dt (s) is the grid step.
  GridReference(const Reference& reference, double dt)
      : reference_(reference), dt_(dt), w_(reference.angular_rate()), step_(Phase::Of(w_ * dt)) {}
  /// The reference at t_k = k dt.
  UnicycleSample At(std::size_t k) {
    const double t = static_cast<double>(k) * dt_;
    phase_ = k != next_ || k % kExactEvery == 0 ? Phase::Of(w_ * t) : phase_.Rotated(step_);
    next_ = k + 1;
    return reference_.Evaluate(t, phase_);
  }

 private:
  const Reference& reference_;
  double dt_;
  double w_;
  Phase step_;            ///< [sin(w dt), cos(w dt)]
  Phase phase_;           ///< the phase at the last point
  std::size_t next_ = 0;  ///< the point after the last one
};

/// The paper's circle: q_d = [cx + rho sin(w t), cy - rho cos(w t), w t], u_d = [rho w, w].
class CircleReference final : public Reference {
 public:
  CircleReference(double cx, double cy, double radius, double rate);
  using Reference::Evaluate;
  std::string type() const override { return "circle"; }
  double angular_rate() const override { return rate_; }
  UnicycleSample Evaluate(double t, Phase phase) const override;

 private:
  double cx_, cy_, radius_, rate_;
};

/// A planar path p(t) with its derivatives up to the third, turned into a unicycle reference by
/// flatness: phi_d = atan2(y', x') (continuous), nu_d = |p'|, omega_d = (x' y'' - y' x'') / nu_d^2,
/// and u_d' from the third derivatives. The path must keep |p'| > 0.
class FlatReference : public Reference {
 public:
  using Reference::Evaluate;
  UnicycleSample Evaluate(double t, Phase phase) const final;

 protected:
  /// Position and its first three time derivatives at t: p, p', p'', p''' (m, m/s, m/s^2, m/s^3).
  struct PathDerivatives {
    double x[4];
    double y[4];
  };
  /// The path at t (s), given phase = [sin(w t), cos(w t)] of w = angular_rate().
  virtual PathDerivatives Path(double t, Phase phase) const = 0;
  /// An angle c such that the path heading always lies in (c - pi, c + pi); phi_d is reported
  /// in that range, which makes it continuous without unwrapping state.
  virtual double HeadingCentre() const = 0;
};

/// A straight line from `start` at `heading` (rad) with constant speed (m/s).
class LineReference final : public FlatReference {
 public:
  LineReference(double x0, double y0, double heading, double speed);
  std::string type() const override { return "line"; }
  double angular_rate() const override { return 0.0; }

 private:
  PathDerivatives Path(double t, Phase phase) const override;
  double HeadingCentre() const override { return heading_; }
  double x0_, y0_, heading_, speed_;
};

/// A figure-eight (lemniscate of Gerono): p = c + [a sin(w t), (a/2) sin(2 w t)], w = 2 pi / T.
class FigureEightReference final : public FlatReference {
 public:
  FigureEightReference(double cx, double cy, double size, double period);
  std::string type() const override { return "figure_eight"; }
  double angular_rate() const override { return w_; }

 private:
  PathDerivatives Path(double t, Phase phase) const override;
  double HeadingCentre() const override;
  double cx_, cy_, size_, w_;
};

/// A sinusoid along x: p = [v t, A sin(2 pi v t / lambda)].
class SinusoidReference final : public FlatReference {
 public:
  SinusoidReference(double amplitude, double wavelength, double speed);
  std::string type() const override { return "sinusoid"; }
  /// k = 2 pi v / lambda.
  double angular_rate() const override { return k_; }

 private:
  PathDerivatives Path(double t, Phase phase) const override;
  double HeadingCentre() const override { return 0.0; }
  double amplitude_, speed_, k_;
};

}  // namespace nonholo
