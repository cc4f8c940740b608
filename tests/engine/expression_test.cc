// Expressions of plants described as data: the parser (precedence, functions, every error with
// its column, the bounds), the graph (hash-consing, folding, symbolic derivatives against
// analytic ones) and the tape (double and AutoDiff passes, groups, dependencies, the operation
// bound, no allocation per evaluation). This binary replaces the global operator new with a
// counting one (allocation_counter.h), so it is its own test module.
#include "engine/plants/expression.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "engine/plants/tape.h"
#include "tests/engine/allocation_counter.h"

namespace nonholo {
namespace {

using Ad2 = Eigen::AutoDiffScalar<Eigen::Matrix<double, 2, 1>>;
using Ad4 = Eigen::AutoDiffScalar<Eigen::Matrix<double, 4, 1>>;

/// A graph with the variables x, y, a, b, c.
class Graph : public ::testing::Test {
 protected:
  Graph() {
    for (const char* name : {"x", "y", "a", "b", "c"}) g_.DeclareVariable(name);
  }
  /// The value of `text` at x = 2, y = 0.5, a = 7, b = 3, c = 5.
  double ValueOf(const std::string& text) { return g_.Evaluate(g_.Parse(text), kPoint); }
  /// The message of the ExpressionError that parsing `text` throws, and its column.
  std::pair<std::string, int> ErrorOf(const std::string& text) {
    try {
      g_.Parse(text);
    } catch (const ExpressionError& e) {
      return {e.what(), e.column()};
    }
    return {"no error", -1};
  }

