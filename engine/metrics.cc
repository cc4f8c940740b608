#include "engine/metrics.h"

#include <algorithm>
#include <cmath>

namespace nonholo {

SignalRecorder::SignalRecorder(int dims, double dt, std::size_t expected_samples)
    : dt_(dt),
      iae_(static_cast<std::size_t>(dims), 0.0),
      max_abs_(static_cast<std::size_t>(dims), 0.0),
      last_abs_(static_cast<std::size_t>(dims), 0.0) {
  norm2_.reserve(expected_samples);
}

void SignalRecorder::Add(const Vec& e) {
  const bool first = norm2_.empty();
  for (std::size_t i = 0; i < iae_.size(); ++i) {
    const double a = std::abs(e(static_cast<Eigen::Index>(i)));
    if (!first) iae_[i] += 0.5 * dt_ * (a + last_abs_[i]);
    last_abs_[i] = a;
    max_abs_[i] = std::max(max_abs_[i], a);
  }
  norm2_.push_back(e.squaredNorm());
}

double SignalRecorder::IntegralOfSquare() const {
  if (norm2_.size() < 2) return 0.0;
  double sum = 0.0;
  for (double v : norm2_) sum += v;
  return dt_ * (sum - 0.5 * (norm2_.front() + norm2_.back()));
}

SignalMetrics SignalRecorder::Compute(double tol) const {
  SignalMetrics m;
  m.iae = iae_;
  m.max_abs = max_abs_;
  if (norm2_.empty()) return m;
  double sum = 0.0, peak = 0.0;
  for (double v : norm2_) {
    sum += v;
    peak = std::max(peak, v);
  }
  const std::size_t last = norm2_.size() - 1;
  m.table_norm = std::sqrt(sum);
  m.l2 = std::sqrt(IntegralOfSquare());
  m.rms = std::sqrt(sum / static_cast<double>(norm2_.size()));
  m.max = std::sqrt(peak);
  m.final = std::sqrt(norm2_.back());

  // Settling: the sample after the last one outside the tube (none if the last is outside).
  const double tol2 = tol * tol;
  std::size_t k = norm2_.size();
  while (k > 0 && norm2_[k - 1] <= tol2) --k;
  if (k < norm2_.size()) m.settling_time = static_cast<double>(k) * dt_;

  // Ultimate bound: the last 20 % of the recorded horizon.
  const auto from = static_cast<std::size_t>(std::ceil(0.8 * static_cast<double>(last)));
  double tail = 0.0;
  for (std::size_t i = from; i <= last; ++i) tail = std::max(tail, norm2_[i]);
  m.ultimate_bound = std::sqrt(tail);
  return m;
}

}  // namespace nonholo
