// Sobol indices against the analytic indices of the Ishigami function and of a linear model.
#include "engine/studies/sensitivity.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>

#include "engine/studies/random.h"
#include "tests/engine/paper_scenario.h"

namespace nonholo {
namespace {

using Model = std::function<double(const std::vector<double>&)>;

/// f(A), f(B), f(A_B^(i)) of `model` on n scrambled Sobol points of dimension 2P mapped by `map`
/// from [0, 1) (A: the first P coordinates, B: the last P).
struct Design {
  std::vector<double> a, b;
  std::vector<std::vector<double>> ab;
};
Design Evaluate(const Model& model, std::size_t p, std::size_t n,
                const std::function<double(double)>& map) {
  RandomEngine engine(StreamSeed(7, 1));
  const SobolPoints points(2 * p, engine);
  Design d;
  d.ab.resize(p);
  std::vector<std::uint64_t> raw(2 * p);
  for (std::size_t j = 0; j < n; ++j) {
    points.Point(j, raw);
    std::vector<double> xa(p), xb(p);
    for (std::size_t i = 0; i < p; ++i) {
      xa[i] = map(ToUnitInterval(raw[i]));
      xb[i] = map(ToUnitInterval(raw[p + i]));
    }
    d.a.push_back(model(xa));
    d.b.push_back(model(xb));
    for (std::size_t i = 0; i < p; ++i) {
      std::vector<double> x = xa;
      x[i] = xb[i];
      d.ab[i].push_back(model(x));
    }
  }
  return d;
}

TEST(SobolIndices, IshigamiAsAnalytic) {
  // f = sin x1 + a sin^2 x2 + b x3^4 sin x1, x_i ~ U(-pi, pi), a = 7, b = 0.1 (Ishigami and
  // Homma 1990): V = a^2/8 + b pi^4/5 + b^2 pi^8/18 + 1/2, V1 = (1 + b pi^4/5)^2 / 2,
  // V2 = a^2/8, V3 = 0, VT3 = V13 = 8 b^2 pi^8 / 225, VT1 = V1 + V13, VT2 = V2.
  constexpr double a = 7, b = 0.1, pi = std::numbers::pi;
  const double v = a * a / 8 + b * std::pow(pi, 4) / 5 + b * b * std::pow(pi, 8) / 18 + 0.5;
  const double v1 = 0.5 * std::pow(1 + b * std::pow(pi, 4) / 5, 2);
  const double v13 = 8 * b * b * std::pow(pi, 8) / 225;
  const double first[] = {v1 / v, a * a / 8 / v, 0.0};
  const double total[] = {(v1 + v13) / v, a * a / 8 / v, v13 / v};
  const Model ishigami = [&](const std::vector<double>& x) {
    return std::sin(x[0]) + a * std::pow(std::sin(x[1]), 2) +
           b * std::pow(x[2], 4) * std::sin(x[0]);
  };
  const Design d = Evaluate(ishigami, 3, 1 << 14, [&](double u) { return -pi + 2 * pi * u; });
  const std::optional<SobolIndices> s = EstimateSobolIndices(d.a, d.b, d.ab);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->n, 16384u);
  EXPECT_NEAR(s->variance, v, 0.02 * v);
  for (std::size_t i = 0; i < 3; ++i) {
    const SobolIndex& x = s->inputs[i];
    EXPECT_NEAR(x.first, first[i], 0.02) << i;
    EXPECT_NEAR(x.total, total[i], 0.02) << i;
    EXPECT_LE(x.first_interval.low, first[i]) << i;
    EXPECT_GE(x.first_interval.high, first[i]) << i;
    EXPECT_LE(x.total_interval.low, total[i]) << i;
    EXPECT_GE(x.total_interval.high, total[i]) << i;
    EXPECT_LT(x.first_interval.high - x.first_interval.low, 0.1) << i;
  }
}

TEST(SobolIndices, ALinearModelsIndicesAreItsShareOfTheVariance) {
  // f = sum c_i x_i, x_i ~ U(0, 1): V_i = c_i^2 / 12 and no interactions, so S_i = ST_i =
  // c_i^2 / sum c^2.
  const double c[] = {1, 2, 3, 0};
  const Model linear = [&](const std::vector<double>& x) {
    return c[0] * x[0] + c[1] * x[1] + c[2] * x[2] + c[3] * x[3];
  };
  const Design d = Evaluate(linear, 4, 1 << 12, [](double u) { return u; });
  const std::optional<SobolIndices> s = EstimateSobolIndices(d.a, d.b, d.ab, 100, 3);
  ASSERT_TRUE(s.has_value());
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(s->inputs[i].first, c[i] * c[i] / 14, 0.01) << i;
    EXPECT_NEAR(s->inputs[i].total, c[i] * c[i] / 14, 0.01) << i;
  }
  EXPECT_EQ(s->inputs[3].total, 0.0);  // f(A_B^(4)) = f(A) exactly
  // Reproducible: the same seed, the same intervals.
  const std::optional<SobolIndices> again = EstimateSobolIndices(d.a, d.b, d.ab, 100, 3);
  EXPECT_EQ(again->inputs[1].first_interval, s->inputs[1].first_interval);
}