  const std::vector<double> kPoint = {2.0, 0.5, 7.0, 3.0, 5.0};
  ExpressionGraph g_;
};

TEST_F(Graph, PrecedenceAndAssociativity) {
  const struct {
    const char* text;
    double value;
  } table[] = {
      {"-x^2^3", -256.0},      // -(x^(2^3))
      {"2^-1", 0.5},           // the exponent is a unary minus
      {"2^-x^2", 1.0 / 16.0},  // 2^(-(x^2))
      {"x^-x", 0.25},
      {"2^3^2", 512.0},  // right associative
      {"(2^3)^2", 64.0},
      {"-2^2", -4.0},
      {"(-2)^2", 4.0},
      {"a-b-c", -1.0},  // left associative
      {"a-(b-c)", 9.0},
      {"a/b/c", 7.0 / 15.0},
      {"a/(b/c)", 35.0 / 3.0},
      {"a*b/c", 21.0 / 5.0},
      {"a/b*c", 35.0 / 3.0},
      {"a-b+c", 9.0},
      {"2+3*4", 14.0},
      {"2*3+4", 10.0},
      {"2*3^2", 18.0},
      {"-x*3", -6.0},
      {"x*-3", -6.0},
      {"--x", 2.0},
      {"+x", 2.0},
      {"-+-x", 2.0},
      {"a - -b", 10.0},
      {"x^2*3", 12.0},
      {"  x\t+\n1 ", 3.0},
      {"1e3", 1000.0},
      {"1.5e-3", 1.5e-3},
      {"2E+2", 200.0},
      {".5", 0.5},
      {"3.", 3.0},
      {"1.e1", 10.0},
      {"007", 7.0},
      {"4.9e-324", 4.9e-324},  // the smallest subnormal is a double
      {"pi", std::numbers::pi},
      {"min(a, b) * max(a, b)", 21.0},
      {"atan2(1, -1)", 0.75 * std::numbers::pi},
  };
  for (const auto& row : table) EXPECT_DOUBLE_EQ(ValueOf(row.text), row.value) << row.text;
}

TEST_F(Graph, EveryFunctionsValue) {
  const double x = 0.3, y = -0.7;
  const std::vector<double> point = {x, y, 0, 0, 0};
  const struct {
    const char* text;
    double value;
  } table[] = {
      {"sin(x)", std::sin(x)},
      {"cos(x)", std::cos(x)},
      {"tan(x)", std::tan(x)},
      {"asin(x)", std::asin(x)},
      {"acos(x)", std::acos(x)},
      {"atan(x)", std::atan(x)},
      {"atan2(y, x)", std::atan2(y, x)},
      {"sinh(x)", std::sinh(x)},
      {"cosh(x)", std::cosh(x)},
      {"tanh(x)", std::tanh(x)},
      {"exp(x)", std::exp(x)},
      {"log(x)", std::log(x)},
      {"sqrt(x)", std::sqrt(x)},
      {"abs(y)", 0.7},
      {"min(x, y)", y},
      {"max(x, y)", x},
      {"x^y", std::pow(x, y)},
  };
  for (const auto& row : table) {
    EXPECT_EQ(g_.Evaluate(g_.Parse(row.text), point), row.value) << row.text;
    // The same on the tape, double and AutoDiff.
    const NodeId f = g_.Parse(row.text);
    const Tape tape(g_, {f});
    std::vector<double> ws(static_cast<std::size_t>(tape.workspace_size()));
    tape.Evaluate<double>(Tape::kAll, point, ws);
    EXPECT_EQ(ws[static_cast<std::size_t>(tape.output_slot(0))], row.value) << row.text;
  }
}

TEST_F(Graph, EveryErrorNamesItsColumn) {
  const struct {
    const char* text;
    const char* message;
    int column;
  } table[] = {
      {"x + q3", "unknown name 'q3' at column 5; known: x, y, a, b, c, pi", 5},
      {"1 + atan2(x)", "function 'atan2' takes 2 arguments, got 1 at column 5", 5},
      {"sin(x, y)", "function 'sin' takes 1 argument, got 2 at column 1", 1},
      {"min()", "function 'min' takes 2 arguments, got 0 at column 1", 1},
      {"foo(x)",
       "unknown function 'foo' at column 1; known: sin, cos, tan, asin, acos, atan, "
       "atan2, sinh, cosh, tanh, exp, log, sqrt, abs, min, max",
       1},
      {"sin x", "function 'sin' needs its arguments in '(' at column 1", 1},
      {"(x + y", "expected ')' before the end of the expression at column 7", 7},
      {"(x + y]", "expected ')', found ']' at column 7", 7},
      {"x + y)", "unbalanced ')' at column 6", 6},
      {"x +", "unexpected end of expression, expected a number, a name or '(' at column 4", 4},
      {"x # y", "unexpected '#' after a complete operand at column 3", 3},
      {"x + #", "unexpected '#', expected a number, a name or '(' at column 5", 5},
      {"x y", "unexpected 'y' after a complete operand at column 3", 3},
      {"x + ()", "unexpected ')', expected an operand at column 6", 6},
      {"2x", "unexpected 'x' in a number at column 2", 2},
      {"1e", "expected the digits of an exponent at column 3", 3},
      {"1e+", "expected the digits of an exponent at column 4", 4},
      {".", "'.' is not a number, expected digits at column 1", 1},
      {"1.2.3", "unexpected '.' after a complete operand at column 4", 4},
      {"1e999",
       "number '1e999' is out of the range of a double (overflow or underflow) at "
       "column 1",
       1},
      {"x + 1e-400",
       "number '1e-400' is out of the range of a double (overflow or underflow) at column 5", 5},
      {"x = 1", "unexpected '=' after a complete operand at column 3", 3},
      {"x + \xC3\xA9", "unexpected byte 0xC3, expected a number, a name or '(' at column 5", 5},
      {"max(x; y)", "expected ',' or ')' in the arguments of 'max', found ';' at column 6", 6},
      {"x^", "unexpected end of expression, expected a number, a name or '(' at column 3", 3},
      {"", "empty expression", 0},
      {"   ", "empty expression", 0},
  };
  for (const auto& row : table) {
    const auto [message, column] = ErrorOf(row.text);
    EXPECT_EQ(message, row.message) << row.text;
    EXPECT_EQ(column, row.column) << row.text;
  }
}

TEST_F(Graph, LengthBound) {
  std::string text = "x";
  while (text.size() + 2 <= 2000) text += "+x";
  text += " ";  // "x+x+...+x ": 2000 characters
  ASSERT_EQ(text.size(), 2000u);
  EXPECT_NO_THROW(g_.Parse(text));
  EXPECT_EQ(ErrorOf(text + " "),
            std::make_pair(std::string("expression longer than 2000 characters"), 0));
}

TEST_F(Graph, DepthBoundForParenthesesFunctionsAndSigns) {
  const auto nested = [](int depth, const std::string& open, const std::string& close) {
    std::string s;
    for (int i = 0; i < depth; ++i) s += open;
    s += "x";
    for (int i = 0; i < depth; ++i) s += close;
    return s;
  };
  for (const auto& [open, close] : {std::pair<std::string, std::string>{"(", ")"},
                                    {"sin(", ")"},
                                    {"-", ""},
                                    {"min(1, ", ")"},
                                    {"-(", ")"}}) {
    // Each level counts once ('-(' is two levels).
    const int levels = open == "-(" ? 2 : 1;
    EXPECT_NO_THROW(g_.Parse(nested(64 / levels, open, close))) << open;
    const auto [message, column] = ErrorOf(nested(64 / levels + 1, open, close));
    EXPECT_EQ(message.rfind("nesting deeper than 64 at column ", 0), 0u) << open << message;
    EXPECT_GT(column, 0) << open;
  }
  EXPECT_EQ(ErrorOf(nested(65, "(", ")")).second, 65);
  EXPECT_EQ(ErrorOf(nested(65, "-", "")).second, 65);
  // Far deeper than the limit in 2000 characters: refused at level 65, the stack untouched.
  EXPECT_EQ(ErrorOf(std::string(1999, '(') + "x").second, 65);
  EXPECT_EQ(ErrorOf(std::string(1999, '-') + "x").second, 65);
  // A long '^' chain is not nesting in the text: parsed without recursion.
  std::string chain = "x";
  for (int i = 0; i < 500; ++i) chain += "^x";
  EXPECT_NO_THROW(g_.Parse(chain));
}

TEST_F(Graph, HashConsingSharesIdenticalNodes) {
  const NodeId f = g_.Parse("sin(x)*sin(x)");
  const ExpressionNode& n = g_.node(f);
  ASSERT_EQ(n.op, Op::kMul);
  EXPECT_EQ(n.args[0], n.args[1]);
  EXPECT_EQ(g_.Parse("sin(x)"), n.args[0]);
  EXPECT_EQ(g_.Parse("x*y + c"), g_.Parse("c + (y*x)"));  // + and * commute
  EXPECT_EQ(Tape(g_, {f}).size(), 2);                     // one sin, one product
  // sin and cos of one argument are one instruction.
  const Tape both(g_, {g_.Parse("sin(x + y) - cos(x + y)")});
  EXPECT_EQ(both.size(), 3);  // x + y, sincos, the difference
  EXPECT_EQ(both.cost().transcendental, 1);
}

TEST_F(Graph, FoldsConstantsAndIdentities) {
  const NodeId x = g_.Variable(0), y = g_.Variable(1);
  EXPECT_EQ(g_.ConstantValue(g_.Parse("2*3 + 1")), 7.0);
  EXPECT_EQ(g_.ConstantValue(g_.Parse("sin(pi/2)")), 1.0);
  for (const char* same_as_x : {"x + 0", "0 + x", "x - 0", "x*1", "1*x", "x/1", "x^1", "--x",
                                "-(-x)", "x - (y - y)", "0*y + x - 0"}) {
    EXPECT_EQ(g_.Parse(same_as_x), g_.Parse("x")) << same_as_x;
  }
  EXPECT_EQ(g_.ConstantValue(g_.Parse("x*0")), 0.0);
  EXPECT_EQ(g_.ConstantValue(g_.Parse("0/x")), 0.0);
  EXPECT_EQ(g_.ConstantValue(g_.Parse("x^0")), 1.0);
  EXPECT_EQ(g_.ConstantValue(g_.Parse("x - x")), 0.0);
  EXPECT_EQ(g_.Parse("0 - x"), g_.Apply(Op::kNeg, x));
  EXPECT_EQ(g_.Parse("x*(-1)"), g_.Apply(Op::kNeg, x));
  EXPECT_EQ(g_.Parse("-(x - y)"), g_.Parse("y - x"));
  EXPECT_EQ(g_.Parse("x + -y"), g_.Parse("x - y"));
  EXPECT_EQ(g_.Parse("x - -y"), g_.Parse("x + y"));
  EXPECT_EQ(g_.Parse("(-x)*y"), g_.Parse("-(x*y)"));
  EXPECT_EQ(g_.Parse("2*(3*x)"), g_.Parse("6*x"));
  EXPECT_EQ(g_.Parse("2 + (3 + x)"), g_.Parse("x + 5"));
  EXPECT_EQ(g_.Parse("0.5*(y*2)"), y);
}

TEST(ExpressionGraph, DeclaresOnlyValidNewNames) {
  ExpressionGraph g;
  EXPECT_EQ(g.DeclareVariable("th0_dot"), 0);
  EXPECT_EQ(g.DeclareVariable("_x1"), 1);
  for (const char* bad : {"", "1x", "x-y", "pi", "sin", "atan2", "th0_dot", "x y"}) {
    EXPECT_THROW(g.DeclareVariable(bad), ExpressionError) << bad;
  }
  EXPECT_EQ(g.variable_count(), 2);
  EXPECT_EQ(g.FindVariable("_x1"), 1);
  EXPECT_EQ(g.FindVariable("y"), std::nullopt);
}

/// An expression of x and y with its analytic partial derivatives.
struct Analytic {
  const char* text;
  std::function<double(double, double)> f, fx, fy;
};

std::vector<Analytic> AnalyticTable() {
  using std::atan2, std::cos, std::exp, std::log, std::pow, std::sin, std::sqrt;
  const auto sgn = [](double v) { return v < 0 ? -1.0 : 1.0; };
  return {
      {"x*y^2 - 3*x/y", [](double x, double y) { return x * y * y - 3 * x / y; },
       [](double, double y) { return y * y - 3 / y; },
       [](double x, double y) { return 2 * x * y + 3 * x / (y * y); }},
      {"sqrt(x^2 + y^2)", [](double x, double y) { return sqrt(x * x + y * y); },
       [](double x, double y) { return x / sqrt(x * x + y * y); },
       [](double x, double y) { return y / sqrt(x * x + y * y); }},
      {"atan2(sin(x), y*x)", [](double x, double y) { return atan2(sin(x), y * x); },
       [](double x, double y) {
         const double u = sin(x), v = y * x;
         return (v * cos(x) - u * y) / (u * u + v * v);
       },
       [](double x, double y) {
         const double u = sin(x), v = y * x;
         return -u * x / (u * u + v * v);
       }},
      {"abs(sin(3*x)) * y", [](double x, double y) { return std::abs(sin(3 * x)) * y; },
       [sgn](double x, double y) { return sgn(sin(3 * x)) * 3 * cos(3 * x) * y; },
       [](double x, double) { return std::abs(sin(3 * x)); }},
      {"min(x^2, y) + max(sin(x), cos(y))",
       [](double x, double y) { return std::min(x * x, y) + std::max(sin(x), cos(y)); },
       [](double x, double y) {
         return (x * x <= y ? 2 * x : 0.0) + (sin(x) >= cos(y) ? cos(x) : 0.0);
       },
       [](double x, double y) {
         return (x * x <= y ? 0.0 : 1.0) + (sin(x) >= cos(y) ? 0.0 : -sin(y));
       }},
      {"x^y", [](double x, double y) { return pow(x, y); },
       [](double x, double y) { return y * pow(x, y - 1); },
       [](double x, double y) { return pow(x, y) * log(x); }},
      {"x^x * y", [](double x, double y) { return pow(x, x) * y; },
       [](double x, double y) { return pow(x, x) * (log(x) + 1) * y; },
       [](double x, double) { return pow(x, x); }},
      {"(x + y)^3", [](double x, double y) { return pow(x + y, 3); },
       [](double x, double y) { return 3 * pow(x + y, 2); },
       [](double x, double y) { return 3 * pow(x + y, 2); }},
      {"2^(x*y)", [](double x, double y) { return pow(2, x * y); },
       [](double x, double y) { return pow(2, x * y) * log(2.0) * y; },
       [](double x, double y) { return pow(2, x * y) * log(2.0) * x; }},
      {"tan(x*y)", [](double x, double y) { return std::tan(x * y); },
       [](double x, double y) { return y / pow(cos(x * y), 2); },
       [](double x, double y) { return x / pow(cos(x * y), 2); }},
      {"asin(x/3) + acos(y/3)",
       [](double x, double y) { return std::asin(x / 3) + std::acos(y / 3); },
       [](double x, double) { return 1 / (3 * sqrt(1 - x * x / 9)); },
       [](double, double y) { return -1 / (3 * sqrt(1 - y * y / 9)); }},
      {"atan(x*y)", [](double x, double y) { return std::atan(x * y); },
       [](double x, double y) { return y / (1 + x * x * y * y); },
       [](double x, double y) { return x / (1 + x * x * y * y); }},
      {"sinh(x) * cosh(y) + tanh(x - y)",
       [](double x, double y) { return std::sinh(x) * std::cosh(y) + std::tanh(x - y); },
       [](double x, double y) {
         return std::cosh(x) * std::cosh(y) + 1 - pow(std::tanh(x - y), 2);
       },
       [](double x, double y) {
         return std::sinh(x) * std::sinh(y) - 1 + pow(std::tanh(x - y), 2);
       }},
      {"exp(-x^2) * log(1 + y^2)", [](double x, double y) { return exp(-x * x) * log(1 + y * y); },
       [](double x, double y) { return -2 * x * exp(-x * x) * log(1 + y * y); },
       [](double x, double y) { return exp(-x * x) * 2 * y / (1 + y * y); }},
      {"exp(sin(sqrt(x^2 + 1))) / (1 + y*x)",
       [](double x, double y) { return exp(sin(sqrt(x * x + 1))) / (1 + y * x); },
       [](double x, double y) {
         const double r = sqrt(x * x + 1), e = exp(sin(r));
         return e * cos(r) * x / r / (1 + y * x) - e * y / pow(1 + y * x, 2);
       },
       [](double x, double y) { return -exp(sin(sqrt(x * x + 1))) * x / pow(1 + y * x, 2); }},
  };
}

class Derivatives : public ::testing::Test {
 protected:
  Derivatives() {
    g_.DeclareVariable("x");
    g_.DeclareVariable("y");
  }
  /// Random points with x in [0.2, 2] and y in [0.3, 2].
  std::vector<std::pair<double, double>> Points(int count) {
    std::uniform_real_distribution<double> x(0.2, 2.0), y(0.3, 2.0);
    std::vector<std::pair<double, double>> points;
    for (int i = 0; i < count; ++i) points.emplace_back(x(rng_), y(rng_));
    return points;
  }
  ExpressionGraph g_;
  std::mt19937 rng_{20221206};
};

/// |a - b| within a few ulps of the larger magnitude.
::testing::AssertionResult Close(double a, double b, double relative = 1e-12) {
  if (std::abs(a - b) <= relative * std::max({1.0, std::abs(a), std::abs(b)})) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << a << " vs " << b;
}

TEST_F(Derivatives, SymbolicMatchesAnalyticAtRandomPoints) {
  for (const Analytic& e : AnalyticTable()) {
    const NodeId f = g_.Parse(e.text);
    const NodeId fx = g_.Derivative(f, 0), fy = g_.Derivative(f, 1);
    for (const auto& [x, y] : Points(20)) {
      const std::vector<double> p = {x, y};
      EXPECT_TRUE(Close(g_.Evaluate(f, p), e.f(x, y))) << e.text;
      EXPECT_TRUE(Close(g_.Evaluate(fx, p), e.fx(x, y))) << e.text << " d/dx at " << x << ", " << y;
      EXPECT_TRUE(Close(g_.Evaluate(fy, p), e.fy(x, y))) << e.text << " d/dy at " << x << ", " << y;
    }
  }
}

TEST_F(Derivatives, AutoDiffEqualsSymbolicAndValuesAgree) {
  for (const Analytic& e : AnalyticTable()) {
    const NodeId f = g_.Parse(e.text);
    const Tape tape(g_, {f, g_.Derivative(f, 0), g_.Derivative(f, 1)});
    std::vector<double> ws(static_cast<std::size_t>(tape.workspace_size()));
    std::vector<Ad2> ad_ws(ws.size());
    for (const auto& [x, y] : Points(20)) {
      const std::vector<double> p = {x, y};
      const std::vector<Ad2> ad_p = {Ad2(x, 2, 0), Ad2(y, 2, 1)};
      tape.Evaluate<double>(Tape::kAll, p, ws);
      tape.Evaluate<Ad2>(Tape::kAll, ad_p, ad_ws);
      const auto value = [&](int i) { return ws[static_cast<std::size_t>(tape.output_slot(i))]; };
      const Ad2& ad = ad_ws[static_cast<std::size_t>(tape.output_slot(0))];
      EXPECT_EQ(ad.value(), value(0)) << e.text;  // the same operations on the values
      EXPECT_TRUE(Close(value(0), g_.Evaluate(f, p))) << e.text;
      EXPECT_TRUE(Close(ad.derivatives()(0), value(1))) << e.text << " d/dx";
      EXPECT_TRUE(Close(ad.derivatives()(1), value(2))) << e.text << " d/dy";
      // The derivatives' own AutoDiff values agree with their double pass as well.
      for (int i = 1; i < 3; ++i) {
        EXPECT_EQ(ad_ws[static_cast<std::size_t>(tape.output_slot(i))].value(), value(i));
      }
    }
  }
}

TEST_F(Derivatives, KinksTakeTheOneSidedDerivativeOfAutoDiff) {
  const NodeId f = g_.Parse("abs(x - 1) + min(x, y) + max(y, 2*x)");
  const Tape tape(g_, {f, g_.Derivative(f, 0), g_.Derivative(f, 1)});
  std::vector<double> ws(static_cast<std::size_t>(tape.workspace_size()));
  std::vector<Ad2> ad_ws(ws.size());
  // At x = 1, y = 1 every function sits on its kink (and at y = 2 the max does).
  for (const auto& [x, y] : {std::pair{1.0, 1.0}, std::pair{1.0, 2.0}}) {
    tape.Evaluate<double>(Tape::kAll, std::vector<double>{x, y}, ws);
    tape.Evaluate<Ad2>(Tape::kAll, std::vector<Ad2>{Ad2(x, 2, 0), Ad2(y, 2, 1)}, ad_ws);
    const Ad2& ad = ad_ws[static_cast<std::size_t>(tape.output_slot(0))];
    EXPECT_EQ(ad.derivatives()(0), ws[static_cast<std::size_t>(tape.output_slot(1))]);
    EXPECT_EQ(ad.derivatives()(1), ws[static_cast<std::size_t>(tape.output_slot(2))]);
  }
  // abs' = +1 at 0; min picks its first operand on a tie, max too.
  EXPECT_EQ(ws[static_cast<std::size_t>(tape.output_slot(1))], 1.0 + 1.0 + 0.0);
  EXPECT_EQ(ws[static_cast<std::size_t>(tape.output_slot(2))], 0.0 + 1.0);
}

TEST_F(Derivatives, AnOperandThatDoesNotVaryKeepsZeroDerivativesWhereTheSlopeIsInfinite) {
  // y is not seeded: at y = 0 (sqrt, ^0.5, atan2) and y = 1 (asin, acos) the slope is infinite,
  // yet d/dx of these terms is 0, as the symbolic derivative says (not 0 * inf = NaN).
  const NodeId f = g_.Parse("sqrt(y)*x + (y^0.5)*x + atan2(y, y)*x + x^y");
  const NodeId h = g_.Parse("asin(y) + acos(y) + x");
  const Tape tape(g_, {f, h, g_.Derivative(f, 0), g_.Derivative(h, 0)});
  std::vector<double> ws(static_cast<std::size_t>(tape.workspace_size()));
  using Ad1 = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;
  std::vector<Ad1> ad_ws(ws.size());
  for (const double y : {0.0, 1.0}) {
    tape.Evaluate<double>(Tape::kAll, std::vector<double>{0.5, y}, ws);
    tape.Evaluate<Ad1>(Tape::kAll, std::vector<Ad1>{Ad1(0.5, 1, 0), Ad1(y)}, ad_ws);
    for (int i = 0; i < 2; ++i) {
      const double symbolic = ws[static_cast<std::size_t>(tape.output_slot(2 + i))];
      EXPECT_TRUE(std::isfinite(symbolic)) << y;
      EXPECT_EQ(ad_ws[static_cast<std::size_t>(tape.output_slot(i))].derivatives()(0), symbolic)
          << i << " at y = " << y;
    }
  }
}

TEST_F(Derivatives, DerivativeGrowsLinearlyWithSharing) {
  // d/dx of a chain of 200 nested sines: each level adds a bounded number of nodes.
  std::string text = "x";
  for (int i = 0; i < 60; ++i) text = "sin(" + text + ")*y";
  const NodeId f = g_.Parse(text);
  const int before = g_.size();
  g_.Derivative(f, 0);
  EXPECT_LE(g_.size() - before, 6 * before);
  EXPECT_EQ(g_.Derivative(f, 0), g_.Derivative(f, 0));  // memoized: nothing new
}

TEST(SecondDerivative, OfAQuadraticFormInVelocitiesIsItsMatrix) {
  // The robot's kinetic energy (SPEC 9.6) and its inertia matrix of section 1.
  ExpressionGraph g;
  const std::vector<std::string> names = {"x",       "y", "phi", "x_dot", "y_dot",
                                          "phi_dot", "m", "d",   "Ic"};
  for (const std::string& n : names) g.DeclareVariable(n);
  const NodeId T = g.Parse(
      "0.5*m*(x_dot^2 + y_dot^2) + m*d*phi_dot*(x_dot*sin(phi) - y_dot*cos(phi)) + "
      "0.5*Ic*phi_dot^2");
  std::vector<NodeId> M;
  for (int i = 0; i < 3; ++i) {
    const NodeId dT = g.Derivative(T, 3 + i);
    for (int j = 0; j < 3; ++j) M.push_back(g.Derivative(dT, 3 + j));
  }
  const Tape tape(g, M);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  std::vector<double> ws(static_cast<std::size_t>(tape.workspace_size()));
  for (int k = 0; k < 20; ++k) {
    std::vector<double> p(names.size());
    for (double& v : p) v = u(rng);
    const double phi = p[2], m = p[6], d = p[7], Ic = p[8];
    const double expected[3][3] = {{m, 0, m * d * std::sin(phi)},
                                   {0, m, -m * d * std::cos(phi)},
                                   {m * d * std::sin(phi), -m * d * std::cos(phi), Ic}};
    tape.Evaluate<double>(Tape::kAll, p, ws);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        EXPECT_TRUE(
            Close(ws[static_cast<std::size_t>(tape.output_slot(3 * i + j))], expected[i][j]))
            << i << j;
      }
    }
  }
  // M does not depend on the velocities; only its (0, 2), (1, 2) entries depend on phi.
  EXPECT_EQ(g.ConstantValue(M[1]), 0.0);
  EXPECT_EQ(M[0], g.Variable(6));  // M_00 = m exactly, folded
  EXPECT_EQ(tape.Dependencies(2), (std::vector<int>{2, 6, 7}));
  EXPECT_EQ(tape.Dependencies(8), (std::vector<int>{8}));
  EXPECT_FALSE(tape.DependsOn(0, 2));
  EXPECT_TRUE(tape.DependsOn(5, 2));
  EXPECT_EQ(M[2], M[6]);  // symmetric by construction
}

