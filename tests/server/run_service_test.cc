// The run service: jobs, workers, cancellation timing, deletion, limits, shutdown and restart.
#include "server/jobs/run_service.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <thread>

#include "server/json/scenario_json.h"
#include "test_server.h"

namespace nonholo {
namespace {

using std::chrono::milliseconds;
using testing::TempDir;

/// The paper preset with `duration` seconds and only the controllers in `keep` (all if empty).
Scenario Paper(double duration, std::vector<int> keep = {}) {
  nlohmann::json doc = nlohmann::json::parse(testing::PaperPreset());
  doc["simulation"]["duration"] = duration;
  if (!keep.empty()) {
    nlohmann::json controllers = nlohmann::json::array();
    for (int i : keep) controllers.push_back(doc["controllers"][i]);
    doc["controllers"] = controllers;
  }
  DecodeResult decoded = DecodeScenario(doc);
  EXPECT_TRUE(decoded.issues.empty());
  return decoded.scenario;
}

/// Waits until the run is running (has live progress).
void WaitUntilRunning(const RunService& service, std::int64_t id) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!service.Progress(id) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(milliseconds(2));
  }
  ASSERT_TRUE(service.Progress(id)) << "run " << id << " never started";
}

class RunServiceTest : public ::testing::Test {
 protected:
  TempDir dir_;
  std::string db_ = (dir_.path() / "runs.db").string();
};

TEST_F(RunServiceTest, RunsOneRunPerControllerAndStoresEverything) {
  Store store(db_);
  RunService service(store, {});
  service.Start();
  const SubmitOutcome out = service.Submit(Paper(0.5), "");
  ASSERT_EQ(out.kind, SubmitOutcome::Kind::kAccepted);
  ASSERT_EQ(out.run_ids.size(), 2u);
  ASSERT_EQ(service.WaitForRuns(out.run_ids, std::chrono::minutes(2)), WaitOutcome::kEnded);
  for (std::int64_t id : out.run_ids) {
    const RunRecord run = *store.GetRun(id);
    EXPECT_EQ(run.state, RunState::kSucceeded);
    EXPECT_FALSE(run.metrics_json.empty());
    EXPECT_FALSE(run.assumptions_json.empty());
    EXPECT_EQ(run.series_rows, 501);
    EXPECT_EQ(run.series_names.front(), "t");
    EXPECT_EQ(run.attempts, 1);
    EXPECT_TRUE(run.started_ms && run.finished_ms);
    EXPECT_FALSE(service.Progress(id));
  }
  EXPECT_EQ(store.GetRun(out.run_ids[0])->controller, "single_stage");
  EXPECT_EQ(store.GetRun(out.run_ids[1])->controller, "double_stage");
}

TEST_F(RunServiceTest, CancelStopsARunningSimulationWithin100Ms) {
  Store store(db_);
  RunService service(store, {});
  service.Start();
  const SubmitOutcome out = service.Submit(Paper(600, {0}), "");
  ASSERT_EQ(out.kind, SubmitOutcome::Kind::kAccepted);
  const std::int64_t id = out.run_ids[0];
  WaitUntilRunning(service, id);
  std::this_thread::sleep_for(milliseconds(100));
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(service.Cancel(id, std::chrono::seconds(5)), CancelOutcome::kCancelled);
  const auto elapsed = std::chrono::steady_clock::now() - start;
  EXPECT_LT(elapsed, milliseconds(100));
  const RunRecord run = *store.GetRun(id);
  EXPECT_EQ(run.state, RunState::kCancelled);
  EXPECT_EQ(run.error_reason, "cancelled");
  ASSERT_TRUE(run.t_reached);
  EXPECT_GT(*run.t_reached, 0.0);
  EXPECT_LT(*run.t_reached, 600.0);
  EXPECT_GT(run.series_rows, 0);  // what was computed is kept
  EXPECT_EQ(service.Cancel(id, milliseconds(10)), CancelOutcome::kFinished);
  EXPECT_EQ(service.Cancel(12345, milliseconds(10)), CancelOutcome::kNotFound);
}