TEST(SobolIndices, AnOffsetLeavesTheIndicesAsTheyAre) {
  // A metric such as |e_q| of about 55 with a spread of about 1: the indices of f + 1000 are
  // those of f. Saltelli's f(B) (f(A_B) - f(A)) on uncentred values carries the offset into
  // every product, and on 16 rows gave first-order indices far outside [0, 1]; centred by the
  // mean of f(A) and f(B) (as SALib does) the estimate does not depend on the offset.
  const double c[] = {1, 2, 3, 0};
  const auto model = [&](double offset) -> Model {
    return [&c, offset](const std::vector<double>& x) {
      return offset + c[0] * x[0] + c[1] * x[1] + c[2] * x[2] + c[3] * x[3];
    };
  };
  const Design plain = Evaluate(model(0.0), 4, 16, [](double u) { return u; });
  const Design offset = Evaluate(model(1000.0), 4, 16, [](double u) { return u; });
  const std::optional<SobolIndices> s = EstimateSobolIndices(plain.a, plain.b, plain.ab, 100, 3);
  const std::optional<SobolIndices> t =
      EstimateSobolIndices(offset.a, offset.b, offset.ab, 100, 3);
  ASSERT_TRUE(s.has_value());
  ASSERT_TRUE(t.has_value());
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(t->inputs[i].first, s->inputs[i].first, 1e-9) << i;
    EXPECT_NEAR(t->inputs[i].total, s->inputs[i].total, 1e-9) << i;
  }
}

TEST(SobolIndices, UndefinedForAConstantOutputOrTooFewRows) {
  const std::vector<double> one = {1, 1, 1};
  EXPECT_FALSE(EstimateSobolIndices(one, one, {one}).has_value());
  EXPECT_FALSE(
      EstimateSobolIndices(std::vector<double>{1}, std::vector<double>{2}, {std::vector<double>{3}})
          .has_value());
  EXPECT_THROW(EstimateSobolIndices(one, one, {std::vector<double>{1}}), std::invalid_argument);
}

/// A sobol_indices study of the true mass and inertia (uniform) with n rows.
Study IndicesStudy(std::int64_t rows) {
  Study s;
  s.base = PaperScenario();
  s.design.type = "sobol_indices";
  s.design.samples = rows;
  s.design.seed = 5;
  s.parameters = {{"/plant/m", Distribution{"uniform", 2.0, 4.0, {}, {}, {}, {}}, ""},
                  {"/plant/Ic", Distribution{"uniform", 4.0, 7.0, {}, {}, {}, {}}, ""}};
  return s;
}

TEST(SobolIndicesDesign, RowsOfAAndBAndEachABi) {
  const Study study = IndicesStudy(8);
  ASSERT_TRUE(ValidateStudy(study).empty());
  const StudyExpansion e(study);
  ASSERT_EQ(e.size(), 8u * 4);  // n (P + 2)
  for (std::uint64_t row = 0; row < 8; ++row) {
    const std::vector<double> a = e.Expand(4 * row).numbers;
    const std::vector<double> b = e.Expand(4 * row + 1).numbers;
    EXPECT_NE(a[0], b[0]);
    EXPECT_NE(a[1], b[1]);
    EXPECT_EQ(e.Expand(4 * row + 2).numbers, (std::vector<double>{b[0], a[1]})) << row;
    EXPECT_EQ(e.Expand(4 * row + 3).numbers, (std::vector<double>{a[0], b[1]})) << row;
    for (double x : a) EXPECT_TRUE(x > 2.0 && x < 7.0);
  }
  // A grid in it would split the rows: refused.
  Study with_list = study;
  with_list.parameters.push_back({"/plant/d", std::vector<double>{0.1, 0.2}, ""});
  const std::vector<StudyIssue> issues = ValidateStudy(with_list);
  ASSERT_FALSE(issues.empty());
  EXPECT_EQ(issues[0].pointer, "/parameters/2");
}

TEST(SobolIndicesDesign, TheIndicesOfAStudysRowsAsAnalytic) {
  // J = 3 m + Ic, m ~ U(2, 4), Ic ~ U(4, 7): V_m = 9 * 4/12 = 3, V_Ic = 9/12 = 0.75, so
  // S_m = ST_m = 0.8 and S_Ic = ST_Ic = 0.2. A failed run (NaN) drops its row.
  const StudyExpansion e(IndicesStudy(1024));
  std::vector<double> j(e.size());
  for (std::uint64_t k = 0; k < e.size(); ++k) {
    const std::vector<double> x = e.Expand(k).numbers;
    j[k] = 3 * x[0] + x[1];
  }
  j[5] = std::nan("");  // row 1
  const std::optional<SobolIndices> s = StudySobolIndices(e, j);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->n, 1023u);
  EXPECT_NEAR(s->inputs[0].first, 0.8, 0.02);
  EXPECT_NEAR(s->inputs[0].total, 0.8, 0.02);
  EXPECT_NEAR(s->inputs[1].first, 0.2, 0.02);
  EXPECT_NEAR(s->inputs[1].total, 0.2, 0.02);
  Study other = IndicesStudy(4);
  other.design.type = "sobol";
  EXPECT_FALSE(StudySobolIndices(StudyExpansion(other), std::vector<double>(4)).has_value());
}

}  // namespace
}  // namespace nonholo
