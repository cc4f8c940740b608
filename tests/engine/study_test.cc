// Studies: expansion of grids and random designs, reproducibility, relative_to and validation.
#include "engine/studies/study.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <boost/random/sobol.hpp>
#include <cmath>
#include <numbers>
#include <set>
#include <thread>

#include "engine/scenario/scenario_fields.h"
#include "engine/studies/random.h"
#include "tests/engine/paper_scenario.h"

namespace nonholo {
namespace {

using ::testing::HasSubstr;

Parameter List(std::string pointer, std::vector<double> values, std::string relative_to = {}) {
  return {std::move(pointer), std::move(values), std::move(relative_to)};
}
Parameter Spaced(std::string pointer, double first, double last, std::int64_t count,
                 bool geometric = false) {
  return {std::move(pointer), Spacing{first, last, count, geometric, false}, {}};
}
Distribution Uniform(double min, double max) { return {"uniform", min, max, {}, {}, {}, {}}; }
Distribution LogUniform(double min, double max) { return {"loguniform", min, max, {}, {}, {}, {}}; }
Distribution Normal(double mean, double sd, double min, double max) {
  return {"normal", min, max, mean, sd, {}, {}};
}
Distribution LogNormal(double mu, double sigma, double min, double max) {
  return {"lognormal", min, max, {}, {}, mu, sigma};
}
Parameter Drawn(std::string pointer, Distribution d, std::string relative_to = {}) {
  return {std::move(pointer), std::move(d), std::move(relative_to)};
}

Study MakeStudy(std::string design, std::vector<Parameter> parameters,
                std::optional<std::int64_t> samples = std::nullopt, std::uint64_t seed = 0) {
  Study s;
  s.base = PaperScenario();
  s.design = {std::move(design), samples, seed, {}};
  s.parameters = std::move(parameters);
  return s;
}

const std::vector<std::string> kRandomDesigns = {"monte_carlo", "latin_hypercube", "sobol"};

// ---------------------------------------------------------------------------------------------
// Grids.

TEST(StudyGrid, CartesianProductWithTheFirstParameterSlowest) {
  const StudyExpansion e(MakeStudy(
      "grid", {List("/nominal/R", {0.10, 0.13, 0.16}), Spaced("/nominal/L", 0.45, 0.90, 10)}));
  ASSERT_EQ(e.size(), 30u);
  EXPECT_EQ(e.grid_points(), 30u);
  EXPECT_EQ(e.samples_per_point(), 1u);
  EXPECT_EQ(e.grid_parameters(), (std::vector<std::size_t>{0, 1}));
  for (std::uint64_t k = 0; k < e.size(); ++k) {
    const Sample s = e.Expand(k);
    EXPECT_EQ(s.index, k);
    EXPECT_EQ(s.grid_point, k);
    EXPECT_EQ(s.draw, 0u);
    EXPECT_EQ(s.numbers[0], (std::vector<double>{0.10, 0.13, 0.16})[k / 10]);
    // NumPy's linspace: first + i step, step = (last - first) / (n - 1), the last one exact.
    const double l = k % 10 == 9 ? 0.90 : 0.45 + static_cast<double>(k % 10) * (0.45 / 9);
    EXPECT_EQ(s.numbers[1], l) << k;
    EXPECT_EQ(s.values, s.numbers);
    const Scenario scenario = e.Materialize(s);
    EXPECT_EQ(scenario.nominal.R, s.values[0]);
    EXPECT_EQ(scenario.nominal.L, s.values[1]);
    EXPECT_EQ(scenario.plant.R, 0.13);  // untouched
  }
}

TEST(StudyGrid, LogspaceIsGeometricFromFirstToLast) {
  const StudyExpansion e(MakeStudy("grid", {Spaced("/controllers/0/K/0", 1.0, 1000.0, 4, true)}));
  ASSERT_EQ(e.size(), 4u);
  EXPECT_EQ(e.list(0), (std::vector<double>{1.0, 10.0, 100.0, 1000.0}));
  const StudyExpansion uneven(MakeStudy("grid", {Spaced("/plant/m", 2.0, 5.0, 3, true)}));
  EXPECT_EQ(uneven.list(0)[0], 2.0);
  EXPECT_DOUBLE_EQ(uneven.list(0)[1], std::sqrt(10.0));
  EXPECT_EQ(uneven.list(0)[2], 5.0);
}

TEST(StudyGrid, ACountOfOneIsTheFirstValue) {
  const StudyExpansion e(MakeStudy("grid", {Spaced("/plant/m", 2.0, 5.0, 1)}));
  EXPECT_EQ(e.list(0), (std::vector<double>{2.0}));
}

TEST(StudyGrid, IntegerFieldsTakeWholeNumbers) {
  const StudyExpansion e(MakeStudy("grid", {Spaced("/simulation/max_rhs_evals", 1e6, 2e6, 4)}));
  std::vector<double> values;
  for (std::uint64_t k = 0; k < e.size(); ++k) values.push_back(e.Expand(k).values[0]);
  EXPECT_EQ(values, (std::vector<double>{1e6, 1333333.0, 1666667.0, 2e6}));
}

// ---------------------------------------------------------------------------------------------
// relative_to.

TEST(StudyRelativeTo, MultipliesByTheValueInTheSameSample) {
  const StudyExpansion e(MakeStudy(
      "monte_carlo",
      {Drawn("/plant/R", Uniform(0.1, 0.2)),
       Drawn("/nominal/R", Uniform(0.7, 1.3), "/plant/R"),  // an earlier parameter's value
       Drawn("/nominal/L", Uniform(0.7, 1.3), "/plant/L"),  // a field not varied: the base's
       Drawn("/plant/m", Uniform(0.7, 1.3), "/plant/m")},   // itself: the base's value
      50, 7));
  for (std::uint64_t k = 0; k < e.size(); ++k) {
    const Sample s = e.Expand(k);
    EXPECT_EQ(s.values[0], s.numbers[0]);
    EXPECT_EQ(s.values[1], s.numbers[1] * s.values[0]);
    EXPECT_EQ(s.values[2], s.numbers[2] * 0.75);
    EXPECT_EQ(s.values[3], s.numbers[3] * 3.0);
    const Scenario scenario = e.Materialize(s);
    EXPECT_EQ(scenario.nominal.R / scenario.plant.R, s.values[1] / s.values[0]);
    EXPECT_EQ(scenario.plant.m, s.values[3]);
  }
}

TEST(StudyRelativeTo, ARatioGridOfTheMismatch) {
  Study study =
      MakeStudy("grid", {Spaced("/nominal/R", 0.7, 1.3, 11), Spaced("/nominal/L", 0.7, 1.3, 11)});
  study.parameters[0].relative_to = "/plant/R";
  study.parameters[1].relative_to = "/plant/L";
  EXPECT_TRUE(ValidateStudy(study).empty());
  const StudyExpansion e(study);
  ASSERT_EQ(e.size(), 121u);
  const Sample last = e.Expand(120);
  EXPECT_EQ(last.numbers, (std::vector<double>{1.3, 1.3}));
  EXPECT_EQ(last.values, (std::vector<double>{1.3 * 0.13, 1.3 * 0.75}));
}

// ---------------------------------------------------------------------------------------------
// Random designs.

TEST(StudyRandom, ListsFormAnOuterGridAroundTheSameInnerSamples) {
  for (const std::string& design : kRandomDesigns) {
    const StudyExpansion e(MakeStudy(
        design,
        {Drawn("/plant/m", Uniform(2.0, 4.0)), List("/disturbance/amplitude/1", {0.1, 0.3, 0.5}),
         Drawn("/plant/Ic", Normal(5.625, 0.5, 4.0, 7.0))},
        20, 3));
    ASSERT_EQ(e.size(), 60u) << design;
    EXPECT_EQ(e.grid_points(), 3u);
    EXPECT_EQ(e.samples_per_point(), 20u);
    for (std::uint64_t k = 0; k < e.size(); ++k) {
      const Sample s = e.Expand(k);
      EXPECT_EQ(s.grid_point, k / 20);
      EXPECT_EQ(s.draw, k % 20);
      EXPECT_EQ(s.numbers[1], (std::vector<double>{0.1, 0.3, 0.5})[k / 20]);
      const Sample same_plant = e.Expand(k % 20);
      EXPECT_EQ(s.numbers[0], same_plant.numbers[0]) << design << " " << k;
      EXPECT_EQ(s.numbers[2], same_plant.numbers[2]) << design << " " << k;
    }
  }
}

TEST(StudyRandom, LatinHypercubeHasOneSamplePerStratumPerParameter) {
  constexpr std::int64_t kSamples = 1000;
  const StudyExpansion e(
      MakeStudy("latin_hypercube",
                {Drawn("/plant/m", Uniform(0.0, 1.0)), Drawn("/plant/Ic", Uniform(0.0, 1.0)),
                 Drawn("/plant/d", Uniform(0.0, 1.0))},
                kSamples, 11));
  std::vector<std::set<std::int64_t>> strata(3);
  for (std::uint64_t k = 0; k < e.size(); ++k) {
    const Sample s = e.Expand(k);
    for (std::size_t p = 0; p < 3; ++p) {
      strata[p].insert(static_cast<std::int64_t>(std::floor(s.numbers[p] * kSamples)));
    }
  }
  for (std::size_t p = 0; p < 3; ++p) {
    ASSERT_EQ(strata[p].size(), static_cast<std::size_t>(kSamples)) << p;
    EXPECT_EQ(*strata[p].begin(), 0);
    EXPECT_EQ(*strata[p].rbegin(), kSamples - 1);
  }
}

TEST(StudyRandom, LatinHypercubeStrataAreQuantilesOfTheDistribution) {
  // One draw per stratum of the quantile range: exactly 10 % of the samples per decile.
  constexpr std::int64_t kSamples = 200;
  const Distribution d = Normal(1.0, 2.0, 0.0, 3.0);
  const StudyExpansion e(MakeStudy("latin_hypercube", {Drawn("/plant/m", d)}, kSamples, 5));
  const double a = 0.5 * std::erfc(0.5 / std::numbers::sqrt2);   // Phi(-0.5)
  const double b = 0.5 * std::erfc(-1.0 / std::numbers::sqrt2);  // Phi(1)
  std::vector<int> deciles(10);
  for (std::uint64_t k = 0; k < e.size(); ++k) {
    const double z = (e.Expand(k).numbers[0] - 1.0) / 2.0;
    const double u = (0.5 * std::erfc(-z / std::numbers::sqrt2) - a) / (b - a);
    ++deciles[std::min(9, static_cast<int>(u * 10))];
  }
  EXPECT_EQ(deciles, std::vector<int>(10, 20));
}

TEST(StudyRandom, SobolPointsBeforeScramblingAreBoostsSequence) {
  constexpr std::size_t kDims = 5;
  const SobolPoints points(kDims);
  boost::random::sobol boost_sequence(kDims);
  std::vector<std::uint64_t> point(kDims);
  for (std::uint64_t j = 0; j < 4096; ++j) {
    points.Point(j, point);
    for (std::size_t d = 0; d < kDims; ++d) ASSERT_EQ(point[d], boost_sequence()) << j << " " << d;
  }
  // Any point alone: Boost's first point is 1/2 in every dimension (the origin is skipped).
  points.Point(0, point);
  EXPECT_EQ(point, std::vector<std::uint64_t>(kDims, std::uint64_t{1} << 63));
}

/// Whether points j in [2^m - 1, 2^(m+1) - 1) of the sequence (the Sobol points with Gray-code
/// indices 2^m..2^(m+1) - 1) put exactly one point in every elementary box of volume 2^-m in
/// dimensions 0 and 1: a (0, m, 2)-net.
bool IsNet(const SobolPoints& points, unsigned m) {
  std::vector<std::uint64_t> point(points.dimension());
  for (unsigned i = 0; i <= m; ++i) {  // boxes of 2^i by 2^(m - i)
    std::set<std::pair<std::uint64_t, std::uint64_t>> boxes;
    for (std::uint64_t j = (1u << m) - 1; j < (2u << m) - 1; ++j) {
      points.Point(j, point);
      const std::uint64_t x = i == 0 ? 0 : point[0] >> (64 - i);
      const std::uint64_t y = i == m ? 0 : point[1] >> (64 - (m - i));
      if (!boxes.insert({x, y}).second) return false;
    }
  }
  return true;
}

TEST(StudyRandom, ScrambledSobolPointsDifferAndStayANet) {
  RandomEngine engine(StreamSeed(42, kDesignStream));
  const SobolPoints scrambled(3, engine);
  const SobolPoints plain(3);
  std::vector<std::uint64_t> a(3);
  std::vector<std::uint64_t> b(3);
  int equal = 0;
  for (std::uint64_t j = 0; j < 256; ++j) {
    scrambled.Point(j, a);
    plain.Point(j, b);
    equal += a == b;
  }
  EXPECT_EQ(equal, 0);
  for (unsigned m = 1; m <= 8; ++m) {
    EXPECT_TRUE(IsNet(plain, m)) << m;
    EXPECT_TRUE(IsNet(scrambled, m)) << m;
  }
}

/// Mean and variance of parameter 0 of every sample.
std::pair<double, double> Moments(const StudyExpansion& e, bool log = false) {
  double sum = 0.0;
  double sum2 = 0.0;
  for (std::uint64_t k = 0; k < e.size(); ++k) {
    const double x = e.Expand(k).numbers[0];
    const double v = log ? std::log(x) : x;
    sum += v;
    sum2 += v * v;
  }
  const double n = static_cast<double>(e.size());
  const double mean = sum / n;
  return {mean, sum2 / n - mean * mean};
}

/// Expects the sample mean of N draws within 5 standard errors of `mean`, and the sample
/// variance within 10 %, and every draw within [lo, hi].
void ExpectDistribution(const Distribution& d, double mean, double variance, bool log = false) {
  constexpr std::int64_t kSamples = 20000;
  for (const std::string& design : kRandomDesigns) {
    const StudyExpansion e(MakeStudy(design, {Drawn("/plant/m", d)}, kSamples, 2024));
    for (std::uint64_t k = 0; k < e.size(); ++k) {
      const double x = e.Expand(k).numbers[0];
      ASSERT_GE(x, *d.min) << design;
      ASSERT_LE(x, *d.max) << design;
    }
    const auto [m, v] = Moments(e, log);
    EXPECT_NEAR(m, mean, 5 * std::sqrt(variance / kSamples)) << d.type << " " << design;
    EXPECT_NEAR(v, variance, 0.1 * variance) << d.type << " " << design;
  }
}

double Phi(double z) { return 0.5 * std::erfc(-z / std::numbers::sqrt2); }
double phi(double z) { return std::exp(-z * z / 2) / std::sqrt(2 * std::numbers::pi); }

TEST(StudyRandom, DrawsFollowTheirDistributions) {
  ExpectDistribution(Uniform(2.0, 5.0), 3.5, 9.0 / 12);
  // ln x uniform on [ln 0.1, ln 10]: mean 0, variance (ln 100)^2 / 12.
  ExpectDistribution(LogUniform(0.1, 10.0), 0.0, std::pow(std::log(100.0), 2) / 12, true);
  {
    // N(1, 2^2) truncated to [0, 3]: mean mu + sd (phi(a) - phi(b)) / Z, variance
    // sd^2 (1 + (a phi(a) - b phi(b)) / Z - ((phi(a) - phi(b)) / Z)^2), a = -1/2, b = 1.
    const double a = -0.5;
    const double b = 1.0;
    const double z = Phi(b) - Phi(a);
    const double shift = (phi(a) - phi(b)) / z;
    const double mean = 1.0 + 2.0 * shift;
    EXPECT_NEAR(mean, 1.41326, 1e-5);
    const double variance = 4.0 * (1 + (a * phi(a) - b * phi(b)) / z - shift * shift);
    ExpectDistribution(Normal(1.0, 2.0, 0.0, 3.0), mean, variance);
  }
  // ln x ~ N(0.3, 0.5^2), bounds 8 sigma away: ln x has mean 0.3 and variance 0.25.
  ExpectDistribution(LogNormal(0.3, 0.5, std::exp(0.3 - 4.0), std::exp(0.3 + 4.0)), 0.3, 0.25,
                     true);
}

TEST(StudyRandom, UpperTailTruncationKeepsItsPrecision) {
  // N(0, 1) truncated to [6, 7] holds 1e-9 of the mass; the draws still fill [6, 7].
  const StudyExpansion e(
      MakeStudy("latin_hypercube", {Drawn("/plant/m", Normal(0, 1, 6, 7))}, 100));
  double lo = 7.0;
  double hi = 6.0;
  for (std::uint64_t k = 0; k < e.size(); ++k) {
    lo = std::min(lo, e.Expand(k).numbers[0]);
    hi = std::max(hi, e.Expand(k).numbers[0]);
  }
  EXPECT_GT(lo, 6.0);
  EXPECT_LT(lo, 6.002);  // the first percentile of the truncated law is about 6.0017
  EXPECT_LT(hi, 7.0);
  EXPECT_GT(hi, 6.4);
}

// ---------------------------------------------------------------------------------------------
// Reproducibility.

TEST(StudyReproducibility, StreamSeedsAreFixedAndDoNotCollide) {
  EXPECT_EQ(SplitMix64(0), 0xE220A8397B1DCDAFull);  // SplitMix64's first output from state 0
  EXPECT_EQ(StreamSeed(0, 1), SplitMix64(SplitMix64(0) + 1));
  EXPECT_NE(StreamSeed(0, 1), StreamSeed(1, 0));  // seed XOR k would give the same seed
  std::set<std::uint64_t> seeds;
  for (std::uint64_t seed = 0; seed < 100; ++seed) {
    for (std::uint64_t k = 0; k < 1000; ++k) seeds.insert(StreamSeed(seed, k));
  }
  EXPECT_EQ(seeds.size(), 100000u);
  EXPECT_EQ(ToUnitInterval(0), 0x1p-54);
  EXPECT_EQ(ToUnitInterval(~std::uint64_t{0}), 1.0 - 0x1p-54);
}

TEST(StudyReproducibility, SampleKDependsOnlyOnTheStudyAndK) {
  for (const std::string& design : kRandomDesigns) {
    const Study study =
        MakeStudy(design,
                  {Drawn("/plant/m", Uniform(2.0, 4.0)), List("/nominal/R", {0.1, 0.2}),
                   Drawn("/plant/Ic", LogNormal(1.7, 0.2, 3.0, 9.0))},
                  64, 99);
    const StudyExpansion e(study);
    std::vector<Sample> forward;
    for (std::uint64_t k = 0; k < e.size(); ++k) forward.push_back(e.Expand(k));
    // Backwards, alone, and from four threads taking k mod 4 (like shards).
    for (std::uint64_t k = e.size(); k-- > 0;) {
      EXPECT_EQ(e.Expand(k).numbers, forward[k].numbers);
    }
    EXPECT_EQ(ExpandSample(study, 77).values, forward[77].values);
    std::vector<Sample> threaded(e.size());
    std::vector<std::thread> threads;
    for (std::uint64_t shard = 0; shard < 4; ++shard) {
      threads.emplace_back([&, shard] {
        for (std::uint64_t k = shard; k < e.size(); k += 4) threaded[k] = e.Expand(k);
      });
    }
    for (auto& t : threads) t.join();
    for (std::uint64_t k = 0; k < e.size(); ++k) {
      EXPECT_EQ(threaded[k].values, forward[k].values) << design << " " << k;
    }
    // Another seed gives other samples.
    Study other = study;
    other.design.seed = 100;
    const StudyExpansion f(other);
    int same = 0;
    for (std::uint64_t k = 0; k < e.size(); ++k) same += f.Expand(k).numbers == forward[k].numbers;
    EXPECT_EQ(same, 0) << design;
  }
}

TEST(StudyReproducibility, MonteCarloSampleJIsStreamJ) {
  const StudyExpansion e(MakeStudy(
      "monte_carlo", {Drawn("/plant/m", Uniform(2.0, 4.0)), Drawn("/plant/Ic", Uniform(5.0, 6.0))},
      10, 5));
  RandomEngine stream(StreamSeed(5, 7));
  const double u0 = ToUnitInterval(stream());
  const double u1 = ToUnitInterval(stream());
  EXPECT_EQ(e.Expand(7).numbers, (std::vector<double>{2.0 + u0 * 2.0, 5.0 + u1 * 1.0}));
}

TEST(StudyExpansion, RefusesAnInvalidStudyAndSamplesPastTheEnd) {
  EXPECT_THROW(StudyExpansion(MakeStudy("grid", {})), std::invalid_argument);
  const StudyExpansion e(MakeStudy("grid", {List("/plant/m", {2.0, 3.0})}));
  EXPECT_THROW(e.Expand(2), std::out_of_range);
}

// ---------------------------------------------------------------------------------------------
// Validation: every issue with its pointer into the study document.

/// The issues of a study, expecting exactly one, at `pointer`, saying `words`.
StudyIssue OnlyIssue(const Study& study, const std::string& pointer, const std::string& words,
                     const StudyLimits& limits = {}) {
  const std::vector<StudyIssue> issues = ValidateStudy(study, limits);
  EXPECT_EQ(issues.size(), 1u) << pointer;
  if (issues.empty()) return {};
  EXPECT_EQ(issues[0].pointer, pointer);
  EXPECT_THAT(issues[0].message, HasSubstr(words)) << pointer;
  return issues[0];
}

Study OneDistribution(Distribution d) {
  return MakeStudy("monte_carlo", {Drawn("/plant/m", std::move(d))}, 10);
}

TEST(StudyValidation, ValidStudiesHaveNoIssues) {
  EXPECT_TRUE(ValidateStudy(MakeStudy("grid", {List("/plant/m", {2.0, 3.0})})).empty());
  for (const std::string& design : kRandomDesigns) {
    EXPECT_TRUE(ValidateStudy(MakeStudy(design,
                                        {Drawn("/plant/m", Uniform(2.1, 3.9)),
                                         Drawn("/plant/Ic", LogUniform(4.0, 7.0)),
                                         Drawn("/plant/friction/0", Normal(0.05, 0.01, 0, 0.1)),
                                         Drawn("/plant/L", LogNormal(-0.3, 0.1, 0.5, 1.0))},
                                        100))
                    .empty())
        << design;
  }
}

TEST(StudyValidation, TheDesign) {
  OnlyIssue(MakeStudy("factorial", {List("/plant/m", {2.0})}), "/design/type",
            "unknown design 'factorial'; allowed: grid, monte_carlo, latin_hypercube, sobol");
  OnlyIssue(MakeStudy("monte_carlo", {Drawn("/plant/m", Uniform(2, 3))}), "/design/samples",
            "required for design 'monte_carlo'");
  OnlyIssue(MakeStudy("sobol", {Drawn("/plant/m", Uniform(2, 3))}, 0), "/design/samples",
            "must be >= 1 (got 0)");
  OnlyIssue(MakeStudy("grid", {List("/plant/m", {2.0})}, 10), "/design/samples",
            "design 'grid' takes no samples");
  OnlyIssue(MakeStudy("grid", {Drawn("/plant/m", Uniform(2, 3))}), "/parameters/0/distribution",
            "a distribution needs a random design");
  OnlyIssue(MakeStudy("latin_hypercube", {List("/plant/m", {2.0})}, 10), "/parameters",
            "needs at least one parameter with a distribution");
}

TEST(StudyValidation, TooManySamples) {
  OnlyIssue(MakeStudy("grid", {Spaced("/plant/m", 1, 5, 1000), Spaced("/plant/Ic", 1, 5, 1000)}),
            "/parameters", "exceed the limit of 100000 samples");
  OnlyIssue(MakeStudy("monte_carlo", {Drawn("/plant/m", Uniform(2, 3))}, 100001), "/design/samples",
            "exceed the limit of 100000 samples");
  // The caller's bound: 3 grid points x 20 samples > 50.
  OnlyIssue(MakeStudy("monte_carlo",
                      {Drawn("/plant/m", Uniform(2, 3)), List("/plant/Ic", {5, 6, 7})}, 20),
            "/design/samples", "exceed the limit of 50 samples", {50});
  OnlyIssue(MakeStudy("grid", {Spaced("/plant/m", 1, 5, 1'000'000'000'000)}),
            "/parameters/0/linspace/2", "the count must be in [1, 100000]");
  // Products too large for 64 bits do not wrap around.
  std::vector<Parameter> huge;
  for (const char* p : {"/plant/m", "/plant/Ic", "/plant/d", "/plant/R", "/plant/L"}) {
    huge.push_back(Spaced(p, 0.1, 1, 100000));
  }
  OnlyIssue(MakeStudy("grid", huge), "/parameters", "exceed the limit");
}

TEST(StudyValidation, TheParameterList) {
  OnlyIssue(MakeStudy("grid", {}), "/parameters", "at least one parameter is required");
  std::vector<Parameter> many(33, List("/plant/m", {2.0}));
  OnlyIssue(MakeStudy("grid", many), "/parameters", "at most 32 parameters (got 33)");
  OnlyIssue(MakeStudy("grid", {List("/plant/m", {2.0}), List("/plant/m", {3.0})}),
            "/parameters/1/pointer", "'/plant/m' is varied already by /parameters/0");
}

TEST(StudyValidation, PointersMustNameNumbersOfTheBase) {
  OnlyIssue(MakeStudy("grid", {List("/plant", {2.0})}), "/parameters/0/pointer",
            "must name a numeric field of the base scenario: '/plant' is an object");
  OnlyIssue(MakeStudy("grid", {List("/plant/type", {2.0})}), "/parameters/0/pointer",
            "not a number");
  OnlyIssue(MakeStudy("grid", {List("/plant/friction/3", {2.0})}), "/parameters/0/pointer",
            "names no entry");
  OnlyIssue(MakeStudy("grid", {List("/controllers/1/K/0", {2.0})}), "/parameters/0/pointer",
            "('K' is a field of controller type single_stage)");
  OnlyIssue(MakeStudy("grid", {List("/nominal/R", {1.0}, "/nominal/x")}),
            "/parameters/0/relative_to", "must name a numeric field of the base scenario");
  OnlyIssue(MakeStudy("grid", {List("/nominal/R", {1.0}, "/plant/R"), List("/plant/R", {0.1})}),
            "/parameters/0/relative_to",
            "'/plant/R' is varied by /parameters/1, which comes later");
}

TEST(StudyValidation, Lists) {
  OnlyIssue(MakeStudy("grid", {List("/plant/m", {})}), "/parameters/0/values",
            "must hold at least one value");
  OnlyIssue(MakeStudy("grid", {List("/plant/m", {2.0, std::nan("")})}), "/parameters/0/values/1",
            "must be a finite number");
  OnlyIssue(MakeStudy("grid", {Spaced("/plant/m", 2, 3, 0)}), "/parameters/0/linspace/2",
            "the count must be in [1, 100000] (got 0)");
  OnlyIssue(MakeStudy("grid", {Spaced("/plant/m", 0, 3, 4, true)}), "/parameters/0/geomspace/0",
            "must be > 0: geomspace spaces values geometrically from first to last (got 0)");
  OnlyIssue(MakeStudy("grid", {Spaced("/plant/m", 2, -3, 4, true)}), "/parameters/0/geomspace/1",
            "must be > 0");
}

TEST(StudyValidation, NumPyStyleLogspaceExponentsAreRefusedWithBothReadings) {
  // logspace [-2, 1, 4] means 10^-2 to 10^1 in NumPy; here it would be geometric from -2 to 1.
  Parameter p = Spaced("/plant/m", -2, 1, 4, true);
  std::get<Spacing>(p.values).logspace = true;
  OnlyIssue(MakeStudy("grid", {p}), "/parameters/0/logspace/0",
            "not NumPy's logspace from 10^first to 10^last; for 10^-2 to 10^1 write geomspace "
            "[0.01, 10, 4]");
}

TEST(StudyWarnings, WhatAValidStudyDoesThatItsAuthorMayNotMean) {
  Parameter logspace = Spaced("/plant/m", 2, 4, 3, true);
  std::get<Spacing>(logspace.values).logspace = true;
  Study s = MakeStudy("grid", {logspace, List("/disturbance/omega", {0.1, 0.2}),
                               List("/simulation/dt", {1e-4, 2e-4})});
  s.base.disturbance.enabled = false;
  ASSERT_TRUE(ValidateStudy(s).empty());
  std::vector<StudyIssue> w = StudyWarnings(s);  // dopri5: dt is not read
  ASSERT_EQ(w.size(), 3u);
  EXPECT_EQ(w[0].pointer, "/parameters/0/logspace");
  EXPECT_THAT(w[0].message, HasSubstr("read as geomspace: 3 values from 2 to 4 geometrically"));
  EXPECT_EQ(w[1].pointer, "/parameters/1/pointer");
  EXPECT_THAT(w[1].message, HasSubstr("disturbance is disabled"));
  EXPECT_EQ(w[2].pointer, "/parameters/2/pointer");
  EXPECT_THAT(w[2].message, HasSubstr("dt is the step of rk4"));

  Study rk4 = MakeStudy(
      "grid", {List("/simulation/rtol", {1e-6, 1e-8}), List("/simulation/dt", {1e-4, 2e-4})});
  rk4.base.simulation.integrator = "rk4";
  w = StudyWarnings(rk4);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].pointer, "/parameters/0/pointer");
  EXPECT_THAT(w[0].message, HasSubstr("rtol sets dopri5's step control"));

