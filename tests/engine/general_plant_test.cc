// Both controllers on a plant other than the robot, through the general interfaces (SPEC 9.4):
// references sized by the plant and integrated in the state, the kinematic reference, the joints
// of the double-stage law, domain guards, the Mbar report and the point channels.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "engine/simulation/plant_reference.h"
#include "engine/simulation/registry.h"
#include "engine/simulation/simulation.h"
#include "tests/engine/carrier_plant.h"
#include "tests/engine/paper_scenario.h"

namespace nonholo {
namespace {

using testing::CarrierModels;
using testing::CarrierPlant;
using testing::CarrierScenario;

RunResult RunCarrier(const Scenario& s, std::size_t controller, const PlantModels& models) {
  return Simulate(s, controller, models, MakeVelocityProfiles(s.reference, *models.plant));
}

/// Column `name` of a series.
const std::vector<double>& Column(const Series& series, const std::string& name) {
  const auto it = std::find(series.names.begin(), series.names.end(), name);
  EXPECT_NE(it, series.names.end()) << name;
  return series.columns.at(static_cast<std::size_t>(it - series.names.begin()));
}

/// Whether some issue has this pointer and a message containing `text`.
bool HasIssue(const std::vector<ScenarioIssue>& issues, const std::string& pointer,
              const std::string& text) {
  return std::any_of(issues.begin(), issues.end(), [&](const ScenarioIssue& i) {
    return i.pointer == pointer && i.message.find(text) != std::string::npos;
  });
}

TEST(PlantReference, SampleIsSizedByThePlant) {
  const PlantModels models = CarrierModels();
  const Scenario s = CarrierScenario();
  const auto reference =
      MakePlantReference(s, *models.plant, MakeVelocityProfiles(s.reference, *models.plant));
  ASSERT_EQ(reference->state_size(), 1);  // th only: the circle gives x, y, phi
  std::array<double, 1> xr{};
  reference->InitialState(xr.data());
  EXPECT_EQ(xr[0], 0.2);
  const ReferenceSample r = reference->Evaluate(1.0, xr.data());
  EXPECT_EQ(r.q.size(), 4);
  EXPECT_EQ(r.qdot.size(), 4);
  EXPECT_EQ(r.u.size(), 3);
  EXPECT_EQ(r.udot.size(), 3);
  // The circle on the pose, the profile and its derivative by AutoDiff on w1.
  EXPECT_DOUBLE_EQ(r.q(0), 2.0 * std::sin(1.0));
  EXPECT_DOUBLE_EQ(r.u(0), 2.0);
  EXPECT_DOUBLE_EQ(r.u(2), 0.3 * std::cos(1.0));
  EXPECT_DOUBLE_EQ(r.udot(2), -0.3 * std::sin(1.0));
  EXPECT_DOUBLE_EQ(r.qdot(3), r.u(2));
}

TEST(PlantReference, RefusesAShapeOnAPlantWithoutAPose) {
  const PlantModels models = CarrierModels(/*with_pose=*/false);
  const Scenario s = CarrierScenario();
  EXPECT_THROW(
      MakePlantReference(s, *models.plant, MakeVelocityProfiles(s.reference, *models.plant)),
      std::invalid_argument);
  EXPECT_TRUE(HasIssue(Validate(s, *models.plant), "/reference/type", "declares none"));
}

/// q_d' = S(q_d) u_d(t) for the carrier's kinematic reference below, integrated separately.
struct KinematicRhs {
  void operator()(const std::array<double, 4>& q, std::array<double, 4>& dq, double t) const {
    const double v = 1.0, w = 0.5 * std::sin(t), w1 = 0.3 * std::cos(t);
    dq = {v * std::cos(q[2]), v * std::sin(q[2]), w, w1};
  }
};

Scenario KinematicScenario() {
  Scenario s = CarrierScenario();
  s.reference.type = "kinematic";
  s.reference.initial = {{"x", 2.0}, {"y", -1.0}, {"phi", 0.4}, {"th", 0.1}};
  s.reference.velocities = {{"v", "1"}, {"w", "0.5*sin(t)"}, {"w1", "0.3*cos(t)"}};
  return s;
}

// The kinematic reference is integrated as part of the closed-loop state (dopri5 at rtol 1e-8);
// its samples on the grid equal a separate integration of q_d' = S(q_d) u_d at rtol 1e-13.
TEST(PlantReference, KinematicReferenceInTheStateEqualsASeparateIntegration) {
  const Scenario s = KinematicScenario();
  EXPECT_TRUE(Validate(s, *CarrierModels().plant).empty());
  for (std::size_t controller : {0u, 1u}) {
    const RunResult run = RunCarrier(s, controller, CarrierModels());
    ASSERT_EQ(run.status, RunStatus::kSucceeded) << run.message;
    const auto& t = Column(run.series, "t");
    const std::array<const std::vector<double>*, 4> q_d = {
        &Column(run.series, "q_d.x"), &Column(run.series, "q_d.y"), &Column(run.series, "q_d.phi"),
        &Column(run.series, "q_d.th")};
    std::array<double, 4> q = {2.0, -1.0, 0.4, 0.1};
    double at = 0.0;
    namespace odeint = boost::numeric::odeint;
    for (std::size_t k = 0; k < t.size(); k += 100) {
      if (t[k] > at) {
        odeint::integrate_adaptive(
            odeint::make_controlled<odeint::runge_kutta_dopri5<std::array<double, 4>>>(1e-13,
                                                                                       1e-13),
            KinematicRhs{}, q, at, t[k], 1e-3);
        at = t[k];
      }
      for (std::size_t j = 0; j < 4; ++j) {
        EXPECT_NEAR((*q_d[j])[k], q[j], 1e-7) << "coordinate " << j << " at t = " << t[k];
      }
    }
    EXPECT_GT(at, 3.9);
  }
}

// A shape on the pose and an integrated joint coordinate: q_d.th = 0.2 + 0.3 sin t exactly.
TEST(PlantReference, IntegratedCoordinateFollowsItsVelocity) {
  const RunResult run = RunCarrier(CarrierScenario(), 0, CarrierModels());
  ASSERT_EQ(run.status, RunStatus::kSucceeded) << run.message;
  const auto& t = Column(run.series, "t");
  const auto& th_d = Column(run.series, "q_d.th");
  for (std::size_t k = 0; k < t.size(); k += 50) {
    EXPECT_NEAR(th_d[k], 0.2 + 0.3 * std::sin(t[k]), 1e-7) << "t = " << t[k];
  }
}

// The double-stage law feeds the joint back: u_c,w1 = w1_d + kj (th_d - th). Without the joint
// feedback the arm's initial error 0.2 would stay; with kj = 2 it decays by about e^-8 in 4 s.
TEST(DoubleStage, TracksAJoint) {
  Scenario s = CarrierScenario();
  const RunResult run = RunCarrier(s, 1, CarrierModels());
  ASSERT_EQ(run.status, RunStatus::kSucceeded) << run.message;
  const double e_th = Column(run.series, "e_q.th").back();
  EXPECT_LT(std::abs(e_th), 2e-3);
  EXPECT_NEAR(Column(run.series, "e_q.th").front(), -0.2, 1e-12);

  // A slower joint gain leaves more of the error: the gain is the one fed back.
  std::get<DoubleStageConfig>(s.controllers[1].params).kj = {0.5};
  const RunResult slow = RunCarrier(s, 1, CarrierModels());
  ASSERT_EQ(slow.status, RunStatus::kSucceeded) << slow.message;
  EXPECT_GT(std::abs(Column(slow.series, "e_q.th").back()), 10.0 * std::abs(e_th));
}

TEST(DoubleStage, RefusesAPlantWithoutAPose) {
  const PlantModels models = CarrierModels(/*with_pose=*/false);
  Scenario s = KinematicScenario();
  const auto issues = Validate(s, *models.plant);
  EXPECT_TRUE(
      HasIssue(issues, "/controllers/1/type",
               "controller 'double_stage' (Fierro-Lewis on the pose) needs a plant with a "
               "pose (x, y, heading; speed, turn_rate), and plant 'carrier' declares none"));
  EXPECT_FALSE(HasIssue(issues, "/controllers/0/type", ""));
  EXPECT_THROW(MakeController(s, 1, models), std::invalid_argument);
  // The single-stage law drives it.
  s.controllers.pop_back();
  EXPECT_EQ(RunCarrier(s, 0, models).status, RunStatus::kSucceeded);
}

TEST(DoubleStage, JointGainsHaveOnePerJoint) {
  Scenario s = CarrierScenario();
  std::get<DoubleStageConfig>(s.controllers[1].params).kj = {2.0, 3.0};
  EXPECT_TRUE(HasIssue(Validate(s, *CarrierModels().plant), "/controllers/1/kj",
                       "must have 1 entries (one gain per joint of the plant), got 2"));
}

// The arm's reference 0.2 + 0.3 sin t crosses 0.3 at t = asin(1/3) = 0.34 s; the arm, tracking
// it, leaves the domain |th| <= 0.3 soon after, and the run ends failed there.
TEST(Domain, LeavingItEndsTheRunFailed) {
  for (std::size_t controller : {0u, 1u}) {
    const RunResult run = RunCarrier(CarrierScenario(), controller, CarrierModels(true, 0.3));
    EXPECT_EQ(run.status, RunStatus::kFailed);
    EXPECT_EQ(run.reason, FailureReason::kDomain);
    EXPECT_EQ(ToString(run.reason), "domain");
    EXPECT_NE(run.message.find("left the domain 'arm': its value 0.3"), std::string::npos)
        << run.message;
    EXPECT_NE(run.message.find("exceeds the max 0.3 at t = "), std::string::npos) << run.message;
    EXPECT_GT(run.t_reached, 0.34);
    EXPECT_LT(run.t_reached, 1.5);
    // The samples up to the step that left the domain are kept.
    const auto& t = Column(run.series, "t");
    ASSERT_FALSE(t.empty());
    EXPECT_LE(t.back(), run.t_reached);
    EXPECT_GT(t.back(), 0.3);
  }
}

// Mbar = diag(m, I, J) = diag(3, 5, 0.5): eigenvalues 0.5 and 5, condition number 10.
TEST(Assumptions, MbarEigenvaluesAreThePlants) {
  const RunResult run = RunCarrier(CarrierScenario(), 0, CarrierModels());
  ASSERT_EQ(run.status, RunStatus::kSucceeded) << run.message;
  EXPECT_NEAR(run.assumptions.mbar_min_eigenvalue, 0.5, 1e-14);
  EXPECT_NEAR(run.assumptions.mbar_max_eigenvalue, 5.0, 1e-14);
  EXPECT_NEAR(run.assumptions.mbar_condition, 10.0, 1e-13);
  EXPECT_EQ(run.assumptions.r, 3);
  EXPECT_EQ(run.assumptions.bbar_rank, 3);
}

TEST(Assumptions, MbarEigenvaluesOfTheRobot) {
  const RunResult run = Simulate(PaperScenario(), 0);
  EXPECT_NEAR(run.assumptions.mbar_min_eigenvalue, 3.0, 1e-14);    // m
  EXPECT_NEAR(run.assumptions.mbar_max_eigenvalue, 5.625, 1e-14);  // Ic
  EXPECT_NEAR(run.assumptions.mbar_condition, 1.875, 1e-14);
}

TEST(Series, ChannelsAreThePlantsWithItsPoints) {
  const RunResult run = RunCarrier(CarrierScenario(), 0, CarrierModels());
  const Series& series = run.series;
  for (const std::string name : {"q.th", "q_d.th", "e_q.th", "u.w1", "e_u.w1", "tau.arm",
                                 "tau_d.th", "point.tip.x", "point.tip.y"}) {
    EXPECT_NE(std::find(series.names.begin(), series.names.end(), name), series.names.end())
        << name;
  }
  const auto unit = [&](const std::string& name) {
    return series.units[static_cast<std::size_t>(
        std::find(series.names.begin(), series.names.end(), name) - series.names.begin())];
  };
  EXPECT_EQ(unit("point.tip.x"), "m");
  EXPECT_EQ(unit("tau.arm"), "N m");
  EXPECT_EQ(unit("tau_d.th"), "N m");
  const auto &x = Column(series, "q.x"), &phi = Column(series, "q.phi"),
             &th = Column(series, "q.th"), &tip = Column(series, "point.tip.x");
  for (std::size_t k = 0; k < x.size(); k += 500) {
    EXPECT_DOUBLE_EQ(tip[k], x[k] + 0.4 * std::cos(th[k]) * std::cos(phi[k]));
  }
}

TEST(Validation, ReferenceNamesAgainstThePlant) {
  const PlantModels models = CarrierModels();
  Scenario s = CarrierScenario();
  s.reference.initial = {{"x", 1.0}, {"nope", 0.0}};
  s.reference.velocities = {{"v", "1"}, {"w1", "0.3*cos(t"}, {"zz", "0"}};
  const auto issues = Validate(s, *models.plant);
  EXPECT_TRUE(HasIssue(issues, "/reference/initial/x", "the pose's; the shape 'circle' gives it"));
  EXPECT_TRUE(HasIssue(issues, "/reference/initial/nope",
                       "unknown coordinate 'nope'; allowed: x, y, phi, th"));
  EXPECT_TRUE(HasIssue(issues, "/reference/velocities/v", "the pose's"));
  EXPECT_TRUE(HasIssue(issues, "/reference/velocities/w1", "at column"));
  EXPECT_TRUE(
      HasIssue(issues, "/reference/velocities/zz", "unknown velocity 'zz'; allowed: v, w, w1"));

  Scenario k = KinematicScenario();
  k.reference.initial.erase("th");
  k.reference.velocities.erase("w");
  const auto missing = Validate(k, *models.plant);
  EXPECT_TRUE(HasIssue(missing, "/reference/initial", "'th' is missing"));
  EXPECT_TRUE(HasIssue(missing, "/reference/velocities", "'w' is missing"));
}

// Unknown names of t are refused with the column of the name.
TEST(Validation, VelocityExpressionsAreOfTimeOnly) {
  const auto error = VelocityExpressionError("0.3*cos(x)");
  ASSERT_TRUE(error.has_value());
  EXPECT_NE(error->find("at column 9"), std::string::npos) << *error;
  EXPECT_FALSE(VelocityExpressionError("0.3*cos(2*pi*t)").has_value());
}

}  // namespace
}  // namespace nonholo
