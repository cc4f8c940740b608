// Plants: the generic reduction (5) equals the closed forms, Properties 3 and 3', kinematics.
#include "engine/plants/plant.h"

#include <gtest/gtest.h>

#include <random>

#include "engine/plants/wmr.h"
#include "engine/simulation/registry.h"

namespace nonholo {
namespace {

constexpr double kRoundOff = 1e-12;

/// Random states and random physical parameters, reproducibly.
class RandomStates : public ::testing::Test {
 protected:
  Vec RandomVec(int n, double scale) {
    Vec v(n);
    for (int i = 0; i < n; ++i) v(i) = scale * uniform_(rng_);
    return v;
  }
  WmrParameters RandomParameters() {
    std::uniform_real_distribution<double> pos(0.05, 5.0);
    WmrParameters p;
    p.m = pos(rng_);
    p.Ic = pos(rng_);
    p.d = pos(rng_);
    p.R = pos(rng_);
    p.L = pos(rng_);
    p.friction = {pos(rng_), pos(rng_), pos(rng_)};
    return p;
  }
  std::mt19937 rng_{20221206};
  std::uniform_real_distribution<double> uniform_{-1.0, 1.0};
};

/// Every plant in the registry passes these checks.
std::vector<std::unique_ptr<Plant>> RegistryPlants() {
  std::vector<std::unique_ptr<Plant>> plants;
  for (const std::string& type : PlantTypes()) {
    PlantConfig config;
    config.type = type;
    plants.push_back(MakePlant(config));
  }
  return plants;
}

TEST_F(RandomStates, GenericReductionEqualsWmrClosedForms) {
  for (int trial = 0; trial < 200; ++trial) {
    const WheeledMobileRobot robot(RandomParameters());
    const Vec q = RandomVec(3, 10.0), qdot = RandomVec(3, 5.0);
    const ReducedDynamics generic = GenericReduce(robot, q, qdot);
    const ReducedDynamics closed = robot.Reduce(q, qdot);
    EXPECT_LT((generic.Mbar - closed.Mbar).norm(), kRoundOff * (1 + closed.Mbar.norm()));
    EXPECT_LT((generic.Cbar - closed.Cbar).norm(), kRoundOff * (1 + closed.Cbar.norm()));
    EXPECT_LT((generic.Gbar - closed.Gbar).norm(), kRoundOff);
    EXPECT_LT((generic.Fbar - closed.Fbar).norm(), kRoundOff * (1 + closed.Fbar.norm()));
    EXPECT_LT((generic.Bbar - closed.Bbar).norm(), kRoundOff * (1 + closed.Bbar.norm()));
    EXPECT_LT((generic.S - closed.S).norm(), kRoundOff);
    const Mat bbar = robot.S(q).transpose() * robot.B(q);
    EXPECT_LT((robot.ReducedInputMatrix(q) - bbar).norm(), kRoundOff * (1 + bbar.norm()));
  }
}

TEST_F(RandomStates, ReducedInputSolverSolvesWithBbar) {
  for (int trial = 0; trial < 200; ++trial) {
    const WheeledMobileRobot robot(RandomParameters());
    const Vec q = RandomVec(3, 10.0), b = RandomVec(2, 5.0);
    const Mat bbar = robot.ReducedInputMatrix(q);
    // The compiled model's constant solver, and the general interface's default from Bbar(q).
    const Vec x = robot.model().ReducedInputSolver(q).Solve(VecT<2>(b));
    const Vec x_general = robot.Plant::ReducedInputSolver(q).Solve(b);
    const Vec bbar_x = bbar * x;
    EXPECT_LT((bbar_x - b).norm(), kRoundOff * (1 + b.norm()));
    EXPECT_EQ(x, x_general);  // the same arithmetic: 1 / det(Bbar) first
    EXPECT_EQ(x, SolveSmall(bbar, b));
  }
}

TEST_F(RandomStates, SmallSolverSolvesEverySize) {
  for (int n : {1, 2, 3, 6}) {
    for (int trial = 0; trial < 50; ++trial) {
      Mat a = 3.0 * Mat::Identity(n, n);
      for (int j = 0; j < n; ++j) a.col(j) += RandomVec(n, 1.0);
      const Vec b = RandomVec(n, 1.0);
      const Vec x = SmallSolver<kDynamic>(a).Solve(b);
      const Vec ax = a * x;
      EXPECT_LT((ax - b).norm(), kRoundOff) << "n = " << n;
      EXPECT_EQ(x, SolveSmall(a, b)) << "n = " << n;
    }
  }
}

TEST_F(RandomStates, WmrClosedFormsAreThePapers) {
  const WmrParameters p = RandomParameters();
  const WheeledMobileRobot robot(p);
  const Vec q = RandomVec(3, 10.0), qdot = RandomVec(3, 5.0);
  const ReducedDynamics red = robot.Reduce(q, qdot);
  EXPECT_DOUBLE_EQ(red.Mbar(0, 0), p.m);
  EXPECT_DOUBLE_EQ(red.Mbar(1, 1), p.Ic);
  EXPECT_DOUBLE_EQ(red.Mbar(0, 1), 0.0);
  EXPECT_DOUBLE_EQ(red.Cbar(0, 1), p.m * p.d * qdot(2));
  EXPECT_DOUBLE_EQ(red.Cbar(1, 0), -p.m * p.d * qdot(2));
  EXPECT_DOUBLE_EQ(red.Bbar(0, 0), 1.0 / p.R);
  EXPECT_DOUBLE_EQ(red.Bbar(1, 1), -p.L / p.R);
}

TEST_F(RandomStates, SkewSymmetryOfFullAndReducedDynamics) {
  for (const auto& plant : RegistryPlants()) {
    for (int trial = 0; trial < 200; ++trial) {
      const Vec q = RandomVec(plant->n(), 10.0), qdot = RandomVec(plant->n(), 5.0);
      const Mat N = plant->Mdot(q, qdot) - 2.0 * plant->C(q, qdot);  // Property 3
      EXPECT_LT((N + N.transpose()).norm(), kRoundOff) << plant->type();
      EXPECT_LT(Property3Residual(*plant, q, qdot), kRoundOff) << plant->type();  // 3'
    }
  }
}

TEST_F(RandomStates, TimeDerivativesMatchFiniteDifferences) {
  for (const auto& plant : RegistryPlants()) {
    for (int trial = 0; trial < 50; ++trial) {
      const Vec q = RandomVec(plant->n(), 10.0), qdot = RandomVec(plant->n(), 5.0);
      const double h = 1e-6;
      const Mat dM = (plant->M(q + h * qdot) - plant->M(q - h * qdot)) / (2 * h);
      const Mat dS = (plant->S(q + h * qdot) - plant->S(q - h * qdot)) / (2 * h);
      EXPECT_LT((dM - plant->Mdot(q, qdot)).norm(), 1e-7 * (1 + dM.norm()));
      EXPECT_LT((dS - plant->Sdot(q, qdot)).norm(), 1e-7 * (1 + dS.norm()));
    }
  }
}

TEST_F(RandomStates, KinematicsSpanTheNullSpaceOfTheConstraint) {
  for (const auto& plant : RegistryPlants()) {
    for (int trial = 0; trial < 100; ++trial) {
      const Vec q = RandomVec(plant->n(), 10.0), u = RandomVec(plant->r(), 5.0);
      const Mat S = plant->S(q);
      ASSERT_EQ(S.rows(), plant->n());
      ASSERT_EQ(S.cols(), plant->r());
      EXPECT_LT((plant->A(q) * S).norm(), kRoundOff);  // S^T A^T = 0 (3)
      const Vec qdot = S * u;
      EXPECT_LT((plant->InternalVelocity(S, qdot) - u).norm(), kRoundOff);  // (8)
      EXPECT_LT((GenericInternalVelocity(S, qdot) - u).norm(), kRoundOff);
    }
  }
}

// A declared pose moves as a unicycle: x' = speed cos(heading), y' = speed sin(heading),
// heading' = turn_rate, whatever the other velocities do.
TEST_F(RandomStates, DeclaredPoseMovesAsAUnicycle) {
  WheeledMobileRobot robot(WmrParameters{});
  ASSERT_TRUE(robot.pose().has_value());
  EXPECT_TRUE(robot.joints().empty());
  EXPECT_TRUE(robot.point_names().empty());
  EXPECT_TRUE(robot.domains().empty());
  for (const auto& plant : RegistryPlants()) {
    const auto pose = plant->pose();
    if (!pose) continue;
    for (int trial = 0; trial < 100; ++trial) {
      const Vec q = RandomVec(plant->n(), 10.0), u = RandomVec(plant->r(), 5.0);
      const Vec qdot = plant->S(q) * u;
      const double heading = q(pose->heading), speed = u(pose->speed);
      EXPECT_NEAR(qdot(pose->x), speed * std::cos(heading), kRoundOff);
      EXPECT_NEAR(qdot(pose->y), speed * std::sin(heading), kRoundOff);
      EXPECT_NEAR(qdot(pose->heading), u(pose->turn_rate), kRoundOff);
    }
  }
}

TEST_F(RandomStates, InertiaIsSymmetricPositiveDefinite) {
  for (const auto& plant : RegistryPlants()) {
    const Mat M = plant->M(RandomVec(plant->n(), 10.0));
    EXPECT_LT((M - M.transpose()).norm(), kRoundOff);
    EXPECT_EQ(M.llt().info(), Eigen::Success);
  }
}

}  // namespace
}  // namespace nonholo
