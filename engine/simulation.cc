#include "engine/simulation.h"

#include <algorithm>
#include <boost/numeric/odeint/util/odeint_error.hpp>
#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "engine/closed_loop.h"
#include "engine/integrator.h"
#include "engine/registry.h"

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

/// One column of the recorded series: its name, unit and how to read it from a sample.
struct Column {
  std::string name;
  std::string unit;
  std::function<double(const LoopSample&)> read;
};

/// Force units of the generalized coordinates: N per m, N m per rad.
std::string ForceUnit(const std::string& coordinate_unit) {
  return coordinate_unit == "rad" ? "N m" : "N";
}

std::vector<Column> MakeColumns(const Plant& plant, const Controller& controller) {
  std::vector<Column> cols;
  cols.push_back({"t", "s", [](const LoopSample& s) { return s.t; }});
  // A vector quantity: one column per component, "<group>.<component name>".
  const auto add_vector = [&cols](const std::string& group, const std::vector<std::string>& names,
                                  const std::vector<std::string>& units,
                                  std::function<const Vec&(const LoopSample&)> get) {
    for (std::size_t i = 0; i < names.size(); ++i) {
      const auto idx = static_cast<Eigen::Index>(i);
      cols.push_back({group + "." + names[i], units[i],
                      [get, idx](const LoopSample& s) { return get(s)(idx); }});
    }
  };
  const auto qn = plant.coordinate_names(), qu = plant.coordinate_units();
  const auto un = plant.velocity_names(), uu = plant.velocity_units();
  std::vector<std::string> fu;
  for (const auto& unit : qu) fu.push_back(ForceUnit(unit));
  add_vector("q", qn, qu, [](const LoopSample& s) -> const Vec& { return s.q; });
  add_vector("q_d", qn, qu, [](const LoopSample& s) -> const Vec& { return s.ref.q; });
  add_vector("e_q", qn, qu, [](const LoopSample& s) -> const Vec& { return s.e_q; });
  add_vector("u", un, uu, [](const LoopSample& s) -> const Vec& { return s.u; });
  add_vector("u_d", un, uu, [](const LoopSample& s) -> const Vec& { return s.ref.u; });
  add_vector("e_u", un, uu, [](const LoopSample& s) -> const Vec& { return s.e_u; });
  add_vector("tau", plant.input_names(), plant.input_units(),
             [](const LoopSample& s) -> const Vec& { return s.control.tau; });
  add_vector("tau_d", qn, fu, [](const LoopSample& s) -> const Vec& { return s.tau_d; });
  cols.push_back({"xi_norm", "", [](const LoopSample& s) { return s.xi_norm; }});
  cols.push_back({"constraint", "m/s", [](const LoopSample& s) { return s.constraint; }});
  const auto zn = controller.state_names();
  for (std::size_t i = 0; i < zn.size(); ++i) {
    const auto idx = static_cast<Eigen::Index>(i);
    cols.push_back({zn[i], "", [idx](const LoopSample& s) { return s.z(idx); }});
  }
  const auto dn = controller.diagnostic_names();
  for (std::size_t i = 0; i < dn.size(); ++i) {
    const auto idx = static_cast<Eigen::Index>(i);
    cols.push_back({dn[i], "", [idx](const LoopSample& s) { return s.control.diag(idx); }});
  }
  return cols;
}

/// Largest singular value and numerical rank of a small matrix.
struct SvdSummary {
  double norm;
  int rank;
};
SvdSummary Summarize(const Mat& a) {
  Eigen::JacobiSVD<Mat> svd(a);
  const auto& sv = svd.singularValues();
  const double top = sv.size() > 0 ? sv(0) : 0.0;
  int rank = 0;
  for (Eigen::Index i = 0; i < sv.size(); ++i) rank += sv(i) > 1e-10 * std::max(top, 1e-300);
  return {top, rank};
}

