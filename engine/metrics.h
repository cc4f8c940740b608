#pragma once
/// @file metrics.h
/// Metrics of a run (SPEC section 5), accumulated on the uniform metric grid t_k = k / f_s.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "engine/types.h"

namespace nonholo {

/// Metrics of one vector signal e(t) sampled at t_k = k / f_s, k = 0..N.
struct SignalMetrics {
  double table_norm = 0.0;      ///< Table I norm sqrt(sum_k |e(t_k)|^2) (depends on f_s)
  double l2 = 0.0;              ///< sqrt(integral |e|^2 dt), trapezoidal rule
  double rms = 0.0;             ///< sqrt(mean_k |e(t_k)|^2)
  double max = 0.0;             ///< max_k |e(t_k)|
  double final = 0.0;           ///< |e(t_N)|
  std::vector<double> iae;      ///< integral |e_i| dt per component
  std::vector<double> max_abs;  ///< max_k |e_i(t_k)| per component
  /// First time after which |e| stays within the settling tube; empty if it never settles.
  std::optional<double> settling_time;
  double ultimate_bound = 0.0;  ///< max |e(t_k)| over the last 20 % of the horizon
};

/// Metrics of a run: position error e_q, velocity error e_u and input tau.
struct Metrics {
  double rate = 0.0;        ///< metric grid rate f_s (Hz)
  std::size_t samples = 0;  ///< number of grid points N + 1
  SignalMetrics e_q;        ///< e_q = q - q_d (m, rad)
  SignalMetrics e_u;        ///< e_u = u - u_d (m/s, rad/s)
  SignalMetrics tau;        ///< tau (N m)
  double effort = 0.0;      ///< control effort integral |tau|^2 dt (N^2 m^2 s)
};

/// Check of the paper's assumptions along a run: |T|, rank(Bbar) and Property 3' at 100 Hz (or
/// the record rate if lower) and at the last recorded sample; the constraint at every recorded
/// sample.
struct AssumptionReport {
  double t_norm = 0.0;            ///< max over the run of |T| = |Bbar Bhat^-1 - I| (spectral norm)
  std::optional<double> tbar;     ///< the controller's Tbar, if it has one (single-stage)
  bool assumption2_holds = true;  ///< |T| <= Tbar (true when there is no Tbar)
  int bbar_rank = 0;              ///< smallest numerical rank of Bbar seen (Assumption 1: = r)
  int r = 0;                      ///< number of inputs r
  double property3_residual = 0.0;    ///< max |x^T (Mbar' - 2 Cbar) x| / |x|^2 along the run
  double constraint_residual = 0.0;   ///< max |A(q) q'| along the run
  std::vector<std::string> warnings;  ///< human-readable warnings
};

/// Collects one vector signal e on the uniform grid t_k = k dt and computes its SignalMetrics:
///   table_norm = sqrt(sum_k |e_k|^2),  l2 = sqrt(trapz |e|^2 dt),  rms = sqrt(mean_k |e_k|^2),
///   iae_i = trapz |e_i| dt,  settling_time = first t_k after which |e| <= tol for good,
///   ultimate_bound = max |e_k| over t_k >= 0.8 t_N.
class SignalRecorder {
 public:
  /// Starts a signal of `dims` components sampled every `dt` seconds.
  SignalRecorder(int dims, double dt, std::size_t expected_samples);
  /// Adds the sample at the next grid point.
  void Add(const Vec& e);
  /// Number of samples added.
  std::size_t size() const { return norm2_.size(); }
  /// trapz |e|^2 dt over the samples so far.
  double IntegralOfSquare() const;
  /// The metrics of the samples so far, with settling tube radius `tol`.
  SignalMetrics Compute(double tol) const;

 private:
  double dt_;
  std::vector<double> norm2_;     ///< |e_k|^2
  std::vector<double> iae_;       ///< running trapz |e_i| dt
  std::vector<double> max_abs_;   ///< running max |e_i|
  std::vector<double> last_abs_;  ///< |e_i| at the previous sample
};

}  // namespace nonholo