TEST_F(RunServiceTest, CancelsAQueuedRunAtOnceAndProgressGrows) {
  Store store(db_);
  ServiceOptions options;
  options.workers = 1;
  RunService service(store, options);
  service.Start();
  const SubmitOutcome out = service.Submit(Paper(600), "");
  WaitUntilRunning(service, out.run_ids[0]);
  EXPECT_EQ(store.GetRun(out.run_ids[1])->state, RunState::kQueued);
  EXPECT_EQ(service.Cancel(out.run_ids[1], milliseconds(0)), CancelOutcome::kCancelled);
  EXPECT_EQ(store.GetRun(out.run_ids[1])->state, RunState::kCancelled);
  const double p0 = *service.Progress(out.run_ids[0]);
  std::this_thread::sleep_for(milliseconds(300));
  const double p1 = *service.Progress(out.run_ids[0]);
  EXPECT_GT(p1, p0);
  EXPECT_LT(p1, 1.0);
  EXPECT_EQ(service.Cancel(out.run_ids[0], std::chrono::seconds(5)), CancelOutcome::kCancelled);
}

TEST_F(RunServiceTest, DeletingARunningRunStopsItAndRemovesIt) {
  Store store(db_);
  ServiceOptions options;
  options.workers = 1;
  RunService service(store, options);
  service.Start();
  const SubmitOutcome long_job = service.Submit(Paper(600, {0}), "");
  WaitUntilRunning(service, long_job.run_ids[0]);
  EXPECT_TRUE(service.Delete(long_job.run_ids[0]));
  EXPECT_FALSE(store.GetRun(long_job.run_ids[0]));
  EXPECT_FALSE(store.GetJob(long_job.job_id));
  EXPECT_FALSE(service.Delete(long_job.run_ids[0]));
  // The worker is free again.
  const SubmitOutcome next = service.Submit(Paper(0.2, {1}), "");
  ASSERT_EQ(service.WaitForRuns(next.run_ids, std::chrono::minutes(1)), WaitOutcome::kEnded);
  EXPECT_EQ(store.GetRun(next.run_ids[0])->state, RunState::kSucceeded);
  EXPECT_FALSE(store.GetRun(long_job.run_ids[0]));
}

TEST_F(RunServiceTest, ShutdownInterruptsRunningRunsAndARestartResumesQueuedOnes) {
  std::int64_t running = 0, queued = 0;
  {
    Store store(db_);
    ServiceOptions options;
    options.workers = 1;
    RunService service(store, options);
    service.Start();
    running = service.Submit(Paper(600, {0}), "").run_ids[0];
    queued = service.Submit(Paper(0.2, {1}), "").run_ids[0];
    WaitUntilRunning(service, running);
    service.Shutdown();
    EXPECT_EQ(store.GetRun(running)->state, RunState::kInterrupted);
    EXPECT_EQ(store.GetRun(running)->error_reason, "interrupted");
    EXPECT_EQ(store.GetRun(queued)->state, RunState::kQueued);
    EXPECT_EQ(service.Submit(Paper(0.2), "").kind, SubmitOutcome::Kind::kStopping);
  }
  Store store(db_);
  RunService service(store, {});
  const StartReport report = service.Start();
  EXPECT_EQ(report.queued, 1u);
  ASSERT_EQ(service.WaitForRuns({queued}, std::chrono::minutes(1)), WaitOutcome::kEnded);
  EXPECT_EQ(store.GetRun(queued)->state, RunState::kSucceeded);
  EXPECT_EQ(store.GetRun(running)->state, RunState::kInterrupted);
}

