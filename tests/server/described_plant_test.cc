// Described plants (SPEC 9.2, 9.3, 9.6): the built-in descriptions loaded from data/plants through
// the codec, checked against closed forms derived by hand here, against the compiled robot, and by
// the physics every Euler-Lagrange plant obeys (energy balance, the full-order constrained
// dynamics with multipliers, exact tracking under feed-forward).

#include "engine/plants/described_plant.h"

#include <gtest/gtest.h>

#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <thread>

#include "engine/plants/plant_checks.h"
#include "engine/plants/wmr.h"
#include "engine/scenario/scenario_fields.h"
#include "engine/simulation/plant_reference.h"
#include "engine/simulation/registry.h"
#include "engine/simulation/simulation.h"
#include "server/json/plant_json.h"
#include "server/json/scenario_json.h"

namespace nonholo {
namespace {

namespace odeint = boost::numeric::odeint;
using State = std::vector<double>;

PlantDescription LoadDescription(const std::string& name) {
  std::ifstream in(std::string(NONHOLO_SOURCE_DIR) + "/data/plants/" + name + ".json");
  std::stringstream text;
  text << in.rdbuf();
  PlantDecodeResult result = DecodePlantDescription(nlohmann::json::parse(text.str()), "");
  EXPECT_TRUE(result.issues.empty()) << name;
  return result.description;
}

std::shared_ptr<const DescribedModel> Model(const std::string& name) {
  return LoadDescribedModel(LoadDescription(name));
}

/// The plant `name` with some parameters changed.
DescribedPlant WithParameters(const std::shared_ptr<const DescribedModel>& model,
                              const std::map<std::string, double>& values) {
  std::vector<double> p = model->TrueParameters();
  const auto& params = model->description().parameters;
  for (const auto& [name, value] : values) {
    bool found = false;
    for (std::size_t i = 0; i < params.size(); ++i) {
      if (params[i].name == name) {
        p[i] = value;
        found = true;
      }
    }
    EXPECT_TRUE(found) << name;
  }
  return DescribedPlant(model, p);
}

double Param(const DescribedModel& model, const std::string& name) {
  return FindParameter(model.description(), name)->value;
}

const char* const kBuiltIns[] = {"wmr", "tractor-trailer", "mobile-manipulator"};

/// A random state: q within +-1 (the trailer's hitch angle kept small), u within +-1.
struct RandomStates {
  std::mt19937_64 rng{7};
  std::uniform_real_distribution<double> unit{-1.0, 1.0};
  std::pair<Vec, Vec> Draw(const DescribedPlant& plant) {
    Vec q(plant.n()), u(plant.r());
    for (int i = 0; i < plant.n(); ++i) q(i) = unit(rng);
    for (int i = 0; i < plant.r(); ++i) u(i) = unit(rng);
    return {q, plant.S(q) * u};
  }
};

double MaxAbs(const Mat& X) { return X.size() ? X.cwiseAbs().maxCoeff() : 0.0; }

/// Integrates dx/dt = rhs(x, t) from 0 to t_end with dopri5 at tight tolerances, calling
/// observe(x, t) every 0.01 s.
template <class Rhs, class Observe>
void Integrate(Rhs rhs, State& x, double t_end, Observe observe) {
  odeint::integrate_const(
      odeint::make_dense_output(1e-12, 1e-12, odeint::runge_kutta_dopri5<State>()), rhs, x, 0.0,
      t_end, 0.01, observe);
}

TEST(DescribedPlant, BuiltInsPassTheLoadChecks) {
  for (const char* name : kBuiltIns) {
    SCOPED_TRACE(name);
    const auto model = Model(name);
    const PlantCheckReport report =
        CheckDescribedPlant(DescribedPlant::True(model), Vec::Zero(model->n()));
    for (const auto& issue : report.issues) ADD_FAILURE() << issue.message;
    EXPECT_EQ(report.q.size(), static_cast<std::size_t>(kCheckPoints + 1));
    EXPECT_GT(report.mbar_eigenvalue_min, 0.0);
    EXPECT_GT(report.tape_instructions, 0);
  }
}

TEST(DescribedPlant, StructureAtRandomStates) {
  RandomStates states;
  for (const char* name : kBuiltIns) {
    SCOPED_TRACE(name);
    const DescribedPlant plant = DescribedPlant::True(Model(name));
    for (int k = 0; k < 50; ++k) {
      const auto [q, qdot] = states.Draw(plant);
      const DescribedTerms t = plant.Terms(q, qdot);
      const Mat A = plant.A(q);
      EXPECT_LE(MaxAbs(A * t.S), 1e-14);
      EXPECT_LE(MaxAbs(t.M - t.M.transpose()), 1e-14 * MaxAbs(t.M));
      EXPECT_EQ(Eigen::LLT<Mat>(t.M).info(), Eigen::Success);
      const Mat N = t.Mdot - 2.0 * t.C;  // Property 3
      EXPECT_LE(MaxAbs(N + N.transpose()), 1e-12 * (1.0 + MaxAbs(t.Mdot)));
      const ReducedDynamics red = plant.Reduce(q, qdot);
      const Mat Nbar = ReducedInertiaDot<Plant>(plant, q, qdot) - 2.0 * red.Cbar;  // Property 3'
      EXPECT_LE(MaxAbs(Nbar + Nbar.transpose()), 1e-12 * (1.0 + MaxAbs(red.Cbar)));
      EXPECT_TRUE(red.Mbar.allFinite() && red.Cbar.allFinite() && red.Gbar.allFinite() &&
                  red.Fbar.allFinite() && red.Bbar.allFinite());
      // The generic reduction agrees with the one-pass Reduce().
      const ReducedDynamics generic = GenericReduce(plant, q, qdot);
      EXPECT_LE(MaxAbs(generic.Cbar - red.Cbar), 1e-13 * (1.0 + MaxAbs(red.Cbar)));
      EXPECT_LE(MaxAbs(generic.Mbar - red.Mbar), 1e-13 * MaxAbs(red.Mbar));
    }
  }
}

TEST(DescribedPlant, RobotAsADescriptionIsTheCompiledRobot) {
  const DescribedPlant described = DescribedPlant::True(Model("wmr"));
  const WheeledMobileRobot compiled(WmrParameters{});
  RandomStates states;
  for (int k = 0; k < 50; ++k) {
    const auto [q, qdot] = states.Draw(described);
    EXPECT_LE(MaxAbs(described.M(q) - compiled.M(q)), 1e-15);
    EXPECT_LE(MaxAbs(described.Mdot(q, qdot) - compiled.Mdot(q, qdot)), 1e-15);
    EXPECT_LE(MaxAbs(described.C(q, qdot) - compiled.C(q, qdot)), 1e-15);
    EXPECT_LE(MaxAbs(described.G(q) - compiled.G(q)), 0.0);
    EXPECT_LE(MaxAbs(described.F(q, qdot) - compiled.F(q, qdot)), 1e-16);
    EXPECT_LE(MaxAbs(described.B(q) - compiled.B(q)), 1e-14);
    EXPECT_LE(MaxAbs(described.A(q) - compiled.A(q)), 0.0);
    EXPECT_LE(MaxAbs(described.S(q) - compiled.S(q)), 0.0);
    EXPECT_LE(MaxAbs(described.Sdot(q, qdot) - compiled.Sdot(q, qdot)), 1e-16);
    const ReducedDynamics a = described.Reduce(q, qdot), b = compiled.Reduce(q, qdot);
    EXPECT_LE(MaxAbs(a.Mbar - b.Mbar), 1e-14);
    EXPECT_LE(MaxAbs(a.Cbar - b.Cbar), 1e-14);
    EXPECT_LE(MaxAbs(a.Fbar - b.Fbar), 1e-15);
    EXPECT_LE(MaxAbs(a.Bbar - b.Bbar), 1e-13);
  }
}

/// The robot's reduced model of SPEC section 1, by hand: Mbar = diag(m, Ic),
/// Cbar = [[0, m d w], [-m d w, 0]], Bbar = (1/R) [[1, 1], [L, -L]].
Mat RobotMbar(double m, double Ic) {
  Mat out(2, 2);
  out << m, 0.0, 0.0, Ic;
  return out;
}
Mat RobotCbar(double m, double d, double w) {
  Mat out(2, 2);
  out << 0.0, m * d * w, -m * d * w, 0.0;
  return out;
}
Mat RobotBbar(double R, double L) {
  Mat out(2, 2);
  out << 1.0, 1.0, L, -L;
  return out / R;
}

/// Evaluates robots of one model with different parameters (more of them than a thread keeps
/// workspaces for) and a copy, interleaved on the calling thread as the true plant and the
/// nominal model alternate in a run, and checks each against its own reduced model: a workspace
/// must not keep the parameters another plant left there.
void ExpectInterleavedPlantsKeepTheirParameters(
    const std::shared_ptr<const DescribedModel>& model) {
  struct Robot {
    DescribedPlant plant;
    double m, R;
  };
  std::vector<Robot> robots;
  for (int i = 0; i < 6; ++i) {
    const double m = 10.0 + 3.0 * i, R = 0.15 + 0.02 * i;
    robots.push_back({WithParameters(model, {{"m", m}, {"R", R}}), m, R});
  }
  robots.push_back(robots[1]);
  const double Ic = Param(*model, "Ic"), L = Param(*model, "L");
  RandomStates states;
  for (int k = 0; k < 10; ++k) {
    for (const Robot& robot : robots) {
      const auto [q, qdot] = states.Draw(robot.plant);
      const ReducedDynamics red = robot.plant.Reduce(q, qdot);  // AutoDiff, then double pass
      EXPECT_LE(MaxAbs(red.Mbar - RobotMbar(robot.m, Ic)), 1e-14) << "m = " << robot.m;
      EXPECT_LE(MaxAbs(red.Bbar - RobotBbar(robot.R, L)), 1e-13) << "R = " << robot.R;
      EXPECT_LE(MaxAbs(robot.plant.ReducedInputMatrix(q) - RobotBbar(robot.R, L)), 1e-13)
          << "R = " << robot.R;
    }
  }
}

TEST(DescribedPlant, InstancesOfOneModelKeepTheirParametersOnEachThread) {
  const auto model = Model("wmr");
  ExpectInterleavedPlantsKeepTheirParameters(model);
  // Worker threads (a study's samples) each have their own workspaces.
  std::thread worker([&] { ExpectInterleavedPlantsKeepTheirParameters(model); });
  ExpectInterleavedPlantsKeepTheirParameters(model);
  worker.join();
}

TEST(DescribedPlant, InternalVelocityIsTheGenericFormBitForBit) {
  // Random S and q' (any n x r S: the form does not need S(q)), so that every sum's order counts.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (const char* name : kBuiltIns) {
    const DescribedPlant plant = DescribedPlant::True(Model(name));
    for (int k = 0; k < 200; ++k) {
      Mat S(plant.n(), plant.r());
      Vec qdot(plant.n());
      for (Eigen::Index i = 0; i < S.size(); ++i) S.data()[i] = unit(rng);
      for (Eigen::Index i = 0; i < qdot.size(); ++i) qdot(i) = unit(rng);
      const Vec u = plant.InternalVelocity(S, qdot), generic = GenericInternalVelocity(S, qdot);
      ASSERT_EQ(u.size(), generic.size()) << name;
      for (Eigen::Index i = 0; i < u.size(); ++i) EXPECT_EQ(u(i), generic(i)) << name << " " << i;
    }
  }
}

TEST(DescribedPlant, TrailerWithTheHitchOnTheAxle) {
  // a = 0: the trailer adds m1 cos^2 psi + J sin^2 psi to the tractor's mass, psi = th0 - th1,
  // J = (I1 + m1 (L1 - c1)^2) / L1^2 (derived by hand from T with th1' = v sin psi / L1).
  const auto model = Model("tractor-trailer");
  const DescribedPlant plant = WithParameters(model, {{"c1", 0.3}});  // c1 != L1: J has both terms
  const double m = Param(*model, "m"), Ic = Param(*model, "Ic"), m1 = Param(*model, "m1");
  const double I1 = Param(*model, "I1"), L1 = Param(*model, "L1"), c1 = 0.3;
  const double J = (I1 + m1 * (L1 - c1) * (L1 - c1)) / (L1 * L1);
  RandomStates states;
  for (int k = 0; k < 20; ++k) {
    const auto [q, qdot] = states.Draw(plant);
    const double psi = q(2) - q(3);
    Mat expected(2, 2);
    expected << m + m1 * std::cos(psi) * std::cos(psi) + J * std::sin(psi) * std::sin(psi), 0.0,
        0.0, Ic;
    const ReducedDynamics red = plant.Reduce(q, qdot);
    EXPECT_LE(MaxAbs(red.Mbar - expected), 1e-13);
    EXPECT_LE(MaxAbs(red.Bbar - RobotBbar(Param(*model, "R"), Param(*model, "L"))), 1e-13);
  }
}

TEST(DescribedPlant, TrailerOnACircleSettlesAtTheSteadyHitchAngle) {
  // a = 0, u = (rho w, w): psi' = w - rho w sin(psi) / L1 settles at psi = asin(L1 / rho).
  const DescribedPlant plant = DescribedPlant::True(Model("tractor-trailer"));
  const double rho = 2.0, w = 1.0, L1 = 0.5;
  Vec u(2);
  u << rho * w, w;
  State x = {0.0, -rho, 0.0, 0.0};
  Integrate(
      [&](const State& s, State& dxdt, double) {
        const Vec qd = plant.S(Eigen::Map<const Eigen::VectorXd>(s.data(), 4)) * u;
        for (int i = 0; i < 4; ++i) dxdt[static_cast<std::size_t>(i)] = qd(i);
      },
      x, 20.0, [](const State&, double) {});
  EXPECT_NEAR(x[2] - x[3], std::asin(L1 / rho), 1e-9);
}

TEST(DescribedPlant, MasslessTrailerIsTheRobot) {
  const auto model = Model("tractor-trailer");
  const DescribedPlant plant = WithParameters(model, {{"m1", 0.0}, {"I1", 0.0}, {"a", 0.1}});
  RandomStates states;
  for (int k = 0; k < 20; ++k) {
    const auto [q, qdot] = states.Draw(plant);
    const ReducedDynamics red = plant.Reduce(q, qdot);
    const double w = qdot(2);
    EXPECT_LE(MaxAbs(red.Mbar - RobotMbar(Param(*model, "m"), Param(*model, "Ic"))), 1e-14);
    EXPECT_LE(MaxAbs(red.Cbar - RobotCbar(Param(*model, "m"), Param(*model, "d"), w)), 1e-14);
  }
}

TEST(DescribedPlant, ManipulatorWithAMasslessArmHasTheRobotsBase) {
  // With m1 = m2 = 0 the base block is the robot's reduced model with d = -db and
  // Ic = Ib + mb db^2 (T = 1/2 mb |p_b'|^2 + 1/2 Ib phi'^2 expanded about the axle).
  const auto model = Model("mobile-manipulator");
  const DescribedPlant plant = WithParameters(model, {{"m1", 0.0}, {"m2", 0.0}});
  const double mb = Param(*model, "mb"), db = Param(*model, "db"), Ib = Param(*model, "Ib");
  RandomStates states;
  for (int k = 0; k < 20; ++k) {
    const auto [q, qdot] = states.Draw(plant);
    const ReducedDynamics red = plant.Reduce(q, qdot);
    EXPECT_LE(MaxAbs(red.Mbar.topLeftCorner(2, 2) - RobotMbar(mb, Ib + mb * db * db)), 1e-13);
    EXPECT_LE(MaxAbs(red.Cbar.topLeftCorner(2, 2) - RobotCbar(mb, -db, qdot(2))), 1e-13);
    EXPECT_LE(
        MaxAbs(red.Bbar.topLeftCorner(2, 2) - RobotBbar(Param(*model, "R"), Param(*model, "L"))),
        1e-13);
    EXPECT_LE(MaxAbs(red.Mbar.bottomRows(2)), 0.0);  // the massless arm adds nothing
  }
}

TEST(DescribedPlant, ManipulatorWithTheBaseHeldStillIsTheTwoLinkArm) {
  // The textbook two-link arm in a vertical plane (Spong, Robot Modeling and Control, 7.3):
  // M11 = m1 lc1^2 + m2 (l1^2 + lc2^2 + 2 l1 lc2 c2) + J1 + J2, M12 = m2 (lc2^2 + l1 lc2 c2) + J2,
  // M22 = m2 lc2^2 + J2; h = -m2 l1 lc2 s2, C = [[h q2', h (q1' + q2')], [-h q1', 0]];
  // G = [(m1 lc1 + m2 l1) g c1 + m2 lc2 g c12, m2 lc2 g c12].
  const auto model = Model("mobile-manipulator");
  const DescribedPlant plant = DescribedPlant::True(model);
  const double m1 = Param(*model, "m1"), m2 = Param(*model, "m2"), l1 = Param(*model, "l1");
  const double l2 = Param(*model, "l2"), lc1 = Param(*model, "lc1"), lc2 = Param(*model, "lc2");
  const double g = Param(*model, "g");
  const double J1 = m1 * l1 * l1 / 12.0, J2 = m2 * l2 * l2 / 12.0;
  RandomStates states;
  for (int k = 0; k < 20; ++k) {
    auto [q, qdot] = states.Draw(plant);
    Vec u = Vec::Zero(4);
    u(2) = states.unit(states.rng);
    u(3) = states.unit(states.rng);
    qdot = plant.S(q) * u;
    const double c1 = std::cos(q(3)), c2 = std::cos(q(4)), s2 = std::sin(q(4));
    const double c12 = std::cos(q(3) + q(4));
    Mat M(2, 2), C(2, 2);
    M << m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2 * l1 * lc2 * c2) + J1 + J2,
        m2 * (lc2 * lc2 + l1 * lc2 * c2) + J2, m2 * (lc2 * lc2 + l1 * lc2 * c2) + J2,
        m2 * lc2 * lc2 + J2;
    const double h = -m2 * l1 * lc2 * s2;
    C << h * u(3), h * (u(2) + u(3)), -h * u(2), 0.0;
    Vec G(2);
    G << (m1 * lc1 + m2 * l1) * g * c1 + m2 * lc2 * g * c12, m2 * lc2 * g * c12;
    const ReducedDynamics red = plant.Reduce(q, qdot);
    EXPECT_LE(MaxAbs(red.Mbar.bottomRightCorner(2, 2) - M), 1e-13);
    EXPECT_LE(MaxAbs(red.Cbar.bottomRightCorner(2, 2) - C), 1e-13);
    EXPECT_LE(MaxAbs(red.Gbar.tail(2) - G), 1e-12);
  }
}

