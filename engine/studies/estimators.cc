/// @file estimators.cc
/// Generic estimators: intervals, quantiles, ranks and rank correlation.
#include "engine/studies/estimators.h"

#include <algorithm>
#include <boost/math/distributions/complement.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <boost/math/statistics/bivariate_statistics.hpp>
#include <boost/math/statistics/univariate_statistics.hpp>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace nonholo {

std::optional<Interval> WilsonInterval(std::size_t x, std::size_t n, double z) {
  if (n == 0) return std::nullopt;
  const double nn = static_cast<double>(n);
  const double p = static_cast<double>(x) / nn;
  const double z2 = z * z;
  const double denominator = 1 + z2 / nn;
  const double centre = (p + z2 / (2 * nn)) / denominator;
  const double half = z / denominator * std::sqrt(p * (1 - p) / nn + z2 / (4 * nn * nn));
  // At x = 0 (x = n) centre and half width are equal in exact arithmetic; their rounded
  // difference is not, so the ends are set exactly.
  return Interval{x == 0 ? 0.0 : std::max(0.0, centre - half),
                  x == n ? 1.0 : std::min(1.0, centre + half)};
}

std::optional<Interval> MeanInterval(std::span<const double> values) {
  const std::size_t n = values.size();
  if (n < 2 ||
      !std::all_of(values.begin(), values.end(), [](double v) { return std::isfinite(v); })) {
    return std::nullopt;
  }
  const auto [mean, variance] =
      boost::math::statistics::mean_and_sample_variance(values.begin(), values.end());
  const boost::math::students_t t(static_cast<double>(n - 1));
  const double half = boost::math::quantile(boost::math::complement(t, 0.025)) *
                      std::sqrt(variance / static_cast<double>(n));
  return Interval{mean - half, mean + half};
}

double Quantile(std::span<const double> sorted, double q) {
  if (sorted.empty()) throw std::invalid_argument("Quantile of no values");
  const std::size_t n = sorted.size();
  const double h = static_cast<double>(n - 1) * q;
  const double below = std::floor(h);
  const std::size_t i = std::min(static_cast<std::size_t>(below), n - 1);
  const double a = sorted[i];
  const double b = sorted[std::min(i + 1, n - 1)];
  const double g = h - below;
  if (a == b || g == 0) return a;
  if (std::isinf(b)) return b;  // the limit of a + g (b - a), for g > 0
  if (std::isinf(a)) return a;
  const double diff = b - a;
  return g >= 0.5 ? b - diff * (1 - g) : a + diff * g;
}

double Median(std::vector<double> values) {
  if (values.empty()) return std::nan("");
  std::sort(values.begin(), values.end());
  return Quantile(values, 0.5);
}

Ranked Rank(std::span<const double> values) {
  const std::size_t n = values.size();
  std::vector<std::pair<double, std::size_t>> order(n);  // (value, index): one contiguous sort
  for (std::size_t i = 0; i < n; ++i) order[i] = {values[i], i};
  std::sort(order.begin(), order.end());
  Ranked out{std::vector<double>(n), std::vector<double>(n)};
  for (std::size_t first = 0; first < n;) {
    std::size_t last = first + 1;  // one past the run of values equal to order[first]'s
    while (last < n && order[last].first == order[first].first) ++last;
    const double rank = (static_cast<double>(first + 1) + static_cast<double>(last)) / 2;
    for (std::size_t i = first; i < last; ++i) {
      out.sorted[i] = order[i].first;
      out.ranks[order[i].second] = rank;
    }
    first = last;
  }
  return out;
}

/// Pearson's correlation of two rank vectors of one size; nullopt for fewer than 2 or a constant
/// one.
std::optional<double> RankCorrelation(const std::vector<double>& rx,
                                      const std::vector<double>& ry) {
  const auto constant = [](const std::vector<double>& v) {
    return std::all_of(v.begin(), v.end(), [&](double e) { return e == v[0]; });
  };
  if (rx.size() < 2 || constant(rx) || constant(ry)) return std::nullopt;
  return boost::math::statistics::correlation_coefficient(rx, ry);
}

std::vector<double> AverageRanks(std::span<const double> values) { return Rank(values).ranks; }

std::optional<double> SpearmanCorrelation(std::span<const double> x, std::span<const double> y) {
  if (x.size() != y.size()) throw std::invalid_argument("SpearmanCorrelation: sizes differ");
  return RankCorrelation(AverageRanks(x), AverageRanks(y));
}

Proportion MakeProportion(std::size_t x, std::size_t n) {
  Proportion p;
  p.count = x;
  p.n = n;
  if (n > 0) p.rate = static_cast<double>(x) / static_cast<double>(n);
  p.interval = WilsonInterval(x, n);
  return p;
}
}  // namespace nonholo
