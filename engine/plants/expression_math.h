#pragma once
/// @file expression_math.h
/// The tape's instruction set and the arithmetic of each instruction on a scalar T: double, or a
/// forward-mode Eigen::AutoDiffScalar<Eigen::Matrix<double, K, 1>> with a fixed K (value and K
/// partial derivatives, nothing allocated). Execute() is the one place where an operation's value
/// is defined: the tape runs it, and the graph folds constants with it (ApplyOp<double>), so
/// both agree to the bit.
/// For AutoDiff, atan, atan2, pow, sqrt, asin and acos are written here: Eigen's atan2 returns a
/// dynamic-size derivative that allocates, it has no atan and no pow(x, y) for a varying y, and
/// where a function's slope is infinite (sqrt at 0) an operand that does not vary must keep a
/// zero derivative (Scaled), not 0 * inf = NaN. min, max and select choose by value and carry the
/// chosen operand's derivatives.

#include <Eigen/Core>
#include <bit>
#include <cmath>
#include <cstdint>
#include <unsupported/Eigen/AutoDiff>

#include "engine/plants/expression.h"

namespace nonholo::expression_math {

/// The value of a scalar (itself for a double).
inline double Value(double x) { return x; }
template <class Der>
double Value(const Eigen::AutoDiffScalar<Der>& x) {
  return x.value();
}

/// factor * d, and 0 where d is 0 whatever the factor: the derivative of a function of an operand
/// that does not vary is 0 even where the function's slope is infinite (sqrt at 0, asin at 1,
/// x^0.5 at 0), as in the graph's symbolic derivative, where 0 * f' folds to 0.
template <class Der>
Der Scaled(const Der& d, double factor) {
  return d.isZero(0.0) ? Der(Der::Zero(d.size())) : Der(d * factor);
}

/// atan(x); for AutoDiff d atan(x) = dx / (1 + x^2).
inline double Atan(double x) { return std::atan(x); }
template <class Der>
Eigen::AutoDiffScalar<Der> Atan(const Eigen::AutoDiffScalar<Der>& x) {
  const double v = x.value();
  return {std::atan(v), x.derivatives() * (1.0 / (1.0 + v * v))};
}

/// sqrt(x); for AutoDiff d sqrt(x) = dx / (2 sqrt(x)).
inline double Sqrt(double x) { return std::sqrt(x); }
template <class Der>
Eigen::AutoDiffScalar<Der> Sqrt(const Eigen::AutoDiffScalar<Der>& x) {
  const double r = std::sqrt(x.value());
  return {r, Scaled(x.derivatives(), 0.5 / r)};
}

/// asin(x); for AutoDiff d asin(x) = dx / sqrt(1 - x^2).
inline double Asin(double x) { return std::asin(x); }
template <class Der>
Eigen::AutoDiffScalar<Der> Asin(const Eigen::AutoDiffScalar<Der>& x) {
  const double v = x.value();
  return {std::asin(v), Scaled(x.derivatives(), 1.0 / std::sqrt(1.0 - v * v))};
}

/// acos(x); for AutoDiff d acos(x) = -dx / sqrt(1 - x^2).
inline double Acos(double x) { return std::acos(x); }
template <class Der>
Eigen::AutoDiffScalar<Der> Acos(const Eigen::AutoDiffScalar<Der>& x) {
  const double v = x.value();
  return {std::acos(v), Scaled(x.derivatives(), -1.0 / std::sqrt(1.0 - v * v))};
}

/// atan2(y, x); for AutoDiff d atan2(y, x) = (x dy - y dx) / (x^2 + y^2).
inline double Atan2(double y, double x) { return std::atan2(y, x); }
template <class Der>
Eigen::AutoDiffScalar<Der> Atan2(const Eigen::AutoDiffScalar<Der>& y,
                                 const Eigen::AutoDiffScalar<Der>& x) {
  const double yv = y.value(), xv = x.value(), inv = 1.0 / (xv * xv + yv * yv);
  return {std::atan2(yv, xv),
          Der(Scaled(y.derivatives(), xv * inv) - Scaled(x.derivatives(), yv * inv))};
}

/// x^y with a varying exponent; for AutoDiff d(x^y) = y x^(y-1) dx + x^y log(x) dy, each term
/// only where dx, dy are not zero (so that a negative x keeps a defined derivative when the
/// exponent does not vary), as the graph's symbolic derivative drops them.
inline double Pow(double x, double y) { return std::pow(x, y); }
template <class Der>
Eigen::AutoDiffScalar<Der> Pow(const Eigen::AutoDiffScalar<Der>& x,
                               const Eigen::AutoDiffScalar<Der>& y) {
  const double xv = x.value(), yv = y.value(), p = std::pow(xv, yv);
  Eigen::AutoDiffScalar<Der> r(p, Scaled(x.derivatives(), yv * std::pow(xv, yv - 1.0)));
  if (!y.derivatives().isZero(0.0)) r.derivatives() += y.derivatives() * (p * std::log(xv));
  return r;
}

/// x^k with a constant exponent k: d(x^k) = k x^(k-1) dx.
inline double PowConstant(double x, double k) { return std::pow(x, k); }
template <class Der>
Eigen::AutoDiffScalar<Der> PowConstant(const Eigen::AutoDiffScalar<Der>& x, double k) {
  const double v = x.value();
  return {std::pow(v, k), Scaled(x.derivatives(), k * std::pow(v, k - 1.0))};
}

/// s = sin x and c = cos x together (one libm sincos), remembered for the last x (bit for bit:
/// -0 is not +0) on the calling thread: the plants a run alternates between (the true plant's
/// S(q), then the nominal model's reduction at the same q) take sin and cos of one coordinate in
/// turn.
inline void SinCos(double x, double* s, double* c) {
  struct Last {
    std::uint64_t x_bits = 0;  // x = +0: sin = +0, cos = 1
    double s = 0.0, c = 1.0;
  };
  thread_local Last last;
  const auto x_bits = std::bit_cast<std::uint64_t>(x);
  if (x_bits != last.x_bits) last = {x_bits, std::sin(x), std::cos(x)};
  *s = last.s;
  *c = last.c;
}
/// For AutoDiff, with ds = cos x dx and dc = -sin x dx.
template <class Der>
void SinCos(const Eigen::AutoDiffScalar<Der>& x, Eigen::AutoDiffScalar<Der>* s,
            Eigen::AutoDiffScalar<Der>* c) {
  double sv = 0.0, cv = 0.0;
  SinCos(x.value(), &sv, &cv);
  s->value() = sv;
  s->derivatives() = x.derivatives() * cv;
  c->value() = cv;
  c->derivatives() = x.derivatives() * -sv;
}

}  // namespace nonholo::expression_math

