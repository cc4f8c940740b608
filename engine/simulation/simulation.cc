#include "engine/simulation/simulation.h"

#include <algorithm>
#include <boost/numeric/odeint/util/odeint_error.hpp>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <type_traits>

#include "engine/format.h"
#include "engine/simulation/closed_loop.h"
#include "engine/simulation/integrator.h"
#include "engine/simulation/registry.h"

namespace nonholo {

std::string ToString(RunStatus s) {
  switch (s) {
    case RunStatus::kSucceeded:
      return "succeeded";
    case RunStatus::kFailed:
      return "failed";
    case RunStatus::kCancelled:
      return "cancelled";
  }
  return "unknown";
}

std::string ToString(FailureReason r) {
  switch (r) {
    case FailureReason::kNone:
      return "";
    case FailureReason::kDiverged:
      return "diverged";
    case FailureReason::kStepBudget:
      return "step_budget";
    case FailureReason::kWallTime:
      return "wall_time";
    case FailureReason::kStepSize:
      return "step_size";
    case FailureReason::kDomain:
      return "domain";
  }
  return "unknown";
}

namespace {

using Clock = std::chrono::steady_clock;

/// Thrown inside the integration to end it early; caught by Run::Execute.
struct StopRun {
  RunStatus status;
  FailureReason reason;
  std::string message;
  double t;
};

std::string FormatTime(double t) {
  std::ostringstream out;
  out.precision(6);
  out << t << " s";
  return out.str();
}

/// Rate of the assumption checks along a run (Hz); the record rate if that is lower.
constexpr double kAssumptionRate = 100.0;

/// An initial velocity off the constraint by more than this, relative to |q'(0)|, is reported
/// as projected (Validate refuses more than 1e-6).
constexpr double kProjectionNote = 1e-12;

/// Force units of the generalized coordinates: N per m, N m per rad.
std::string ForceUnit(const std::string& coordinate_unit) {
  return coordinate_unit == "rad" ? "N m" : "N";
}

/// Names and units of the channels of one run, for VisitChannels.
struct ChannelNames {
  std::vector<std::string> q, q_units, u, u_units, tau, tau_units, force_units;
  std::vector<std::string> z, z_units, diag, diag_units;  ///< the controller's (no units)
  std::vector<std::string> points, point_units;           ///< "<point>.x", "<point>.y" (m)
};

template <class P, class C>
ChannelNames MakeChannelNames(const P& plant, const C& controller) {
  ChannelNames c;
  c.q = plant.coordinate_names();
  c.q_units = plant.coordinate_units();
  c.u = plant.velocity_names();
  c.u_units = plant.velocity_units();
  c.tau = plant.input_names();
  c.tau_units = plant.input_units();
  for (const auto& unit : c.q_units) c.force_units.push_back(ForceUnit(unit));
  c.z = controller.state_names();
  c.z_units.assign(c.z.size(), "");
  c.diag = controller.diagnostic_names();
  c.diag_units.assign(c.diag.size(), "");
  if constexpr (std::is_same_v<P, Plant>) {
    for (const std::string& point : plant.point_names()) {
      c.points.push_back(point + ".x");
      c.points.push_back(point + ".y");
    }
    c.point_units.assign(c.points.size(), "m");
  }
  return c;
}

/// The recorded series, in column order: t; q, q_d, e_q; u, u_d, e_u; tau; tau_d; xi_norm;
/// constraint; the controller's state z and its diagnostics; the plant's declared points. Calls
/// group(prefix, names, units, values) once per group, values an Eigen vector; a column is named
/// "<prefix>.<name>", or "<name>" without a prefix. The one place that fixes the columns.
template <class Sample, class Group>
void VisitChannels(const ChannelNames& c, const Sample& s, Group&& group) {
  static const std::vector<std::string> kT = {"t"}, kSeconds = {"s"}, kXi = {"xi_norm"},
                                        kNone = {""}, kConstraint = {"constraint"},
                                        kSpeed = {"m/s"};
  group("", kT, kSeconds, VecT<1>(s.t));
  group("q", c.q, c.q_units, s.q);
  group("q_d", c.q, c.q_units, s.ref.q);
  group("e_q", c.q, c.q_units, s.e_q);
  group("u", c.u, c.u_units, s.u);
  group("u_d", c.u, c.u_units, s.ref.u);
  group("e_u", c.u, c.u_units, s.e_u);
  group("tau", c.tau, c.tau_units, s.control.tau);
  group("tau_d", c.q, c.force_units, s.tau_d);
  group("", kXi, kNone, VecT<1>(s.xi_norm));
  group("", kConstraint, kSpeed, VecT<1>(s.constraint));
  group("", c.z, c.z_units, s.z);
  group("", c.diag, c.diag_units, s.control.diag);
  group("point", c.points, c.point_units,
        Eigen::Map<const Eigen::VectorXd>(s.points.data(),
                                          static_cast<Eigen::Index>(s.points.size())));
}

/// Largest singular value and numerical rank of a small matrix.
struct SvdSummary {
  double norm;
  int rank;
};
template <class M>
SvdSummary Summarize(const M& a) {
  Eigen::JacobiSVD<M> svd(a);
  const auto& sv = svd.singularValues();
  const double top = sv.size() > 0 ? sv(0) : 0.0;
  int rank = 0;
  for (Eigen::Index i = 0; i < sv.size(); ++i) rank += sv(i) > 1e-10 * std::max(top, 1e-300);
  return {top, rank};
}

/// Index of the last metric grid point, N = floor(T f_s) up to rounding (T f_s <= 1e8: Validate).
std::size_t GridLast(const SimulationConfig& sim) {
  return static_cast<std::size_t>(std::floor(sim.duration * sim.metrics_rate + 1e-9));
}

/// The mutable machinery of one run of closed loop `Loop`: counters, recorders, the series.
template <class Loop>
class Run {
 public:
  using State = typename Loop::State;
  static constexpr int kN = Loop::kN;
  static constexpr int kR = Loop::kR;
  /// Whether the loop runs through the general interfaces (a plant that may declare domains).
  static constexpr bool kGeneral = std::is_same_v<typename Loop::ReferenceT, PlantReference>;

