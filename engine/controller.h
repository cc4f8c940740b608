#pragma once
/// @file controller.h
/// Controllers: const descriptions that map a measurement, the reference and the controller's
/// own state z (adaptive gains) to the input tau and z'. All memory lives in z.

#include <string>
#include <vector>

#include "engine/reference.h"
#include "engine/types.h"

namespace nonholo {

/// What the sensors give: q (m, m, rad) and q' (m/s, m/s, rad/s). Never u' or plant parameters.
/// A view: it refers to vectors the caller keeps alive for the call.
struct Measurement {
  const Vec& q;
  const Vec& qdot;
};

/// What a controller computes at one point.
struct ControlOutput {
  Vec tau;   ///< input tau (r), N m for the robot's wheels
  Vec zdot;  ///< derivative of the controller state z
  Vec diag;  ///< diagnostics named by diagnostic_names() (e.g. rho)
};

class Controller {
 public:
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

}  // namespace nonholo
