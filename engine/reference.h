#pragma once
/// @file reference.h
/// Reference trajectories that satisfy the constraint, A(q_d) q_d' = 0 (9), for unicycle
/// kinematics q = [x, y, phi], q' = S(q) u, u = [nu, omega].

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

/// A reference is a const, analytic function of time.
class Reference {
 public:
  virtual ~Reference() = default;
  /// Short machine name ("circle", "line", "figure_eight", "sinusoid").
  virtual std::string type() const = 0;
  /// Evaluates q_d(t), q_d'(t), u_d(t), u_d'(t) at time t (s).
  virtual UnicycleSample Evaluate(double t) const = 0;
};

/// The paper's circle: q_d = [cx + rho sin(w t), cy - rho cos(w t), w t], u_d = [rho w, w].
class CircleReference final : public Reference {
 public:
  CircleReference(double cx, double cy, double radius, double rate);
  std::string type() const override { return "circle"; }
  UnicycleSample Evaluate(double t) const override;

 private:
  double cx_, cy_, radius_, rate_;
};

/// A planar path p(t) with its derivatives up to the third, turned into a unicycle reference by
/// flatness: phi_d = atan2(y', x') (continuous), nu_d = |p'|, omega_d = (x' y'' - y' x'') / nu_d^2,
/// and u_d' from the third derivatives. The path must keep |p'| > 0.
class FlatReference : public Reference {
 public:
  UnicycleSample Evaluate(double t) const final;

 protected:
  /// Position and its first three time derivatives at t: p, p', p'', p''' (m, m/s, m/s^2, m/s^3).
  struct PathDerivatives {
    double x[4];
    double y[4];
  };
  virtual PathDerivatives Path(double t) const = 0;
  /// An angle c such that the path heading always lies in (c - pi, c + pi); phi_d is reported
  /// in that range, which makes it continuous without unwrapping state.
  virtual double HeadingCentre() const = 0;
};

/// A straight line from `start` at `heading` (rad) with constant speed (m/s).
class LineReference final : public FlatReference {
 public:
  LineReference(double x0, double y0, double heading, double speed);
  std::string type() const override { return "line"; }

 private:
  PathDerivatives Path(double t) const override;
  double HeadingCentre() const override { return heading_; }
  double x0_, y0_, heading_, speed_;
};

/// A figure-eight (lemniscate of Gerono): p = c + [a sin(w t), (a/2) sin(2 w t)], w = 2 pi / T.
class FigureEightReference final : public FlatReference {
 public:
  FigureEightReference(double cx, double cy, double size, double period);
  std::string type() const override { return "figure_eight"; }

 private:
  PathDerivatives Path(double t) const override;
  double HeadingCentre() const override;
  double cx_, cy_, size_, w_;
};

/// A sinusoid along x: p = [v t, A sin(2 pi v t / lambda)].
class SinusoidReference final : public FlatReference {
 public:
  SinusoidReference(double amplitude, double wavelength, double speed);
  std::string type() const override { return "sinusoid"; }

 private:
  PathDerivatives Path(double t) const override;
  double HeadingCentre() const override { return 0.0; }
  double amplitude_, wavelength_, speed_;
};

}  // namespace nonholo