  EXPECT_TRUE(StudyWarnings(MakeStudy("sobol", {Drawn("/plant/m", Uniform(2, 4))}, 64)).empty());
  w = StudyWarnings(MakeStudy("sobol", {Drawn("/plant/m", Uniform(2, 4))}, 100));
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].pointer, "/design/samples");
  EXPECT_THAT(w[0].message, HasSubstr("100 is not one (take 64 or 128)"));
  EXPECT_TRUE(StudyWarnings(MakeStudy("grid", {List("/plant/m", {2, 3})})).empty());
}

TEST(StudyValidation, Distributions) {
  OnlyIssue(OneDistribution({"beta", 0, 1, {}, {}, {}, {}}), "/parameters/0/distribution/type",
            "unknown distribution 'beta'; allowed: uniform, loguniform, normal, lognormal");
  OnlyIssue(OneDistribution(Uniform(3, 2)), "/parameters/0/distribution/min",
            "must be < max (2), got 3");
  OnlyIssue(OneDistribution(Uniform(2, 2)), "/parameters/0/distribution/min", "must be < max");
  OnlyIssue(OneDistribution({"uniform", 2, {}, {}, {}, {}, {}}), "/parameters/0/distribution/max",
            "required for a uniform distribution; its fields: min, max");
  OnlyIssue(OneDistribution({"uniform", 2, 3, 2.5, {}, {}, {}}), "/parameters/0/distribution/mean",
            "not a field of a uniform distribution; its fields: min, max");
  OnlyIssue(OneDistribution(LogUniform(0, 3)), "/parameters/0/distribution/min",
            "must be > 0 for a loguniform distribution (got 0)");
  OnlyIssue(OneDistribution(LogNormal(1, 0.1, -1, 3)), "/parameters/0/distribution/min",
            "must be > 0 for a lognormal distribution");
  OnlyIssue(OneDistribution(Normal(3, 0, 2, 4)), "/parameters/0/distribution/sd",
            "must be > 0 (got 0)");
  OnlyIssue(OneDistribution(LogNormal(1, -1, 2, 4)), "/parameters/0/distribution/sigma",
            "must be > 0");
  // A normal without bounds: both are required.
  const std::vector<StudyIssue> unbounded =
      ValidateStudy(OneDistribution({"normal", {}, {}, 3.0, 0.3, {}, {}}));
  ASSERT_EQ(unbounded.size(), 2u);
  EXPECT_EQ(unbounded[0].pointer, "/parameters/0/distribution/min");
  EXPECT_THAT(unbounded[0].message,
              HasSubstr("required for a normal distribution (it is truncated to [min, max]; both "
                        "are required); its fields: mean, sd, min, max"));
  EXPECT_EQ(unbounded[1].pointer, "/parameters/0/distribution/max");
  OnlyIssue(OneDistribution({"lognormal", 2, 4, {}, {}, 1.0, {}}),
            "/parameters/0/distribution/sigma", "required for a lognormal distribution");
  OnlyIssue(OneDistribution(Normal(0, 1, 40, 41)), "/parameters/0/distribution",
            "holds a probability of only 0 of the distribution");
  OnlyIssue(OneDistribution(Uniform(2, std::numeric_limits<double>::infinity())),
            "/parameters/0/distribution/max", "must be a finite number (got inf)");
}