/// Smooth open-loop torques and a disturbance for the physics tests.
Vec Torque(int r, double t) {
  Vec tau(r);
  for (int i = 0; i < r; ++i)
    tau(i) = 0.4 * std::sin(1.3 * t + i) + 0.1 * std::cos(0.7 * t * (i + 1));
  return tau;
}
Vec Disturbance(int n, double t) {
  Vec d(n);
  for (int i = 0; i < n; ++i) d(i) = 0.05 * (i + 1) * std::sin(0.9 * t + 0.5 * i);
  return d;
}

/// An initial state of the physics tests: q near zero (the trailer straight), u moving.
std::pair<Vec, Vec> InitialState(const DescribedPlant& plant) {
  Vec q = Vec::Zero(plant.n()), u(plant.r());
  for (int i = 0; i < plant.n(); ++i) q(i) = 0.1 * (i + 1);
  for (int i = 0; i < plant.r(); ++i) u(i) = 0.3 - 0.1 * i;
  return {q, u};
}

TEST(DescribedPlant, EnergyBalanceOpenLoop) {
  // H = 1/2 u^T Mbar u + V changes by the work of the inputs, friction and the disturbance:
  // H(t) - H(0) = integral of u^T (Bbar tau - Fbar + S^T tau_d) dt (Property 3' makes the rest
  // vanish). The work is integrated as an extra state.
  for (const char* name : kBuiltIns) {
    SCOPED_TRACE(name);
    const DescribedPlant plant = DescribedPlant::True(Model(name));
    const int n = plant.n(), r = plant.r();
    const auto energy = [&](const Vec& q, const Vec& u) {
      return 0.5 * u.dot(plant.Reduce(q, plant.S(q) * u).Mbar * u) + plant.Potential(q);
    };
    const auto rhs = [&](const State& x, State& dxdt, double t) {
      const Vec q = Eigen::Map<const Eigen::VectorXd>(x.data(), n);
      const Vec u = Eigen::Map<const Eigen::VectorXd>(x.data() + n, r);
      const ReducedDynamics red = plant.Reduce(q, plant.S(q) * u);
      const Vec f = red.Bbar * Torque(r, t) - red.Fbar + red.S.transpose() * Disturbance(n, t);
      const Vec ud = red.Mbar.ldlt().solve(f - red.Cbar * u - red.Gbar);
      const Vec qd = red.S * u;
      for (int i = 0; i < n; ++i) dxdt[static_cast<std::size_t>(i)] = qd(i);
      for (int i = 0; i < r; ++i) dxdt[static_cast<std::size_t>(n + i)] = ud(i);
      dxdt[static_cast<std::size_t>(n + r)] = u.dot(f);
    };
    const auto [q0, u0] = InitialState(plant);
    State x(static_cast<std::size_t>(n + r + 1), 0.0);
    for (int i = 0; i < n; ++i) x[static_cast<std::size_t>(i)] = q0(i);
    for (int i = 0; i < r; ++i) x[static_cast<std::size_t>(n + i)] = u0(i);
    odeint::integrate_adaptive(
        odeint::make_controlled(1e-12, 1e-12, odeint::runge_kutta_dopri5<State>()), rhs, x, 0.0,
        3.0, 1e-3);
    const Vec q = Eigen::Map<const Eigen::VectorXd>(x.data(), n);
    const Vec u = Eigen::Map<const Eigen::VectorXd>(x.data() + n, r);
    const double dH = energy(q, u) - energy(q0, u0), work = x.back();
    EXPECT_LE(std::abs(dH - work), 1e-7 * std::max(std::abs(dH), std::abs(work)))
        << "dH " << dH << " work " << work;
    EXPECT_GT(std::abs(work), 1e-3);  // the balance is not trivially 0 = 0
  }
}

