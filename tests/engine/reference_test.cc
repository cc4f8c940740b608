// References: analytic derivatives agree with finite differences, and A(q_d) q_d' = 0 (9).
#include "engine/simulation/reference.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "engine/simulation/registry.h"
#include "engine/plants/wmr.h"

namespace nonholo {
namespace {

ReferenceConfig ConfigOf(const std::string& type) {
  ReferenceConfig c;
  c.type = type;
  c.center = {0.5, -0.3};
  c.start = {1.0, 2.0};
  c.heading = 2.5;
  c.speed = 0.8;
  c.period = 12.0;
  c.amplitude = 1.5;
  c.wavelength = 6.0;
  return c;
}

class EveryReference : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryReference, DerivativesMatchFiniteDifferences) {
  const auto ref = MakeReference(ConfigOf(GetParam()));
  EXPECT_EQ(ref->type(), GetParam());
  const double h = 1e-5;
  for (double t = 0.05; t < 30.0; t += 0.37) {
    const ReferenceSample a = ref->Evaluate(t - h), b = ref->Evaluate(t + h);
    const ReferenceSample r = ref->Evaluate(t);
    const Vec dq = (b.q - a.q) / (2 * h), du = (b.u - a.u) / (2 * h);
    EXPECT_LT((dq - r.qdot).norm(), 1e-7 * (1 + r.qdot.norm())) << "t = " << t;
    EXPECT_LT((du - r.udot).norm(), 1e-7 * (1 + r.udot.norm())) << "t = " << t;
  }
}

TEST_P(EveryReference, SatisfiesTheNonholonomicConstraint) {
  const auto ref = MakeReference(ConfigOf(GetParam()));
  const WheeledMobileRobot kinematics{WmrParameters{}};
  for (double t = 0.0; t < 30.0; t += 0.1) {
    const ReferenceSample r = ref->Evaluate(t);
    EXPECT_LT((kinematics.A(r.q) * r.qdot).norm(), 1e-12) << "t = " << t;
    EXPECT_LT((kinematics.S(r.q) * r.u - r.qdot).norm(), 1e-12) << "t = " << t;
  }
}

TEST_P(EveryReference, HeadingIsContinuous) {
  const auto ref = MakeReference(ConfigOf(GetParam()));
  double last = ref->Evaluate(0.0).q(2);
  for (double t = 1e-3; t < 40.0; t += 1e-3) {
    const double phi = ref->Evaluate(t).q(2);
    EXPECT_LT(std::abs(phi - last), 0.05) << "t = " << t;
    last = phi;
  }
}

/// The largest entry of |a - b| over q, q', u and u', relative to 1 + that entry of |b|.
double RelativeGap(const UnicycleSample& a, const UnicycleSample& b) {
  const auto gap = [](const auto& x, const auto& y) {
    return ((x - y).array().abs() / (1.0 + y.array().abs())).maxCoeff();
  };
  return std::max({gap(a.q, b.q), gap(a.qdot, b.qdot), gap(a.u, b.u), gap(a.udot, b.udot)});
}

TEST_P(EveryReference, OnTheGridEqualsItsValueAtTheGridTimesToRounding) {
  const auto ref = MakeReference(ConfigOf(GetParam()));
  const double dt = 1e-4;
  GridReference grid(*ref, dt);
  double worst = 0.0;
  for (std::size_t k = 0; k <= 200000; ++k) {  // 20 s at 10 kHz
    worst = std::max(worst, RelativeGap(grid.At(k), ref->Evaluate(static_cast<double>(k) * dt)));
  }
  // The phase is off by a few 1e-15 at most; the flat references' derivatives amplify that.
  EXPECT_LT(worst, 1e-13);
  // The points of a phase computed afresh, and any point out of order, are the same numbers.
  for (std::size_t k : {std::size_t{64}, std::size_t{7}, std::size_t{100001}}) {
    EXPECT_EQ(RelativeGap(grid.At(k), ref->Evaluate(static_cast<double>(k) * dt)), 0.0) << k;
  }
}

/// The planar shapes among the reference types ("kinematic" is tested on plants, in
/// general_plant_test.cc: it has no shape of its own).
std::vector<std::string> PlanarShapes() {
  std::vector<std::string> types = ReferenceTypes();
  std::erase_if(types, [](const std::string& t) { return !IsPlanarShape(t); });
  return types;
}

INSTANTIATE_TEST_SUITE_P(Registry, EveryReference, ::testing::ValuesIn(PlanarShapes()));

TEST(CircleReference, IsThePapers) {
  const CircleReference circle(0.0, 0.0, 2.0, 1.0);
  for (double t : {0.0, 0.7, 3.9}) {
    // The shape's own fixed-size sample (a copy into run-time sizes would leave the unused tail
    // of its storage unset, which GCC 12 reports as maybe uninitialized inside Eigen's norm).
    const UnicycleSample r = circle.Evaluate(t);
    EXPECT_DOUBLE_EQ(r.q(0), 2 * std::sin(t));
    EXPECT_DOUBLE_EQ(r.q(1), -2 * std::cos(t));
    EXPECT_DOUBLE_EQ(r.q(2), t);
    EXPECT_DOUBLE_EQ(r.u(0), 2.0);
    EXPECT_DOUBLE_EQ(r.u(1), 1.0);
    EXPECT_EQ(r.udot.norm(), 0.0);
  }
}

TEST(LineReference, KeepsItsHeadingAndSpeed) {
  const LineReference line(1.0, 2.0, 2.5, 0.8);
  const ReferenceSample r = line.Evaluate(3.0);
  EXPECT_NEAR(r.q(0), 1.0 + 2.4 * std::cos(2.5), 1e-14);
  EXPECT_NEAR(r.q(2), 2.5, 1e-14);
  EXPECT_NEAR(r.u(0), 0.8, 1e-14);
  EXPECT_NEAR(r.u(1), 0.0, 1e-14);
}

}  // namespace
}  // namespace nonholo