TEST_F(RunServiceTest, RunsLeftRunningByACrashAreRerun) {
  std::int64_t id = 0;
  {
    Store store(db_);
    RunService service(store, {});  // never started: nothing runs
    id = service.Submit(Paper(0.2, {0}), "").run_ids[0];
    ASSERT_TRUE(store.MarkRunning(id, NowMs()));  // a worker took it, then the process died
  }
  Store store(db_);
  RunService service(store, {});
  const StartReport report = service.Start();
  EXPECT_EQ(report.recovery.requeued, std::vector<std::int64_t>{id});
  ASSERT_EQ(service.WaitForRuns({id}, std::chrono::minutes(1)), WaitOutcome::kEnded);
  EXPECT_EQ(store.GetRun(id)->state, RunState::kSucceeded);
  EXPECT_EQ(store.GetRun(id)->attempts, 2);
}

TEST_F(RunServiceTest, RefusesWorkBeyondTheLimitsWithTheLimitInTheMessage) {
  Store store(db_);
  ServiceOptions options;
  options.workers = 1;
  options.limits.max_duration = 100;
  options.limits.max_samples = 50000;
  options.limits.max_queue = 1;
  RunService service(store, options);
  service.Start();
  const SubmitOutcome too_long = service.Submit(Paper(150, {0}), "");
  ASSERT_EQ(too_long.kind, SubmitOutcome::Kind::kOverLimit);
  EXPECT_EQ(too_long.issues[0].pointer, "/simulation/duration");
  EXPECT_NE(too_long.issues[0].message.find("100"), std::string::npos);
  ASSERT_EQ(too_long.issues.size(), 2u);  // 150 s at 1 kHz is also too many samples
  EXPECT_EQ(too_long.issues[1].pointer, "/simulation/record_rate");
  EXPECT_NE(too_long.issues[1].message.find("50000"), std::string::npos);

  // Two controllers are two runs: more than a queue of one can ever hold.
  const SubmitOutcome crowd = service.Submit(Paper(1), "");
  ASSERT_EQ(crowd.kind, SubmitOutcome::Kind::kOverLimit);
  ASSERT_EQ(crowd.issues.size(), 1u);
  EXPECT_EQ(crowd.issues[0].pointer, "/controllers");
  EXPECT_NE(crowd.issues[0].message.find("more than the 1 "), std::string::npos);

  const SubmitOutcome first = service.Submit(Paper(40, {0}), "");
  WaitUntilRunning(service, first.run_ids[0]);
  const SubmitOutcome second = service.Submit(Paper(1, {1}), "");  // queued behind it
  ASSERT_EQ(second.kind, SubmitOutcome::Kind::kAccepted);
  const SubmitOutcome full = service.Submit(Paper(1, {1}), "");
  ASSERT_EQ(full.kind, SubmitOutcome::Kind::kQueueFull);
  EXPECT_NE(full.message.find("at most 1 "), std::string::npos);
  EXPECT_EQ(store.CountStates().total, 2);  // nothing stored
  service.Cancel(first.run_ids[0], std::chrono::seconds(5));
}

TEST_F(RunServiceTest, LimitsArePrintedExactly) {
  Store store(db_);
  RunService service(store, {});
  Scenario s = Paper(1);
  s.simulation.max_rhs_evals = 500000001;
  const std::vector<ScenarioIssue> issues = service.CheckLimits(s);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].message,
            "a budget of 500000001 right-hand-side evaluations exceeds the limit of 500000000");
}

