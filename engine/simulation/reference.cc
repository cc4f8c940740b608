#include "engine/simulation/reference.h"

#include <cmath>
#include <numbers>

namespace nonholo {

CircleReference::CircleReference(double cx, double cy, double radius, double rate)
    : cx_(cx), cy_(cy), radius_(radius), rate_(rate) {}

UnicycleSample CircleReference::Evaluate(double t, Phase phase) const {
  const double a = rate_ * t, s = phase.sin, c = phase.cos;
  UnicycleSample r;
  r.q << cx_ + radius_ * s, cy_ - radius_ * c, a;
  r.qdot << radius_ * rate_ * c, radius_ * rate_ * s, rate_;
  r.u << radius_ * rate_, rate_;
  r.udot.setZero();
  return r;
}

UnicycleSample FlatReference::Evaluate(double t, Phase phase) const {
  const PathDerivatives p = Path(t, phase);
  const double xd = p.x[1], yd = p.y[1], xdd = p.x[2], ydd = p.y[2];
  const double v2 = xd * xd + yd * yd, v = std::sqrt(v2);
  const double cross = xd * ydd - yd * xdd;            // x' y'' - y' x''
  const double dot = xd * xdd + yd * ydd;              // x' x'' + y' y''
  const double cross_dot = xd * p.y[3] - yd * p.x[3];  // d/dt (x' y'' - y' x'')
  const double centre = HeadingCentre();
  const double heading =
      centre + std::remainder(std::atan2(yd, xd) - centre, 2.0 * std::numbers::pi);
  const double omega = cross / v2;

  UnicycleSample r;
  r.q << p.x[0], p.y[0], heading;
  r.qdot << xd, yd, omega;
  r.u << v, omega;
  r.udot << dot / v, cross_dot / v2 - 2.0 * cross * dot / (v2 * v2);
  return r;
}

LineReference::LineReference(double x0, double y0, double heading, double speed)
    : x0_(x0), y0_(y0), heading_(heading), speed_(speed) {}

FlatReference::PathDerivatives LineReference::Path(double t, Phase /*phase*/) const {
  const double c = std::cos(heading_), s = std::sin(heading_);
  return {{x0_ + speed_ * t * c, speed_ * c, 0.0, 0.0},
          {y0_ + speed_ * t * s, speed_ * s, 0.0, 0.0}};
}

FigureEightReference::FigureEightReference(double cx, double cy, double size, double period)
    : cx_(cx), cy_(cy), size_(size), w_(2.0 * std::numbers::pi / period) {}

FlatReference::PathDerivatives FigureEightReference::Path(double /*t*/, Phase phase) const {
  const double a = size_, w = w_, s1 = phase.sin, c1 = phase.cos;
  // sin(2 w t) = 2 sin(w t) cos(w t), cos(2 w t) = (cos(w t) - sin(w t)) (cos(w t) + sin(w t)).
  const double s2 = 2.0 * s1 * c1, c2 = (c1 - s1) * (c1 + s1);
  const double h = 0.5 * a;  // y = (a/2) sin(2 w t)
  return {{cx_ + a * s1, a * w * c1, -a * w * w * s1, -a * w * w * w * c1},
          {cy_ + h * s2, 2.0 * h * w * c2, -4.0 * h * w * w * s2, -8.0 * h * w * w * w * c2}};
}

// The heading of p' = a w [cos(w t), cos(2 w t)] starts at pi/4, turns down to -5 pi/4 on the
// first lobe and back on the second: it stays within (-pi/2 - pi, -pi/2 + pi).
double FigureEightReference::HeadingCentre() const { return -0.5 * std::numbers::pi; }

SinusoidReference::SinusoidReference(double amplitude, double wavelength, double speed)
    : amplitude_(amplitude), speed_(speed), k_(2.0 * std::numbers::pi * speed / wavelength) {}

FlatReference::PathDerivatives SinusoidReference::Path(double t, Phase phase) const {
  const double k = k_, s = phase.sin, c = phase.cos, a = amplitude_;
  return {{speed_ * t, speed_, 0.0, 0.0}, {a * s, a * k * c, -a * k * k * s, -a * k * k * k * c}};
}

}  // namespace nonholo
