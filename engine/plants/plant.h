#pragma once
/// @file plant.h
/// Nonholonomic Euler-Lagrange plants (paper Section II):
///   M(q) q'' + C(q,q') q' + G(q) + F(q,q') = B(q) tau + A(q)^T lambda + tau_d(t)   (1)
///   A(q) q' = 0,  q' = S(q) u,  S^T A^T = 0                                        (2)-(4)

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "engine/types.h"

namespace nonholo {

/// The reduced (unconstrained) dynamics (5) at one state, all in the internal coordinates u:
///   Mbar u' + Cbar u + Gbar + Fbar = Bbar tau + S^T tau_d.
/// N = n and R = r when known at compile time, kDynamic otherwise.
template <int N, int R>
struct ReducedDynamicsT {
  MatT<R, R> Mbar;  ///< S^T M S (r x r)
  MatT<R, R> Cbar;  ///< S^T (M S' + C S) (r x r)
  VecT<R> Gbar;     ///< S^T G (r)
  VecT<R> Fbar;     ///< S^T F (r)
  MatT<R, R> Bbar;  ///< S^T B (r x r)
  MatT<N, R> S;     ///< S(q) (n x r), kept because the caller needs it to map tau_d and u
};
using ReducedDynamics = ReducedDynamicsT<kDynamic, kDynamic>;

/// The planar unicycle part of a plant (SPEC 9.1 `pose`): indices into q of the coordinates x, y
/// (m) and heading (rad), and into u of the velocities speed (m/s) and turn_rate (rad/s), with
/// x' = speed cos(heading), y' = speed sin(heading), heading' = turn_rate in q' = S(q) u.
struct PoseIndices {
  int x = 0;          ///< index of x in q
  int y = 1;          ///< index of y in q
  int heading = 2;    ///< index of the heading in q
  int speed = 0;      ///< index of the speed in u
  int turn_rate = 1;  ///< index of the turn rate in u
};

/// A joint (SPEC 9.1 `joints`): the internal velocity u_velocity drives the coordinate
/// q_coordinate, so that the double-stage law can feed q_coordinate back through u_velocity.
struct Joint {
  int velocity = 0;    ///< index into u
  int coordinate = 0;  ///< index into q
};

/// A declared domain of validity (SPEC 9.1 `domain`): a scalar function of (q, q') that must stay
/// within [min, max] during a run; either bound may be absent. Its unit is that of the expression.
struct PlantDomain {
  std::string name;           ///< e.g. "jack-knife"
  std::optional<double> min;  ///< lower bound, if any
  std::optional<double> max;  ///< upper bound, if any
};

/// A plant is a const description: it answers the terms of (1)-(4) for a given q, q'.
/// It holds no mutable state. Units are SI: q in m and rad, q' in m/s and rad/s, tau in N m.
/// This is the general interface (any n and m, sizes at run time); a plant whose sizes are fixed
/// implements it through FixedPlant (below), and the same code then also serves the compiled
/// closed loop of that plant.
class Plant {
 public:
  /// Sizes at compile time: unknown for the general interface (n() and r() tell).
  static constexpr int kN = kDynamic;
  static constexpr int kR = kDynamic;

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
  /// Bbar(q) prepared for solving Bbar x = b (the default from ReducedInputMatrix).
  virtual SmallSolver<kDynamic> ReducedInputSolver(const Vec& q) const {
    return SmallSolver<kDynamic>(ReducedInputMatrix(q));
  }

  /// Internal velocities from measured velocities (8), u = (S^T S)^-1 S^T q', given S = S(q)
  /// (the default computes it generically; a plant may give the closed form).
  virtual Vec InternalVelocity(const Mat& S, const Vec& qdot) const;

  /// The planar unicycle part, if the plant has one (default: none). It enables the planar
  /// reference shapes and the double-stage baseline.
  virtual std::optional<PoseIndices> pose() const { return std::nullopt; }
  /// The joints: internal velocities that drive one other coordinate each (default: none).
  virtual std::vector<Joint> joints() const { return {}; }

  /// Names of the declared planar points (default: none), e.g. "trailer axle".
  virtual std::vector<std::string> point_names() const { return {}; }
  /// Planar positions of the declared points at q, in m: xy[2 i] = x_i(q), xy[2 i + 1] = y_i(q),
  /// with xy of size 2 point_names().size(). Allocation-free; the default (no points) writes
  /// nothing.
  virtual void PointPositions(const Vec& /*q*/, std::span<double> /*xy*/) const {}