  Run(const SimulationConfig& sim, const InitialConfig& initial, const Loop& loop,
      const RunOptions& options)
      : sim_(sim),
        options_(options),
        loop_(loop),
        grid_dt_(1.0 / sim.metrics_rate),
        grid_last_(GridLast(sim)),
        // Both strides at most N + 1 (a single record row), so that no cast overflows.
        stride_(static_cast<std::size_t>(std::min(std::round(sim.metrics_rate / sim.record_rate),
                                                  static_cast<double>(grid_last_) + 1.0))),
        last_record_(grid_last_ / stride_ * stride_),
        assumption_stride_(
            static_cast<std::size_t>(std::clamp(std::floor(sim.record_rate / kAssumptionRate), 1.0,
                                                static_cast<double>(grid_last_) + 1.0))),
        max_rhs_evals_(static_cast<long>(sim.max_rhs_evals)),
        e_q_(loop.plant().n(), grid_dt_, sim.settling_tol, TailFrom()),
        e_u_(loop.plant().r(), grid_dt_, sim.settling_tol, TailFrom()),
        tau_(loop.plant().r(), grid_dt_, sim.settling_tol, TailFrom()),
        reference_(loop, grid_dt_),
        x0_(loop.InitialState(initial)) {
    if constexpr (kGeneral) {
      domains_ = loop_.plant().domains();
      domain_values_.resize(domains_.size());
    }
    if (options_.record_series) {
      names_ = MakeChannelNames(loop_.plant(), loop_.controller());
      Series& series = result_.series;
      series.rate = sim_.record_rate;
      VisitChannels(names_, sample_,
                    [&series](std::string_view prefix, const std::vector<std::string>& names,
                              const std::vector<std::string>& units, const auto&) {
                      for (std::size_t i = 0; i < names.size(); ++i) {
                        series.names.push_back(
                            prefix.empty() ? names[i] : std::string(prefix) + "." + names[i]);
                        series.units.push_back(units[i]);
                      }
                    });
      series.columns.resize(series.names.size());
      for (auto& col : series.columns) col.reserve(grid_last_ / stride_ + 1);
    }
    AssumptionReport& a = result_.assumptions;
    a.r = loop_.plant().r();
    a.bbar_rank = a.r;
    if (loop_.controller().has_tbar()) a.tbar = loop_.controller().tbar();
    NoteProjectedVelocity(initial);
  }

