#pragma once
/// @file plant.h
/// Nonholonomic Euler-Lagrange plants (paper Section II):
///   M(q) q'' + C(q,q') q' + G(q) + F(q,q') = B(q) tau + A(q)^T lambda + tau_d(t)   (1)
///   A(q) q' = 0,  q' = S(q) u,  S^T A^T = 0                                        (2)-(4)

#include <string>
#include <vector>

#include "engine/types.h"

namespace nonholo {

/// The reduced (unconstrained) dynamics (5) at one state, all in the internal coordinates u:
///   Mbar u' + Cbar u + Gbar + Fbar = Bbar tau + S^T tau_d.
struct ReducedDynamics {
  Mat Mbar;  ///< S^T M S (r x r)
  Mat Cbar;  ///< S^T (M S' + C S) (r x r)
  Vec Gbar;  ///< S^T G (r)
  Vec Fbar;  ///< S^T F (r)
  Mat Bbar;  ///< S^T B (r x r)
  Mat S;     ///< S(q) (n x r), kept because the caller needs it to map tau_d and u
};

/// A plant is a const description: it answers the terms of (1)-(4) for a given q, q'.
/// It holds no mutable state. Units are SI: q in m and rad, q' in m/s and rad/s, tau in N m.
class Plant {
 public:
  virtual ~Plant() = default;

  /// Number of generalized coordinates n.
  virtual int n() const = 0;
  /// Number of nonholonomic constraints m.
  virtual int m() const = 0;
  /// Number of internal velocities and of inputs, r = n - m.
  int r() const { return n() - m(); }
  /// Short machine name of the plant type ("wmr").
  virtual std::string type() const = 0;
  /// Names of the generalized coordinates q (n entries, e.g. x, y, phi).
  virtual std::vector<std::string> coordinate_names() const = 0;
  /// Names of the internal velocities u (r entries, e.g. nu, omega).
  virtual std::vector<std::string> velocity_names() const = 0;
  /// Names of the inputs tau (r entries, e.g. r, l).
  virtual std::vector<std::string> input_names() const = 0;
  /// Units of q (n entries, e.g. m, m, rad); generalized forces have "N" per "m", "N m" per "rad".
  virtual std::vector<std::string> coordinate_units() const = 0;
  /// Units of u (r entries, e.g. m/s, rad/s).
  virtual std::vector<std::string> velocity_units() const = 0;
  /// Units of tau (r entries, e.g. N m).
  virtual std::vector<std::string> input_units() const = 0;

  /// Inertia matrix M(q) (n x n), symmetric positive definite.
  virtual Mat M(const Vec& q) const = 0;
  /// Time derivative of M along the motion, M'(q, q') = sum_i dM/dq_i q'_i (n x n).
  virtual Mat Mdot(const Vec& q, const Vec& qdot) const = 0;
  /// Coriolis and centripetal matrix C(q, q') (n x n), with M' - 2C skew-symmetric.
  virtual Mat C(const Vec& q, const Vec& qdot) const = 0;
  /// Gravity vector G(q) (n).
  virtual Vec G(const Vec& q) const = 0;
  /// Friction vector F(q, q') (n).
  virtual Vec F(const Vec& q, const Vec& qdot) const = 0;
  /// Input matrix B(q) (n x r).
  virtual Mat B(const Vec& q) const = 0;
  /// Constraint matrix A(q) (m x n).
  virtual Mat A(const Vec& q) const = 0;
  /// Null-space basis S(q) (n x r), with A(q) S(q) = 0.
  virtual Mat S(const Vec& q) const = 0;
  /// Time derivative of S along the motion, S'(q, q') (n x r).
  virtual Mat Sdot(const Vec& q, const Vec& qdot) const = 0;

  /// The reduced terms of (5). The default computes them generically from M, C, G, F, B, S, S';
  /// a plant may override it with closed forms (tests check that both agree).
  virtual ReducedDynamics Reduce(const Vec& q, const Vec& qdot) const;

  /// The reduced input matrix Bbar(q) = S^T B alone (the default computes it generically).
  virtual Mat ReducedInputMatrix(const Vec& q) const;

  /// Internal velocities from measured velocities (8), u = (S^T S)^-1 S^T q', given S = S(q)
  /// (the default computes it generically; a plant may give the closed form).
  virtual Vec InternalVelocity(const Mat& S, const Vec& qdot) const;
};

/// The generic form of (8): u = (S^T S)^-1 S^T q', given S = S(q).
Vec GenericInternalVelocity(const Mat& S, const Vec& qdot);

/// The generic reduction (5) from M, C, G, F, B, S and S':
///   Mbar = S^T M S, Cbar = S^T (M S' + C S), Gbar = S^T G, Fbar = S^T F, Bbar = S^T B.
ReducedDynamics GenericReduce(const Plant& plant, const Vec& q, const Vec& qdot);

/// Time derivative of the reduced inertia, Mbar' = S'^T M S + S^T M' S + S^T M S' (r x r).
Mat ReducedInertiaDot(const Plant& plant, const Vec& q, const Vec& qdot);

/// Property 3' residual at one state: max over x of |x^T (Mbar' - 2 Cbar) x| / |x|^2, which is
/// the spectral norm of the symmetric part of Mbar' - 2 Cbar (zero when Property 3' holds).
double Property3Residual(const Plant& plant, const Vec& q, const Vec& qdot);

}  // namespace nonholo
