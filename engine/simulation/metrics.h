#pragma once
/// @file metrics.h
/// Metrics of a run (SPEC section 5), accumulated on the uniform metric grid t_k = k / f_s.
/// A metric over a sample that is not finite is NaN or infinite (null in JSON), never a number.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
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
  /// First time after which |e| stays within the settling tube; empty if it never settles, NaN
  /// if a sample is NaN.
  std::optional<double> settling_time;
  /// max |e(t_k)| over the last 20 % of the horizon, k >= ceil(0.8 N) with N = T f_s; NaN for a
  /// run that ended before.
  double ultimate_bound = 0.0;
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
  double t_norm = 0.0;         ///< max over the run of |T| = |Bbar Bhat^-1 - I| (spectral norm)
  std::optional<double> tbar;  ///< the controller's Tbar, if it has one (single-stage)
  /// |T| <= Tbar; empty (not applicable) when the controller has no Tbar.
  std::optional<bool> assumption2_holds;
  int bbar_rank = 0;                 ///< smallest numerical rank of Bbar seen (Assumption 1: = r)
  int r = 0;                         ///< number of inputs r
  double property3_residual = 0.0;   ///< max |x^T (Mbar' - 2 Cbar) x| / |x|^2 along the run
  double constraint_residual = 0.0;  ///< max |A(q) q'| along the run
  /// Smallest and largest eigenvalue of the true plant's Mbar(q) = S^T M S seen along the run
  /// (SPEC 9.3; kg, kg m^2 or mixed, as the velocities' units make it), and the largest
  /// condition number lambda_max / lambda_min seen (the same samples as |T|).
  double mbar_min_eigenvalue = std::numeric_limits<double>::infinity();
  double mbar_max_eigenvalue = 0.0;
  double mbar_condition = 0.0;
  /// Human-readable warnings about the run: assumptions that do not hold, an initial velocity
  /// projected onto the constraint.
  std::vector<std::string> warnings;
};

/// max(a, b) that keeps a NaN: NaN if either is NaN (std::max would drop a NaN in b).
inline double NanMax(double a, double b) { return a > b || std::isnan(a) ? a : b; }
/// min(a, b) that keeps a NaN.
inline double NanMin(double a, double b) { return a < b || std::isnan(a) ? a : b; }

/// Accumulates the metrics of one vector signal e on the uniform grid t_k = k dt, k = 0, 1, ...,
/// in constant memory, sample by sample:
///   table_norm = sqrt(sum_k |e_k|^2),  l2 = sqrt(trapz |e|^2 dt),  rms = sqrt(mean_k |e_k|^2),
///   iae_i = trapz |e_i| dt,  where trapz f dt = dt (sum_k f_k - (f_0 + f_N) / 2),  settling_time =
///   first t_k after which |e| <= tol for good, ultimate_bound = max |e_k| over k >= tail_from.
class SignalRecorder {
 public:
  /// A signal of `dims` components (at most kMaxDof) sampled every `dt` seconds, with settling
  /// tube radius `tol`; the ultimate bound is taken over the samples k >= `tail_from`.
  SignalRecorder(int dims, double dt, double tol, std::size_t tail_from);

  /// Adds the sample at the next grid point. No heap allocation.
  template <class Derived>
  void Add(const Eigen::MatrixBase<Derived>& e) {
    const double norm2 = e.squaredNorm();
    // Per component, in a plain loop (as cheap for a run-time size as for a fixed one). A
    // maximum is a number or NaN after a NaN sample; Compute() makes it NaN where a sum says a
    // NaN came (a sum of values >= 0 is NaN exactly then).
    for (Eigen::Index i = 0; i < e.size(); ++i) {
      const auto k = static_cast<std::size_t>(i);
      const double a = std::abs(e(i));
      sum_abs_[k] += a;
      last_abs_[k] = a;
      max_abs_[k] = std::max(max_abs_[k], a);
    }
    if (count_ == 0) {
      first_ = norm2;
      first_abs_ = last_abs_;
    }
    last_ = norm2;
    sum_ += norm2;
    peak_ = std::max(peak_, norm2);
    if (!(norm2 <= tol2_)) after_last_outside_ = count_ + 1;  // NaN is outside the tube
    if (count_ >= tail_from_) tail_ = NanMax(tail_, norm2);
    ++count_;
  }

  /// Number of samples added.
  std::size_t size() const { return count_; }
  /// trapz |e|^2 dt over the samples so far.
  double IntegralOfSquare() const;
  /// trapz |e_i| dt over the samples so far, for component i.
  double IntegralOfAbs(std::size_t i) const;
  /// The metrics of the samples so far.
  SignalMetrics Compute() const;

 private:
  int dims_;
  double dt_;
  double tol2_;                              ///< tol^2
  std::size_t tail_from_;                    ///< first sample of the ultimate-bound window
  std::size_t count_ = 0;                    ///< samples so far
  double first_ = 0.0;                       ///< |e_0|^2
  double last_ = 0.0;                        ///< |e_k|^2 of the last sample
  double sum_ = 0.0;                         ///< sum_k |e_k|^2
  double peak_ = 0.0;                        ///< max_k |e_k|^2
  double tail_ = 0.0;                        ///< max |e_k|^2 over k >= tail_from
  std::size_t after_last_outside_ = 0;       ///< 1 + index of the last sample outside the tube
  std::array<double, kMaxDof> sum_abs_{};    ///< sum_k |e_i(t_k)|
  std::array<double, kMaxDof> max_abs_{};    ///< max_k |e_i(t_k)| (used when no NaN came)
  std::array<double, kMaxDof> first_abs_{};  ///< |e_i(t_0)|
  std::array<double, kMaxDof> last_abs_{};   ///< |e_i| at the last sample
};

}  // namespace nonholo
