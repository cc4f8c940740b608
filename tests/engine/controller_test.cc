// Controllers: the paper's hand check, and the same contract for every registered controller.
#include "engine/control/controller.h"

#include <gtest/gtest.h>

#include <cmath>
#include <type_traits>

#include "engine/simulation/closed_loop.h"
#include "engine/simulation/reference.h"
#include "engine/simulation/registry.h"
#include "tests/engine/paper_scenario.h"

namespace nonholo {
namespace {

/// The paper's q(0) and q'(0).
struct PaperInitialState {
  PaperInitialState() : q(3), qdot(3) {
    q << 2.5, -1.5, 0.5;
    qdot << 0.0, 0.0, 0.6;
  }
  Vec q, qdot;
};

TEST(SingleStage, HandCheckAtTimeZero) {
  const auto controller = MakeController(PaperScenario(), 0);
  ASSERT_EQ(controller->type(), "single_stage");
  const auto reference = MakeReference(ReferenceConfig{});
  ControlOutput out;
  const PaperInitialState x0;
  controller->Evaluate(0.0, Measurement{x0.q, x0.qdot}, reference->Evaluate(0.0),
                       controller->initial_state(), &out);
  EXPECT_NEAR(out.tau(0), -2.2800, 5e-5);
  EXPECT_NEAR(out.tau(1), 1.3429, 5e-5);
}

TEST(SingleStage, NominalInputMatrixUsesOnlyNominalValues) {
  Scenario s = PaperScenario();
  s.plant.R = 0.5;  // the true plant must not matter
  s.plant.L = 2.0;
  const auto controller = MakeController(s, 0);
  const PaperInitialState x0;
  const Measurement y{x0.q, x0.qdot};
  const Mat bhat = controller->NominalInputMatrix(y.q, y.qdot);
  EXPECT_DOUBLE_EQ(bhat(0, 0), 1.0 / 0.15);
  EXPECT_DOUBLE_EQ(bhat(1, 0), 0.6 / 0.15);
  EXPECT_DOUBLE_EQ(bhat(1, 1), -0.6 / 0.15);
}

TEST(DoubleStage, ExactKnowledgeUsesTheTruePlant) {
  Scenario s = PaperScenario();
  std::get<DoubleStageConfig>(s.controllers[1].params).knowledge = ModelKnowledge::kExact;
  const auto controller = MakeController(s, 1);
  const PaperInitialState x0;
  const Measurement y{x0.q, x0.qdot};
  EXPECT_DOUBLE_EQ(controller->NominalInputMatrix(y.q, y.qdot)(0, 0), 1.0 / 0.13);
}

TEST(DoubleStage, ZeroTrackingErrorGivesTheFeedforwardVelocity) {
  const auto controller = MakeController(PaperScenario(), 1);
  const auto reference = MakeReference(ReferenceConfig{});
  const ReferenceSample r = reference->Evaluate(1.3);
  ControlOutput out;
  controller->Evaluate(1.3, Measurement{r.q, r.qdot}, r, controller->initial_state(), &out);
  EXPECT_NEAR((out.diag - r.u).norm(), 0.0, 1e-12);  // v_c = u_d when e = 0
}

/// The contract of every controller in the registry.
class EveryController : public ::testing::TestWithParam<std::size_t> {};

TEST_P(EveryController, SizesFinitenessAndNoHiddenState) {
  const Scenario s = PaperScenario();
  const auto controller = MakeController(s, GetParam());
  const auto reference = MakeReference(s.reference);
  const Vec z = controller->initial_state();
  ASSERT_EQ(z.size(), controller->state_size());
  ASSERT_EQ(static_cast<int>(controller->state_names().size()), controller->state_size());
  const PaperInitialState x0;
  const Measurement y{x0.q, x0.qdot};
  ControlOutput first, second;
  for (double t : {0.0, 0.5, 2.0}) {
    controller->Evaluate(t, y, reference->Evaluate(t), z, &first);
    controller->Evaluate(t, y, reference->Evaluate(t), z, &second);
    ASSERT_EQ(first.tau.size(), 2);
    ASSERT_EQ(first.zdot.size(), controller->state_size());
    ASSERT_EQ(static_cast<std::size_t>(first.diag.size()), controller->diagnostic_names().size());
    EXPECT_TRUE(first.tau.allFinite());
    EXPECT_TRUE(first.zdot.allFinite());
    EXPECT_EQ(first.tau, second.tau);  // evaluating twice at one point: the same answer
    EXPECT_EQ(first.zdot, second.zdot);
    EXPECT_EQ(first.diag, second.diag);
  }
}

INSTANTIATE_TEST_SUITE_P(Registry, EveryController, ::testing::Values(0u, 1u));

// The metrics-only observation fills what the metrics read exactly as the full one does, for the
// compiled loop and the general one, at states away from the initial one.
TEST_P(EveryController, MetricObservationIsTheFullOnesErrorsAndTorque) {
  const Scenario s = PaperScenario();
  for (bool compiled : {true, false}) {
    VisitClosedLoop(s, GetParam(), compiled, [&](const auto& loop) {
      auto x = loop.InitialState(s.initial);
      typename std::decay_t<decltype(loop)>::Sample full, metrics_only;
      LoopGridReference grid(loop, 1e-3);
      for (std::size_t k = 0; k < 50; ++k) {
        const double t = 1e-3 * static_cast<double>(k);
        for (std::size_t i = 0; i < x.size(); ++i) x[i] += 1e-3 * std::sin(t + i);
        const auto ref = grid.At(k, x.data());
        loop.template Observe<true>(t, x.data(), ref, &full);
        loop.template Observe<false>(t, x.data(), ref, &metrics_only);
        EXPECT_EQ(metrics_only.e_q, full.e_q) << "k = " << k;
        EXPECT_EQ(metrics_only.e_u, full.e_u) << "k = " << k;
        EXPECT_EQ(metrics_only.control.tau, full.control.tau) << "k = " << k;
      }
      return 0;
    });
  }
}

TEST(Registry, PairingsOfControllersAndPlants) {
  for (const std::string& controller : ControllerTypes()) {
    EXPECT_TRUE(ControllerAcceptsPlant(controller, "wmr")) << controller;
    EXPECT_FALSE(ControllerAcceptsPlant(controller, "manipulator")) << controller;
  }
  EXPECT_FALSE(ControllerAcceptsPlant("pid", "wmr"));
  Scenario s = PaperScenario();
  s.plant.type = "manipulator";
  EXPECT_THROW(MakeController(s, 0), std::invalid_argument);
}

TEST(Registry, EveryControllerTypeIsInThePaperScenario) {
  const Scenario s = PaperScenario();
  ASSERT_EQ(ControllerTypes().size(), s.controllers.size());
  for (std::size_t i = 0; i < s.controllers.size(); ++i) {
    EXPECT_EQ(MakeController(s, i)->type(), ControllerTypes()[i]);
  }
}

}  // namespace
}  // namespace nonholo
