// The study tables of the store: creation and listing, batches of sample rows (one transaction,
// never a row twice), counts, sorted and filtered pages with keyset cursors, recovery, merging
// another database's rows, and the size of a row on disk.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <set>

#include "server/store/store.h"
#include "test_server.h"

namespace nonholo {
namespace {

using testing::TempDir;

NewStudy MakeNewStudy(std::int64_t samples = 10, std::string document = "{\"doc\":1}") {
  NewStudy s;
  s.name = "mc";
  s.description = "a study";
  s.document = std::move(document);
  s.design = "monte_carlo";
  s.samples = samples;
  s.controllers = 2;
  return s;
}

/// The rows of sample k: controller 0 succeeds, controller 1 fails (diverged) on odd k.
std::vector<SampleRow> Rows(std::uint64_t k) {
  std::vector<SampleRow> rows(2);
  for (std::size_t c = 0; c < 2; ++c) {
    SampleRow& r = rows[c];
    r.sample = k;
    r.controller = c;
    r.values = {0.1 * static_cast<double>(k), 3.0};
    r.numbers = r.values;
    r.t_reached = 4.0;
    for (std::size_t m = 0; m < kSampleMetricCount; ++m) {
      r.metrics[m] = 100.0 + static_cast<double>((k * 7) % 10) + 0.5 * static_cast<double>(c) +
                     static_cast<double>(m);
    }
    r.metrics[5] = std::numeric_limits<double>::infinity();  // e_q.settling_time: never settles
    r.t_norm = 0.25;
    if (c == 0) r.assumption2 = true;
    r.rhs_evals = 12345;
    r.wall_time = 0.01;
  }
  if (k % 2 == 1) {
    rows[1].status = RunStatus::kFailed;
    rows[1].reason = FailureReason::kDiverged;
    rows[1].message = "diverged at t = 1 s";
    rows[1].t_reached = 1.0;
    rows[1].metrics[0] = std::nan("");
  }
  return rows;
}

std::vector<SampleRow> Batch(std::uint64_t from, std::uint64_t to) {
  std::vector<SampleRow> rows;
  for (std::uint64_t k = from; k < to; ++k) {
    for (const SampleRow& r : Rows(k)) rows.push_back(r);
  }
  return rows;
}

std::int64_t Count(const StudyRecord& s, const std::string& status, const std::string& reason) {
  for (const StudyCount& c : s.counts) {
    if (c.status == status && c.reason == reason) return c.n;
  }
  return 0;
}

StudyRowQuery All(std::int64_t id) {
  StudyRowQuery q;
  q.study_id = id;
  return q;
}

class StudyStoreTest : public ::testing::Test {
 protected:
  TempDir dir_;
  Store store_{(dir_.path() / "s.db").string()};
};

TEST_F(StudyStoreTest, TheSampleTableHasAColumnPerMetric) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((dir_.path() / "s.db").c_str(), &db), SQLITE_OK);
  sqlite3_stmt* stmt = nullptr;
  sqlite3_prepare_v2(db, "SELECT name FROM pragma_table_info('study_samples')", -1, &stmt, nullptr);
  std::set<std::string> columns;
  while (sqlite3_step(stmt) == SQLITE_ROW) {
    columns.insert(reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0)));
  }
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  for (const SampleMetric& m : SampleMetrics()) {
    std::string column(m.name);
    std::replace(column.begin(), column.end(), '.', '_');
    EXPECT_TRUE(columns.contains(column)) << column;
  }
  EXPECT_TRUE(columns.contains("objective"));  // design optimize (migration 3)
  EXPECT_EQ(columns.size(), kSampleMetricCount + 13);
  EXPECT_EQ(store_.SchemaVersion(), 3);
}

TEST(StudyStore, AVersionOneDatabaseGainsTheStudyTables) {
  TempDir dir;
  const std::string path = (dir.path() / "v1.db").string();
  { Store store(path); }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db,
                         "DROP TABLE study_counts; DROP TABLE study_samples; DROP TABLE studies; "
                         "PRAGMA user_version = 1",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  Store store(path);
  EXPECT_EQ(store.SchemaVersion(), 3);
  EXPECT_EQ(store.CreateStudy(MakeNewStudy(), 0), 1);
}