TEST(DescribedPlant, FullOrderDynamicsWithMultipliersAgreeWithTheReducedOnes) {
  // (1) integrated in q, q' with lambda = (A M^-1 A^T)^-1 (A M^-1 (C q' + G + F - B tau - tau_d)
  // - A' q'), which keeps A q'' + A' q' = 0, against the reduced dynamics (5) in q, u.
  for (const char* name : kBuiltIns) {
    SCOPED_TRACE(name);
    const DescribedPlant plant = DescribedPlant::True(Model(name));
    const int n = plant.n(), r = plant.r();
    const auto full = [&](const State& x, State& dxdt, double t) {
      const Vec q = Eigen::Map<const Eigen::VectorXd>(x.data(), n);
      const Vec qd = Eigen::Map<const Eigen::VectorXd>(x.data() + n, n);
      const DescribedTerms tm = plant.Terms(q, qd);
      const Mat A = plant.A(q);
      const Eigen::LDLT<Mat> M(tm.M);
      const Vec free = tm.B * Torque(r, t) + Disturbance(n, t) - tm.C * qd - tm.G - tm.F;
      const Mat MinvAt = M.solve(Mat(A.transpose()));
      const Vec lambda = (A * MinvAt).ldlt().solve(-A * M.solve(free) - plant.Adot(q, qd) * qd);
      const Vec qdd = M.solve(free + A.transpose() * lambda);
      for (int i = 0; i < n; ++i) {
        dxdt[static_cast<std::size_t>(i)] = qd(i);
        dxdt[static_cast<std::size_t>(n + i)] = qdd(i);
      }
    };
    const auto reduced = [&](const State& x, State& dxdt, double t) {
      const Vec q = Eigen::Map<const Eigen::VectorXd>(x.data(), n);
      const Vec u = Eigen::Map<const Eigen::VectorXd>(x.data() + n, r);
      const ReducedDynamics red = plant.Reduce(q, plant.S(q) * u);
      const Vec f = red.Bbar * Torque(r, t) - red.Fbar + red.S.transpose() * Disturbance(n, t);
      const Vec ud = red.Mbar.ldlt().solve(f - red.Cbar * u - red.Gbar);
      const Vec qd = red.S * u;
      for (int i = 0; i < n; ++i) dxdt[static_cast<std::size_t>(i)] = qd(i);
      for (int i = 0; i < r; ++i) dxdt[static_cast<std::size_t>(n + i)] = ud(i);
    };
    const auto [q0, u0] = InitialState(plant);
    const Vec qd0 = plant.S(q0) * u0;
    State xf(static_cast<std::size_t>(2 * n)), xr(static_cast<std::size_t>(n + r));
    for (int i = 0; i < n; ++i) {
      xf[static_cast<std::size_t>(i)] = xr[static_cast<std::size_t>(i)] = q0(i);
      xf[static_cast<std::size_t>(n + i)] = qd0(i);
    }
    for (int i = 0; i < r; ++i) xr[static_cast<std::size_t>(n + i)] = u0(i);
    std::vector<State> samples_full, samples_reduced;
    Integrate(full, xf, 3.0, [&](const State& x, double) { samples_full.push_back(x); });
    Integrate(reduced, xr, 3.0, [&](const State& x, double) { samples_reduced.push_back(x); });
    ASSERT_EQ(samples_full.size(), samples_reduced.size());
    double worst = 0.0;
    for (std::size_t k = 0; k < samples_full.size(); ++k) {
      for (int i = 0; i < n; ++i) {
        worst = std::max(worst, std::abs(samples_full[k][static_cast<std::size_t>(i)] -
                                         samples_reduced[k][static_cast<std::size_t>(i)]));
      }
    }
    EXPECT_LE(worst, 1e-7);
    // The runs moved: the comparison is not of two resting states.
    EXPECT_GT(std::abs(samples_full.back()[0] - q0(0)), 0.1);
  }
}