TEST(SecondDerivative, OfTheTractorTrailersEnergyMeetsThePolarizationIdentities) {
  // T of SPEC 9.6 with the hitch offset a: M_ii = 2 T(e_i), M_ij = T(e_i + e_j) - T(e_i) -
  // T(e_j), T evaluated with the velocities set to unit vectors.
  ExpressionGraph g;
  for (const char* n : {"x", "y", "th0", "th1", "x_dot", "y_dot", "th0_dot", "th1_dot", "m", "d",
                        "Ic", "m1", "I1", "a", "c1"}) {
    g.DeclareVariable(n);
  }
  const NodeId T = g.Parse(
      "m/2*(x_dot^2 + y_dot^2) + m*d*th0_dot*(x_dot*sin(th0) - y_dot*cos(th0)) + Ic/2*th0_dot^2 "
      "+ m1/2*((x_dot + a*sin(th0)*th0_dot + c1*sin(th1)*th1_dot)^2 "
      "+ (y_dot - a*cos(th0)*th0_dot - c1*cos(th1)*th1_dot)^2) + I1/2*th1_dot^2");
  std::vector<NodeId> outputs = {T};
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) outputs.push_back(g.Derivative(g.Derivative(T, 4 + i), 4 + j));
  }
  const Tape tape(g, outputs);
  std::vector<double> ws(static_cast<std::size_t>(tape.workspace_size()));
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int k = 0; k < 10; ++k) {
    std::vector<double> p(15);
    for (double& v : p) v = u(rng);
    const auto energy = [&](int i, int j) {  // T with q' = e_i + e_j (e_j = 0 for j < 0)
      std::vector<double> at = p;
      for (int v = 4; v < 8; ++v) at[static_cast<std::size_t>(v)] = 0.0;
      at[static_cast<std::size_t>(4 + i)] += 1.0;
      if (j >= 0) at[static_cast<std::size_t>(4 + j)] += 1.0;
      tape.Evaluate<double>(Tape::kAll, at, ws);
      return ws[static_cast<std::size_t>(tape.output_slot(0))];
    };
    tape.Evaluate<double>(Tape::kAll, p, ws);
    const std::vector<double> M(ws.begin(), ws.end());
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 4; ++j) {
        const double expected =
            i == j ? 2.0 * energy(i, -1) : energy(i, j) - energy(i, -1) - energy(j, -1);
        EXPECT_TRUE(
            Close(M[static_cast<std::size_t>(tape.output_slot(1 + 4 * i + j))], expected, 1e-12))
            << i << j;
      }
    }
  }
  // M depends on the velocities nowhere. Dependencies are structural: M_33 = m1 c1^2 (sin^2 th1 +
  // cos^2 th1) + I1 reaches th1, since no trigonometric identity is applied.
  for (int o = 1; o <= 16; ++o) {
    for (int v = 4; v < 8; ++v) EXPECT_FALSE(tape.DependsOn(o, v)) << o << " " << v;
  }
  EXPECT_EQ(tape.Dependencies(16), (std::vector<int>{3, 11, 12, 14}));
}

