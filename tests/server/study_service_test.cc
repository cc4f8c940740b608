// The study service: batches on the run service's workers, runs not starved by a study, cancel,
// resume after a stop with exactly the rows of an uninterrupted study, shards, delete, and the
// statistics report.
#include "server/jobs/study_service.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <thread>

#include "server/json/preset_files.h"
#include "server/json/scenario_json.h"
#include "server/json/study_json.h"
#include "test_server.h"

namespace nonholo {
namespace {

using nlohmann::json;
using std::chrono::milliseconds;
using testing::TempDir;

const PresetFiles kPresets(std::string(NONHOLO_SOURCE_DIR) + "/data/presets");
const PresetFiles kStudyPresets(std::string(NONHOLO_SOURCE_DIR) + "/data/studies");

/// The paper preset over `duration` s as a study base.
json Base(double duration) {
  json base = *kPresets.Find("paper-cdc2022");
  base["simulation"]["duration"] = duration;
  return base;
}

Study Decode(const json& doc) {
  StudyDecodeResult r = DecodeStudy(
      doc, [](const std::string& name) { return kPresets.Find(name); }, StudyLimits{});
  EXPECT_TRUE(r.issues.empty()) << r.issues[0].pointer << ": " << r.issues[0].message;
  return r.study;
}

/// A Monte Carlo over the true mass and inertia, `samples` samples of `duration` s.
Study MonteCarlo(std::int64_t samples, double duration = 0.1) {
  return Decode({{"name", "mc"},
                 {"base", Base(duration)},
                 {"design", {{"type", "monte_carlo"}, {"samples", samples}, {"seed", 42}}},
                 {"parameters",
                  {{{"pointer", "/plant/m"},
                    {"relative_to", "/plant/m"},
                    {"distribution", {{"type", "uniform"}, {"min", 0.7}, {"max", 1.3}}}},
                   {{"pointer", "/plant/Ic"},
                    {"relative_to", "/plant/Ic"},
                    {"distribution", {{"type", "uniform"}, {"min", 0.7}, {"max", 1.3}}}}}}});
}

/// Everything of a row but its wall time, as text.
std::string Key(const SampleRow& r) {
  json j = {r.sample,           r.controller, ToString(r.status),
            ToString(r.reason), r.message,    r.t_reached,
            r.values,           r.t_norm,     r.assumption2 ? json(*r.assumption2) : json(),
            r.rhs_evals};
  for (double m : r.metrics) j.push_back(std::isnan(m) ? json("nan") : json(m));
  return j.dump();
}

std::vector<std::string> Keys(Store& store, std::int64_t id) {
  StudyRowQuery q;
  q.study_id = id;
  std::vector<std::string> keys;
  for (const SampleRow& r : store.ReadStudyRows(q)) keys.push_back(Key(r));
  return keys;
}

/// A store, a run service and a study service over one database.
struct Services {
  explicit Services(const std::filesystem::path& db, int workers = 2,
                    StudyServiceOptions options = {})
      : store(db.string()),
        runs(store, ServiceOptions{workers, {}}),
        studies(store, runs, options) {
    runs.Start();
    studies.Start();
  }
  Store store;
  RunService runs;
  StudyService studies;
};

class StudyServiceTest : public ::testing::Test {
 protected:
  TempDir dir_;
};

TEST_F(StudyServiceTest, AWaitThatEndsReadsTheFinalStateStored) {
  // Polling waits, as nonholo study's progress bar does: once a wait says the study ended, the
  // store says how (the service once let waiters go before it stored the final state).
  Services s(dir_.path() / "w.db");
  for (int i = 0; i < 10; ++i) {
    const StudySubmitOutcome out = s.studies.Submit(MonteCarlo(2));
    ASSERT_EQ(out.kind, StudySubmitOutcome::Kind::kAccepted);
    while (s.studies.Wait(out.study_id, std::chrono::milliseconds(1)) == WaitOutcome::kTimedOut) {
    }
    EXPECT_EQ(s.store.GetStudy(out.study_id)->state, StudyState::kSucceeded) << "study " << i;
  }
}

TEST_F(StudyServiceTest, AStudyQueuedTwiceEndsItsWaitOnlyWhenItHasEnded) {
  // As nonholo study does: submitted before Start(), which queues every queued study again. The
  // second batch then finds the study running; it once took the study for ended, so a wait
  // returned while the study ran.
  for (int i = 0; i < 20; ++i) {
    Store store((dir_.path() / std::to_string(i)).string());  // a database per study
    RunService runs(store, ServiceOptions{2, {}});
    StudyService studies(store, runs, {});
    const StudySubmitOutcome out = studies.Submit(MonteCarlo(8));
    ASSERT_EQ(out.kind, StudySubmitOutcome::Kind::kAccepted);
    runs.Start();
    studies.Start();
    ASSERT_EQ(studies.Wait(out.study_id, std::chrono::minutes(1)), WaitOutcome::kEnded);
    EXPECT_EQ(store.GetStudy(out.study_id)->state, StudyState::kSucceeded) << "study " << i;
  }
}

/// The tune-paper preset with `evaluations` per controller.
Study TunePaper(std::int64_t evaluations) {
  json doc = *kStudyPresets.Find("tune-paper");
  doc["design"]["evaluations"] = evaluations;
  return Decode(doc);
}

/// Stores the record of a tuning (no rows) as the service would; returns its id.
std::int64_t StoreTuning(Store& store, const Study& study) {
  NewStudy record;
  record.name = study.name;
  record.document = EncodeStudy(study).dump();
  record.design = "optimize";
  record.samples = study.design.optimize.evaluations;
  record.controllers = static_cast<std::int64_t>(study.base.controllers.size());
  return store.CreateStudy(record, 0);
}

TEST_F(StudyServiceTest, ATuningsConvergenceIsThinnedToTheExtremesOfEachRun) {
  // 5,000 evaluations of each controller, stored as a tuning stores them: the report keeps at
  // most kConvergencePoints of them (the lowest and highest J of each run of 5), the best so far
  // exact at each, and the page's statistics stay far below 1 MB.
  const Study study = TunePaper(5000);
  Store store((dir_.path() / "t.db").string());
  const std::int64_t id = StoreTuning(store, study);
  const auto j = [](std::uint64_t e, std::size_t c) {  // a noisy descent, a failure in 97
    if (e % 97 == 3) return HUGE_VAL;
    return 300.0 - 0.01 * static_cast<double>(e) + static_cast<double>((e * 7919 + c) % 101);
  };
  std::vector<SampleRow> rows;
  for (std::uint64_t e = 0; e < 5000; ++e) {
    for (std::size_t c = 0; c < 2; ++c) {
      SampleRow& r = rows.emplace_back();
      r.sample = e;
      r.controller = c;
      r.values.assign(study.parameters.size(), 1.0 + static_cast<double>(e));
      r.objective = j(e, c);
      r.metrics.fill(1.0);
    }
  }
  store.AddStudyRows(id, rows);
  const auto report = StudyService::ComputeReport(store, *store.GetStudy(id));
  ASSERT_EQ(report->tuning.size(), 2u);
  for (std::size_t c = 0; c < 2; ++c) {
    const TuningSeries& t = report->tuning[c];
    EXPECT_EQ(t.evaluations, 5000u);
    ASSERT_LE(t.evaluation.size(), kConvergencePoints);
    ASSERT_EQ(t.objective.size(), t.evaluation.size());
    ASSERT_EQ(t.best_so_far.size(), t.evaluation.size());
    double best = HUGE_VAL;
    std::size_t i = 0;
    for (std::uint64_t run = 0; run < 5000; run += 5) {
      std::uint64_t lo = run, hi = run;
      for (std::uint64_t e = run; e < run + 5; ++e) {
        if (j(e, c) < j(lo, c)) lo = e;
        if (j(e, c) > j(hi, c)) hi = e;
      }
      for (std::uint64_t e = run; e < run + 5; ++e) {
        best = std::min(best, j(e, c));
        if (e != lo && e != hi) continue;
        ASSERT_LT(i, t.evaluation.size());
        EXPECT_EQ(t.evaluation[i], e);
        EXPECT_EQ(t.objective[i], j(e, c));
        EXPECT_EQ(t.best_so_far[i], best) << "evaluation " << e;
        ++i;
      }
    }
    EXPECT_EQ(i, t.evaluation.size());
    EXPECT_EQ(t.best_objective, best);
    EXPECT_EQ(t.best_evaluation,
              t.evaluation[std::min_element(t.objective.begin(), t.objective.end()) -
                           t.objective.begin()]);
  }
  EXPECT_LT(EncodeStudyStatistics(*report, study, {}).dump().size(), 300'000u);
}

TEST_F(StudyServiceTest, ASmallTuningReadsBackThoughItsValidationDrawsOutnumberItsEvaluations) {
  // tune-paper with 20 evaluations and its 100 validation draws: the stored study was read
  // against a bound of N = 20 and failed ("validation_samples must be in [1, 20]"), at setup
  // and in every report after.
  const Study study = TunePaper(20);
  ASSERT_EQ(study.design.optimize.validation_samples, 100);
  Store store((dir_.path() / "small.db").string());
  const std::int64_t id = StoreTuning(store, study);
  EXPECT_EQ(StudyService::Expansion(*store.GetStudy(id)).size(), 20u);
  const auto report = StudyService::ComputeReport(store, *store.GetStudy(id));
  EXPECT_EQ(report->tuning.size(), 2u);
}

TEST_F(StudyServiceTest, RunsEverySampleOnEveryControllerAsTheEngineDoes) {
  Services s(dir_.path() / "a.db");
  const Study study = MonteCarlo(12);
  const StudySubmitOutcome out = s.studies.Submit(study);
  ASSERT_EQ(out.kind, StudySubmitOutcome::Kind::kAccepted);
  ASSERT_EQ(s.studies.Wait(out.study_id, std::chrono::minutes(2)), WaitOutcome::kEnded);
  const StudyRecord record = *s.store.GetStudy(out.study_id);
  EXPECT_EQ(record.state, StudyState::kSucceeded);
  EXPECT_EQ(record.samples, 12);
  EXPECT_EQ(record.samples_done, 12);
  EXPECT_EQ(record.controllers, 2);
  EXPECT_EQ(record.document, EncodeStudy(study).dump());
  // The stored rows are the engine's rows of each sample.
  const StudyExpansion e(study);
  std::vector<std::string> want;
  for (std::uint64_t k = 0; k < 12; ++k) {
    for (const SampleRow& r : RunSample(e, k)) want.push_back(Key(r));
  }
  EXPECT_EQ(Keys(s.store, out.study_id), want);
}

TEST_F(StudyServiceTest, RunsSubmittedDuringAStudyAreNotStarved) {
  StudyServiceOptions options;
  options.batch_time = milliseconds(200);
  Services s(dir_.path() / "a.db", 2, options);
  const StudySubmitOutcome study = s.studies.Submit(MonteCarlo(400, 0.3));
  const auto started = std::chrono::steady_clock::now();
  while (s.store.GetStudy(study.study_id)->samples_done == 0) {
    std::this_thread::sleep_for(milliseconds(10));
    ASSERT_LT(std::chrono::steady_clock::now() - started, std::chrono::minutes(1));
  }
  DecodeResult run = DecodeScenario(Base(0.1));
  const SubmitOutcome job = s.runs.Submit(run.scenario, "");
  ASSERT_EQ(s.runs.WaitForRuns(job.run_ids, std::chrono::minutes(1)), WaitOutcome::kEnded);
  const StudyRecord during = *s.store.GetStudy(study.study_id);
  EXPECT_EQ(during.state, StudyState::kRunning) << "the runs waited for the whole study";
  EXPECT_LT(during.samples_done, 400);
  for (std::int64_t id : job.run_ids) {
    EXPECT_EQ(s.store.GetRun(id)->state, RunState::kSucceeded);
  }
  EXPECT_EQ(s.studies.Cancel(study.study_id, std::chrono::seconds(30)), CancelOutcome::kCancelled);
}

TEST_F(StudyServiceTest, CancelStopsWithinABatchAndKeepsWholeSamples) {
  Services s(dir_.path() / "a.db");
  const StudySubmitOutcome out = s.studies.Submit(MonteCarlo(1000, 0.3));
  while (s.store.GetStudy(out.study_id)->samples_done == 0) {
    std::this_thread::sleep_for(milliseconds(5));
  }
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(s.studies.Cancel(out.study_id, std::chrono::seconds(30)), CancelOutcome::kCancelled);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
  const StudyRecord record = *s.store.GetStudy(out.study_id);
  EXPECT_EQ(record.state, StudyState::kCancelled);
  EXPECT_LT(record.samples_done, 1000);
  EXPECT_EQ(Keys(s.store, out.study_id).size(), static_cast<std::size_t>(record.samples_done * 2));
  EXPECT_EQ(s.studies.Cancel(out.study_id, milliseconds(10)), CancelOutcome::kFinished);
  EXPECT_EQ(s.studies.Cancel(424242, milliseconds(10)), CancelOutcome::kNotFound);
}

TEST_F(StudyServiceTest, AStoppedStudyResumesWithExactlyTheRowsOfAnUninterruptedOne) {
  const Study study = MonteCarlo(60);
  std::int64_t id = 0;
  {
    StudyServiceOptions options;
    options.batch_samples = 4;
    Services s(dir_.path() / "a.db", 2, options);
    id = s.studies.Submit(study).study_id;
    while (s.store.GetStudy(id)->samples_done < 8) std::this_thread::sleep_for(milliseconds(2));
    s.studies.Shutdown();
    const StudyRecord stopped = *s.store.GetStudy(id);
    EXPECT_EQ(stopped.state, StudyState::kQueued);
    EXPECT_LT(stopped.samples_done, 60);
    EXPECT_EQ(Keys(s.store, id).size(), static_cast<std::size_t>(stopped.samples_done * 2));
  }
  std::vector<std::string> resumed;
  {
    Services s(dir_.path() / "a.db");
    ASSERT_EQ(s.studies.Wait(id, std::chrono::minutes(2)), WaitOutcome::kEnded);
    EXPECT_EQ(s.store.GetStudy(id)->state, StudyState::kSucceeded);
    resumed = Keys(s.store, id);
  }
  Services fresh(dir_.path() / "b.db", 1);
  const std::int64_t whole = fresh.studies.Submit(study).study_id;
  ASSERT_EQ(fresh.studies.Wait(whole, std::chrono::minutes(2)), WaitOutcome::kEnded);
  EXPECT_EQ(resumed, Keys(fresh.store, whole));
}

TEST_F(StudyServiceTest, ShardsTogetherHoldTheRowsOfTheWholeStudy) {
  const Study study = MonteCarlo(17);
  std::vector<std::string> shards;
  for (std::int64_t k = 0; k < 3; ++k) {
    Services s(dir_.path() / ("shard" + std::to_string(k) + ".db"));
    const std::int64_t id = s.studies.Submit(study, {k, 3}).study_id;
    ASSERT_EQ(s.studies.Wait(id, std::chrono::minutes(2)), WaitOutcome::kEnded);
    const StudyRecord r = *s.store.GetStudy(id);
    EXPECT_EQ(r.state, StudyState::kSucceeded);
    EXPECT_EQ(r.samples_done, k < 2 ? 6 : 5);
    for (std::string& key : Keys(s.store, id)) shards.push_back(std::move(key));
  }
  Services whole(dir_.path() / "whole.db");
  const std::int64_t id = whole.studies.Submit(study).study_id;
  ASSERT_EQ(whole.studies.Wait(id, std::chrono::minutes(2)), WaitOutcome::kEnded);
  std::vector<std::string> all = Keys(whole.store, id);
  std::sort(all.begin(), all.end());
  std::sort(shards.begin(), shards.end());
  EXPECT_EQ(shards, all);
}

TEST_F(StudyServiceTest, DeleteStopsAndRemovesARunningStudy) {
  Services s(dir_.path() / "a.db");
  const std::int64_t id = s.studies.Submit(MonteCarlo(1000, 0.3)).study_id;
  while (s.store.GetStudy(id)->samples_done == 0) std::this_thread::sleep_for(milliseconds(5));
  EXPECT_TRUE(s.studies.Delete(id));
  EXPECT_FALSE(s.store.GetStudy(id));
  EXPECT_TRUE(Keys(s.store, id).empty());
  EXPECT_FALSE(s.studies.Delete(id));
  EXPECT_EQ(s.studies.Wait(id, milliseconds(10)), WaitOutcome::kEnded);
}

TEST_F(StudyServiceTest, LimitsOfTheRunServiceApplyToEverySample) {
  Services s(dir_.path() / "a.db");
  Study study = MonteCarlo(4);
  study.base.simulation.duration = 700;
  std::vector<StudyIssue> issues = s.studies.CheckLimits(study);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].pointer, "/base/simulation/duration");
  study =
      Decode({{"base", Base(1)},
              {"parameters", {{{"pointer", "/simulation/duration"}, {"values", {1, 2, 700}}}}}});
  issues = s.studies.CheckLimits(study);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].pointer, "/parameters/0");
  EXPECT_EQ(issues[0].sample, 2u);
  EXPECT_EQ(issues[0].field, "/simulation/duration");
  EXPECT_EQ(s.studies.Submit(study).kind, StudySubmitOutcome::Kind::kOverLimit);
  EXPECT_TRUE(s.store.ListStudies({}).empty());
}