/// The mutable machinery of one run: counters, recorders, the series being written.
class Run {
 public:
  Run(const Scenario& scenario, std::size_t index, const RunOptions& options)
      : sim_(scenario.simulation),
        options_(options),
        plant_(MakePlant(scenario.plant)),
        reference_(MakeReference(scenario.reference)),
        controller_(MakeController(scenario, index)),
        loop_(*plant_, *reference_, *controller_, scenario.disturbance),
        columns_(MakeColumns(*plant_, *controller_)),
        grid_dt_(1.0 / sim_.metrics_rate),
        grid_last_(static_cast<std::size_t>(std::floor(sim_.duration * sim_.metrics_rate + 1e-9))),
        stride_(static_cast<std::size_t>(std::llround(sim_.metrics_rate / sim_.record_rate))),
        assumption_stride_(static_cast<std::size_t>(
            std::max(1.0, std::floor(sim_.record_rate / kAssumptionRate)))),
        e_q_(plant_->n(), grid_dt_, grid_last_ + 1),
        e_u_(plant_->r(), grid_dt_, grid_last_ + 1),
        tau_(plant_->r(), grid_dt_, grid_last_ + 1),
        x0_(loop_.InitialState(scenario.initial)) {
    result_.series.rate = sim_.record_rate;
    result_.series.columns.resize(columns_.size());
    for (const Column& c : columns_) {
      result_.series.names.push_back(c.name);
      result_.series.units.push_back(c.unit);
    }
    for (auto& col : result_.series.columns) col.reserve(grid_last_ / stride_ + 1);
    result_.assumptions.r = plant_->r();
    result_.assumptions.bbar_rank = plant_->r();
    if (controller_->has_tbar()) result_.assumptions.tbar = controller_->tbar();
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
          [this](std::size_t k, const State& x) { ObserveGrid(k, x); });
      result_.t_reached = last_observed_;
    } catch (const StopRun& stop) {
      result_.status = stop.status;
      result_.reason = stop.reason;
      result_.message = stop.message;
      result_.t_reached = stop.t;
    } catch (const boost::numeric::odeint::odeint_error& e) {
      result_.status = RunStatus::kFailed;
      result_.reason = FailureReason::kStepSize;
      result_.message =
          "step-size control failed after t = " + FormatTime(last_step_time_) + ": " + e.what();
      result_.t_reached = last_step_time_;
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

  /// x' = f(t, x), with the budgets and the cancellation flag checked every 64 evaluations.
  void Rhs(const State& x, State& dxdt, double t) {
    if ((++result_.stats.rhs_evals & 63) == 0) CheckBudgets(t);
    loop_.Derivative(t, x.data(), dxdt.data());
  }

  void CheckBudgets(double t) {
    if (options_.cancel != nullptr && options_.cancel->load(std::memory_order_relaxed)) {
      throw StopRun{RunStatus::kCancelled, FailureReason::kNone,
                    "cancelled at t = " + FormatTime(t), t};
    }
    if (static_cast<double>(result_.stats.rhs_evals) > sim_.max_rhs_evals) {
      throw StopRun{RunStatus::kFailed, FailureReason::kStepBudget,
                    "more than " + std::to_string(static_cast<long>(sim_.max_rhs_evals)) +
                        " right-hand-side evaluations by t = " + FormatTime(t),
                    t};
    }
    const double wall = std::chrono::duration<double>(Clock::now() - start_).count();
    if (wall > sim_.wall_time_limit) {
      throw StopRun{RunStatus::kFailed, FailureReason::kWallTime,
                    "wall-clock budget of " + FormatTime(sim_.wall_time_limit) +
                        " used up at t = " + FormatTime(t),
                    t};
    }
  }

  /// After each accepted step: a non-finite or unbounded state ends the run as diverged.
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
  }

  /// Grid point k (t = k / f_s): metrics every point, the series every stride-th point.
  void ObserveGrid(std::size_t k, const State& x) {
    const double t = static_cast<double>(k) * grid_dt_;
    if (options_.cancel != nullptr && options_.cancel->load(std::memory_order_relaxed)) {
      throw StopRun{RunStatus::kCancelled, FailureReason::kNone,
                    "cancelled at t = " + FormatTime(t), t};
    }
    const bool record = k % stride_ == 0;
    loop_.Observe(t, x.data(), record, &sample_);
    e_q_.Add(sample_.e_q);
    e_u_.Add(sample_.e_u);
    tau_.Add(sample_.control.tau);
    last_observed_ = t;
    if (!record) return;
    if (options_.record_series) {
      for (std::size_t c = 0; c < columns_.size(); ++c) {
        result_.series.columns[c].push_back(columns_[c].read(sample_));
      }
    }
    result_.assumptions.constraint_residual =
        std::max(result_.assumptions.constraint_residual, sample_.constraint);
    if (k % (stride_ * assumption_stride_) == 0 || k == grid_last_) CheckAssumptions();
    const double fraction = static_cast<double>(k) / static_cast<double>(grid_last_);
    if (options_.progress && (fraction - reported_ >= 0.001 || k == grid_last_)) {
      reported_ = fraction;
      options_.progress(fraction);
    }
  }

  void CheckAssumptions() {
    AssumptionReport& a = result_.assumptions;
    const ReducedDynamics red = plant_->Reduce(sample_.q, sample_.qdot);
    const Mat bhat = controller_->NominalInputMatrix(sample_.q, sample_.qdot);
    const Mat t_mat = red.Bbar * bhat.inverse() - Mat::Identity(red.Bbar.rows(), red.Bbar.cols());
    a.t_norm = std::max(a.t_norm, Summarize(t_mat).norm);
    a.bbar_rank = std::min(a.bbar_rank, Summarize(red.Bbar).rank);
    a.property3_residual =
        std::max(a.property3_residual, Property3Residual(*plant_, sample_.q, sample_.qdot));
  }

  void Finish() {
    result_.stats.wall_time = std::chrono::duration<double>(Clock::now() - start_).count();
    Metrics& m = result_.metrics;
    m.rate = sim_.metrics_rate;
    m.samples = e_q_.size();
    m.e_q = e_q_.Compute(sim_.settling_tol);
    m.e_u = e_u_.Compute(sim_.settling_tol);
    m.tau = tau_.Compute(sim_.settling_tol);
    m.effort = tau_.IntegralOfSquare();
    AssumptionReport& a = result_.assumptions;
    if (a.tbar && a.t_norm > *a.tbar) {
      a.assumption2_holds = false;
      std::ostringstream msg;
      msg.precision(3);
      msg << "Assumption 2 does not hold: |T| = |Bbar Bhat^-1 - I| = " << a.t_norm
          << " exceeds Tbar = " << *a.tbar
          << "; the stability guarantee of Theorem 1 does not apply";
      a.warnings.push_back(msg.str());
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
  RunOptions options_;
  std::unique_ptr<Plant> plant_;
  std::unique_ptr<Reference> reference_;
  std::unique_ptr<Controller> controller_;
  ClosedLoop loop_;
  std::vector<Column> columns_;
  double grid_dt_;
  std::size_t grid_last_;
  std::size_t stride_;
  std::size_t assumption_stride_;  ///< record samples between assumption checks
  SignalRecorder e_q_, e_u_, tau_;
  State x0_;
  LoopSample sample_;
  RunResult result_;
  Clock::time_point start_;
  double last_observed_ = 0.0;
  double last_step_time_ = 0.0;
  double reported_ = 0.0;
};

}  // namespace

RunResult Simulate(const Scenario& scenario, std::size_t controller_index,
                   const RunOptions& options) {
  const std::vector<ScenarioIssue> issues = Validate(scenario);
  if (!issues.empty()) {
    throw std::invalid_argument(issues.front().pointer + ": " + issues.front().message);
  }
  if (controller_index >= scenario.controllers.size()) {
    throw std::invalid_argument("no controller with index " + std::to_string(controller_index));
  }
  return Run(scenario, controller_index, options).Execute();
}

}  // namespace nonholo