  RunResult Execute() {
    start_ = Clock::now();
    try {
      IntegratorSettings settings;
      settings.adaptive = adaptive();
      settings.dt = sim_.dt;
      settings.rtol = sim_.rtol;
      settings.atol = sim_.atol;
      settings.max_step = sim_.max_step;
      IntegrateOnGrid(
          settings, [this](const State& x, State& dxdt, double t) { Rhs(x, dxdt, t); }, x0_,
          sim_.duration, grid_dt_, grid_last_,
          [this](double t, const State& x) { CheckState(t, x); },
          [this](std::size_t k, double t, const State& x) { ObserveGrid(k, t, x); });
      result_.t_reached = last_observed_;
      if (e_q_.size() != grid_last_ + 1) {
        Fail(FailureReason::kStepSize,
             "the integration ended at t = " + FormatTime(last_observed_) + " before the horizon");
      }
    } catch (const StopRun& stop) {
      result_.status = stop.status;
      result_.reason = stop.reason;
      result_.message = stop.message;
      result_.t_reached = stop.t;
    } catch (const boost::numeric::odeint::odeint_error& e) {
      Fail(FailureReason::kStepSize,
           "step-size control failed after t = " + FormatTime(last_step_time_) + ": " + e.what());
      result_.t_reached = last_step_time_;
    } catch (const IntegrationError& e) {
      Fail(FailureReason::kStepSize, e.what());
      result_.t_reached = last_observed_;
    }
    if (adaptive()) {
      // dopri5 is FSAL: one evaluation to start, then six per attempted step.
      result_.stats.rejected_steps =
          std::max(0L, (result_.stats.rhs_evals - 1) / 6 - result_.stats.steps);
    }
    Finish();
    return std::move(result_);
  }

 private:
  bool adaptive() const { return sim_.integrator != "rk4"; }

  /// The first metric sample of the last 20 % of the horizon, ceil(0.8 N).
  std::size_t TailFrom() const {
    return static_cast<std::size_t>(std::ceil(0.8 * static_cast<double>(grid_last_)));
  }

  void Fail(FailureReason reason, std::string message) {
    result_.status = RunStatus::kFailed;
    result_.reason = reason;
    result_.message = std::move(message);
  }

  /// x' = f(t, x), never beyond the evaluation budget; cancellation and the wall-clock budget
  /// are checked every 64 evaluations.
  void Rhs(const State& x, State& dxdt, double t) {
    if (result_.stats.rhs_evals >= max_rhs_evals_) {
      throw StopRun{RunStatus::kFailed, FailureReason::kStepBudget,
                    "the budget of " + std::to_string(max_rhs_evals_) +
                        " right-hand-side evaluations was used up by t = " + FormatTime(t),
                    t};
    }
    if ((++result_.stats.rhs_evals & 63) == 0) CheckCancelAndWallTime(t);
    loop_.Derivative(t, x.data(), dxdt.data());
  }

  void CheckCancel(double t) const {
    if (options_.cancel != nullptr && options_.cancel->load(std::memory_order_relaxed)) {
      throw StopRun{RunStatus::kCancelled, FailureReason::kNone,
                    "cancelled at t = " + FormatTime(t), t};
    }
  }

  void CheckCancelAndWallTime(double t) const {
    CheckCancel(t);
    const double wall = std::chrono::duration<double>(Clock::now() - start_).count();
    if (wall > sim_.wall_time_limit) {
      throw StopRun{RunStatus::kFailed, FailureReason::kWallTime,
                    "wall-clock budget of " + FormatTime(sim_.wall_time_limit) +
                        " used up at t = " + FormatTime(t),
                    t};
    }
  }

  /// After each accepted step: a non-finite or unbounded state ends the run as diverged, a
  /// declared domain left as failed with reason kDomain.
  void CheckState(double t, const State& x) {
    ++result_.stats.steps;
    last_step_time_ = t;
    for (double v : x) {
      if (!std::isfinite(v)) {
        throw StopRun{RunStatus::kFailed, FailureReason::kDiverged,
                      "diverged: the state became non-finite at t = " + FormatTime(t), t};
      }
      if (std::abs(v) > sim_.state_bound) {
        std::ostringstream msg;
        msg << "diverged: a state entry reached " << v << ", beyond the state bound "
            << sim_.state_bound << ", at t = " << FormatTime(t);
        throw StopRun{RunStatus::kFailed, FailureReason::kDiverged, msg.str(), t};
      }
    }
    if constexpr (kGeneral) {
      if (!domains_.empty()) CheckDomains(t, x);
    }
  }