TEST_F(StudyStoreTest, AnEvaluationsObjectiveRoundTripsInfinityAndAbsence) {
  const std::int64_t id = store_.CreateStudy(MakeNewStudy(), 0);
  std::vector<SampleRow> rows(2);
  rows[0].sample = rows[1].sample = 0;
  rows[1].controller = 1;
  rows[0].objective = HUGE_VAL;  // a failed evaluation
  rows[0].status = rows[1].status = RunStatus::kSucceeded;
  store_.AddStudyRows(id, rows);
  StudyRowQuery query;
  query.study_id = id;
  const std::vector<SampleRow> read = store_.ReadStudyRows(query);
  ASSERT_EQ(read.size(), 2u);
  EXPECT_EQ(read[0].objective, HUGE_VAL);
  EXPECT_FALSE(read[1].objective.has_value());
  EXPECT_TRUE(store_.LinkStudyComparisons(id, 7, std::nullopt));
  EXPECT_EQ(store_.GetStudy(id)->tuned_job_id, 7);
  EXPECT_FALSE(store_.GetStudy(id)->validation_study_id.has_value());
}

TEST_F(StudyStoreTest, CreateGetListAndFind) {
  const std::int64_t a = store_.CreateStudy(MakeNewStudy(), 1000);
  NewStudy other = MakeNewStudy(4, "{\"doc\":2}");
  other.name = "grid of R";
  const std::int64_t b = store_.CreateStudy(other, 2000);
  const std::optional<StudyRecord> got = store_.GetStudy(a);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->name, "mc");
  EXPECT_EQ(got->state, StudyState::kQueued);
  EXPECT_EQ(got->samples, 10);
  EXPECT_EQ(got->controllers, 2);
  EXPECT_EQ(got->created_ms, 1000);
  EXPECT_FALSE(got->started_ms);
  EXPECT_EQ(got->executor, "local");
  EXPECT_FALSE(store_.GetStudy(424242));

  std::vector<StudyRecord> all = store_.ListStudies({});
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].id, b);  // newest first
  StudyQuery q;
  q.name_contains = "of R";
  EXPECT_EQ(store_.ListStudies(q).size(), 1u);
  q = {};
  q.before_id = b;
  ASSERT_EQ(store_.ListStudies(q).size(), 1u);
  EXPECT_EQ(store_.ListStudies(q)[0].id, a);
  q = {};
  q.states = {StudyState::kRunning};
  EXPECT_TRUE(store_.ListStudies(q).empty());

  EXPECT_EQ(store_.FindStudies("{\"doc\":1}", 0, 1), std::vector<std::int64_t>{a});
  EXPECT_TRUE(store_.FindStudies("{\"doc\":1}", 1, 2).empty());
  EXPECT_EQ(store_.QueuedStudyIds(), (std::vector<std::int64_t>{a, b}));
}

TEST_F(StudyStoreTest, BatchesStoreEachRowOnceAndCount) {
  const std::int64_t id = store_.CreateStudy(MakeNewStudy(), 0);
  ASSERT_TRUE(store_.StartStudy(id, 5));
  EXPECT_FALSE(store_.StartStudy(id, 6));  // running already
  StudyBatchOutcome out = store_.AddStudyRows(id, Batch(0, 4));
  EXPECT_TRUE(out.found);
  EXPECT_EQ(out.samples_added, 4);
  EXPECT_EQ(out.samples_done, 4);
  // A batch overlapping what is stored adds only the new samples.
  out = store_.AddStudyRows(id, Batch(2, 6));
  EXPECT_EQ(out.samples_added, 2);
  EXPECT_EQ(out.samples_done, 6);
  out = store_.AddStudyRows(id, Batch(0, 6));
  EXPECT_EQ(out.samples_added, 0);
  const StudyRecord s = *store_.GetStudy(id);
  EXPECT_EQ(s.samples_done, 6);
  EXPECT_EQ(s.started_ms, 5);
  EXPECT_EQ(Count(s, "succeeded", ""), 9);
  EXPECT_EQ(Count(s, "failed", "diverged"), 3);
  EXPECT_EQ(store_.ReadStudyRows(All(id)).size(), 12u);

  std::vector<std::uint64_t> stored;
  store_.ForEachStoredSample(id, [&](std::uint64_t k) { stored.push_back(k); });
  EXPECT_EQ(stored, (std::vector<std::uint64_t>{0, 1, 2, 3, 4, 5}));

  std::vector<SampleRow> cancelled = Rows(7);
  cancelled[1].status = RunStatus::kCancelled;
  EXPECT_THROW(store_.AddStudyRows(id, cancelled), std::invalid_argument);
  EXPECT_FALSE(store_.AddStudyRows(424242, Rows(0)).found);
}

