#pragma once
/// @file described_plant.h
/// A plant described as data (SPEC 9): its description compiled once into one tape
/// (DescribedModel, immutable and shared), and plant instances over it with their own parameter
/// values (DescribedPlant), which answer the Plant interface.
///
/// Derivations (SPEC 9.2):
///   M_ij = d^2 T / dq'_i dq'_j symbolically at load (or `inertia` as given),
///   dM/dq_k, dS/dq_k and G = dV/dq by forward-mode AutoDiff through the tape,
///   C_kj = sum_i 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) q'_i  (Christoffel symbols),
///   M' = sum_i dM/dq_i q'_i,  S' = sum_i dS/dq_i q'_i,  A' = sum_i dA/dq_i q'_i,
/// then the generic reduction of SPEC section 1.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/plants/expression.h"
#include "engine/plants/plant.h"
#include "engine/plants/plant_description.h"
#include "engine/plants/tape.h"

namespace nonholo {

/// A description that cannot be compiled or fails a check: every issue found.
class DescriptionError : public std::invalid_argument {
 public:
  explicit DescriptionError(std::vector<DescriptionIssue> issues);
  const std::vector<DescriptionIssue>& issues() const { return issues_; }

 private:
  std::vector<DescriptionIssue> issues_;
};

/// The terms of (1)-(4) and their derivatives at one state, as one evaluation of the tape gives
/// them (n x n, n x r, m x n; unused entries of the fixed maximum sizes are left unset).
struct DescribedTerms {
  Mat M;     ///< M(q)
  Mat Mdot;  ///< M' = sum_i dM/dq_i q'_i
  Mat C;     ///< Christoffel C(q, q')
  Vec G;     ///< dV/dq
  Vec F;     ///< F(q, q') (zero for a model without friction)
  Mat B;     ///< B(q)
  Mat S;     ///< S(q)
  Mat Sdot;  ///< S' = sum_i dS/dq_i q'_i
};

/// DescribedTerms in matrices of sizes N = n, R = r fixed at compile time (described_plant.cc).
template <int N, int R>
struct DescribedTermsN;

/// The compiled form of a description: one ExpressionGraph and one Tape of every term (M, S, V, B,
/// F, A, T, points, domains) with shared subexpressions, and the tape's groups that a right-hand
/// side evaluates. Immutable; shared by every DescribedPlant of the description.
class DescribedModel {
 public:
  /// Parses and compiles `d` (which must pass ValidateDescription; its issues are thrown
  /// otherwise). Throws DescriptionError naming each expression that does not parse (with its
  /// column) or uses a name it may not (a velocity in V, B, A, S, a point or the inertia), and
  /// the tape's size bound.
  static std::shared_ptr<const DescribedModel> Compile(PlantDescription d);

  const PlantDescription& description() const { return d_; }
  int n() const { return n_; }
  int r() const { return r_; }
  int m() const { return n_ - r_; }
  /// The tape of the whole description.
  const Tape& tape() const { return *tape_; }
  /// Instructions one right-hand side of the true plant evaluates: the AutoDiff pass (M, S, V)
  /// and the double pass (B, F; a plant without friction evaluates B alone).
  TapeCost rhs_cost_ad() const { return tape_->cost(group_ad_); }
  TapeCost rhs_cost_double() const { return tape_->cost(group_bf_); }
  /// Parameter values of the true plant, in description order.
  std::vector<double> TrueParameters() const;
  /// Parameter values the controllers are told: the description's `nominal` where given, else
  /// `true_values` (default: the description's true values).
  std::vector<double> NominalParameters(std::vector<double> true_values = {}) const;

 private:
  friend class DescribedPlant;
  explicit DescribedModel(PlantDescription d) : d_(std::move(d)) {}

  PlantDescription d_;
  int n_ = 0, r_ = 0;
  std::unique_ptr<ExpressionGraph> graph_;
  std::unique_ptr<Tape> tape_;
  // Output indices into the tape, by term (row-major).
  std::vector<int> out_M_;  ///< n x n (from T: the upper triangle mirrored)
  std::vector<int> out_S_, out_B_, out_A_, out_F_, out_points_, out_domain_;
  int out_V_ = -1, out_T_ = -1;  ///< out_T_ < 0 when M is given as `inertia`
  // Their workspace slots, for the terms a right-hand side reads.
  std::vector<int> slot_M_, slot_S_, slot_B_, slot_A_, slot_F_;
  int slot_V_ = -1;
  /// The entries of M (row-major indices into slot_M_) that depend on a coordinate.
  std::vector<int> varying_M_;
  int group_ad_ = 0;      ///< M, S, V on AutoDiff
  int group_bf_ = 0;      ///< B, F on doubles
  int group_b_ = 0;       ///< B alone on doubles (a model without friction)
  int group_sb_ = 0;      ///< S and B (Bbar = S^T B)
  int group_s_ = 0;       ///< S alone, on doubles
  int group_a_ = 0;       ///< A (on AutoDiff for A')
  int group_t_ = 0;       ///< T (the polarization check)
  int group_v_ = 0;       ///< V alone, on doubles
  int group_points_ = 0;  ///< the points
  int group_domain_ = 0;  ///< the domains
};

/// A plant instance over a shared DescribedModel, with its own parameter values; with
/// `friction` false its F is zero (the nominal model a controller is told, SPEC 3.2). Const and
/// thread-safe: evaluations use a per-thread workspace, sized once per thread, so that a
/// right-hand side allocates nothing.
class DescribedPlant final : public Plant {
 public:
  /// Units: the description's. `parameters` holds one value per description parameter.
  DescribedPlant(std::shared_ptr<const DescribedModel> model, std::vector<double> parameters,
                 bool friction = true);