  /// The plant's declared domains at the state x at time t (s). No heap allocation.
  void CheckDomains(double t, const State& x) {
    const auto& plant = loop_.plant();
    const int n = plant.n(), r = plant.r();
    const Vec q = Eigen::Map<const Eigen::VectorXd>(x.data(), n);
    const Vec u = Eigen::Map<const Eigen::VectorXd>(x.data() + n, r);
    const Vec qdot = plant.S(q) * u;
    plant.DomainValues(q, qdot, domain_values_);
    for (std::size_t i = 0; i < domains_.size(); ++i) {
      const PlantDomain& d = domains_[i];
      const double v = domain_values_[i];
      const bool below = d.min && !(v >= *d.min), above = d.max && !(v <= *d.max);
      if (!below && !above) continue;
      std::ostringstream msg;
      msg << "left the domain '" << d.name << "': its value " << FormatNumber(v);
      if (below) {
        msg << " is below the min " << FormatNumber(*d.min);
      } else {
        msg << " exceeds the max " << FormatNumber(*d.max);
      }
      msg << " at t = " << FormatTime(t);
      throw StopRun{RunStatus::kFailed, FailureReason::kDomain, msg.str(), t};
    }
  }

  /// Grid point k at t = k / f_s (s): metrics at every point, the series and the assumption
  /// checks at every stride-th point.
  void ObserveGrid(std::size_t k, double t, const State& x) {
    CheckCancel(t);
    const bool record = until_record_ == 0;
    until_record_ = record ? stride_ - 1 : until_record_ - 1;
    const typename Loop::RefSample ref = reference_.At(k, x.data());
    if (record) {
      loop_.template Observe<true>(t, x.data(), ref, &sample_);
    } else {
      loop_.template Observe<false>(t, x.data(), ref, &sample_);
    }
    e_q_.Add(sample_.e_q);
    e_u_.Add(sample_.e_u);
    tau_.Add(sample_.control.tau);
    last_observed_ = t;
    if (record) {
      if (options_.record_series) WriteRow();
      result_.assumptions.constraint_residual =
          NanMax(result_.assumptions.constraint_residual, sample_.constraint);
      if (records_ % assumption_stride_ == 0 || k == last_record_) CheckAssumptions();
      ++records_;
    }
    if (options_.progress && (record || k == grid_last_)) {
      const double fraction =
          grid_last_ == 0 ? 1.0 : static_cast<double>(k) / static_cast<double>(grid_last_);
      if (fraction - reported_ >= 0.001 || k == grid_last_) {
        reported_ = fraction;
        options_.progress(fraction);
      }
    }
  }

  void WriteRow() {
    std::vector<std::vector<double>>& columns = result_.series.columns;
    std::size_t c = 0;
    VisitChannels(names_, sample_,
                  [&columns, &c](std::string_view, const std::vector<std::string>&,
                                 const std::vector<std::string>&, const auto& values) {
                    for (Eigen::Index i = 0; i < values.size(); ++i) {
                      columns[c++].push_back(values(i));
                    }
                  });
    if (options_.on_series_block && options_.series_block_rows > 0 &&
        result_.series.rows() % options_.series_block_rows == 0) {
      options_.on_series_block(result_.series);
    }
  }

  void CheckAssumptions() {
    AssumptionReport& a = result_.assumptions;
    const auto& plant = loop_.plant();
    const auto red = plant.Reduce(sample_.q, sample_.qdot);
    const MatT<kR, kR> bhat = loop_.controller().NominalInputMatrix(sample_.q, sample_.qdot);
    const MatT<kR, kR> t_mat =
        red.Bbar * bhat.inverse() - MatT<kR, kR>::Identity(red.Bbar.rows(), red.Bbar.cols());
    a.t_norm = NanMax(a.t_norm, Summarize(t_mat).norm);
    a.bbar_rank = std::min(a.bbar_rank, Summarize(red.Bbar).rank);
    a.property3_residual =
        NanMax(a.property3_residual, Property3Residual(plant, sample_.q, sample_.qdot));
    const Eigen::SelfAdjointEigenSolver<MatT<kR, kR>> eig(red.Mbar, Eigen::EigenvaluesOnly);
    const double lo = eig.eigenvalues().minCoeff(), hi = eig.eigenvalues().maxCoeff();
    a.mbar_min_eigenvalue = NanMin(a.mbar_min_eigenvalue, lo);
    a.mbar_max_eigenvalue = NanMax(a.mbar_max_eigenvalue, hi);
    a.mbar_condition = NanMax(a.mbar_condition, hi / lo);
  }