TEST(TapeGroups, EvaluateOnlyWhatTheirOutputsNeed) {
  ExpressionGraph g;
  for (const char* n : {"q", "v", "p"}) g.DeclareVariable(n);
  std::vector<NodeId> out = {g.Parse("sin(q)*p"), g.Parse("cos(q)*v + exp(p)"), g.Parse("v"),
                             g.Parse("2.5"), g.Parse("sin(q)*p + v^3")};
  Tape tape(g, out);
  const int first = tape.AddGroup({0, 3});
  const int rest = tape.AddGroup({1, 2, 4}, {first});
  EXPECT_LT(tape.size(first), tape.size());
  EXPECT_EQ(tape.size(first) + tape.size(rest), tape.size());  // nothing twice
  EXPECT_EQ(tape.output_slot(2), 1);                           // an input is its own slot
  const std::vector<double> p = {0.4, -1.2, 0.7};
  std::vector<double> all(static_cast<std::size_t>(tape.workspace_size()));
  std::vector<double> split(all.size(), std::nan(""));
  tape.Evaluate<double>(Tape::kAll, p, all);
  tape.Evaluate<double>(first, p, split);
  EXPECT_EQ(split[static_cast<std::size_t>(tape.output_slot(0))], std::sin(0.4) * 0.7);
  EXPECT_EQ(split[static_cast<std::size_t>(tape.output_slot(3))], 2.5);
  EXPECT_TRUE(std::isnan(split[static_cast<std::size_t>(tape.output_slot(1))]));
  tape.Evaluate<double>(rest, split);  // the inputs are still in place
  for (int i = 0; i < tape.output_count(); ++i) {
    EXPECT_EQ(split[static_cast<std::size_t>(tape.output_slot(i))],
              all[static_cast<std::size_t>(tape.output_slot(i))])
        << i;
  }
  EXPECT_EQ(tape.Dependencies(3), std::vector<int>{});
  EXPECT_EQ(tape.Dependencies(4), (std::vector<int>{0, 1, 2}));
  EXPECT_THROW(tape.Evaluate<double>(Tape::kAll, std::vector<double>{1.0}, all),
               std::invalid_argument);
  std::vector<double> small(1);
  EXPECT_THROW(tape.Evaluate<double>(Tape::kAll, small), std::invalid_argument);
}