namespace nonholo {

/// The tape's instruction set: the operations of Op (same codes; Op::kConstant loads the
/// constant k), then the forms with an inline constant and the fused sin/cos.
enum class TapeCode : std::uint8_t {
  kAddK = static_cast<std::uint8_t>(Op::kSelect) + 1,  ///< a + k
  kSubK,                                               ///< k - a
  kMulK,                                               ///< k * a
  kDivK,                                               ///< a / k
  kKDiv,                                               ///< k / a
  kPowK,                                               ///< a ^ k
  kSquare,                                             ///< a * a
  kSinCos,                                             ///< slot dst = sin a, slot c = cos a
};

/// One instruction: slot dst = code(slot a, slot b, slot c, constant k); unused operands are 0.
struct TapeInstruction {
  std::uint8_t code;
  std::int32_t dst;
  std::int32_t a;
  std::int32_t b;
  std::int32_t c;
  double k;
};

namespace expression_math {

constexpr std::uint8_t Code(Op op) { return static_cast<std::uint8_t>(op); }
constexpr std::uint8_t Code(TapeCode code) { return static_cast<std::uint8_t>(code); }

/// Executes one instruction on the slots `w`: the one definition of every operation's value.
template <class T>
inline void Execute(const TapeInstruction& in, T* w) {
  using std::abs, std::cos, std::cosh, std::exp, std::log, std::sin, std::sinh, std::tan, std::tanh;
  const T& a = w[in.a];
  const T& b = w[in.b];
  T& out = w[in.dst];
  switch (in.code) {
    case Code(Op::kConstant):
      out = T(in.k);
      return;
    case Code(Op::kVariable):
      out = a;
      return;
    case Code(Op::kNeg):
      out = -a;
      return;
    case Code(Op::kAdd):
      out = a + b;
      return;
    case Code(Op::kSub):
      out = a - b;
      return;
    case Code(Op::kMul):
      out = a * b;
      return;
    case Code(Op::kDiv):
      out = a / b;
      return;
    case Code(Op::kPow):
      out = Pow(a, b);
      return;
    case Code(Op::kSin):
      out = sin(a);
      return;
    case Code(Op::kCos):
      out = cos(a);
      return;
    case Code(Op::kTan):
      out = tan(a);
      return;
    case Code(Op::kAsin):
      out = Asin(a);
      return;
    case Code(Op::kAcos):
      out = Acos(a);
      return;
    case Code(Op::kAtan):
      out = Atan(a);
      return;
    case Code(Op::kAtan2):
      out = Atan2(a, b);
      return;
    case Code(Op::kSinh):
      out = sinh(a);
      return;
    case Code(Op::kCosh):
      out = cosh(a);
      return;
    case Code(Op::kTanh):
      out = tanh(a);
      return;
    case Code(Op::kExp):
      out = exp(a);
      return;
    case Code(Op::kLog):
      out = log(a);
      return;
    case Code(Op::kSqrt):
      out = Sqrt(a);
      return;
    case Code(Op::kAbs):
      out = abs(a);
      return;
    case Code(Op::kMin):
      out = Value(a) <= Value(b) ? a : b;
      return;
    case Code(Op::kMax):
      out = Value(a) >= Value(b) ? a : b;
      return;
    case Code(Op::kSelect):
      out = Value(a) >= 0.0 ? b : w[in.c];
      return;
    case Code(TapeCode::kAddK):
      out = a + in.k;
      return;
    case Code(TapeCode::kSubK):
      out = in.k - a;
      return;
    case Code(TapeCode::kMulK):
      out = a * in.k;
      return;
    case Code(TapeCode::kDivK):
      out = a / in.k;
      return;
    case Code(TapeCode::kKDiv):
      out = in.k / a;
      return;
    case Code(TapeCode::kPowK):
      out = PowConstant(a, in.k);
      return;
    case Code(TapeCode::kSquare):
      out = a * a;
      return;
    case Code(TapeCode::kSinCos):
      SinCos(a, &out, &w[in.c]);
      return;
    default:  // no other code exists (the tape and ApplyOp emit only these): no range check
      __builtin_unreachable();
  }
}

/// The value of the operation `op` (not kConstant) on its operands, the unused ones ignored.
template <class T>
T ApplyOp(Op op, const T& a, const T& b, const T& c) {
  T w[4] = {a, b, c, a};
  Execute<T>({Code(op), 3, 0, 1, 2, 0.0}, w);
  return w[3];
}

}  // namespace expression_math
}  // namespace nonholo
