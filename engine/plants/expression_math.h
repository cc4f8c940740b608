#pragma once
/// @file expression_math.h
/// The arithmetic of each expression operation on a scalar T: double, or a forward-mode
/// Eigen::AutoDiffScalar<Eigen::Matrix<double, K, 1>> with a fixed K (value and K partial
/// derivatives, nothing allocated). The one place where an Op's value is defined: the graph folds
/// constants with ApplyOp<double> and the tape evaluates with ApplyOp<T>, so both agree.
/// For AutoDiff, atan, atan2 and pow with a varying exponent are written here (Eigen's atan2
/// returns a dynamic-size derivative that allocates, and it has no atan and no pow(x, y) for a
/// varying y); min, max and select choose by value and carry the chosen operand's derivatives.

#include <Eigen/Core>
#include <cmath>
#include <unsupported/Eigen/AutoDiff>

#include "engine/plants/expression.h"

namespace nonholo::expression_math {

/// The value of a scalar (itself for a double).
inline double Value(double x) { return x; }
template <class Der>
double Value(const Eigen::AutoDiffScalar<Der>& x) {
  return x.value();
}

/// atan(x); for AutoDiff d atan(x) = dx / (1 + x^2).
inline double Atan(double x) { return std::atan(x); }
template <class Der>
Eigen::AutoDiffScalar<Der> Atan(const Eigen::AutoDiffScalar<Der>& x) {
  const double v = x.value();
  return {std::atan(v), x.derivatives() * (1.0 / (1.0 + v * v))};
}

/// atan2(y, x); for AutoDiff d atan2(y, x) = (x dy - y dx) / (x^2 + y^2).
inline double Atan2(double y, double x) { return std::atan2(y, x); }
template <class Der>
Eigen::AutoDiffScalar<Der> Atan2(const Eigen::AutoDiffScalar<Der>& y,
                                 const Eigen::AutoDiffScalar<Der>& x) {
  const double yv = y.value(), xv = x.value(), inv = 1.0 / (xv * xv + yv * yv);
  return {std::atan2(yv, xv), (y.derivatives() * (xv * inv) - x.derivatives() * (yv * inv)).eval()};
}

/// x^y with a varying exponent; for AutoDiff d(x^y) = y x^(y-1) dx + x^y log(x) dy, the second
/// term only where dy is not zero (so that a negative x keeps a defined derivative when the
/// exponent does not vary), as the graph's symbolic derivative drops it.
inline double Pow(double x, double y) { return std::pow(x, y); }
template <class Der>
Eigen::AutoDiffScalar<Der> Pow(const Eigen::AutoDiffScalar<Der>& x,
                               const Eigen::AutoDiffScalar<Der>& y) {
  const double xv = x.value(), yv = y.value(), p = std::pow(xv, yv);
  Eigen::AutoDiffScalar<Der> r(p, x.derivatives() * (yv * std::pow(xv, yv - 1.0)));
  if (!y.derivatives().isZero(0.0)) r.derivatives() += y.derivatives() * (p * std::log(xv));
  return r;
}

/// x^k with a constant exponent k: d(x^k) = k x^(k-1) dx.
inline double PowConstant(double x, double k) { return std::pow(x, k); }
template <class Der>
Eigen::AutoDiffScalar<Der> PowConstant(const Eigen::AutoDiffScalar<Der>& x, double k) {
  const double v = x.value();
  return {std::pow(v, k), x.derivatives() * (k * std::pow(v, k - 1.0))};
}

/// s = sin x and c = cos x together (one libm sincos for double; for AutoDiff ds = cos x dx,
/// dc = -sin x dx).
inline void SinCos(double x, double* s, double* c) {
  *s = std::sin(x);
  *c = std::cos(x);
}
template <class Der>
void SinCos(const Eigen::AutoDiffScalar<Der>& x, Eigen::AutoDiffScalar<Der>* s,
            Eigen::AutoDiffScalar<Der>* c) {
  const double sv = std::sin(x.value()), cv = std::cos(x.value());
  s->value() = sv;
  s->derivatives() = x.derivatives() * cv;
  c->value() = cv;
  c->derivatives() = x.derivatives() * -sv;
}

/// The value of `op` on its operands (unused operands are ignored). kConstant and kVariable
/// have no operation: they give `a`.
template <class T>
T ApplyOp(Op op, const T& a, const T& b, const T& c) {
  using std::abs, std::acos, std::asin, std::cos, std::cosh, std::exp, std::log, std::sin,
      std::sinh, std::sqrt, std::tan, std::tanh;
  switch (op) {
    case Op::kConstant:
    case Op::kVariable:
      return a;
    case Op::kNeg:
      return T(-a);
    case Op::kAdd:
      return T(a + b);
    case Op::kSub:
      return T(a - b);
    case Op::kMul:
      return T(a * b);
    case Op::kDiv:
      return T(a / b);
    case Op::kPow:
      return Pow(a, b);
    case Op::kSin:
      return T(sin(a));
    case Op::kCos:
      return T(cos(a));
    case Op::kTan:
      return T(tan(a));
    case Op::kAsin:
      return T(asin(a));
    case Op::kAcos:
      return T(acos(a));
    case Op::kAtan:
      return Atan(a);
    case Op::kAtan2:
      return Atan2(a, b);
    case Op::kSinh:
      return T(sinh(a));
    case Op::kCosh:
      return T(cosh(a));
    case Op::kTanh:
      return T(tanh(a));
    case Op::kExp:
      return T(exp(a));
    case Op::kLog:
      return T(log(a));
    case Op::kSqrt:
      return T(sqrt(a));
    case Op::kAbs:
      return T(abs(a));
    case Op::kMin:
      return Value(a) <= Value(b) ? a : b;
    case Op::kMax:
      return Value(a) >= Value(b) ? a : b;
    case Op::kSelect:
      return Value(a) >= 0.0 ? b : c;
  }
  return a;
}

}  // namespace nonholo::expression_math
