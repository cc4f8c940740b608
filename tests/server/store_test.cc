// The SQLite store: migrations, pragmas, jobs and idempotency, the run lifecycle in single
// transactions, chunked series, deletion, listing and start-up recovery.
#include "server/store/store.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <span>
#include <thread>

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

/// Starts and finishes run `id` with `series`.
void FinishWithSeries(Store& store, std::int64_t id, const Series& series) {
  ASSERT_TRUE(store.MarkRunning(id, 1));
  FinishedRun end;
  end.series = &series;
  ASSERT_TRUE(store.FinishRun(id, end));
}

/// A new job's first run, finished with `series`; its id.
std::int64_t StoreFinishedRun(Store& store, const Series& series) {
  const std::int64_t id = store.CreateJob(TwoRunJob(), 0).run_ids[0];
  FinishWithSeries(store, id, series);
  return id;
}

/// Rows [begin, end) of `columns` of a run, read through a SeriesCursor.
std::vector<std::vector<double>> ReadWindow(Store& store, std::int64_t run,
                                            const std::vector<int>& columns, std::size_t begin,
                                            std::size_t end) {
  std::vector<std::vector<double>> out(columns.size());
  SeriesCursor cursor(store, run, columns, begin, end);
  while (cursor.Next()) {
    for (std::size_t i = 0; i < columns.size(); ++i) {
      out[i].insert(out[i].end(), cursor.block()[i].begin(), cursor.block()[i].end());
    }
  }
  return out;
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
    EXPECT_EQ(store.SchemaVersion(), 3);
    EXPECT_EQ(store.IntegrityCheck(), "ok");
  }
  EXPECT_EQ(Pragma(db, "PRAGMA journal_mode"), "wal");
  Store again(db);
  EXPECT_EQ(again.SchemaVersion(), 3);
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

  EXPECT_EQ(ReadWindow(store, id, {0, 1}, 0, series.rows()), series.columns);
  // A window across chunk boundaries, in blocks of at most one chunk.
  const std::size_t b = kChunkRows - 5, e = 2 * kChunkRows + 9;
  SeriesCursor cursor(store, id, {1}, b, e);
  std::vector<std::size_t> starts;
  while (cursor.Next()) starts.push_back(cursor.row());
  EXPECT_EQ(starts, std::vector<std::size_t>({b, kChunkRows, 2 * kChunkRows}));
  const std::vector<double> window = ReadWindow(store, id, {1}, b, e)[0];
  ASSERT_EQ(window.size(), e - b);
  for (std::size_t k = b; k < e; ++k) EXPECT_EQ(window[k - b], series.columns[1][k]);
  EXPECT_TRUE(ReadWindow(store, id, {1}, 5, 5)[0].empty());
  EXPECT_FALSE(store.FinishRun(id, end));  // already finished

  // Decoded chunks come from the cache the second time; they go with the run.
  const std::vector<Chunk> chunk = store.ReadChunks(id, {1, 0}, 1);
  EXPECT_EQ(chunk[0]->size(), kChunkRows);
  EXPECT_EQ((*chunk[1])[0], series.columns[0][kChunkRows]);
  EXPECT_EQ(store.ReadChunks(id, {1}, 1)[0], chunk[0]);  // the same object
  ASSERT_TRUE(store.DeleteRun(id));
  EXPECT_THROW(store.ReadChunks(id, {1}, 1), StoreError);
}

TEST(Store, ChunksEncodedDuringTheRunAreStoredAsTheyAre) {
  // A run's encoder has the first two full chunks (of the first 2.5 chunks' rows); the store
  // takes those and encodes the rest: the series reads back whole.
  TempDir dir;
  Store store((dir.path() / "a.db").string());
  const std::int64_t id = store.CreateJob(TwoRunJob(), 0).run_ids[0];
  const Series series = MakeSeries(3 * kChunkRows + 17);
  Series first = series;
  for (auto& column : first.columns) column.resize(5 * kChunkRows / 2);
  ChunkEncoder encoder;
  encoder.EncodeFull(first.columns);
  ASSERT_EQ(encoder.chunks().size(), 2u);
  EXPECT_EQ(encoder.chunks()[1].size(), 2u);
  ASSERT_TRUE(store.MarkRunning(id, 1));
  FinishedRun end;
  end.series = &series;
  end.encoded_chunks = &encoder.chunks();
  ASSERT_TRUE(store.FinishRun(id, end));
  EXPECT_EQ(ReadWindow(store, id, {0, 1}, 0, series.rows()), series.columns);
}