TEST_F(StudyStoreTest, RowsReadBackAsTheyWereStored) {
  const std::int64_t id = store_.CreateStudy(MakeNewStudy(), 0);
  store_.AddStudyRows(id, Rows(1));
  const std::vector<SampleRow> rows = store_.ReadStudyRows(All(id));
  ASSERT_EQ(rows.size(), 2u);
  const std::vector<SampleRow> want = Rows(1);
  for (std::size_t c = 0; c < 2; ++c) {
    EXPECT_EQ(rows[c].sample, 1u);
    EXPECT_EQ(rows[c].controller, c);
    EXPECT_EQ(rows[c].status, want[c].status);
    EXPECT_EQ(rows[c].reason, want[c].reason);
    EXPECT_EQ(rows[c].message, want[c].message);
    EXPECT_EQ(rows[c].values, want[c].values);
    EXPECT_TRUE(rows[c].numbers.empty());
    EXPECT_EQ(rows[c].t_reached, want[c].t_reached);
    for (std::size_t m = 0; m < kSampleMetricCount; ++m) {
      if (std::isnan(want[c].metrics[m])) {
        EXPECT_TRUE(std::isnan(rows[c].metrics[m]));
      } else {
        EXPECT_EQ(rows[c].metrics[m], want[c].metrics[m]) << m;
      }
    }
    EXPECT_EQ(rows[c].t_norm, 0.25);
    EXPECT_EQ(rows[c].assumption2, want[c].assumption2);
    EXPECT_EQ(rows[c].rhs_evals, 12345);
    EXPECT_EQ(rows[c].wall_time, 0.01);
  }
}

// Every failure reason reads back as itself, the plant's domain guard included.
TEST_F(StudyStoreTest, EveryFailureReasonReadsBack) {
  const std::int64_t id = store_.CreateStudy(MakeNewStudy(), 0);
  const FailureReason reasons[] = {FailureReason::kDiverged, FailureReason::kStepBudget,
                                   FailureReason::kWallTime, FailureReason::kStepSize,
                                   FailureReason::kDomain};
  for (std::size_t k = 0; k < std::size(reasons); ++k) {
    std::vector<SampleRow> rows = Rows(2 * k);
    rows[1].status = RunStatus::kFailed;
    rows[1].reason = reasons[k];
    store_.AddStudyRows(id, rows);
  }
  const std::vector<SampleRow> rows = store_.ReadStudyRows(All(id));
  ASSERT_EQ(rows.size(), 2 * std::size(reasons));
  for (std::size_t k = 0; k < std::size(reasons); ++k) {
    EXPECT_EQ(rows[2 * k + 1].reason, reasons[k]) << ToString(reasons[k]);
  }
}

TEST_F(StudyStoreTest, PagesSortByAnyMetricWithKeysetCursors) {
  const std::int64_t id = store_.CreateStudy(MakeNewStudy(20), 0);
  store_.AddStudyRows(id, Batch(0, 20));
  for (const bool descending : {false, true}) {
    StudyRowQuery all = All(id);
    all.metric = 0;  // e_q.table_norm, NaN (NULL) for the failed runs
    all.descending = descending;
    const std::vector<SampleRow> whole = store_.ReadStudyRows(all);
    ASSERT_EQ(whole.size(), 40u);
    // Pages of 7 rows, each after the last row of the previous one, give the same order.
    std::vector<SampleRow> paged;
    StudyRowQuery page = all;
    page.limit = 7;
    while (true) {
      const std::vector<SampleRow> rows = store_.ReadStudyRows(page);
      if (rows.empty()) break;
      paged.insert(paged.end(), rows.begin(), rows.end());
      page.after = StudyRowKey::Of(rows.back(), all.metric);
    }
    ASSERT_EQ(paged.size(), whole.size());
    for (std::size_t i = 0; i < whole.size(); ++i) {
      EXPECT_EQ(paged[i].sample, whole[i].sample);
      EXPECT_EQ(paged[i].controller, whole[i].controller);
    }
    // The succeeded runs' numbers in order; the failed runs worst: last ascending, first
    // descending.
    const std::size_t numbers = descending ? 10 : 0;
    for (std::size_t i = numbers + 1; i < numbers + 30; ++i) {
      const double a = whole[i - 1].metrics[0], b = whole[i].metrics[0];
      EXPECT_TRUE(descending ? a >= b : a <= b) << i;
    }
    const std::size_t failures = descending ? 0 : 30;
    for (std::size_t i = failures; i < failures + 10; ++i) {
      EXPECT_EQ(whole[i].status, RunStatus::kFailed) << i;
    }
  }
  StudyRowQuery failed = All(id);
  failed.status = RunStatus::kFailed;
  EXPECT_EQ(store_.ReadStudyRows(failed).size(), 10u);
  StudyRowQuery first = All(id);
  first.controller = 0;
  first.descending = true;
  first.limit = 3;
  const std::vector<SampleRow> top = store_.ReadStudyRows(first);
  ASSERT_EQ(top.size(), 3u);
  EXPECT_EQ(top[0].sample, 19u);
  EXPECT_EQ(top[2].sample, 17u);
  first.after = StudyRowKey{MetricRank::kNumber, std::nullopt, 17, 0};
  EXPECT_EQ(store_.ReadStudyRows(first)[0].sample, 16u);
}

