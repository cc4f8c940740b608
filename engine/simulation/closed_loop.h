#pragma once
/// @file closed_loop.h
/// The closed loop as one pure function x' = f(t, x) over x = [q (n), u (r), z (controller),
/// the reference's integrated coordinates].

#include <array>
#include <cmath>
#include <type_traits>
#include <vector>

#include "engine/control/controller.h"
#include "engine/plants/plant.h"
#include "engine/scenario/scenario.h"
#include "engine/simulation/plant_reference.h"
#include "engine/simulation/reference.h"

namespace nonholo {

/// Everything observable at one (t, x), for recording and metrics. Sizes n, r, dim z and the
/// number of diagnostics are fixed or kDynamic.
template <int N, int R, int Z, int D>
struct LoopSampleT {
  double t = 0.0;
  VecT<N> q, qdot;                  ///< plant state: q, q' = S(q) u
  VecT<R> u;                        ///< plant state u
  ReferenceSampleT<N, R> ref;       ///< q_d, q_d', u_d, u_d'
  VecT<N> e_q, e_qdot;              ///< q - q_d, q' - q_d'
  VecT<R> e_u;                      ///< u - u_d
  double xi_norm = 0.0;             ///< |xi| = |[e_u; e_q; e_q']|
  ControlOutputT<R, Z, D> control;  ///< tau, z', diagnostics
  VecT<Z> z;                        ///< controller state
  VecT<N> tau_d;                    ///< disturbance tau_d(t)
  double constraint = 0.0;          ///< |A(q) q'| (m/s), zero up to round-off
  /// The plant's declared points at q (m): x_0, y_0, x_1, y_1, ... (general loop only).
  std::vector<double> points;
};

/// The plant, reference, controller and disturbance wired together:
///   q' = S(q) u,
///   u' = Mbar^-1 (Bbar tau + S^T tau_d - Cbar u - Gbar - Fbar),
///   z' = controller z',  with tau = controller(t, q, q', reference(t), z),
///   q_d,j' = (S(q_d) u_d)_j for the reference's integrated coordinates j (general loop only).
/// PlantT is the general Plant interface or a fixed-size plant model (see FixedPlant);
/// ControllerT is the general Controller interface or a control law instantiated for that model.
/// With fixed sizes the state is a std::array and every call on the hot path is inline: that is
/// the compiled closed loop of one plant/controller pair, whose reference is an analytic
/// unicycle shape (Reference); the general one runs the same code through virtual calls, with a
/// PlantReference sized by the plant whose integrated coordinates are part of x. All references
/// are non-owning; the loop holds no mutable state.
template <class PlantT, class ControllerT>
class ClosedLoopT {
 public:
  static constexpr int kN = PlantT::kN;
  static constexpr int kR = PlantT::kR;
  static constexpr int kZ = ControllerT::kStates;
  static constexpr int kD = ControllerT::kDiagnostics;
  static constexpr bool kFixed = kN != kDynamic && kR != kDynamic && kZ != kDynamic;
  /// Dimension of x at compile time (kDynamic for the general loop).
  static constexpr int kX = kFixed ? kN + kR + kZ : kDynamic;
  /// The integrated state x = [q, u, z]: fixed-size for a compiled loop.
  using State = std::conditional_t<kFixed, std::array<double, MaxSize(kX)>, std::vector<double>>;
  using Sample = LoopSampleT<kN, kR, kZ, kD>;
  /// The reference: an analytic shape for a compiled loop, one sized by the plant otherwise.
  using ReferenceT = std::conditional_t<kFixed, Reference, PlantReference>;
  using RefSample = ReferenceSampleT<kN, kR>;