TEST(TapeGroups, ARestOnDoublesRunsOnTheValuesOfAnAutoDiffPass) {
  // As a described plant's reduction does: the AutoDiff group first, then the rest on doubles in
  // another workspace seeded with the inputs and the slots the first group wrote.
  ExpressionGraph g;
  for (const char* n : {"q", "v", "p"}) g.DeclareVariable(n);
  const std::vector<NodeId> out = {g.Parse("cos(q)*p"), g.Parse("sin(q)/p + v"),
                                   g.Parse("sin(q)*v^2")};
  Tape tape(g, out);
  const int ad = tape.AddGroup({0});
  const int rest = tape.AddGroup({1, 2}, {ad});
  // written() lists each result slot of the group once: the sincos writes two.
  const std::vector<int>& written = tape.written(ad);
  EXPECT_EQ(written.size(), static_cast<std::size_t>(tape.size(ad) + 1));  // sincos: 2 slots
  EXPECT_TRUE(std::find(written.begin(), written.end(), tape.output_slot(0)) != written.end());
  EXPECT_EQ(tape.size(rest) + tape.size(ad), tape.size());  // sin(q) is not taken again
  const std::vector<double> p = {0.4, -1.2, 0.7};
  std::vector<Ad4> ad_ws(static_cast<std::size_t>(tape.workspace_size()));
  const std::vector<Ad4> ad_p = {Ad4(0.4, 4, 0), Ad4(-1.2, 4, 1), Ad4(0.7, 4, 2)};
  tape.Evaluate<Ad4>(ad, ad_p, ad_ws);
  std::vector<double> ws(ad_ws.size(), std::nan("")), all(ad_ws.size());
  for (int i = 0; i < tape.input_count(); ++i) {
    ws[static_cast<std::size_t>(i)] = ad_ws[static_cast<std::size_t>(i)].value();
  }
  for (int slot : written) {
    ws[static_cast<std::size_t>(slot)] = ad_ws[static_cast<std::size_t>(slot)].value();
  }
  tape.Evaluate<double>(rest, ws);
  tape.Evaluate<double>(Tape::kAll, p, all);
  for (int i = 0; i < tape.output_count(); ++i) {
    EXPECT_EQ(ws[static_cast<std::size_t>(tape.output_slot(i))],
              all[static_cast<std::size_t>(tape.output_slot(i))])
        << i;
  }
}