TEST_F(StudyStoreTest, AFailedRunRanksWorseThanAnySuccessWhateverItsPartialMetrics) {
  // A failed run's metrics cover only [0, t_reached]: 1.0 here, below every success (100 and
  // more), and they ranked it the best ascending and the last descending ("worst samples").
  const std::int64_t id = store_.CreateStudy(MakeNewStudy(6), 0);
  std::vector<SampleRow> rows = Batch(0, 6);
  for (SampleRow& r : rows) {
    if (r.status == RunStatus::kFailed) r.metrics[0] = 1.0;
  }
  rows[2].metrics[0] = std::nan("");  // sample 1, controller 0: succeeded without a number
  store_.AddStudyRows(id, rows);
  const auto order = [&](bool descending, std::size_t limit) {
    std::vector<std::pair<std::uint64_t, std::size_t>> out;
    StudyRowQuery q = All(id);
    q.metric = 0;
    q.descending = descending;
    q.limit = limit;
    while (true) {
      const std::vector<SampleRow> page = store_.ReadStudyRows(q);
      for (const SampleRow& r : page) out.emplace_back(r.sample, r.controller);
      if (page.size() < limit) return out;
      q.after = StudyRowKey::Of(page.back(), q.metric);
    }
  };
  using Order = std::vector<std::pair<std::uint64_t, std::size_t>>;
  // Values (k * 7) % 10 + 0.5 c: k 0 -> 0, 2 -> 4, 3 -> 1, 4 -> 8, 5 -> 5; 1 (c = 0) is NaN.
  const Order best_first = {{0, 0}, {0, 1}, {3, 0}, {2, 0}, {2, 1}, {5, 0},
                            {4, 0}, {4, 1}, {1, 0}, {1, 1}, {3, 1}, {5, 1}};
  const Order worst_first = {{1, 1}, {3, 1}, {5, 1}, {1, 0}, {4, 1}, {4, 0},
                             {5, 0}, {2, 1}, {2, 0}, {3, 0}, {0, 1}, {0, 0}};
  for (const std::size_t limit : {100u, 1u, 5u}) {
    EXPECT_EQ(order(false, limit), best_first) << limit;
    EXPECT_EQ(order(true, limit), worst_first) << limit;
  }
}

TEST_F(StudyStoreTest, FinishRequeueRecoverAndDelete) {
  const std::int64_t id = store_.CreateStudy(MakeNewStudy(), 0);
  ASSERT_TRUE(store_.StartStudy(id, 1));
  ASSERT_TRUE(store_.RequeueStudy(id));
  EXPECT_EQ(store_.GetStudy(id)->state, StudyState::kQueued);
  // Found running at start-up: requeued while it makes progress ...
  ASSERT_TRUE(store_.StartStudy(id, 2));
  StudyRecoveryReport r = store_.RecoverStudies(2, 3);
  EXPECT_EQ(r.requeued, std::vector<std::int64_t>{id});
  ASSERT_TRUE(store_.StartStudy(id, 4));
  EXPECT_EQ(store_.GetStudy(id)->attempts, 2);
  // ... and interrupted after max_attempts starts in a row without a stored sample.
  r = store_.RecoverStudies(2, 5);
  EXPECT_EQ(r.interrupted, std::vector<std::int64_t>{id});
  StudyRecord s = *store_.GetStudy(id);
  EXPECT_EQ(s.state, StudyState::kInterrupted);
  EXPECT_EQ(s.error_reason, "interrupted");

  const std::int64_t other = store_.CreateStudy(MakeNewStudy(), 0);
  ASSERT_TRUE(store_.StartStudy(other, 1));
  store_.AddStudyRows(other, Batch(0, 3));
  EXPECT_TRUE(store_.RecoverStudies(2, 2).requeued.size() == 1);
  ASSERT_TRUE(store_.StartStudy(other, 3));
  store_.AddStudyRows(other, Batch(3, 4));  // progress: attempts start over
  EXPECT_TRUE(store_.RecoverStudies(2, 4).requeued.size() == 1);
  ASSERT_TRUE(store_.StartStudy(other, 5));
  EXPECT_EQ(store_.GetStudy(other)->attempts, 1);
  ASSERT_TRUE(store_.FinishStudy(other, StudyState::kCancelled, "", "", 9));
  EXPECT_FALSE(store_.FinishStudy(other, StudyState::kSucceeded, "", "", 10));
  s = *store_.GetStudy(other);
  EXPECT_EQ(s.state, StudyState::kCancelled);
  EXPECT_EQ(s.finished_ms, 9);
  EXPECT_TRUE(s.error_reason.empty());

  EXPECT_TRUE(store_.DeleteStudy(other));
  EXPECT_FALSE(store_.DeleteStudy(other));
  EXPECT_FALSE(store_.GetStudy(other));
  EXPECT_TRUE(store_.ReadStudyRows(All(other)).empty());
  EXPECT_EQ(store_.IntegrityCheck(), "ok");
}

