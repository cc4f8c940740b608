// Design "optimize": NLopt through Tune finds known minima, uses its budget exactly, survives
// failed evaluations and replays stored evaluations into the same trajectory; the objective of
// real runs; validation of optimize documents.
#include "engine/studies/tuning.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "engine/scenario/scenario_fields.h"
#include "tests/engine/paper_scenario.h"

namespace nonholo {
namespace {

using ::testing::HasSubstr;

Parameter Range(std::string pointer, double min, double max, bool log = false) {
  return {std::move(pointer), SearchRange{min, max, log}, {}};
}

/// Both controllers of the paper scenario tuned: the single-stage K, the double-stage k.
Study Optimize(std::string algorithm, std::int64_t evaluations, std::uint64_t seed = 3) {
  Study s;
  s.base = PaperScenario();
  s.design.type = "optimize";
  s.design.seed = seed;
  s.design.optimize.algorithm = std::move(algorithm);
  s.design.optimize.evaluations = evaluations;
  s.design.optimize.objective = {{"e_q.table_norm", 1.0}, {"tau.table_norm", 0.1}};
  s.parameters = {
      Range("/controllers/0/K/0", 1, 100, true), Range("/controllers/0/K/1", 10, 1000, true),
      Range("/controllers/1/k/0", 0.05, 5, true), Range("/controllers/1/k/1", 0.01, 2.0),
      Range("/controllers/1/k/2", 0.5, 20, true)};
  return s;
}

/// A quadratic bowl in the gains of controller 1 with its minimum at `best`.
struct Bowl {
  std::vector<double> best = {0.9, 0.7, 4.0};
  std::vector<std::vector<double>> seen;  // the gains of every evaluation asked for
  double operator()(std::span<const double> x) const {
    double j = 0.0;
    for (std::size_t i = 0; i < best.size(); ++i) {
      const double d = std::log(x[i] + 0.1) - std::log(best[i] + 0.1);
      j += d * d;
    }
    return j;
  }
  TuningEvaluator Evaluator() {
    return [this](std::uint64_t e, std::span<const double> x) -> std::optional<double> {
      EXPECT_EQ(e, seen.size());
      seen.emplace_back(x.begin(), x.end());
      return (*this)(x);
    };
  }
};

TEST(Tune, FindsTheMinimumOfABowlWithEachAlgorithmInExactlyItsBudget) {
  for (const char* algorithm : {"bobyqa", "sbplx", "neldermead", "cobyla", "crs2"}) {
    const Study study = Optimize(algorithm, 400);
    Bowl bowl;
    const TuningTrace t = Tune(study, 1, {}, 1000, bowl.Evaluator());
    EXPECT_EQ(t.evaluations, 400u) << algorithm;
    EXPECT_EQ(t.new_evaluations, 400u) << algorithm;
    EXPECT_EQ(bowl.seen.size(), 400u) << algorithm;
    ASSERT_EQ(t.best_gains.size(), 3u);
    // The global CRS2 spends its budget on a population over the whole box: less precise.
    const bool global = std::string(algorithm) == "crs2";
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_NEAR(t.best_gains[i], bowl.best[i], (global ? 2e-2 : 2e-3) * (bowl.best[i] + 0.1))
          << algorithm;
    }
    EXPECT_LT(t.best, global ? 1e-3 : 1e-5) << algorithm;
    EXPECT_EQ(bowl(bowl.seen[*t.best_evaluation]), t.best) << algorithm;
    // The first evaluation of a local algorithm is the base's gains (0.4, 0.2, 2); BOBYQA moves
    // a start closer than its first trust radius to a bound (k2 = 0.2 is) onto that radius.
    if (!global && std::string(algorithm) != "bobyqa") {
      EXPECT_NEAR(bowl.seen[0][0], 0.4, 1e-12) << algorithm;
      EXPECT_NEAR(bowl.seen[0][1], 0.2, 1e-12) << algorithm;
      EXPECT_NEAR(bowl.seen[0][2], 2.0, 1e-12) << algorithm;
    }
  }
}

TEST(Tune, StaysInsideTheSearchRanges) {
  Study study = Optimize("crs2", 200);
  Bowl bowl;
  bowl.best = {10.0, 5.0, 50.0};  // outside the box: the best is on its upper corner
  const TuningTrace t = Tune(study, 1, {}, 1000, bowl.Evaluator());
  for (const auto& x : bowl.seen) {
    EXPECT_GE(x[0], 0.05);
    EXPECT_LE(x[0], 5.0);
    EXPECT_GE(x[1], 0.01);
    EXPECT_LE(x[1], 2.0);
    EXPECT_GE(x[2], 0.5);
    EXPECT_LE(x[2], 20.0);
  }
  EXPECT_NEAR(t.best_gains[0], 5.0, 0.05);
  EXPECT_NEAR(t.best_gains[2], 20.0, 0.2);
}

TEST(Tune, FailedEvaluationsDoNotStopTheTuning) {
  for (const char* algorithm : {"bobyqa", "sbplx", "neldermead", "crs2"}) {
    const Study study = Optimize(algorithm, 300);
    Bowl bowl;
    std::size_t failed = 0;
    // Every fifth evaluation fails, and so does every point with k1 > 2.
    const TuningTrace t = Tune(study, 1, {}, 1000, [&](std::uint64_t e, std::span<const double> x) {
      bowl.seen.emplace_back(x.begin(), x.end());
      if (e % 5 == 4 || x[0] > 2.0) {
        ++failed;
        return std::optional<double>(e % 2 ? HUGE_VAL : std::nan(""));
      }
      return std::optional<double>(bowl(x));
    });
    EXPECT_EQ(t.evaluations, 300u) << algorithm;
    EXPECT_GE(failed, 60u) << algorithm;
    // BOBYQA's quadratic model is broken by every failure (it restarts): it gets least close.
    EXPECT_LT(t.best, 0.05) << algorithm << " " << t.restarts << " restarts, best at "
                            << t.best_gains[0] << " " << t.best_gains[1] << " " << t.best_gains[2];
    EXPECT_NEAR(t.best_gains[0], bowl.best[0], 0.1) << algorithm;
  }
}

TEST(Tune, ReplayingStoredEvaluationsRetracesTheTrajectory) {
  for (const char* algorithm : {"bobyqa", "neldermead", "crs2", "isres"}) {
    const Study study = Optimize(algorithm, 150, 11);
    Bowl whole;
    const TuningTrace uninterrupted = Tune(study, 1, {}, 1000, whole.Evaluator());
    ASSERT_EQ(whole.seen.size(), 150u);

    // Resumed after every 17 new evaluations, the stored ones answered from their J.
    std::vector<double> stored;
    std::vector<std::vector<double>> points;
    TuningTrace last;
    for (int round = 0; stored.size() < 150; ++round) {
      ASSERT_LT(round, 20);
      Bowl part;
      last = Tune(study, 1, stored, 17, [&](std::uint64_t e, std::span<const double> x) {
        EXPECT_EQ(e, stored.size());
        points.emplace_back(x.begin(), x.end());
        stored.push_back(part(x));
        return std::optional<double>(stored.back());
      });
      EXPECT_EQ(last.evaluations, stored.size());
    }
    EXPECT_EQ(points, whole.seen) << algorithm;
    EXPECT_EQ(last.best_gains, uninterrupted.best_gains) << algorithm;
    EXPECT_EQ(last.best, uninterrupted.best) << algorithm;
    // A finished tuning replays without asking for anything.
    const TuningTrace replay = Tune(study, 1, stored, 1000, [](std::uint64_t, auto) {
      ADD_FAILURE() << "a stored evaluation was asked for";
      return std::optional<double>(0.0);
    });
    EXPECT_EQ(replay.best_gains, uninterrupted.best_gains) << algorithm;
  }
}

TEST(Tune, StopsWhereTheEvaluatorStops) {
  const Study study = Optimize("sbplx", 100);
  Bowl bowl;
  const TuningTrace t = Tune(study, 1, {}, 1000, [&](std::uint64_t e, std::span<const double> x) {
    if (e == 42) return std::optional<double>();
    return std::optional<double>(bowl(x));
  });
  EXPECT_EQ(t.evaluations, 42u);
}

TEST(Tune, UnitMappingIsLinearOrLogarithmic) {
  EXPECT_DOUBLE_EQ(FromUnit({2, 4, false}, 0.5), 3.0);
  EXPECT_NEAR(FromUnit({1, 100, true}, 0.5), 10.0, 1e-12);
  EXPECT_NEAR(ToUnit({1, 100, true}, 10.0), 0.5, 1e-12);
  EXPECT_EQ(ToUnit({1, 100, true}, 1000.0), 1.0);
  EXPECT_EQ(FromUnit({1, 100, true}, 1.0), 100.0);
}

// ---------------------------------------------------------------------------------------------
// The objective of real runs.

TEST(TuningProblem, ObjectiveIsTheWeightedSumOfTheRunsMetrics) {
  Study study = Optimize("sbplx", 5);
  study.base.simulation.duration = 0.5;
  const TuningProblem problem(study);
  EXPECT_EQ(problem.plants(), 1u);
  EXPECT_EQ(problem.StartGains(1), (std::vector<double>{0.4, 0.2, 2.0}));
  const std::vector<double> gains = {1.0, 0.5, 3.0};
  const SampleRow row = problem.Evaluate(1, 3, gains);
  EXPECT_EQ(row.sample, 3u);
  EXPECT_EQ(row.controller, 1u);
  EXPECT_EQ(row.status, RunStatus::kSucceeded);
  Scenario direct = study.base;
  SetNumericField(direct, "/controllers/1/k/0", 1.0);
  SetNumericField(direct, "/controllers/1/k/1", 0.5);
  SetNumericField(direct, "/controllers/1/k/2", 3.0);
  const RunResult run = Simulate(direct, 1);
  EXPECT_DOUBLE_EQ(*row.objective, run.metrics.e_q.table_norm + 0.1 * run.metrics.tau.table_norm);
  // Its parameter values: the gains where tuned, the base elsewhere.
  EXPECT_EQ(row.values, (std::vector<double>{14.5, 145.0, 1.0, 0.5, 3.0}));
}

TEST(TuningProblem, AFailedPlantMakesTheEvaluationInfinitelyBad) {
  for (const char* aggregate : {"mean", "p90", "max"}) {
    Study study = Optimize("sbplx", 5);
    study.base.simulation.duration = 0.3;
    study.design.optimize.aggregate = aggregate;
    // Two inner plants: the base, and one whose state bound makes it diverge at once.
    study.parameters.push_back({"/simulation/state_bound", std::vector<double>{1e6, 1e-3}, {}});
    ASSERT_THAT(ValidateStudy(study), ::testing::IsEmpty());
    const TuningProblem problem(study);
    EXPECT_EQ(problem.plants(), 2u);
    const SampleRow row = problem.Evaluate(0, 0, std::vector<double>{14.5, 145.0});
    EXPECT_EQ(*row.objective, HUGE_VAL) << aggregate;
    EXPECT_EQ(row.status, RunStatus::kFailed);
    EXPECT_EQ(row.reason, FailureReason::kDiverged);
  }
}

TEST(TuningProblem, RobustObjectiveAggregatesOverTheInnerPlants) {
  Study study = Optimize("sbplx", 5);
  study.base.simulation.duration = 0.3;
  study.design.optimize.inner = "latin_hypercube";
  study.design.optimize.inner_samples = 3;
  study.design.optimize.inner_seed = 5;
  study.parameters.push_back(
      {"/plant/m", Distribution{"uniform", 0.8, 1.2, {}, {}, {}, {}}, "/plant/m"});
  ASSERT_THAT(ValidateStudy(study), ::testing::IsEmpty());
  const std::vector<double> gains = {20.0, 100.0};
  double sum = 0.0;
  const StudyExpansion inner(InnerStudy(study));
  ASSERT_EQ(inner.size(), 3u);
  for (std::uint64_t j = 0; j < 3; ++j) {
    Scenario s = inner.Materialize(inner.Expand(j));
    SetNumericField(s, "/controllers/0/K/0", 20.0);
    SetNumericField(s, "/controllers/0/K/1", 100.0);
    const RunResult r = Simulate(s, 0);
    sum += r.metrics.e_q.table_norm + 0.1 * r.metrics.tau.table_norm;
  }
  const SampleRow row = TuningProblem(study).Evaluate(0, 0, gains);
  EXPECT_NEAR(*row.objective, sum / 3, 1e-12 * sum);
  EXPECT_EQ(row.values[5], study.base.plant.m);  // a plant parameter: the base's value
}

TEST(TuningProblem, TuningRealRunsImprovesOnTheStart) {
  Study study = Optimize("sbplx", 12);
  study.base.simulation.duration = 0.5;
  const TuningProblem problem(study);
  const TuningTrace t = Tune(study, 1, {}, 100, [&](std::uint64_t e, std::span<const double> x) {
    return problem.Evaluate(1, e, x).objective;
  });
  EXPECT_EQ(t.evaluations, 12u);
  const double start = *problem.Evaluate(1, 0, problem.StartGains(1)).objective;
  EXPECT_LT(t.best, start);
}

// ---------------------------------------------------------------------------------------------
// Validation.

std::vector<std::string> Pointers(const Study& s) {
  std::vector<std::string> out;
  for (const StudyIssue& i : ValidateStudy(s)) out.push_back(i.pointer);
  return out;
}

TEST(ValidateOptimize, AcceptsAValidStudyOfNEvaluations) {
  const Study s = Optimize("bobyqa", 200);
  EXPECT_THAT(ValidateStudy(s), ::testing::IsEmpty());
  EXPECT_EQ(StudyExpansion(s).size(), 200u);
  EXPECT_EQ(StudyExpansion(s).Expand(7).values[2], 0.4);
}

TEST(ValidateOptimize, NamesEachBadFieldByPointer) {
  using ::testing::Contains;
  Study s = Optimize("simplex", 200);
  EXPECT_THAT(Pointers(s), Contains("/design/algorithm"));
  s = Optimize("bobyqa", 0);
  EXPECT_THAT(Pointers(s), Contains("/design/evaluations"));
  s = Optimize("bobyqa", 10);
  s.parameters[3] = Range("/controllers/1/k/1", 2.0, 2.0);
  EXPECT_THAT(Pointers(s), Contains("/parameters/3/min"));
  s = Optimize("bobyqa", 10);
  s.parameters[3] = Range("/controllers/1/k/1", 0.0, 2.0, true);
  const std::vector<StudyIssue> log = ValidateStudy(s);
  ASSERT_EQ(log.size(), 1u);
  EXPECT_EQ(log[0].pointer, "/parameters/3/min");
  EXPECT_THAT(log[0].message, HasSubstr("log scale"));
  s = Optimize("bobyqa", 10);
  s.parameters.push_back(Range("/plant/m", 5, 15));
  EXPECT_THAT(Pointers(s), Contains("/parameters/5/pointer"));
  s = Optimize("bobyqa", 10);
  s.design.optimize.objective = {{"e_q.tabel_norm", 1.0}};
  EXPECT_THAT(Pointers(s), Contains("/design/objective/0/metric"));
  s = Optimize("bobyqa", 10);
  s.design.optimize.objective.clear();
  EXPECT_THAT(Pointers(s), Contains("/design/objective"));
  s = Optimize("bobyqa", 10);
  s.design.optimize.aggregate = "median";
  EXPECT_THAT(Pointers(s), Contains("/design/aggregate"));
  s = Optimize("bobyqa", 10);
  s.parameters.resize(2);  // controller 1 has no tuned field
  EXPECT_THAT(Pointers(s), Contains("/parameters"));
  s = Optimize("bobyqa", 10);
  s.parameters[0] = {"/controllers/0/K/0", std::vector<double>{1, 2}, {}};
  EXPECT_THAT(Pointers(s), Contains("/parameters/0"));
  s = Optimize("bobyqa", 10);
  s.parameters.push_back({"/plant/m", Distribution{"uniform", 0.8, 1.2, {}, {}, {}, {}}, {}});
  EXPECT_THAT(Pointers(s), Contains("/design/inner_samples"));
  s.design.optimize.inner_samples = 4;
  EXPECT_THAT(Pointers(s), ::testing::IsEmpty());
  // The inner plants' own problems, pointed into this document.
  s.parameters.back() = {"/plant/m", Distribution{"uniform", 1.2, 0.8, {}, {}, {}, {}}, {}};
  EXPECT_THAT(Pointers(s), Contains("/parameters/5/distribution/min"));
  s.parameters.back() = {"/plant/m", Distribution{"uniform", -1.0, 0.8, {}, {}, {}, {}}, {}};
  EXPECT_THAT(Pointers(s), Contains("/parameters/5/distribution/min"));
  // A gain at the end of its range that makes the scenario invalid.
  s = Optimize("bobyqa", 10);
  s.parameters[0] = Range("/controllers/0/K/0", -5, 10);
  EXPECT_THAT(Pointers(s), Contains("/parameters/0/min"));
  // A search range outside design optimize.
  Study grid;
  grid.base = PaperScenario();
  grid.parameters = {Range("/controllers/0/K/0", 1, 10)};
  EXPECT_THAT(Pointers(grid), Contains("/parameters/0/min"));
}

}  // namespace
}  // namespace nonholo