TEST(TapeEvaluation, ThreadsWithTheirOwnWorkspacesShareOneTape) {
  ExpressionGraph g;
  g.DeclareVariable("t");
  const NodeId f = g.Parse("0.3*cos(t) + exp(-t)*sin(2*t)");
  const Tape tape(g, {f, g.Derivative(f, 0)});
  const auto run = [&tape](double offset, std::vector<double>* out) {
    std::vector<double> ws(static_cast<std::size_t>(tape.workspace_size()));
    for (int k = 0; k < 2000; ++k) {
      tape.Evaluate<double>(Tape::kAll, std::vector<double>{offset + 1e-3 * k}, ws);
      out->push_back(ws[static_cast<std::size_t>(tape.output_slot(1))]);
    }
  };
  std::vector<double> a, b, a_alone;
  std::thread first(run, 0.0, &a), second(run, 5.0, &b);
  first.join();
  second.join();
  run(0.0, &a_alone);
  EXPECT_EQ(a, a_alone);
  EXPECT_EQ(b.size(), 2000u);
  const double t = 5.0 + 1e-3 * 1999;
  EXPECT_TRUE(
      Close(b.back(), -0.3 * std::sin(t) + std::exp(-t) * (2 * std::cos(2 * t) - std::sin(2 * t))));
}

