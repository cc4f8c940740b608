// Expressions of plants described as data (engine/plants/expression.h, tape.h) from arbitrary
// bytes, with the variables x, y, th0 and x_dot declared: Parse, then the derivatives d/dx and
// d^2/dx dx_dot, then one tape of the three, evaluated on double and on AutoDiff with 2 partials.
// Properties: the only error is ExpressionError, whose column lies within the text (or is 0) and
// whose message says something; an accepted text has at most 2000 characters; the AutoDiff pass
// gives the double pass's values to the bit (the same instructions on the same values), and
// every output depends only on declared inputs.
#include <cmath>
#include <cstring>
#include <vector>

#include "engine/plants/expression.h"
#include "engine/plants/tape.h"
#include "tests/fuzz/fuzz_check.h"

namespace nonholo::fuzz {
namespace {

using Ad2 = Eigen::AutoDiffScalar<Eigen::Matrix<double, 2, 1>>;

void CheckError(const ExpressionError& e, std::size_t size) {
  Require(e.what()[0] != '\0', "an expression error says what is wrong");
  Require(e.column() >= 0 && static_cast<std::size_t>(e.column()) <= size + 1,
          "an expression error's column lies within the text or one past it");
}

/// Same value, or both NaN.
bool SameBits(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

void CheckTape(const ExpressionGraph& g, const std::vector<NodeId>& outputs) {
  const Tape tape(g, outputs);
  Require(tape.size() <= kMaxTapeOperations, "a tape keeps its operation bound");
  const std::vector<double> in = {0.7, -1.3, 2.1, 0.4};
  const std::vector<Ad2> ad_in = {Ad2(0.7, 2, 0), Ad2(-1.3), Ad2(2.1), Ad2(0.4, 2, 1)};
  std::vector<double> ws(static_cast<std::size_t>(tape.workspace_size()));
  std::vector<Ad2> ad_ws(ws.size());
  tape.Evaluate<double>(Tape::kAll, in, ws);
  tape.Evaluate<Ad2>(Tape::kAll, ad_in, ad_ws);
  for (int i = 0; i < tape.output_count(); ++i) {
    const auto s = static_cast<std::size_t>(tape.output_slot(i));
    Require(SameBits(ws[s], ad_ws[s].value()), "AutoDiff and double passes give the same values");
    for (int input : tape.Dependencies(i)) {
      Require(input >= 0 && input < g.variable_count(), "dependencies are declared inputs");
    }
  }
}

}  // namespace
}  // namespace nonholo::fuzz

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace nonholo;
  using fuzz::Require;
  const std::string_view text = fuzz::Text(data, size);
  ExpressionGraph g;
  for (const char* name : {"x", "y", "th0", "x_dot"}) g.DeclareVariable(name);
  try {
    const NodeId f = g.Parse(text);
    Require(size <= static_cast<std::size_t>(kMaxExpressionLength), "accepted texts are short");
    const NodeId fx = g.Derivative(f, 0);
    fuzz::CheckTape(g, {f, fx, g.Derivative(fx, 3)});
  } catch (const ExpressionError& e) {
    fuzz::CheckError(e, size);
  }
  return 0;
}
