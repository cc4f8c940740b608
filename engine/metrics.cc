#include "engine/metrics.h"

#include <limits>

namespace nonholo {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

SignalRecorder::SignalRecorder(int dims, double dt, double tol, std::size_t tail_from)
    : dims_(dims), dt_(dt), half_dt_(0.5 * dt), tol2_(tol * tol), tail_from_(tail_from) {}

double SignalRecorder::IntegralOfSquare() const {
  // One sample spans no interval: 0, or NaN when that sample is not finite.
  if (count_ < 2) return count_ == 1 && !std::isfinite(last_) ? kNaN : 0.0;
  return dt_ * (sum_ - 0.5 * (first_ + last_));
}

SignalMetrics SignalRecorder::Compute() const {
  SignalMetrics m;
  const auto dims = static_cast<std::size_t>(dims_);
  m.iae.assign(iae_.begin(), iae_.begin() + dims);
  m.max_abs.assign(max_abs_.begin(), max_abs_.begin() + dims);
  if (count_ == 0) return m;
  m.table_norm = std::sqrt(sum_);
  m.l2 = std::sqrt(IntegralOfSquare());
  m.rms = std::sqrt(sum_ / static_cast<double>(count_));
  m.max = std::sqrt(peak_);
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