  /// The true plant of `model` (its parameter values) and the nominal one (nominal values, no
  /// friction).
  static DescribedPlant True(std::shared_ptr<const DescribedModel> model);
  static DescribedPlant Nominal(std::shared_ptr<const DescribedModel> model);

  int n() const override { return model_->n(); }
  int m() const override { return model_->m(); }
  std::string type() const override { return "described"; }
  std::vector<std::string> coordinate_names() const override;
  std::vector<std::string> velocity_names() const override;
  std::vector<std::string> input_names() const override;
  std::vector<std::string> coordinate_units() const override;
  std::vector<std::string> velocity_units() const override;
  std::vector<std::string> input_units() const override;

  Mat M(const Vec& q) const override;
  Mat Mdot(const Vec& q, const Vec& qdot) const override;
  Mat C(const Vec& q, const Vec& qdot) const override;
  Vec G(const Vec& q) const override;
  Vec F(const Vec& q, const Vec& qdot) const override;
  Mat B(const Vec& q) const override;
  Mat A(const Vec& q) const override;
  Mat S(const Vec& q) const override;
  Mat Sdot(const Vec& q, const Vec& qdot) const override;
  /// One AutoDiff pass (M, S, V; n partials) and one double pass (B, F) of the tape, then the
  /// reduction, in matrices whose sizes n and r are fixed at compile time (one instance per n, r).
  ReducedDynamics Reduce(const Vec& q, const Vec& qdot) const override;
  Mat ReducedInputMatrix(const Vec& q) const override;
  /// u = (S^T S)^-1 S^T q' (8), with the n-term sums unrolled for the model's n and summed in
  /// the order of the generic form's run-time-size products (equal to GenericInternalVelocity
  /// bit for bit).
  Vec InternalVelocity(const Mat& S, const Vec& qdot) const override;

  /// Every term and derivative at (q, q'): one AutoDiff and one double pass.
  DescribedTerms Terms(const Vec& q, const Vec& qdot) const;
  /// A'(q, q') = sum_i dA/dq_i q'_i (m x n).
  Mat Adot(const Vec& q, const Vec& qdot) const;
  /// Potential energy V(q) (J).
  double Potential(const Vec& q) const;
  /// Kinetic energy T(q, q') (J) as described (1/2 q'^T M q' when M is given as `inertia`).
  double KineticEnergy(const Vec& q, const Vec& qdot) const;
  std::optional<PoseIndices> pose() const override;
  std::vector<Joint> joints() const override;
  std::vector<std::string> point_names() const override;
  void PointPositions(const Vec& q, std::span<double> xy) const override;
  std::vector<PlantDomain> domains() const override;
  void DomainValues(const Vec& q, const Vec& qdot, std::span<double> values) const override;

  const DescribedModel& model() const { return *model_; }
  const std::shared_ptr<const DescribedModel>& shared_model() const { return model_; }
  const std::vector<double>& parameters() const { return parameters_; }
  bool friction() const { return friction_; }

 private:
  /// The calling thread's workspace of scalars T with the inputs q, q' (seeded for AutoDiff)
  /// and the parameters in place.
  template <class T>
  std::span<T> Workspace(const Vec& q, const Vec& qdot) const;
  /// The same for a group that reads no velocity (V, B, A, S, the points): its q' slots are left
  /// as they are.
  template <class T>
  std::span<T> Workspace(const Vec& q) const;
  /// The terms at (q, q') in matrices of sizes N = n, R = r fixed at compile time, from an
  /// AutoDiff pass with N partials (and a double pass for B and F when `with_bf`; else B = F = 0).
  template <int N, int R>
  DescribedTermsN<N, R> TermsAt(const Vec& q, const Vec& qdot, bool with_bf) const;
  /// TermsAt<n, r>.
  DescribedTerms TermsAt(const Vec& q, const Vec& qdot, bool with_bf) const;
  /// Reduce with N = n and R = r fixed at compile time.
  template <int N, int R>
  ReducedDynamics ReduceAt(const Vec& q, const Vec& qdot) const;

  std::shared_ptr<const DescribedModel> model_;
  std::vector<double> parameters_;
  bool friction_;
  /// Unique per constructed instance (a copy shares it with its equal parameters): a thread's
  /// workspace that holds this identity's parameter values is not filled with them again.
  std::uint64_t identity_;
};

}  // namespace nonholo