TEST_F(StudyStoreTest, MergeCopiesMissingRowsOnceAndCompletesTheStudy) {
  const std::filesystem::path a = dir_.path() / "a.db", b = dir_.path() / "b.db";
  {
    Store shard(a.string());
    const std::int64_t id = shard.CreateStudy(MakeNewStudy(6), 0);
    shard.AddStudyRows(id, Batch(0, 3));
  }
  {
    Store shard(b.string());
    shard.CreateStudy(MakeNewStudy(1, "{\"unrelated\":1}"), 0);
    const std::int64_t id = shard.CreateStudy(MakeNewStudy(6), 0);
    shard.AddStudyRows(id, Batch(2, 6));
  }
  NewStudy target = MakeNewStudy(6);
  target.state = StudyState::kIncomplete;
  const std::int64_t id = store_.CreateStudy(target, 0);
  StudyMergeOutcome out = store_.MergeStudy(id, a.string(), 1, 7);
  EXPECT_EQ(out.rows_added, 6);
  EXPECT_EQ(out.samples_done, 3);
  EXPECT_EQ(out.state, StudyState::kIncomplete);
  out = store_.MergeStudy(id, b.string(), 2, 8);
  EXPECT_EQ(out.rows_added, 6);  // sample 2 was there already
  EXPECT_EQ(out.samples_done, 6);
  EXPECT_EQ(out.state, StudyState::kSucceeded);
  const StudyRecord s = *store_.GetStudy(id);
  EXPECT_EQ(s.finished_ms, 8);
  EXPECT_EQ(Count(s, "failed", "diverged"), 3);
  EXPECT_EQ(Count(s, "succeeded", ""), 9);
  // Merging again changes nothing.
  out = store_.MergeStudy(id, b.string(), 2, 9);
  EXPECT_EQ(out.rows_added, 0);
  EXPECT_EQ(store_.GetStudy(id)->finished_ms, 8);
  EXPECT_THROW(store_.MergeStudy(id, (dir_.path() / "missing" / "x.db").string(), 1, 9),
               StoreError);
}

TEST_F(StudyStoreTest, ARowTakesLessThanOneKilobyte) {
  const std::int64_t id = store_.CreateStudy(MakeNewStudy(5000), 0);
  const auto pages = [&] {
    sqlite3* db = nullptr;
    sqlite3_open((dir_.path() / "s.db").c_str(), &db);
    sqlite3_exec(db, "PRAGMA wal_checkpoint(TRUNCATE)", nullptr, nullptr, nullptr);
    sqlite3_stmt* stmt = nullptr;
    sqlite3_prepare_v2(db, "SELECT page_count * page_size FROM pragma_page_count, pragma_page_size",
                       -1, &stmt, nullptr);
    sqlite3_step(stmt);
    const double bytes = static_cast<double>(sqlite3_column_int64(stmt, 0));
    sqlite3_finalize(stmt);
    sqlite3_close(db);
    return bytes;
  };
  const double before = pages();
  for (std::uint64_t k = 0; k < 5000; k += 50) {
    std::vector<SampleRow> rows = Batch(k, k + 50);
    for (SampleRow& r : rows) {
      for (std::size_t m = 0; m < kSampleMetricCount; ++m) r.metrics[m] = 1.0 / (3.0 + m + k);
      r.message.clear();
    }
    store_.AddStudyRows(id, rows);
  }
  const double per_row = (pages() - before) / 10000.0;
  std::printf("study_samples: %.0f bytes per row\n", per_row);
  EXPECT_LT(per_row, 1024.0);
}

}  // namespace
}  // namespace nonholo
