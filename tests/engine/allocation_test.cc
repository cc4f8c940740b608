// The closed-loop right-hand side and the per-sample observer (observation and metric
// accumulators) allocate nothing on the heap, for the compiled loops and for the general one.
// This binary replaces the global operator new with a counting one (allocation_counter.h), so it
// is its own test module.
#include <gtest/gtest.h>

#include "engine/plants/described_plant.h"
#include "engine/simulation/closed_loop.h"
#include "engine/simulation/metrics.h"
#include "engine/simulation/registry.h"
#include "tests/engine/allocation_counter.h"
#include "tests/engine/carrier_plant.h"
#include "tests/engine/paper_scenario.h"

namespace nonholo {
namespace {

/// Runs check(loop, label) on the closed loop of every controller of the paper scenario, compiled
/// and through the general interfaces, and on the general loops of the carrier test plant (with
/// a reference coordinate integrated in the state and a velocity expression of t).
template <class Check>
void ForEveryLoop(Check&& check) {
  const Scenario s = PaperScenario();
  for (std::size_t i = 0; i < s.controllers.size(); ++i) {
    for (bool compiled : {true, false}) {
      VisitClosedLoop(s, i, compiled, [&](const auto& loop) {
        check(loop, s, ControllerType(s.controllers[i]) + (compiled ? " compiled" : " general"));
        return 0;
      });
    }
  }
  const Scenario carrier = testing::CarrierScenario();
  const PlantModels models = testing::CarrierModels();
  for (std::size_t i = 0; i < carrier.controllers.size(); ++i) {
    VisitGeneralLoop(carrier, i, models, MakeVelocityProfiles(carrier.reference, *models.plant),
                     [&](const auto& loop) {
                       check(loop, carrier, ControllerType(carrier.controllers[i]) + " carrier");
                       return 0;
                     });
  }
}

TEST(RightHandSide, AllocatesNothing) {
  ForEveryLoop([](const auto& loop, const Scenario& s, const std::string& label) {
    auto x = loop.InitialState(s.initial), dxdt = x;
    const long before = g_allocations.load();
    for (int k = 0; k < 1000; ++k) loop.Derivative(1e-3 * k, x.data(), dxdt.data());
    EXPECT_EQ(g_allocations.load() - before, 0) << label;
  });
}

/// Observing 1,000 grid samples of `loop` (every tenth recorded) into the metric accumulators
/// allocates nothing once the loop's vectors are sized.
template <class Loop>
void ExpectObserverAllocatesNothing(const Loop& loop, const Scenario& s, const std::string& label) {
  const auto x = loop.InitialState(s.initial);
  typename Loop::Sample sample;
  const int n = loop.plant().n(), r = loop.plant().r();
  SignalRecorder e_q(n, 1e-4, 0.05, 0), e_u(r, 1e-4, 0.05, 0), tau(r, 1e-4, 0.05, 0);
  LoopGridReference grid(loop, 1e-4);
  // Sizes the general loop's vectors.
  loop.template Observe<true>(0.0, x.data(), grid.At(0, x.data()), &sample);
  const long before = g_allocations.load();
  for (std::size_t k = 0; k < 1000; ++k) {
    const auto ref = grid.At(k, x.data());
    if (k % 10 == 0) {
      loop.template Observe<true>(1e-4 * k, x.data(), ref, &sample);
    } else {
      loop.template Observe<false>(1e-4 * k, x.data(), ref, &sample);
    }
    e_q.Add(sample.e_q);
    e_u.Add(sample.e_u);
    tau.Add(sample.control.tau);
  }
  EXPECT_EQ(g_allocations.load() - before, 0) << label;
  EXPECT_EQ(tau.size(), 1000u);
}

TEST(Observer, AllocatesNothing) {
  ForEveryLoop([](const auto& loop, const Scenario& s, const std::string& label) {
    ExpectObserverAllocatesNothing(loop, s, label);
  });
}

/// The robot of Section V written as a description (data/plants/wmr.json, by hand: the engine
/// reads no JSON).
PlantDescription RobotDescription() {
  PlantDescription d;
  d.name = "wmr";
  d.coordinates = {{"x", "m"}, {"y", "m"}, {"phi", "rad"}};
  d.velocities = {{"nu", "m/s"}, {"omega", "rad/s"}};
  d.inputs = {{"r", "N m"}, {"l", "N m"}};
  for (const auto& [name, value] :
       std::initializer_list<std::pair<const char*, double>>{{"m", 3.0},
                                                             {"Ic", 5.625},
                                                             {"d", 0.2},
                                                             {"R", 0.13},
                                                             {"L", 0.75},
                                                             {"cx", 0.05},
                                                             {"cy", 0.08},
                                                             {"cphi", 0.065}}) {
    d.parameters.push_back({name, value, "", std::nullopt, std::nullopt, ""});
  }
  d.nominal = {{"R", 0.15}, {"L", 0.6}};
  d.kinetic_energy =
      "0.5*m*(x_dot^2 + y_dot^2) + m*d*phi_dot*(x_dot*sin(phi) - y_dot*cos(phi)) + "
      "0.5*Ic*phi_dot^2";
  d.friction = {"cx*(x_dot + sin(x))", "cy*y_dot", "cphi*(phi_dot - sin(phi))"};
  d.input_matrix = {{"cos(phi)/R", "cos(phi)/R"}, {"sin(phi)/R", "sin(phi)/R"}, {"L/R", "-L/R"}};
  d.constraints = {{"-sin(phi)", "cos(phi)", "0"}};
  d.null_space = {{"cos(phi)", "0"}, {"sin(phi)", "0"}, {"0", "1"}};
  d.pose = DescribedPose{"x", "y", "phi", "nu", "omega"};
  return d;
}

TEST(RightHandSideAndObserver, AllocatesNothingOnADescribedPlant) {
  Scenario s = PaperScenario();
  s.plant.type = kDescribedPlantType;
  s.plant.model = DescribedModel::Compile(RobotDescription());
  s.plant.parameters = s.plant.model->TrueParameters();
  s.nominal.parameters = s.plant.model->NominalParameters();
  ASSERT_TRUE(Validate(s).empty());
  for (std::size_t i = 0; i < s.controllers.size(); ++i) {
    VisitClosedLoop(s, i, false, [&](const auto& loop) {
      auto x = loop.InitialState(s.initial), dxdt = x;
      loop.Derivative(0.0, x.data(), dxdt.data());  // sizes this thread's tape workspaces
      const long before = g_allocations.load();
      for (int k = 0; k < 1000; ++k) loop.Derivative(1e-3 * k, x.data(), dxdt.data());
      EXPECT_EQ(g_allocations.load() - before, 0) << ControllerType(s.controllers[i]);
      // The grid samples: each evaluates the controller (the double-stage law's reduction).
      ExpectObserverAllocatesNothing(loop, s, ControllerType(s.controllers[i]) + " described");
      return 0;
    });
  }
}

TEST(RightHandSide, CounterSeesAllocations) {
  const long before = g_allocations.load();
  std::vector<double> v(100);
  EXPECT_EQ(g_allocations.load() - before, 1) << v.size();  // the vector's buffer
}

}  // namespace
}  // namespace nonholo