TEST(DescribedPlant, FeedForwardTracksTheReferenceExactly) {
  // The engine's kinematic reference (MakePlantReference, as the closed loop gets it): u_d(t)
  // smooth expressions of t, q_d' = S(q_d) u_d integrated from q_d(0) in the state; tau_ff =
  // Bbar^-1 (Mbar u_d' + Cbar u_d + Gbar + Fbar) at the reference's sample makes the plant
  // started on the reference stay on it.
  for (const char* name : kBuiltIns) {
    SCOPED_TRACE(name);
    const DescribedPlant plant = DescribedPlant::True(Model(name));
    const int n = plant.n(), r = plant.r();
    // The base drives on (a towed trailer is stable); a joint swings about its coordinate's
    // start, which hangs the arm below the shoulder: open loop, gravity's unstable equilibrium
    // above it would amplify round-off by e^(4 s * 3.8/s).
    std::vector<bool> joint(static_cast<std::size_t>(r), false);
    for (const Joint& j : plant.joints()) joint[static_cast<std::size_t>(j.velocity)] = true;
    auto [q0, u0] = InitialState(plant);
    for (const Joint& j : plant.joints()) q0(j.coordinate) -= 1.7;  // th1 = 0.4 - 1.7: hanging
    Scenario s;
    s.reference.type = "kinematic";
    s.initial.q.assign(q0.data(), q0.data() + n);
    const std::vector<std::string> velocities = plant.velocity_names();
    for (int i = 0; i < r; ++i) {
      const std::string phase = "t + " + std::to_string(i);
      s.reference.velocities[velocities[static_cast<std::size_t>(i)]] =
          joint[static_cast<std::size_t>(i)] ? "0.3*cos(" + phase + ")"
                                             : "0.5 + 0.3*sin(" + phase + ")";
    }
    const std::unique_ptr<PlantReference> reference =
        MakePlantReference(s, plant, MakeVelocityProfiles(s.reference, plant));
    ASSERT_EQ(reference->state_size(), n);  // kinematic: every coordinate integrated
    // x = [q, u, the reference's integrated q_d].
    const auto rhs = [&](const State& x, State& dxdt, double t) {
      const Vec q = Eigen::Map<const Eigen::VectorXd>(x.data(), n);
      const Vec u = Eigen::Map<const Eigen::VectorXd>(x.data() + n, r);
      const ReferenceSample ref = reference->Evaluate(t, x.data() + n + r);
      const ReducedDynamics at_ref = plant.Reduce(ref.q, ref.qdot);
      const Vec tau = at_ref.Bbar.partialPivLu().solve(
          at_ref.Mbar * ref.udot + at_ref.Cbar * ref.u + at_ref.Gbar + at_ref.Fbar);
      const ReducedDynamics red = plant.Reduce(q, plant.S(q) * u);
      const Vec udot = red.Mbar.ldlt().solve(red.Bbar * tau - red.Cbar * u - red.Gbar - red.Fbar);
      const Vec qd = red.S * u;
      for (int i = 0; i < n; ++i) dxdt[static_cast<std::size_t>(i)] = qd(i);
      for (int i = 0; i < r; ++i) dxdt[static_cast<std::size_t>(n + i)] = udot(i);
      reference->Derivative(ref, dxdt.data() + n + r);
    };
    State x(static_cast<std::size_t>(2 * n + r));
    reference->InitialState(x.data() + n + r);
    const ReferenceSample start = reference->Evaluate(0.0, x.data() + n + r);
    for (int i = 0; i < n; ++i) x[static_cast<std::size_t>(i)] = start.q(i);
    for (int i = 0; i < r; ++i) x[static_cast<std::size_t>(n + i)] = start.u(i);
    double worst = 0.0, moved = 0.0;
    Integrate(rhs, x, 4.0, [&](const State& xs, double t) {
      const ReferenceSample ref = reference->Evaluate(t, xs.data() + n + r);
      for (int i = 0; i < n; ++i) {
        worst = std::max(worst, std::abs(xs[static_cast<std::size_t>(i)] - ref.q(i)));
        moved = std::max(moved, std::abs(ref.q(i) - q0(i)));
      }
    });
    EXPECT_LT(worst, 1e-6);
    EXPECT_GT(moved, 0.5);  // the reference moved: not a resting state tracked
  }
}

