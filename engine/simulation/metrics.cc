#include "engine/simulation/metrics.h"

#include <limits>

namespace nonholo {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// trapz f dt = dt (sum_k f_k - (f_0 + f_N) / 2) over `count` samples of f >= 0 with that sum,
/// first and last; one sample spans no interval: 0, or NaN when that sample is not finite.
double Trapezoid(std::size_t count, double dt, double sum, double first, double last) {
  if (count < 2) return count == 1 && !std::isfinite(last) ? kNaN : 0.0;
  return dt * (sum - 0.5 * (first + last));
}
}  // namespace

SignalRecorder::SignalRecorder(int dims, double dt, double tol, std::size_t tail_from)
    : dims_(dims), dt_(dt), tol2_(tol * tol), tail_from_(tail_from) {}

double SignalRecorder::IntegralOfSquare() const {
  return Trapezoid(count_, dt_, sum_, first_, last_);
}

double SignalRecorder::IntegralOfAbs(std::size_t i) const {
  return Trapezoid(count_, dt_, sum_abs_[i], first_abs_[i], last_abs_[i]);
}

SignalMetrics SignalRecorder::Compute() const {
  SignalMetrics m;
  for (std::size_t i = 0; i < static_cast<std::size_t>(dims_); ++i) {
    m.iae.push_back(IntegralOfAbs(i));
    m.max_abs.push_back(std::isnan(sum_abs_[i]) ? kNaN : max_abs_[i]);
  }
  if (count_ == 0) return m;
  m.table_norm = std::sqrt(sum_);
  m.l2 = std::sqrt(IntegralOfSquare());
  m.rms = std::sqrt(sum_ / static_cast<double>(count_));
  m.max = std::isnan(sum_) ? kNaN : std::sqrt(peak_);
  m.final = std::sqrt(last_);
  // Settling: the sample after the last one outside the tube (none if the last is outside).
  if (std::isnan(sum_)) {  // a NaN sample (|e_k|^2 >= 0, so the sum is NaN only then)
    m.settling_time = kNaN;
  } else if (after_last_outside_ < count_) {
    m.settling_time = static_cast<double>(after_last_outside_) * dt_;
  }
  m.ultimate_bound = count_ > tail_from_ ? std::sqrt(tail_) : kNaN;
  return m;
}

}  // namespace nonholo