  ClosedLoopT(const PlantT& plant, const ReferenceT& reference, const ControllerT& controller,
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
        nz_(controller.state_size()) {
    if constexpr (!kFixed) {
      nref_ = reference.state_size();
      point_coordinates_ = 2 * plant.point_names().size();
    }
  }

  /// Dimension of x: n + r + controller state size + integrated reference coordinates.
  int state_size() const { return n_ + r_ + nz_ + nref_; }

  /// x(0) from q(0), q'(0) (u(0) by (8), which projects q'(0) onto the constraint) and the
  /// controller's z(0), and the reference's integrated coordinates at t = 0.
  State InitialState(const InitialConfig& initial) const {
    const VecT<kN> q = ToVec(initial.q);
    const VecT<kR> u = plant_.InternalVelocity(plant_.S(q), VecT<kN>(ToVec(initial.qdot)));
    const VecT<kZ> z = controller_.initial_state();
    State x{};
    if constexpr (!kFixed) x.resize(static_cast<std::size_t>(state_size()));
    StateMap(x.data()) << q, u, z;
    if constexpr (!kFixed) reference_.InitialState(x.data() + n_ + r_ + nz_);
    return x;
  }

  /// The reference at (t, x): the shape's sample for a compiled loop; for the general one, the
  /// plant's reference with its integrated coordinates read from x. No heap allocation.
  RefSample ReferenceAt(double t, const double* x) const {
    if constexpr (kFixed) {
      return reference_.Evaluate(t);
    } else {
      return reference_.Evaluate(t, x + n_ + r_ + nz_);
    }
  }

  /// tau_d(t), the disturbance on the right-hand side of (1): a_i sin(w t + p_i), or 0.
  VecT<kN> Disturbance(double t) const {
    if (!disturbed_) return VecT<kN>::Zero(n_);
    // a_i sin(w t + p_i) = a_i (sin(w t) cos p_i + cos(w t) sin p_i): one sin and one cos.
    const double s = std::sin(omega_ * t), c = std::cos(omega_ * t);
    return amplitude_.cwiseProduct(s * cos_phase_ + c * sin_phase_);
  }

  /// x' = f(t, x). x and dxdt point to state_size() doubles. No heap allocation. Flattened: the
  /// plant's and the controller's terms are compiled into one function, so that shared work such
  /// as sin and cos of the heading is done once.
  [[gnu::flatten]] void Derivative(double t, const double* x, double* dxdt) const {
    const VecT<kN> q = Part<kN>(x, n_);
    const VecT<kR> u = Part<kR>(x + n_, r_);
    const VecT<kZ> z = Part<kZ>(x + n_ + r_, nz_);
    const VecT<kN> qdot = plant_.S(q) * u;
    const auto red = plant_.Reduce(q, qdot);

    ControlOutputT<kR, kZ, kD> control;
    const RefSample ref = ReferenceAt(t, x);
    controller_.Evaluate(t, MeasurementT<kN>{q, qdot}, ref, z, &control);
    const VecT<kR> force = red.Bbar * control.tau + red.S.transpose() * Disturbance(t) -
                           red.Cbar * u - red.Gbar - red.Fbar;
    StateMap(dxdt) << qdot, SolveSmall(red.Mbar, force), control.zdot;
    if constexpr (!kFixed) reference_.Derivative(ref, dxdt + n_ + r_ + nz_);
  }

  /// Evaluates the observable quantities at (t, x), given the reference sample `ref` at (t, x)
  /// (ReferenceAt, or a LoopGridReference on the metric grid): with
  /// `All` false only what the metrics read (e_q, e_u and tau; the rest of *s is left as it was),
  /// with `All` true every field. No heap allocation.
  template <bool All>
  [[gnu::flatten]] void Observe(double t, const double* x, const RefSample& ref, Sample* s) const {
    const VecT<kN> q = Part<kN>(x, n_);
    const VecT<kR> u = Part<kR>(x + n_, r_);
    const VecT<kZ> z = Part<kZ>(x + n_ + r_, nz_);
    const VecT<kN> qdot = plant_.S(q) * u;
    s->e_q = q - ref.q;
    s->e_u = u - ref.u;
    if constexpr (All) {
      s->t = t;
      s->ref = ref;
      s->q = q;
      s->u = u;
      s->z = z;
      s->qdot = qdot;
      controller_.Evaluate(t, MeasurementT<kN>{q, qdot}, ref, z, &s->control);
      s->e_qdot = qdot - ref.qdot;
      s->xi_norm = std::sqrt(s->e_u.squaredNorm() + s->e_q.squaredNorm() + s->e_qdot.squaredNorm());
      s->tau_d = Disturbance(t);
      s->constraint = (plant_.A(q) * qdot).norm();
      if constexpr (!kFixed) {
        s->points.resize(point_coordinates_);  // allocates at the first sample only
        plant_.PointPositions(q, s->points);
      }
    } else {
      // Only tau is kept: the compiled controller's z' and diagnostics, which the metrics do not
      // read, are then never computed.
      ControlOutputT<kR, kZ, kD> control;
      controller_.Evaluate(t, MeasurementT<kN>{q, qdot}, ref, z, &control);
      s->control.tau = control.tau;
    }
  }

  const PlantT& plant() const { return plant_; }
  const ReferenceT& reference() const { return reference_; }
  const ControllerT& controller() const { return controller_; }

 private:
  /// The plant's and the controller's n + r + dim z doubles at x (all of x for a compiled loop)
  /// as a vector.
  Eigen::Map<Eigen::Matrix<double, kX, 1>> StateMap(double* x) const {
    return Eigen::Map<Eigen::Matrix<double, kX, 1>>(x, n_ + r_ + nz_);
  }
  /// The `size` entries at x as a vector of compile-time size Size (or kDynamic).
  template <int Size>
  static VecT<Size> Part(const double* x, int size) {
    return Eigen::Map<const Eigen::Matrix<double, Size, 1>>(x, size);
  }

  const PlantT& plant_;
  const ReferenceT& reference_;
  const ControllerT& controller_;
  bool disturbed_;
  VecT<kN> amplitude_, cos_phase_, sin_phase_;
  double omega_;
  int n_, r_, nz_;
  int nref_ = 0;                       ///< integrated reference coordinates (general loop)
  std::size_t point_coordinates_ = 0;  ///< 2 x the plant's declared points (general loop)
};

/// The reference of a closed loop on the uniform metric grid t_k = k dt, k = 0, 1, ... in order:
/// for a compiled loop the shape through GridReference (its phase advanced by rotation), for the
/// general one the loop's reference at (t_k, x(t_k)). One per run.
template <class Loop>
class LoopGridReference {
 public:
  /// `loop` must outlive this.
  LoopGridReference(const Loop& loop, double dt)
      : loop_(loop), dt_(dt), grid_(MakeGrid(loop, dt)) {}
  /// The reference at t_k = k dt, given the state x(t_k).
  typename Loop::RefSample At(std::size_t k, const double* x) {
    if constexpr (Loop::kFixed) {
      return grid_.At(k);
    } else {
      return loop_.ReferenceAt(static_cast<double>(k) * dt_, x);
    }
  }

 private:
  struct NoGrid {};  ///< the general reference is evaluated at t_k directly
  using Grid = std::conditional_t<Loop::kFixed, GridReference, NoGrid>;
  static Grid MakeGrid(const Loop& loop, double dt) {
    if constexpr (Loop::kFixed) {
      return GridReference(loop.reference(), dt);
    } else {
      return {};
    }
  }
  const Loop& loop_;
  double dt_;
  [[no_unique_address]] Grid grid_;
};

/// The closed loop of any plant and controller, through the general interfaces.
using ClosedLoop = ClosedLoopT<Plant, Controller>;

}  // namespace nonholo
