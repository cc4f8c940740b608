#include "engine/simulation/plant_reference.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "engine/format.h"

namespace nonholo {

namespace {

/// The tape of one expression of t.
Tape CompileOfTime(std::string_view text) {
  ExpressionGraph graph;
  graph.DeclareVariable("t");
  const NodeId root = graph.Parse(text);
  return Tape(graph, {root});
}

}  // namespace

ExpressionVelocity::ExpressionVelocity(std::string_view text)
    : tape_(CompileOfTime(text)), workspace_(static_cast<std::size_t>(tape_.workspace_size())) {}

VelocityValue ExpressionVelocity::Evaluate(double t) const {
  workspace_[0] = Ad(t, 1, 0);  // the input t, seeded with dt/dt = 1
  tape_.Evaluate<Ad>(Tape::kAll, std::span<Ad>(workspace_));
  const Ad& out = workspace_[static_cast<std::size_t>(tape_.output_slot(0))];
  return {out.value(), out.derivatives()(0)};
}

std::optional<std::string> VelocityExpressionError(std::string_view text) {
  try {
    CompileOfTime(text);
  } catch (const ExpressionError& e) {
    return std::string("is no expression of t: ") + e.what();
  }
  return std::nullopt;
}

PlantReference::PlantReference(const Plant& plant, std::unique_ptr<Reference> shape,
                               const Vec& initial,
                               std::vector<std::unique_ptr<VelocityProfile>> velocities)
    : plant_(plant),
      shape_(std::move(shape)),
      velocities_(std::move(velocities)),
      n_(plant.n()),
      r_(plant.r()),
      initial_(initial) {
  if (initial_.size() != n_) {
    throw std::invalid_argument("the reference needs " + std::to_string(n_) +
                                " initial coordinates, got " + std::to_string(initial_.size()));
  }
  if (velocities_.size() != static_cast<std::size_t>(r_)) {
    throw std::invalid_argument("the reference needs " + std::to_string(r_) +
                                " velocity profiles, got " + std::to_string(velocities_.size()));
  }
  if (shape_) {
    const std::optional<PoseIndices> pose = plant.pose();
    if (!pose) {
      throw std::invalid_argument("the reference shape '" + shape_->type() +
                                  "' needs a plant with a pose (x, y, heading; speed, turn_rate)");
    }
    pose_ = *pose;
    if (velocities_[pose_.speed] || velocities_[pose_.turn_rate]) {
      throw std::invalid_argument("the pose velocities come from the reference shape '" +
                                  shape_->type() + "'");
    }
  }
  for (int j = 0; j < n_; ++j) {
    if (!shape_ || (j != pose_.x && j != pose_.y && j != pose_.heading)) {
      integrated_[integrated_count_++] = j;
    }
  }
  if (shape_) {
    // The pose rows of S(q_d) u_d must be the shape's velocity: x' = speed cos(heading), etc.
    std::array<double, kMaxDof> x0{};
    InitialState(x0.data());
    const ReferenceSample s = Evaluate(0.0, x0.data());
    const Vec moved = plant.S(s.q) * s.u;
    const double scale = 1.0 + s.qdot.norm();
    for (int j : {pose_.x, pose_.y, pose_.heading}) {
      if (!(std::abs(moved(j) - s.qdot(j)) <= 1e-9 * scale)) {
        throw std::invalid_argument(
            "this plant's S does not move its pose as a unicycle: along the reference shape '" +
            shape_->type() + "' at t = 0, (S(q_d) u_d)_" + std::to_string(j) + " = " +
            FormatNumber(moved(j)) + " but the shape needs " + FormatNumber(s.qdot(j)));
      }
    }
  }
}

void PlantReference::InitialState(double* xr) const {
  for (int i = 0; i < integrated_count_; ++i) xr[i] = initial_(integrated_[i]);
}

ReferenceSample PlantReference::Evaluate(double t, const double* xr) const {
  ReferenceSample s;
  s.q.resize(n_);
  s.u.resize(r_);
  s.udot.resize(r_);
  for (int i = 0; i < r_; ++i) {
    const VelocityValue v = velocities_[static_cast<std::size_t>(i)]
                                ? velocities_[static_cast<std::size_t>(i)]->Evaluate(t)
                                : VelocityValue{};
    s.u(i) = v.value;
    s.udot(i) = v.rate;
  }
  for (int i = 0; i < integrated_count_; ++i) s.q(integrated_[i]) = xr[i];
  if (!shape_) {
    s.qdot = plant_.S(s.q) * s.u;
    return s;
  }
  const UnicycleSample p = shape_->Evaluate(t);
  s.q(pose_.x) = p.q(0);
  s.q(pose_.y) = p.q(1);
  s.q(pose_.heading) = p.q(2);
  s.u(pose_.speed) = p.u(0);
  s.u(pose_.turn_rate) = p.u(1);
  s.udot(pose_.speed) = p.udot(0);
  s.udot(pose_.turn_rate) = p.udot(1);
  // The rows of S(q_d) u_d beyond the pose are those of the integrated coordinates; without
  // any (the pose is all of q) the shape gives q_d' whole.
  if (integrated_count_ > 0) {
    s.qdot = plant_.S(s.q) * s.u;
  } else {
    s.qdot.resize(n_);
  }
  s.qdot(pose_.x) = p.qdot(0);
  s.qdot(pose_.y) = p.qdot(1);
  s.qdot(pose_.heading) = p.qdot(2);
  return s;
}

void PlantReference::Derivative(const ReferenceSample& sample, double* dxr) const {
  for (int i = 0; i < integrated_count_; ++i) dxr[i] = sample.qdot(integrated_[i]);
}

}  // namespace nonholo
