// The number formatter of messages: exact, and as short as exactness allows.
#include "engine/format.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace nonholo {
namespace {

TEST(FormatNumber, IntegersInFull) {
  EXPECT_EQ(FormatNumber(500000001), "500000001");
  EXPECT_EQ(FormatNumber(500000000), "500000000");
  EXPECT_EQ(FormatNumber(0), "0");
  EXPECT_EQ(FormatNumber(-3), "-3");
  EXPECT_EQ(FormatNumber(9007199254740991.0), "9007199254740991");
}

TEST(FormatNumber, OthersShortestThatReadsBack) {
  EXPECT_EQ(FormatNumber(0.0001), "0.0001");
  EXPECT_EQ(FormatNumber(1e-10), "1e-10");
  EXPECT_EQ(FormatNumber(1.5), "1.5");
  EXPECT_EQ(FormatNumber(0.1 + 0.2), "0.30000000000000004");
  EXPECT_EQ(FormatNumber(1e18), "1e+18");
  EXPECT_EQ(FormatNumber(1e308), "1e+308");
  EXPECT_EQ(FormatNumber(5e-324), "5e-324");
  EXPECT_EQ(FormatNumber(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(FormatNumber(std::nan("")), "nan");
  for (double v : {3.2e-7, 1.0 / 3.0, 2.5e300, -7.25e-5}) {
    EXPECT_EQ(std::stod(FormatNumber(v)), v) << FormatNumber(v);
  }
}

TEST(JoinNames, CommaSeparated) {
  EXPECT_EQ(JoinNames({"grid", "monte_carlo", "sobol"}), "grid, monte_carlo, sobol");
  EXPECT_EQ(JoinNames({"bobyqa"}), "bobyqa");
  EXPECT_EQ(JoinNames({}), "");
}

}  // namespace
}  // namespace nonholo
