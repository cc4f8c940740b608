// The SQLite store: migrations, pragmas, jobs and idempotency, the run lifecycle in single
// transactions, chunked series, deletion, listing and start-up recovery.
#include "server/store/store.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cmath>
#include <fstream>

#include "server/store/series_codec.h"
#include "test_server.h"

namespace nonholo {
namespace {

using testing::TempDir;

NewJob TwoRunJob(const std::string& key = "", const std::string& scenario = "{\"a\":1}") {
  NewJob job;
  job.name = "paper-cdc2022";
  job.scenario_json = scenario;
  job.duration = 4.0;
  job.idempotency_key = key;
  job.runs = {{0, "single_stage", "proposed"}, {1, "double_stage", "baseline"}};
  return job;
}

Series MakeSeries(std::size_t rows) {
  Series s;
  s.rate = 1000;
  s.names = {"t", "e_q.x"};
  s.units = {"s", "m"};
  s.columns.resize(2);
  for (std::size_t k = 0; k < rows; ++k) {
    s.columns[0].push_back(static_cast<double>(k) / 1000.0);
    s.columns[1].push_back(std::cos(0.01 * static_cast<double>(k)));
  }
  return s;
}

std::string Pragma(const std::string& db, const std::string& sql) {
  sqlite3* c = nullptr;
  sqlite3_open(db.c_str(), &c);
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(c, sql.c_str(), -1, &s, nullptr);
  std::string out;
  if (sqlite3_step(s) == SQLITE_ROW) {
    const unsigned char* text = sqlite3_column_text(s, 0);
    out = text ? reinterpret_cast<const char*>(text) : "";
  }
  sqlite3_finalize(s);
  sqlite3_close(c);
  return out;
}

TEST(Store, CreatesTheSchemaInWalModeAndReopens) {
  TempDir dir;
  const std::string db = (dir.path() / "a.db").string();
  {
    Store store(db);
    EXPECT_EQ(store.SchemaVersion(), 2);
    EXPECT_EQ(store.IntegrityCheck(), "ok");
  }
  EXPECT_EQ(Pragma(db, "PRAGMA journal_mode"), "wal");
  Store again(db);
  EXPECT_EQ(again.SchemaVersion(), 2);
}

TEST(Store, RefusesAFileThatIsNotADatabase) {
  TempDir dir;
  const std::filesystem::path db = dir.path() / "junk.db";
  std::ofstream(db) << std::string(8192, 'x');
  EXPECT_THROW(Store(db.string()), StoreError);
}

TEST(Store, RefusesASchemaNewerThanItKnows) {
  TempDir dir;
  const std::string db = (dir.path() / "new.db").string();
  { Store store(db); }
  Pragma(db, "PRAGMA user_version = 99");
  EXPECT_THROW(Store{db}, StoreError);
}

TEST(Store, JobsRunsAndIdempotency) {
  TempDir dir;
  Store store((dir.path() / "a.db").string());
  const CreateJobOutcome a = store.CreateJob(TwoRunJob("key-1"), 1000);
  ASSERT_EQ(a.kind, CreateJobOutcome::Kind::kCreated);
  ASSERT_EQ(a.run_ids.size(), 2u);
  const CreateJobOutcome replay = store.CreateJob(TwoRunJob("key-1"), 2000);
  EXPECT_EQ(replay.kind, CreateJobOutcome::Kind::kReplayed);
  EXPECT_EQ(replay.job_id, a.job_id);
  EXPECT_EQ(replay.run_ids, a.run_ids);
  const CreateJobOutcome conflict = store.CreateJob(TwoRunJob("key-1", "{\"a\":2}"), 3000);
  EXPECT_EQ(conflict.kind, CreateJobOutcome::Kind::kKeyConflict);
  const CreateJobOutcome other = store.CreateJob(TwoRunJob(), 4000);
  EXPECT_NE(other.job_id, a.job_id);

  const std::optional<JobRecord> job = store.GetJob(a.job_id);
  ASSERT_TRUE(job);
  EXPECT_EQ(job->run_ids, a.run_ids);
  EXPECT_EQ(job->scenario_json, "{\"a\":1}");
  const std::optional<RunRecord> run = store.GetRun(a.run_ids[1]);
  ASSERT_TRUE(run);
  EXPECT_EQ(run->state, RunState::kQueued);
  EXPECT_EQ(run->controller, "double_stage");
  EXPECT_EQ(run->controller_index, 1);
  EXPECT_EQ(run->created_ms, 1000);
  EXPECT_EQ(store.QueuedRunIds().size(), 4u);
  EXPECT_FALSE(store.GetRun(999));
  EXPECT_FALSE(store.GetJob(999));
}

TEST(Store, FinishWritesSeriesMetricsAndStatusTogether) {
  TempDir dir;
  Store store((dir.path() / "a.db").string());
  const std::int64_t id = store.CreateJob(TwoRunJob(), 0).run_ids[0];
  EXPECT_FALSE(store.FinishRun(id, FinishedRun{}));  // not running yet
  ASSERT_TRUE(store.MarkRunning(id, 10));
  EXPECT_FALSE(store.MarkRunning(id, 11));  // already running
  const Series series = MakeSeries(3 * kChunkRows + 17);
  FinishedRun end;
  end.state = RunState::kSucceeded;
  end.finished_ms = 20;
  end.metrics_json = "{\"m\":1}";
  end.assumptions_json = "{\"a\":2}";
  end.t_reached = 12.3;
  end.stats.rhs_evals = 42;
  end.series = &series;
  ASSERT_TRUE(store.FinishRun(id, end));
  const RunRecord run = *store.GetRun(id);
  EXPECT_EQ(run.state, RunState::kSucceeded);
  EXPECT_EQ(run.attempts, 1);
  EXPECT_EQ(run.metrics_json, "{\"m\":1}");
  EXPECT_EQ(run.series_rows, static_cast<std::int64_t>(series.rows()));
  EXPECT_EQ(run.series_names, series.names);
  EXPECT_EQ(run.series_units, series.units);
  EXPECT_EQ(run.stats.rhs_evals, 42);
  EXPECT_DOUBLE_EQ(*run.t_reached, 12.3);

  const auto all = store.ReadSeries(id, {0, 1}, 0, series.rows());
  EXPECT_EQ(all[0], series.columns[0]);
  EXPECT_EQ(all[1], series.columns[1]);
  // A window across chunk boundaries.
  const std::size_t b = kChunkRows - 5, e = 2 * kChunkRows + 9;
  const auto window = store.ReadSeries(id, {1}, b, e);
  ASSERT_EQ(window[0].size(), e - b);
  for (std::size_t k = b; k < e; ++k) EXPECT_EQ(window[0][k - b], series.columns[1][k]);
  EXPECT_TRUE(store.ReadSeries(id, {1}, 5, 5)[0].empty());
  // Past the end: clipped.
  EXPECT_EQ(store.ReadSeries(id, {1}, series.rows() - 2, series.rows() + 50)[0].size(), 2u);
  EXPECT_FALSE(store.FinishRun(id, end));  // already finished

  // Whole decoded columns, served from the cache the second time; gone with the run.
  const std::vector<Store::Column> cols = store.ReadColumns(id, series.rows(), {1, 0});
  EXPECT_EQ(*cols[0], series.columns[1]);
  EXPECT_EQ(*cols[1], series.columns[0]);
  EXPECT_EQ(store.ReadColumns(id, series.rows(), {1})[0], cols[0]);  // the same object
  ASSERT_TRUE(store.DeleteRun(id));
  EXPECT_TRUE(store.ReadColumns(id, series.rows(), {1})[0]->empty());
}

TEST(Store, DeleteRemovesRunSeriesAndFinallyTheJob) {
  TempDir dir;
  const std::string db = (dir.path() / "a.db").string();
  Store store(db);
  const CreateJobOutcome job = store.CreateJob(TwoRunJob(), 0);
  const Series series = MakeSeries(5000);
  for (std::int64_t id : job.run_ids) {
    ASSERT_TRUE(store.MarkRunning(id, 1));
    FinishedRun end;
    end.series = &series;
    ASSERT_TRUE(store.FinishRun(id, end));
  }
  EXPECT_TRUE(store.DeleteRun(job.run_ids[0]));
  EXPECT_FALSE(store.DeleteRun(job.run_ids[0]));
  EXPECT_FALSE(store.GetRun(job.run_ids[0]));
  EXPECT_TRUE(store.GetJob(job.job_id));
  EXPECT_TRUE(store.DeleteRun(job.run_ids[1]));
  EXPECT_FALSE(store.GetJob(job.job_id));
  EXPECT_EQ(Pragma(db, "SELECT COUNT(*) FROM series_chunks"), "0");
  EXPECT_EQ(Pragma(db, "SELECT COUNT(*) FROM series_columns"), "0");
}

TEST(Store, CancelQueuedOnlyTouchesQueuedRuns) {
  TempDir dir;
  Store store((dir.path() / "a.db").string());
  const CreateJobOutcome job = store.CreateJob(TwoRunJob(), 0);
  EXPECT_TRUE(store.CancelQueued(job.run_ids[0], 5));
  EXPECT_FALSE(store.CancelQueued(job.run_ids[0], 6));
  EXPECT_EQ(store.GetRun(job.run_ids[0])->state, RunState::kCancelled);
  EXPECT_FALSE(store.MarkRunning(job.run_ids[0], 7));
  ASSERT_TRUE(store.MarkRunning(job.run_ids[1], 7));
  EXPECT_FALSE(store.CancelQueued(job.run_ids[1], 8));
}

TEST(Store, ListsNewestFirstWithFiltersAndPages) {
  TempDir dir;
  Store store((dir.path() / "a.db").string());
  for (int i = 0; i < 5; ++i) {
    NewJob job = TwoRunJob();
    job.name = i % 2 ? "odd_50%" : "even";
    store.CreateJob(job, i);
  }
  RunQuery q;
  q.limit = 4;
  const auto first = store.ListRuns(q);
  ASSERT_EQ(first.size(), 4u);
  EXPECT_EQ(first[0].id, 10);
  EXPECT_EQ(first[3].id, 7);
  q.before_id = first.back().id;
  q.limit = 100;
  EXPECT_EQ(store.ListRuns(q).size(), 6u);
  RunQuery by_controller;
  by_controller.controller = "double_stage";
  EXPECT_EQ(store.ListRuns(by_controller).size(), 5u);
  RunQuery by_name;
  by_name.name_contains = "50%";  // LIKE wildcards are literal
  EXPECT_EQ(store.ListRuns(by_name).size(), 4u);
  by_name.name_contains = "0%";
  EXPECT_EQ(store.ListRuns(by_name).size(), 4u);
  by_name.name_contains = "x%";
  EXPECT_TRUE(store.ListRuns(by_name).empty());
  store.MarkRunning(1, 0);
  RunQuery by_state;
  by_state.states = {RunState::kRunning, RunState::kSucceeded};
  ASSERT_EQ(store.ListRuns(by_state).size(), 1u);
  EXPECT_EQ(store.CountStates().running, 1);
  EXPECT_EQ(store.CountStates().queued, 9);
  EXPECT_EQ(store.CountStates().total, 10);
}

TEST(Store, RecoveryRequeuesRunningRunsThenInterruptsThem) {
  TempDir dir;
  Store store((dir.path() / "a.db").string());
  const std::int64_t id = store.CreateJob(TwoRunJob(), 0).run_ids[0];
  ASSERT_TRUE(store.MarkRunning(id, 1));
  RecoveryReport r = store.Recover(2, 5);
  EXPECT_EQ(r.requeued, std::vector<std::int64_t>{id});
  EXPECT_EQ(store.GetRun(id)->state, RunState::kQueued);
  ASSERT_TRUE(store.MarkRunning(id, 6));  // second start
  r = store.Recover(2, 7);
  EXPECT_TRUE(r.requeued.empty());
  EXPECT_EQ(r.interrupted, std::vector<std::int64_t>{id});
  const RunRecord run = *store.GetRun(id);
  EXPECT_EQ(run.state, RunState::kInterrupted);
  EXPECT_EQ(run.error_reason, "interrupted");
  EXPECT_EQ(run.finished_ms, 7);
}

TEST(Store, StateNames) {
  for (RunState s : {RunState::kQueued, RunState::kRunning, RunState::kSucceeded, RunState::kFailed,
                     RunState::kCancelled, RunState::kInterrupted}) {
    EXPECT_EQ(ParseRunState(ToString(s)), s);
  }
  EXPECT_FALSE(ParseRunState("done"));
  EXPECT_FALSE(IsTerminal(RunState::kRunning));
  EXPECT_TRUE(IsTerminal(RunState::kInterrupted));
}

}  // namespace
}  // namespace nonholo