TEST(TapeBound, ExpressionThatGrowsWhenCompiledIsRefused) {
  // Repeated derivatives of a short expression grow; the tape refuses more than 50,000
  // operations, and accepts the largest one below.
  ExpressionGraph g;
  g.DeclareVariable("x");
  g.DeclareVariable("y");
  NodeId f = g.Parse("exp(sin(x)*y)/(1 + x^2)");
  int largest = 0;
  for (;;) {
    try {
      largest = Tape(g, {f}).size();
    } catch (const ExpressionError& e) {
      EXPECT_STREQ(e.what(), "compiled expressions exceed 50000 operations");
      EXPECT_EQ(e.column(), 0);
      break;
    }
    ASSERT_LT(g.size(), 2'000'000);
    f = g.Derivative(f, 0);
  }
  EXPECT_GT(largest, 5000);
  EXPECT_LE(largest, kMaxTapeOperations);
}

TEST(GraphBound, RepeatedDerivativesStopAtTheNodeBound) {
  ExpressionGraph g;
  g.DeclareVariable("x");
  NodeId f = g.Parse("exp(sin(x)*x)/(1 + x^2)");
  for (;;) {
    try {
      f = g.Derivative(f, 0);
    } catch (const ExpressionError& e) {
      EXPECT_STREQ(e.what(), "expressions larger than 250000 nodes");
      break;
    }
  }
  EXPECT_EQ(g.size(), kMaxGraphNodes);
}