nlohmann::json PaperPreset() {
  std::ifstream in(std::string(NONHOLO_SOURCE_DIR) + "/data/presets/paper-cdc2022.json");
  std::stringstream text;
  text << in.rdbuf();
  return nlohmann::json::parse(text.str());
}

const PresetFiles kPlants(std::string(NONHOLO_SOURCE_DIR) + "/data/plants");

/// The paper preset with the robot written as a description.
nlohmann::json DescribedPaperPreset() {
  nlohmann::json doc = PaperPreset();
  doc["plant"] = {{"type", "described"}, {"model", "wmr"}};
  doc.erase("nominal");  // the description's nominal: R = 0.15, L = 0.6, the rest true
  return doc;
}

TEST(DescribedPlant, PaperPresetOnTheDescribedRobotGivesTheCompiledRobotsNumbers) {
  const DecodeResult compiled = DecodeScenario(PaperPreset(), kPlants);
  const DecodeResult described = DecodeScenario(DescribedPaperPreset(), kPlants);
  ASSERT_TRUE(compiled.issues.empty());
  ASSERT_TRUE(described.issues.empty())
      << described.issues[0].pointer << ": " << described.issues[0].message;
  RunOptions options;
  options.record_series = false;
  for (std::size_t i = 0; i < compiled.scenario.controllers.size(); ++i) {
    SCOPED_TRACE(ControllerType(compiled.scenario.controllers[i]));
    const RunResult a = Simulate(compiled.scenario, i, options);
    const RunResult b = Simulate(described.scenario, i, options);
    ASSERT_EQ(b.status, RunStatus::kSucceeded) << b.message;
    const auto near = [](double x, double y) { return std::abs(x - y) <= 1e-9 * std::abs(x); };
    for (const auto& [x, y] : {std::pair{a.metrics.e_q.table_norm, b.metrics.e_q.table_norm},
                               std::pair{a.metrics.e_u.table_norm, b.metrics.e_u.table_norm},
                               std::pair{a.metrics.tau.table_norm, b.metrics.tau.table_norm},
                               std::pair{a.metrics.e_q.l2, b.metrics.e_q.l2},
                               std::pair{a.metrics.e_u.max, b.metrics.e_u.max},
                               std::pair{a.metrics.effort, b.metrics.effort}}) {
      EXPECT_TRUE(near(x, y)) << x << " vs " << y;
    }
  }
}