  /// The declared domains of validity (default: none).
  virtual std::vector<PlantDomain> domains() const { return {}; }
  /// The value of each declared domain's expression at (q, q'): values[i] for domains()[i], with
  /// values of size domains().size(). Allocation-free (it runs after every accepted step); the
  /// default (no domains) writes nothing.
  virtual void DomainValues(const Vec& /*q*/, const Vec& /*qdot*/,
                            std::span<double> /*values*/) const {}
};

/// The generic form of (8): u = (S^T S)^-1 S^T q', given S = S(q).
Vec GenericInternalVelocity(const Mat& S, const Vec& qdot);

/// The generic reduction (5) from M, C, G, F, B, S and S':
///   Mbar = S^T M S, Cbar = S^T (M S' + C S), Gbar = S^T G, Fbar = S^T F, Bbar = S^T B.
ReducedDynamics GenericReduce(const Plant& plant, const Vec& q, const Vec& qdot);

/// Time derivative of the reduced inertia, Mbar' = S'^T M S + S^T M' S + S^T M S' (r x r), for
/// a Plant or a fixed-size plant model P.
template <class P>
MatT<P::kR, P::kR> ReducedInertiaDot(const P& plant, const VecT<P::kN>& q,
                                     const VecT<P::kN>& qdot) {
  const MatT<P::kN, P::kR> s = plant.S(q), sd = plant.Sdot(q, qdot);
  const MatT<P::kN, P::kN> M = plant.M(q);
  return sd.transpose() * M * s + s.transpose() * plant.Mdot(q, qdot) * s + s.transpose() * M * sd;
}

/// Property 3' residual at one state: max over x of |x^T (Mbar' - 2 Cbar) x| / |x|^2, which is
/// the spectral norm of the symmetric part of Mbar' - 2 Cbar (zero when Property 3' holds).
template <class P>
double Property3Residual(const P& plant, const VecT<P::kN>& q, const VecT<P::kN>& qdot) {
  using RMat = MatT<P::kR, P::kR>;
  const RMat N = ReducedInertiaDot(plant, q, qdot) - 2.0 * plant.Reduce(q, qdot).Cbar;
  const RMat sym = 0.5 * (N + N.transpose());
  // For a symmetric matrix the spectral norm is the largest absolute eigenvalue.
  Eigen::SelfAdjointEigenSolver<RMat> eig(sym, Eigen::EigenvaluesOnly);
  return eig.eigenvalues().cwiseAbs().maxCoeff();
}

/// The Plant interface of a plant model with compile-time sizes. `Model` gives the terms of
/// (1)-(5) as inline functions of fixed-size vectors (Model::kN, Model::kM, Model::kR), its type,
/// names and units (static, named as here), and is built from its `Model::Parameters`; every
/// virtual function here forwards to it, so that the general interface and the compiled closed loop
/// (which calls the model directly) share one copy of the physics. `Model::pose()` and
/// `Model::joints()` (static) give its pose and joints; a fixed-size model declares no points and
/// no domains.
template <class Model>
class FixedPlant final : public Plant {
 public:
  using Q = VecT<Model::kN>;

  explicit FixedPlant(const typename Model::Parameters& p) : model_(p) {}

  int n() const override { return Model::kN; }
  int m() const override { return Model::kM; }
  std::string type() const override { return Model::type(); }
  std::vector<std::string> coordinate_names() const override { return Model::coordinate_names(); }
  std::vector<std::string> velocity_names() const override { return Model::velocity_names(); }
  std::vector<std::string> input_names() const override { return Model::input_names(); }
  std::vector<std::string> coordinate_units() const override { return Model::coordinate_units(); }
  std::vector<std::string> velocity_units() const override { return Model::velocity_units(); }
  std::vector<std::string> input_units() const override { return Model::input_units(); }

  Mat M(const Vec& q) const override { return model_.M(Q(q)); }
  Mat Mdot(const Vec& q, const Vec& qdot) const override { return model_.Mdot(Q(q), Q(qdot)); }
  Mat C(const Vec& q, const Vec& qdot) const override { return model_.C(Q(q), Q(qdot)); }
  Vec G(const Vec& q) const override { return model_.G(Q(q)); }
  Vec F(const Vec& q, const Vec& qdot) const override { return model_.F(Q(q), Q(qdot)); }
  Mat B(const Vec& q) const override { return model_.B(Q(q)); }
  Mat A(const Vec& q) const override { return model_.A(Q(q)); }
  Mat S(const Vec& q) const override { return model_.S(Q(q)); }
  Mat Sdot(const Vec& q, const Vec& qdot) const override { return model_.Sdot(Q(q), Q(qdot)); }
  ReducedDynamics Reduce(const Vec& q, const Vec& qdot) const override {
    const auto red = model_.Reduce(Q(q), Q(qdot));
    return {red.Mbar, red.Cbar, red.Gbar, red.Fbar, red.Bbar, red.S};
  }
  Mat ReducedInputMatrix(const Vec& q) const override { return model_.ReducedInputMatrix(Q(q)); }
  Vec InternalVelocity(const Mat& S, const Vec& qdot) const override {
    return model_.InternalVelocity(MatT<Model::kN, Model::kR>(S), Q(qdot));
  }
  std::optional<PoseIndices> pose() const override { return Model::pose(); }
  std::vector<Joint> joints() const override { return Model::joints(); }

  /// The model itself, for the compiled closed loop.
  const Model& model() const { return model_; }

 private:
  Model model_;
};

}  // namespace nonholo