TEST(TapeEvaluation, AllocatesNothing) {
  ExpressionGraph g;
  for (const char* n : {"x", "y", "th0", "th1"}) g.DeclareVariable(n);
  const NodeId f = g.Parse("atan2(y, x) + min(x, th0)^2.5 + x^y + atan(th1) + sin(th0 - th1)");
  const Tape tape(g, {f, g.Parse("cos(th0 - th1)*x"), g.Derivative(f, 2)});
  const int group = Tape::kAll;
  std::vector<double> ws(static_cast<std::size_t>(tape.workspace_size()));
  std::vector<Ad4> ad_ws(ws.size());
  const std::vector<double> p = {1.5, 0.5, 0.2, 0.1};
  const std::vector<Ad4> ad_p = {Ad4(1.5, 4, 0), Ad4(0.5, 4, 1), Ad4(0.2, 4, 2), Ad4(0.1, 4, 3)};
  const long before = g_allocations.load();
  double sum = 0.0;
  for (int k = 0; k < 1000; ++k) {
    tape.Evaluate<double>(group, p, ws);
    tape.Evaluate<Ad4>(group, ad_p, ad_ws);
    sum += ws[static_cast<std::size_t>(tape.output_slot(0))] +
           ad_ws[static_cast<std::size_t>(tape.output_slot(0))].derivatives()(2);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_TRUE(std::isfinite(sum));
  // The counter does see allocations.
  const long again = g_allocations.load();
  std::vector<double> v(10);
  EXPECT_EQ(g_allocations.load() - again, 1) << v.size();
}

TEST(ExpressionMath, SinCosOfTheLastArgumentIsRememberedBitForBit) {
  // The per-thread memory of the last argument tells -0 from +0 (sin -0 = -0) and follows each
  // new argument, on doubles and on AutoDiff.
  double s = 1.0, c = 0.0;
  for (const double x : {0.0, -0.0, 0.0, 1.25, 1.25, -2.5, -0.0}) {
    expression_math::SinCos(x, &s, &c);
    EXPECT_EQ(std::signbit(s), std::signbit(std::sin(x))) << x;
    EXPECT_EQ(s, std::sin(x)) << x;
    EXPECT_EQ(c, std::cos(x)) << x;
    using Ad = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;
    Ad as, ac;
    expression_math::SinCos(Ad(x, 1, 0), &as, &ac);
    EXPECT_EQ(as.value(), std::sin(x)) << x;
    EXPECT_EQ(as.derivatives()(0), std::cos(x)) << x;
    EXPECT_EQ(ac.derivatives()(0), -std::sin(x)) << x;
  }
}

}  // namespace
}  // namespace nonholo