TEST(DescribedPlant, TheResolvedScenarioHoldsTheWholeDescription) {
  nlohmann::json doc = DescribedPaperPreset();
  doc["plant"]["parameters"] = {{"m", 3.5}};
  doc["nominal"] = {{"parameters", {{"R", 0.14}}}};
  const DecodeResult decoded = DecodeScenario(doc, kPlants);
  ASSERT_TRUE(decoded.issues.empty()) << decoded.issues[0].message;
  const nlohmann::json resolved = EncodeScenario(decoded.scenario);
  EXPECT_TRUE(resolved["plant"]["model"].is_object());
  EXPECT_EQ(resolved["plant"]["parameters"]["m"], 3.5);
  EXPECT_EQ(resolved["plant"]["parameters"]["R"], 0.13);
  EXPECT_EQ(resolved["nominal"]["parameters"]["R"], 0.14);
  EXPECT_EQ(resolved["nominal"]["parameters"]["L"], 0.6);  // the description's nominal
  EXPECT_EQ(resolved["nominal"]["parameters"]["m"], 3.5);  // the rest: the true values
  // It decodes without the plants directory and gives itself back.
  const DecodeResult again = DecodeScenario(resolved, PresetFiles("/nonexistent"));
  ASSERT_TRUE(again.issues.empty()) << again.issues[0].message;
  EXPECT_EQ(EncodeScenario(again.scenario), resolved);
}