TEST_F(RunServiceTest, ARetryIsReplayedEvenWhenTheQueueIsFullOrTheServiceStops) {
  Store store(db_);
  ServiceOptions options;
  options.workers = 1;
  options.limits.max_queue = 1;
  RunService service(store, options);
  service.Start();
  const SubmitOutcome first = service.Submit(Paper(40, {0}), "first");
  WaitUntilRunning(service, first.run_ids[0]);
  const SubmitOutcome second = service.Submit(Paper(1, {1}), "second");  // fills the queue
  ASSERT_EQ(service.Submit(Paper(1, {0}), "").kind, SubmitOutcome::Kind::kQueueFull);
  const SubmitOutcome retry = service.Submit(Paper(1, {1}), "second");
  EXPECT_EQ(retry.kind, SubmitOutcome::Kind::kReplayed);
  EXPECT_EQ(retry.run_ids, second.run_ids);
  EXPECT_EQ(service.Submit(Paper(2, {1}), "second").kind, SubmitOutcome::Kind::kKeyConflict);
  service.Shutdown();
  const SubmitOutcome late = service.Submit(Paper(40, {0}), "first");
  EXPECT_EQ(late.kind, SubmitOutcome::Kind::kReplayed);
  EXPECT_EQ(late.job_id, first.job_id);
  EXPECT_EQ(service.Submit(Paper(1, {0}), "third").kind, SubmitOutcome::Kind::kStopping);
  EXPECT_EQ(store.CountStates().total, 2);
}

TEST_F(RunServiceTest, AWaitThatAShutdownEndsReportsWhatTheStoreRecords) {
  Store store(db_);
  ServiceOptions options;
  options.workers = 1;
  RunService service(store, options);
  service.Start();
  const SubmitOutcome job = service.Submit(Paper(600), "");  // one runs, one waits
  WaitUntilRunning(service, job.run_ids[0]);
  WaitOutcome waited = WaitOutcome::kEnded;
  std::thread waiter([&] { waited = service.WaitForRuns(job.run_ids, std::chrono::minutes(5)); });
  std::this_thread::sleep_for(milliseconds(50));
  service.Shutdown();
  waiter.join();
  EXPECT_EQ(waited, WaitOutcome::kStopping);
  EXPECT_EQ(store.GetRun(job.run_ids[0])->state, RunState::kInterrupted);
  EXPECT_EQ(store.GetRun(job.run_ids[1])->state, RunState::kQueued);
  // Once stopped, a wait returns at once, whatever the runs.
  EXPECT_EQ(service.WaitForRuns(job.run_ids, std::chrono::minutes(5)), WaitOutcome::kStopping);
}

TEST_F(RunServiceTest, ARunWhoseStartCannotBeRecordedEndsFailedNotQueuedForever) {
  {  // The database refuses to record any run as running.
    Store store(db_);
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(db_.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db,
                           "CREATE TRIGGER refuse_start BEFORE UPDATE OF state ON runs "
                           "WHEN NEW.state = 'running' BEGIN SELECT RAISE(ABORT, 'refused'); END",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  }
  Store store(db_);
  RunService service(store, {});
  service.Start();
  const SubmitOutcome job = service.Submit(Paper(0.2, {1}), "");
  ASSERT_EQ(service.WaitForRuns(job.run_ids, std::chrono::minutes(1)), WaitOutcome::kEnded);
  const RunRecord run = *store.GetRun(job.run_ids[0]);
  EXPECT_EQ(run.state, RunState::kFailed);
  EXPECT_EQ(run.error_reason, "internal");
  EXPECT_NE(run.error_message.find("could not be started"), std::string::npos);
  EXPECT_TRUE(run.finished_ms);
}

TEST_F(RunServiceTest, IdempotencyKeysReplayOrConflict) {
  Store store(db_);
  RunService service(store, {});
  const SubmitOutcome a = service.Submit(Paper(0.2), "k1");
  const SubmitOutcome b = service.Submit(Paper(0.2), "k1");
  EXPECT_EQ(b.kind, SubmitOutcome::Kind::kReplayed);
  EXPECT_EQ(b.job_id, a.job_id);
  EXPECT_EQ(b.run_ids, a.run_ids);
  EXPECT_EQ(service.Submit(Paper(0.3), "k1").kind, SubmitOutcome::Kind::kKeyConflict);
  EXPECT_EQ(store.CountStates().total, 2);
}

}  // namespace
}  // namespace nonholo
