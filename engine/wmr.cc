#include "engine/wmr.h"

#include <cmath>

namespace nonholo {

Mat WheeledMobileRobot::M(const Vec& q) const {
  const double s = std::sin(q(2)), c = std::cos(q(2)), md = p_.m * p_.d;
  Mat M(3, 3);
  M << p_.m, 0.0, md * s, 0.0, p_.m, -md * c, md * s, -md * c, p_.Ic;
  return M;
}

Mat WheeledMobileRobot::Mdot(const Vec& q, const Vec& qdot) const {
  const double s = std::sin(q(2)), c = std::cos(q(2)), md = p_.m * p_.d * qdot(2);
  Mat Md(3, 3);
  Md << 0.0, 0.0, md * c, 0.0, 0.0, md * s, md * c, md * s, 0.0;
  return Md;
}

Mat WheeledMobileRobot::C(const Vec& q, const Vec& qdot) const {
  const double s = std::sin(q(2)), c = std::cos(q(2)), md = p_.m * p_.d * qdot(2);
  Mat C = Mat::Zero(3, 3);
  C(0, 2) = md * c;
  C(1, 2) = md * s;
  return C;
}

Vec WheeledMobileRobot::G(const Vec& /*q*/) const { return Vec::Zero(3); }

Vec WheeledMobileRobot::F(const Vec& q, const Vec& qdot) const {
  Vec f(3);
  f << p_.friction[0] * (qdot(0) + std::sin(q(0))), p_.friction[1] * qdot(1),
      p_.friction[2] * (qdot(2) - std::sin(q(2)));
  return f;
}

Mat WheeledMobileRobot::B(const Vec& q) const {
  const double s = std::sin(q(2)), c = std::cos(q(2));
  Mat B(3, 2);
  B << c, c, s, s, p_.L, -p_.L;
  return B / p_.R;
}

Mat WheeledMobileRobot::A(const Vec& q) const {
  Mat A(1, 3);
  A << -std::sin(q(2)), std::cos(q(2)), 0.0;
  return A;
}

Mat WheeledMobileRobot::S(const Vec& q) const {
  const double s = std::sin(q(2)), c = std::cos(q(2));
  Mat S(3, 2);
  S << c, 0.0, s, 0.0, 0.0, 1.0;
  return S;
}

Mat WheeledMobileRobot::Sdot(const Vec& q, const Vec& qdot) const {
  Mat Sd = Mat::Zero(3, 2);
  Sd(0, 0) = -std::sin(q(2)) * qdot(2);
  Sd(1, 0) = std::cos(q(2)) * qdot(2);
  return Sd;
}

ReducedDynamics WheeledMobileRobot::Reduce(const Vec& q, const Vec& qdot) const {
  ReducedDynamics red;
  const double s = std::sin(q(2)), c = std::cos(q(2)), mdw = p_.m * p_.d * qdot(2);
  red.S.resize(3, 2);
  red.S << c, 0.0, s, 0.0, 0.0, 1.0;
  red.Mbar.resize(2, 2);
  red.Mbar << p_.m, 0.0, 0.0, p_.Ic;
  red.Cbar.resize(2, 2);
  red.Cbar << 0.0, mdw, -mdw, 0.0;
  red.Gbar = Vec::Zero(2);
  red.Fbar.resize(2);
  red.Fbar << p_.friction[0] * (qdot(0) + std::sin(q(0))) * c + p_.friction[1] * qdot(1) * s,
      p_.friction[2] * (qdot(2) - s);
  red.Bbar = ReducedInputMatrix(q);
  return red;
}

Mat WheeledMobileRobot::ReducedInputMatrix(const Vec& /*q*/) const {
  Mat bbar(2, 2);
  bbar << 1.0, 1.0, p_.L, -p_.L;
  return bbar / p_.R;
}

Vec WheeledMobileRobot::InternalVelocity(const Mat& S, const Vec& qdot) const {
  Vec u(2);
  u << qdot(0) * S(0, 0) + qdot(1) * S(1, 0), qdot(2);
  return u;
}

}  // namespace nonholo
