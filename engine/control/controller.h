#pragma once
/// @file controller.h
/// Controllers: const descriptions that map a measurement, the reference and the controller's
/// own state z (adaptive gains) to the input tau and z'. All memory lives in z.

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "engine/plants/plant.h"
#include "engine/simulation/reference.h"
#include "engine/types.h"

namespace nonholo {

/// What the sensors give: q (m, m, rad) and q' (m/s, m/s, rad/s). Never u' or plant parameters.
/// A view: it refers to vectors the caller keeps alive for the call. N = n, or kDynamic.
template <int N>
struct MeasurementT {
  const VecT<N>& q;
  const VecT<N>& qdot;
};
using Measurement = MeasurementT<kDynamic>;

/// What a controller computes at one point (sizes r, dim z and number of diagnostics, each
/// fixed or kDynamic).
template <int R, int Z, int D>
struct ControlOutputT {
  VecT<R> tau;   ///< input tau (r), N m for the robot's wheels
  VecT<Z> zdot;  ///< derivative of the controller state z
  VecT<D> diag;  ///< diagnostics named by diagnostic_names() (e.g. rho)
};
using ControlOutput = ControlOutputT<kDynamic, kDynamic, kDynamic>;

/// The general controller interface, for a plant of any n and r.
class Controller {
 public:
  /// Sizes at compile time: unknown for the general interface (state_size() tells).
  static constexpr int kStates = kDynamic;
  static constexpr int kDiagnostics = kDynamic;

  virtual ~Controller() = default;
  /// Machine name ("single_stage", "double_stage").
  virtual std::string type() const = 0;
  /// Size of the controller state z (0 for a static law).
  virtual int state_size() const = 0;
  /// z(0).
  virtual Vec initial_state() const = 0;
  /// Names of the entries of z (e.g. th0, th1, gamma).
  virtual std::vector<std::string> state_names() const = 0;
  /// Names of the entries of ControlOutput::diag.
  virtual std::vector<std::string> diagnostic_names() const = 0;
  /// The nominal input matrix Bhat the controller inverts (for the Assumption 2 report).
  virtual Mat NominalInputMatrix(const Vec& q, const Vec& qdot) const = 0;
  /// The bound Tbar of Assumption 2, for controllers that rely on it.
  virtual bool has_tbar() const { return false; }
  virtual double tbar() const { return 0.0; }
  /// Computes tau, z' and the diagnostics at time t (s). Pure: same inputs, same outputs.
  virtual void Evaluate(double t, const Measurement& y, const ReferenceSample& ref, const Vec& z,
                        ControlOutput* out) const = 0;
};

/// The Controller interface of a control law written once as a template on its model's type.
/// `Law` is the law instantiated for the general Plant interface; it has the same member
/// functions as Controller (not virtual), and the compiled closed loop instantiates the same
/// template for a fixed-size model instead. The controller shares the model it is told about.
template <class Law>
class LawController final : public Controller {
 public:
  LawController(const typename Law::Config& config, std::shared_ptr<const Plant> model)
      : model_(std::move(model)), law_(config, *model_) {}

  std::string type() const override { return law_.type(); }
  int state_size() const override { return law_.state_size(); }
  Vec initial_state() const override { return law_.initial_state(); }
  std::vector<std::string> state_names() const override { return law_.state_names(); }
  std::vector<std::string> diagnostic_names() const override { return law_.diagnostic_names(); }
  Mat NominalInputMatrix(const Vec& q, const Vec& qdot) const override {
    return law_.NominalInputMatrix(q, qdot);
  }
  bool has_tbar() const override { return law_.has_tbar(); }
  double tbar() const override { return law_.tbar(); }
  void Evaluate(double t, const Measurement& y, const ReferenceSample& ref, const Vec& z,
                ControlOutput* out) const override {
    law_.Evaluate(t, y, ref, z, out);
  }

 private:
  std::shared_ptr<const Plant> model_;
  Law law_;
};

}  // namespace nonholo