TEST(DescribedPlant, ParametersAreNumericFieldsOfTheScenario) {
  Scenario s = DecodeScenario(DescribedPaperPreset(), kPlants).scenario;
  ASSERT_TRUE(s.plant.model);
  EXPECT_EQ(GetNumericField(s, "/nominal/parameters/R"), 0.15);
  SetNumericField(s, "/plant/parameters/m", 4.0);
  EXPECT_EQ(s.plant.parameters[0], 4.0);
  EXPECT_EQ(EncodeScenario(s)["plant"]["parameters"]["m"], 4.0);
  EXPECT_EQ(FindNumericLeaf(s, "/plant/parameters/m").unit, "kg");
  EXPECT_NE(FindNumericLeaf(s, "/plant/m").error.find("/plant/parameters/NAME, NAME one of: m, Ic"),
            std::string::npos);
  EXPECT_NE(FindNumericLeaf(s, "/plant/parameters/mass").error.find("names no parameter"),
            std::string::npos);
  bool listed = false;
  for (const NumericField& f : NumericFields(s)) {
    EXPECT_NE(f.pointer, "/plant/m");  // the robot's fields are not the described plant's
    listed = listed || (f.pointer == "/nominal/parameters/L" && f.unit == "m");
  }
  EXPECT_TRUE(listed);
  // A value a study sets is validated like any other.
  SetNumericField(s, "/plant/parameters/R", -1.0);
  bool reported = false;
  for (const auto& issue : Validate(s))
    reported = reported || issue.pointer == "/plant/parameters/R";
  EXPECT_TRUE(reported);
}

/// A described scenario edited, the pointer it must be reported at and a part of the message.
struct BadScenario {
  const char* label;
  const char* patch;
  const char* pointer;
  const char* message;
};

