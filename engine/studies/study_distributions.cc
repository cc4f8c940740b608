/// @file study_distributions.cc
/// The numbers of one study parameter (SPEC section 8): the lists of its spacings and the
/// inverse CDFs of its distributions, truncated ones included.
#include "engine/studies/study_distributions.h"

#include <algorithm>
#include <boost/math/distributions/complement.hpp>
#include <boost/math/distributions/lognormal.hpp>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <limits>

namespace nonholo {

namespace {

/// A normal or lognormal distribution truncated to [a, b]. In the upper tail (F(a) > 1/2) it
/// works with the survival function S = 1 - F, whose small values keep their precision.
template <class D>
class Truncated {
 public:
  Truncated(D d, double a, double b) : d_(d), a_(a), b_(b), upper_(cdf(d, a) > 0.5) {
    using boost::math::complement;
    lo_ = upper_ ? cdf(complement(d, a)) : cdf(d, a);
    hi_ = upper_ ? cdf(complement(d, b)) : cdf(d, b);
  }

  /// P(a <= X <= b).
  double mass() const { return upper_ ? lo_ - hi_ : hi_ - lo_; }

  /// F^-1(F(a) + u (F(b) - F(a))), clamped to [a, b].
  double Quantile(double u) const {
    using boost::math::complement;
    constexpr double kTiny = std::numeric_limits<double>::min();
    constexpr double kBelowOne = 1.0 - std::numeric_limits<double>::epsilon() / 2;
    const double p =
        std::clamp(upper_ ? lo_ - u * (lo_ - hi_) : lo_ + u * (hi_ - lo_), kTiny, kBelowOne);
    const double x = upper_ ? quantile(complement(d_, p)) : quantile(d_, p);
    return std::clamp(x, a_, b_);
  }

 private:
  D d_;
  double a_;
  double b_;
  bool upper_;
  double lo_ = 0.0;  ///< F(a), or S(a) in the upper tail
  double hi_ = 0.0;  ///< F(b), or S(b) in the upper tail
};

Truncated<boost::math::normal> TruncatedNormal(const Distribution& d) {
  return {boost::math::normal(*d.mean, *d.sd), *d.min, *d.max};
}
Truncated<boost::math::lognormal> TruncatedLognormal(const Distribution& d) {
  return {boost::math::lognormal(*d.mu, *d.sigma), *d.min, *d.max};
}
}  // namespace

std::vector<double> SpacedValues(const Spacing& s) {
  const auto n = static_cast<std::size_t>(s.count);
  std::vector<double> out(n);
  const double a = s.geometric ? std::log10(s.first) : s.first;
  const double b = s.geometric ? std::log10(s.last) : s.last;
  const double step = n > 1 ? (b - a) / static_cast<double>(n - 1) : 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double y = static_cast<double>(i) * step + a;
    out[i] = s.geometric ? std::pow(10.0, y) : y;
  }
  out[0] = s.first;
  if (n > 1) out[n - 1] = s.last;
  return out;
}

std::vector<double> ListOf(const Parameter& p) {
  if (const auto* values = std::get_if<std::vector<double>>(&p.values)) return *values;
  if (const auto* spacing = std::get_if<Spacing>(&p.values)) return SpacedValues(*spacing);
  return {};
}

double TruncationMass(const Distribution& d) {
  return d.type == "normal" ? TruncatedNormal(d).mass() : TruncatedLognormal(d).mass();
}

double InverseCdf(const Distribution& d, double u) {
  const double a = *d.min;
  const double b = *d.max;
  if (d.type == "uniform") return std::clamp(a + u * (b - a), a, b);
  if (d.type == "loguniform") {
    return std::clamp(std::exp(std::log(a) + u * (std::log(b) - std::log(a))), a, b);
  }
  if (d.type == "normal") return TruncatedNormal(d).Quantile(u);
  return TruncatedLognormal(d).Quantile(u);
}

}  // namespace nonholo