  /// A q'(0) off the constraint (within Validate's tolerance) starts the run from its projection
  /// S(q) u(0), u(0) = (S^T S)^-1 S^T q'(0): say so.
  void NoteProjectedVelocity(const InitialConfig& initial) {
    const auto& plant = loop_.plant();
    const VecT<kN> q = ToVec(initial.q), qdot = ToVec(initial.qdot);
    const double residual = (plant.A(q) * qdot).norm();
    if (!(residual > kProjectionNote * qdot.norm())) return;
    const VecT<kR> u0 =
        Eigen::Map<const Eigen::Matrix<double, kR, 1>>(x0_.data() + plant.n(), plant.r());
    const VecT<kN> projected = plant.S(q) * u0;
    std::string text;
    for (Eigen::Index i = 0; i < projected.size(); ++i) {
      text += (i ? ", " : "") + FormatNumber(projected(i));
    }
    result_.assumptions.warnings.push_back(
        "q'(0) is off the constraint A(q) q' = 0 by |A(q) q'| = " + FormatNumber(residual) +
        "; the run starts from its projection S(q) u(0) = [" + text + "]");
  }

  void Finish() {
    result_.stats.wall_time = std::chrono::duration<double>(Clock::now() - start_).count();
    Metrics& m = result_.metrics;
    m.rate = sim_.metrics_rate;
    m.samples = e_q_.size();
    m.e_q = e_q_.Compute();
    m.e_u = e_u_.Compute();
    m.tau = tau_.Compute();
    m.effort = tau_.IntegralOfSquare();
    AssumptionReport& a = result_.assumptions;
    if (a.tbar) {
      a.assumption2_holds = a.t_norm <= *a.tbar;
      if (!*a.assumption2_holds) {
        std::ostringstream msg;
        msg.precision(3);
        msg << "Assumption 2 does not hold: |T| = |Bbar Bhat^-1 - I| = " << a.t_norm
            << " exceeds Tbar = " << *a.tbar
            << "; the stability guarantee of Theorem 1 does not apply";
        a.warnings.push_back(msg.str());
      }
    }
    if (a.bbar_rank < a.r) {
      a.warnings.push_back("Assumption 1 does not hold: rank(Bbar) = " +
                           std::to_string(a.bbar_rank) + " < r = " + std::to_string(a.r));
    }
    if (a.property3_residual > 1e-8) {
      a.warnings.push_back("Property 3' does not hold: Mbar' - 2 Cbar is not skew-symmetric");
    }
  }

  const SimulationConfig& sim_;
  const RunOptions& options_;
  const Loop& loop_;
  double grid_dt_;
  std::size_t grid_last_;
  std::size_t stride_;             ///< metric samples per record sample
  std::size_t last_record_;        ///< the last recorded grid point
  std::size_t assumption_stride_;  ///< record samples between assumption checks
  long max_rhs_evals_;
  SignalRecorder e_q_, e_u_, tau_;
  LoopGridReference<Loop> reference_;  ///< the reference on the metric grid
  std::vector<PlantDomain> domains_;   ///< the plant's declared domains (general loop)
  std::vector<double> domain_values_;  ///< their values at the last accepted step
  State x0_;
  ChannelNames names_;
  typename Loop::Sample sample_;
  RunResult result_;
  Clock::time_point start_;
  std::size_t until_record_ = 0;  ///< metric samples until the next record sample
  std::size_t records_ = 0;       ///< record samples so far
  double last_observed_ = 0.0;
  double last_step_time_ = 0.0;
  double reported_ = 0.0;
};

}  // namespace

namespace {

/// Throws std::invalid_argument for the first issue, or for a controller index out of range.
void Require(const std::vector<ScenarioIssue>& issues, const Scenario& scenario,
             std::size_t controller_index) {
  if (!issues.empty()) {
    throw std::invalid_argument(issues.front().pointer + ": " + issues.front().message);
  }
  if (controller_index >= scenario.controllers.size()) {
    throw std::invalid_argument("no controller with index " + std::to_string(controller_index));
  }
}

/// Runs a closed loop of the scenario.
auto Runner(const Scenario& scenario, const RunOptions& options) {
  return [&scenario, &options](const auto& loop) {
    return Run<std::decay_t<decltype(loop)>>(scenario.simulation, scenario.initial, loop, options)
        .Execute();
  };
}

}  // namespace

RunResult Simulate(const Scenario& scenario, std::size_t controller_index,
                   const RunOptions& options) {
  Require(Validate(scenario), scenario, controller_index);
  return VisitClosedLoop(scenario, controller_index, options.compiled, Runner(scenario, options));
}

RunResult Simulate(const Scenario& scenario, std::size_t controller_index,
                   const PlantModels& models,
                   std::vector<std::unique_ptr<VelocityProfile>> profiles,
                   const RunOptions& options) {
  Require(Validate(scenario, *models.plant), scenario, controller_index);
  return VisitGeneralLoop(scenario, controller_index, models, std::move(profiles),
                          Runner(scenario, options));
}

}  // namespace nonholo
