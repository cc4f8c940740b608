#pragma once
/// @file estimators.h
/// Generic estimators on plain numbers, nothing of studies: Wilson's interval of a proportion,
/// Student's t interval of a mean, NumPy's linear quantile, average ranks and Spearman's rank
/// correlation.

#include <cstddef>
#include <optional>
#include <span>
#include <vector>

namespace nonholo {

/// z of a two-sided 95 % interval.
inline constexpr double kZ95 = 1.959964;

/// A closed interval [low, high].
struct Interval {
  double low = 0.0;
  double high = 0.0;
  friend bool operator==(const Interval&, const Interval&) = default;
};

/// Wilson's score interval of a proportion p = x / n (nullopt when n = 0):
///   centre = (p + z^2 / (2n)) / (1 + z^2 / n),
///   half width = z / (1 + z^2 / n) sqrt(p (1 - p) / n + z^2 / (4 n^2)),
/// clipped to [0, 1]; the low end is exactly 0 at x = 0 and the high end exactly 1 at x = n.
std::optional<Interval> WilsonInterval(std::size_t x, std::size_t n, double z = kZ95);

/// Student's t 95 % interval of the mean of `values`: mean -+ t s / sqrt(n), with s the sample
/// standard deviation (n - 1 in the denominator) and t the 0.975 quantile of Student's t with
/// n - 1 degrees of freedom (Boost.Math). nullopt when n < 2 or a value is not finite.
std::optional<Interval> MeanInterval(std::span<const double> values);

/// Quantile q in [0, 1] of ascending `sorted` values (not empty) by linear interpolation between
/// order statistics, NumPy's default method "linear": with h = (n - 1) q, i = floor(h),
/// g = h - i, Q = x_i + g (x_{i+1} - x_i) (computed as x_{i+1} - (1 - g)(x_{i+1} - x_i) when
/// g >= 1/2, as NumPy does). Equal neighbours give their value, an infinite neighbour (with
/// g > 0 towards it) gives infinity (where NumPy gives NaN).
double Quantile(std::span<const double> sorted, double q);

/// The median of `values`: Quantile(sorted values, 1/2), the middle value of an odd count and
/// the mean of the middle two of an even one; NaN when there are none.
double Median(std::vector<double> values);

/// Ranks 1..n of `values`, ties given the average of the ranks they span.
std::vector<double> AverageRanks(std::span<const double> values);

/// Spearman's rank correlation: Pearson's correlation of AverageRanks(x) and AverageRanks(y).
/// nullopt when there are fewer than 2 pairs or x or y is constant (the correlation is then
/// undefined). x and y must have the same size.
std::optional<double> SpearmanCorrelation(std::span<const double> x, std::span<const double> y);

/// A column of values sorted: the values ascending, and each value's average rank.
struct Ranked {
  std::vector<double> sorted;
  std::vector<double> ranks;
};

/// `values` sorted ascending with their average ranks (AverageRanks), from one sort.
Ranked Rank(std::span<const double> values);

/// Pearson's correlation of two rank vectors of one size; nullopt for fewer than 2 or a constant
/// one.
std::optional<double> RankCorrelation(const std::vector<double>& rx, const std::vector<double>& ry);

/// x of n, the rate x / n and its Wilson interval (both nullopt when n = 0).
struct Proportion {
  std::size_t count = 0;
  std::size_t n = 0;
  std::optional<double> rate;
  std::optional<Interval> interval;
};

/// Proportion x of n with Wilson's 95 % interval.
Proportion MakeProportion(std::size_t x, std::size_t n);

}  // namespace nonholo