TEST(StudyValidation, TheBase) {
  Study study = MakeStudy("grid", {List("/plant/m", {2.0})});
  study.base.nominal.R = -1;
  OnlyIssue(study, "/base/nominal/R", "must be > 0");
}

TEST(StudyValidation, ANumberThatMakesAnInvalidScenarioAlone) {
  const StudyIssue entry =
      OnlyIssue(MakeStudy("grid", {List("/plant/m", {2.0, 3.0, -1.0})}), "/parameters/0/values/2",
                "with /plant/m = -1 the scenario is invalid: /plant/m: must "
                "be > 0 (got -1)");
  EXPECT_EQ(entry.field, "/plant/m");
  EXPECT_FALSE(entry.sample.has_value());
  OnlyIssue(MakeStudy("grid", {Spaced("/controllers/0/Tbar", 0.5, 1.5, 3)}),
            "/parameters/0/linspace/1", "with /controllers/0/Tbar = 1.5 the scenario is invalid");
  for (const std::string& design : kRandomDesigns) {
    const StudyIssue bound =
        OnlyIssue(MakeStudy(design, {Drawn("/plant/m", Uniform(-1.0, 3.0))}, 10),
                  "/parameters/0/distribution/min", "with /plant/m = -1 the scenario is invalid");
    EXPECT_EQ(bound.field, "/plant/m");
  }
  // Relative values are checked at the base's value of relative_to: 1.5 x 0.75 m is fine,
  // Tbar 0.5 x 2 = 1 is not.
  EXPECT_TRUE(ValidateStudy(MakeStudy("monte_carlo",
                                      {Drawn("/nominal/L", Uniform(0.5, 1.5), "/plant/L")}, 10))
                  .empty());
  Study tbar = MakeStudy(
      "monte_carlo", {Drawn("/controllers/0/Tbar", Uniform(0.5, 4.0), "/controllers/0/Tbar")}, 10);
  OnlyIssue(tbar, "/parameters/0/distribution/max",
            "with /controllers/0/Tbar = 1.2 the scenario is invalid");
}