TEST(Store, ConcurrentReadersDecodeEachChunkOnceWithinTheDecodingBudget) {
  TempDir dir;
  Store store((dir.path() / "a.db").string());
  const Series series = MakeSeries(64 * kChunkRows);
  const std::int64_t id = StoreFinishedRun(store, series);
  std::vector<std::thread> readers;
  std::atomic<int> wrong{0};
  for (int i = 0; i < 12; ++i) {
    readers.emplace_back([&] {
      if (ReadWindow(store, id, {0, 1}, 0, series.rows()) != series.columns) ++wrong;
    });
  }
  for (std::thread& t : readers) t.join();
  EXPECT_EQ(wrong, 0);
  const ChunkCacheStats stats = store.chunk_cache_stats();
  EXPECT_EQ(stats.decodes, 2u * 64);  // 12 readers, one decode per chunk
  EXPECT_EQ(stats.hits + stats.shared, 11u * 2 * 64);
  EXPECT_LE(stats.peak_decoding, Store::kMaxDecodingBytes);
  EXPECT_LE(stats.bytes, Store::kChunkCacheBytes);
}

TEST(Store, AShortOrMissingChunkIsAnErrorNotAShortAnswer) {
  TempDir dir;
  const std::string db = (dir.path() / "a.db").string();
  Store store(db);
  const Series series = MakeSeries(3 * kChunkRows);
  const std::int64_t id = StoreFinishedRun(store, series);
  {  // Damage the store behind its back: one chunk is shorter, another is gone.
    sqlite3* c = nullptr;
    sqlite3_open(db.c_str(), &c);
    const std::string blob = EncodeChunk(std::span<const double>(series.columns[1].data(), 10));
    sqlite3_stmt* s = nullptr;
    sqlite3_prepare_v2(c, "UPDATE series_chunks SET data = ? WHERE col = 1 AND chunk = 1", -1, &s,
                       nullptr);
    sqlite3_bind_blob(s, 1, blob.data(), static_cast<int>(blob.size()), SQLITE_STATIC);
    sqlite3_step(s);
    sqlite3_finalize(s);
    sqlite3_exec(c, "DELETE FROM series_chunks WHERE col = 0 AND chunk = 2", nullptr, nullptr,
                 nullptr);
    sqlite3_close(c);
  }
  EXPECT_THROW(ReadWindow(store, id, {1}, 0, series.rows()), StoreError);
  EXPECT_THROW(ReadWindow(store, id, {0}, 2 * kChunkRows, series.rows()), StoreError);
  EXPECT_EQ(ReadWindow(store, id, {1}, kChunkRows, kChunkRows + 10)[0].size(), 10u);
}

TEST(Store, DeleteRemovesRunSeriesAndFinallyTheJob) {
  TempDir dir;
  const std::string db = (dir.path() / "a.db").string();
  Store store(db);
  const Series series = MakeSeries(5000);
  const CreateJobOutcome job = store.CreateJob(TwoRunJob(), 0);
  for (std::int64_t id : job.run_ids) FinishWithSeries(store, id, series);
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

TEST(Store, TheNameFilterIgnoresCaseInEveryScript) {
  TempDir dir;
  Store store((dir.path() / "a.db").string());
  for (const char* name : {"Ärger im Ödland", "ΟΔΥΣΣΕΙΑ", "Жуковский", "plain ASCII", "Straße"}) {
    NewJob job = TwoRunJob();
    job.name = name;
    store.CreateJob(job, 0);
  }
  const auto count = [&](const std::string& q) {
    RunQuery query;
    query.name_contains = q;
    return store.ListRuns(query).size() / 2;  // two runs per job
  };
  EXPECT_EQ(count("ärger IM öd"), 1u);
  EXPECT_EQ(count("ÄRGER"), 1u);
  EXPECT_EQ(count("οδυσσεια"), 1u);
  EXPECT_EQ(count("Οδυσσεια"), 1u);
  EXPECT_EQ(count("ςεια"), 1u);  // final sigma folds like sigma
  EXPECT_EQ(count("жуков"), 1u);
  EXPECT_EQ(count("PLAIN ascii"), 1u);
  EXPECT_EQ(count("STRASSE"), 0u);  // no folding to several characters
  EXPECT_EQ(count("STRAẞE"), 1u);   // capital sharp s folds to ß
  EXPECT_EQ(count("\xff"), 0u);     // bytes that are not UTF-8 match themselves only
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