const BadScenario kBadScenarios[] = {
    {"unknown model", R"j([{"op": "replace", "path": "/plant/model", "value": "tank"}])j",
     "/plant/model", "unknown plant model 'tank'; looked in"},
    {"model missing", R"j([{"op": "remove", "path": "/plant/model"}])j", "/plant/model",
     "required field is missing"},
    {"model of a wrong type", R"j([{"op": "replace", "path": "/plant/model", "value": 3}])j",
     "/plant/model", "must be a name of data/plants or a description object"},
    {"unknown parameter", R"j([{"op": "add", "path": "/plant/parameters", "value": {"mass": 3}}])j",
     "/plant/parameters/mass", "unknown parameter 'mass' of plant 'wmr'; allowed: m, Ic, d, R"},
    {"unknown nominal parameter",
     R"j([{"op": "add", "path": "/nominal", "value": {"parameters": {"Rhat": 0.1}}}])j",
     "/nominal/parameters/Rhat", "unknown parameter 'Rhat'"},
    {"parameter below its min",
     R"j([{"op": "add", "path": "/plant/parameters", "value": {"R": -0.1}}])j",
     "/plant/parameters/R", "must be >= 0 (wheel radius, m)"},
    {"wmr field on a described plant", R"j([{"op": "add", "path": "/plant/m", "value": 3}])j",
     "/plant/m", "unknown field 'm' for plant type 'described'; allowed: type, model, parameters"},
    {"nominal wmr field", R"j([{"op": "add", "path": "/nominal", "value": {"R": 0.1}}])j",
     "/nominal/R", "unknown field 'R' for plant type 'described'; allowed: parameters"},
    {"massless plant: M singular",
     R"j([{"op": "add", "path": "/plant/parameters", "value": {"m": 0}}])j",
     "/plant/model/kinetic_energy", "the true plant: M positive definite fails"},
    {"nominal wheel radius zero: B not finite",
     R"j([{"op": "add", "path": "/nominal", "value": {"parameters": {"R": 0}}}])j",
     "/plant/model/input_matrix/0/0", "the nominal model: finite fails"},
    {"inline description with a parse error",
     R"j([{"op": "replace", "path": "/plant/model", "value": "INLINE"},
         {"op": "replace", "path": "/plant/model/null_space/1/0", "value": "sin(phi"}])j",
     "/plant/model/null_space/1/0", "column"},
    {"inline description with S not in the null space of A",
     R"j([{"op": "replace", "path": "/plant/model", "value": "INLINE"},
         {"op": "replace", "path": "/plant/model/null_space/1/0", "value": "cos(phi)"}])j",
     "/plant/model/null_space", "A S = 0 fails"},
    {"inline description whose T is not quadratic",
     R"j([{"op": "replace", "path": "/plant/model", "value": "INLINE"},
         {"op": "replace", "path": "/plant/model/kinetic_energy", "value": "0.5*m*(x_dot^2 + y_dot^2) + 0.5*Ic*phi_dot^2 + x_dot^4"}])j",
     "/plant/model/kinetic_energy", "quadratic form"},
    {"inline description with a velocity in S",
     R"j([{"op": "replace", "path": "/plant/model", "value": "INLINE"},
         {"op": "replace", "path": "/plant/model/null_space/2/1", "value": "1 + phi_dot"}])j",
     "/plant/model/null_space/2/1", "must depend on q only"},
    {"inline description whose pose is no unicycle",
     R"j([{"op": "replace", "path": "/plant/model", "value": "INLINE"},
         {"op": "replace", "path": "/plant/model/null_space/0/0", "value": "2*cos(phi)"},
         {"op": "replace", "path": "/plant/model/constraints/0/1", "value": "2*cos(phi)"}])j",
     "/plant/model/null_space/0", "pose moves as a unicycle fails"},
    {"inline description with Bbar singular",
     R"j([{"op": "replace", "path": "/plant/model", "value": "INLINE"},
         {"op": "replace", "path": "/plant/model/input_matrix/2/1", "value": "L/R"}])j",
     "/plant/model/input_matrix", "Bbar of rank r (Assumption 1) fails"},
};

TEST(DescribedPlant, EveryProblemOfADescribedScenarioIsReportedAtItsPointer) {
  nlohmann::json inline_model = kPlants.Find("wmr").value();
  for (const BadScenario& bad : kBadScenarios) {
    SCOPED_TRACE(bad.label);
    nlohmann::json patch = nlohmann::json::parse(bad.patch);
    for (auto& op : patch) {
      if (op.contains("value") && op["value"] == "INLINE") op["value"] = inline_model;
    }
    const DecodeResult result = DecodeScenario(DescribedPaperPreset().patch(patch), kPlants);
    bool found = false;
    std::string got;
    for (const auto& issue : result.issues) {
      got += issue.pointer + ": " + issue.message + "\n";
      found = found || (issue.pointer == bad.pointer &&
                        issue.message.find(bad.message) != std::string::npos);
    }
    EXPECT_TRUE(found) << "want " << bad.pointer << ": " << bad.message << "\ngot\n" << got;
  }
}

}  // namespace
}  // namespace nonholo