TEST(StudyValidation, AGridPointThatMakesAnInvalidScenarioNamesTheSampleAndField) {
  // Each rate alone is fine; record rate 2000 with metrics rate 3000 is not (not a multiple).
  const StudyIssue issue =
      OnlyIssue(MakeStudy("grid", {List("/simulation/record_rate", {1000, 2000}),
                                   List("/simulation/metrics_rate", {10000, 3000})}),
                "/parameters/1",
                "sample 3 (/simulation/record_rate = 2000, /simulation/metrics_rate = 3000) is an "
                "invalid scenario: /simulation/metrics_rate: must be an integer multiple of "
                "record_rate (2000), got 3000 (1 of 4 samples are invalid)");
  EXPECT_EQ(issue.sample, 3u);
  EXPECT_EQ(issue.field, "/simulation/metrics_rate");
  // A spacing with valid ends and invalid points between them.
  const StudyIssue between =
      OnlyIssue(MakeStudy("grid", {Spaced("/simulation/metrics_rate", 2000, 10000, 4)}),
                "/parameters/0", "(2 of 4 samples are invalid)");
  EXPECT_EQ(between.sample, 1u);
}

TEST(StudyValidation, ARandomDrawThatMakesAnInvalidScenarioNamesTheSampleAndField) {
  // rk4's dt <= duration holds at every bound alone, not for every pair of draws.
  for (const std::string& design : kRandomDesigns) {
    Study study = MakeStudy(design,
                            {Drawn("/simulation/dt", Uniform(0.5, 2.0)),
                             Drawn("/simulation/duration", Uniform(0.5, 8.0))},
                            200, 1);
    study.base.simulation.integrator = "rk4";
    const std::vector<StudyIssue> issues = ValidateStudy(study);
    ASSERT_EQ(issues.size(), 1u) << design;
    EXPECT_EQ(issues[0].pointer, "/parameters/0");
    ASSERT_TRUE(issues[0].sample.has_value());
    EXPECT_EQ(issues[0].field, "/simulation/dt");
    const Sample bad = ExpandSample(study, *issues[0].sample);
    EXPECT_GT(bad.values[0], bad.values[1]);
    EXPECT_THAT(issues[0].message,
                HasSubstr("sample " + std::to_string(bad.index) + " (/simulation/dt = "));
    // The first invalid sample is reported: every earlier one is valid.
    const StudyExpansion e(study);
    for (std::uint64_t k = 0; k < bad.index; ++k) {
      EXPECT_TRUE(Validate(e.Materialize(e.Expand(k))).empty());
    }
  }
}

}  // namespace
}  // namespace nonholo