TEST_F(StudyServiceTest, TheReportHasTheStatisticsEcdfsAndTheTbarBoundary) {
  Services s(dir_.path() / "a.db");
  const Study grid = Decode(
      {{"name", "mismatch"},
       {"base", Base(0.05)},
       {"parameters",
        {{{"pointer", "/nominal/R"}, {"relative_to", "/plant/R"}, {"linspace", {0.7, 1.3, 5}}},
         {{"pointer", "/nominal/L"}, {"relative_to", "/plant/L"}, {"linspace", {0.7, 1.3, 4}}}}}});
  const std::int64_t id = s.studies.Submit(grid).study_id;
  ASSERT_EQ(s.studies.Wait(id, std::chrono::minutes(2)), WaitOutcome::kEnded);
  const StudyRecord record = *s.store.GetStudy(id);
  const std::shared_ptr<const StudyReport> report = s.studies.Report(record);
  EXPECT_EQ(report->samples_done, 20);
  const StudyStatistics& st = report->statistics;
  ASSERT_EQ(st.controllers.size(), 2u);
  EXPECT_EQ(st.controllers[0].n, 20u);
  ASSERT_TRUE(st.grid);
  EXPECT_EQ(st.grid->axes[0].size(), 5u);
  ASSERT_EQ(report->ecdf.size(), 2u);
  ASSERT_EQ(report->ecdf[0].size(), kSampleMetricCount);
  const Ecdf& ecdf = report->ecdf[0][0];
  ASSERT_FALSE(ecdf.x.empty());
  EXPECT_LE(ecdf.x.size(), kEcdfPoints);
  EXPECT_TRUE(std::is_sorted(ecdf.x.begin(), ecdf.x.end()));
  EXPECT_DOUBLE_EQ(ecdf.p.back(), static_cast<double>(st.controllers[0].n_succeeded) / 20.0);
  // |T| grows with the mismatch: Tbar = 0.3 is crossed inside the 0.7..1.3 square.
  ASSERT_FALSE(report->tbar_boundary.empty());
  for (const auto& [x, y] : report->tbar_boundary) {
    EXPECT_GE(x, 0.7);
    EXPECT_LE(x, 1.3);
    EXPECT_GE(y, 0.7);
    EXPECT_LE(y, 1.3);
  }
  // Cached: the same object until samples_done changes.
  EXPECT_EQ(s.studies.Report(record), report);
}

}  // namespace
}  // namespace nonholo
