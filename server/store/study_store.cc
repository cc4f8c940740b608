// The studies and their sample rows (tables studies, study_samples, study_counts).
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <map>
#include <stdexcept>
#include <utility>

#include "server/store/sqlite.h"
#include "server/store/store.h"

namespace nonholo {
namespace {

constexpr std::array<std::pair<StudyState, const char*>, 7> kStudyStateNames = {{
    {StudyState::kQueued, "queued"},
    {StudyState::kRunning, "running"},
    {StudyState::kSucceeded, "succeeded"},
    {StudyState::kFailed, "failed"},
    {StudyState::kCancelled, "cancelled"},
    {StudyState::kInterrupted, "interrupted"},
    {StudyState::kIncomplete, "incomplete"},
}};

constexpr const char* kStudyColumns =
    "id, name, description, document, design, state, samples, controllers, shard_index, "
    "shard_count, samples_done, created_ms, started_ms, finished_ms, attempts, error_reason, "
    "error_message, executor, tuned_job_id, validation_study_id";

StudyRecord ReadStudyRow(const Statement& s) {
  StudyRecord r;
  r.id = s.Int(0);
  r.name = s.Text(1);
  r.description = s.Text(2);
  r.document = s.Text(3);
  r.design = s.Text(4);
  r.state = ParseStudyState(s.Text(5)).value_or(StudyState::kInterrupted);
  r.samples = s.Int(6);
  r.controllers = s.Int(7);
  r.shard_index = s.Int(8);
  r.shard_count = s.Int(9);
  r.samples_done = s.Int(10);
  r.created_ms = s.Int(11);
  r.started_ms = s.OptInt(12);
  r.finished_ms = s.OptInt(13);
  r.attempts = static_cast<int>(s.Int(14));
  r.error_reason = s.Text(15);
  r.error_message = s.Text(16);
  r.executor = s.Text(17);
  r.tuned_job_id = s.OptInt(18);
  r.validation_study_id = s.OptInt(19);
  return r;
}

void ReadCounts(Connection& c, StudyRecord& study) {
  Statement s = c.Prepare(
      "SELECT status, reason, n FROM study_counts WHERE study_id = ? ORDER BY status DESC, reason");
  s.Bind(1, study.id);
  while (s.Step()) study.counts.push_back({s.Text(0), s.Text(1), s.Int(2)});
}

/// The SQL column of a metric: its name with '.' as '_' ("e_q.table_norm" -> e_q_table_norm).
std::string MetricColumn(std::size_t metric) {
  std::string name(SampleMetrics()[metric].name);
  std::replace(name.begin(), name.end(), '.', '_');
  return name;
}

/// The columns of a sample row after (study_id, sample, controller), in table order.
const std::string& RowColumns() {
  static const std::string columns = [] {
    std::string out = "status, reason, message, t_reached, parameters";
    for (std::size_t m = 0; m < kSampleMetricCount; ++m) out += ", " + MetricColumn(m);
    return out + ", t_norm, assumption2, rhs_evals, wall_time, objective";
  }();
  return columns;
}

/// Little-endian IEEE-754 doubles, 8 bytes each.
std::string EncodeDoubles(const std::vector<double>& values) {
  std::string out(values.size() * 8, '\0');
  for (std::size_t i = 0; i < values.size(); ++i) {
    const auto bits = std::bit_cast<std::uint64_t>(values[i]);
    for (int b = 0; b < 8; ++b) out[i * 8 + b] = static_cast<char>((bits >> (8 * b)) & 0xff);
  }
  return out;
}

std::vector<double> DecodeDoubles(std::string_view blob) {
  std::vector<double> out(blob.size() / 8);
  for (std::size_t i = 0; i < out.size(); ++i) {
    std::uint64_t bits = 0;
    for (int b = 0; b < 8; ++b) {
      bits |= static_cast<std::uint64_t>(static_cast<unsigned char>(blob[i * 8 + b])) << (8 * b);
    }
    out[i] = std::bit_cast<double>(bits);
  }
  return out;
}

/// Binds the row's columns from index 4 on (1-3: study, sample, controller); `blob` holds the
/// encoded parameter values until the statement has run.
void BindRow(Statement& s, const SampleRow& row, const std::string& blob) {
  s.Bind(4, ToString(row.status));
  s.BindTextOrNull(5, row.reason == FailureReason::kNone ? std::string() : ToString(row.reason));
  s.BindTextOrNull(6, row.message);
  s.Bind(7, row.t_reached);
  s.BindBlob(8, blob);
  int i = 9;
  for (double v : row.metrics) {
    if (std::isnan(v)) {
      s.BindNull(i++);
    } else {
      s.Bind(i++, v);
    }
  }
  s.Bind(i++, row.t_norm);
  if (row.assumption2) {
    s.Bind(i++, *row.assumption2 ? 1 : 0);
  } else {
    s.BindNull(i++);
  }
  s.Bind(i++, static_cast<std::int64_t>(row.rhs_evals));
  s.Bind(i++, row.wall_time);
  if (row.objective) {
    s.Bind(i, *row.objective);
  } else {
    s.BindNull(i);
  }
}

/// "INSERT OR IGNORE INTO study_samples (...) VALUES (?, ...)" for every column.
const std::string& InsertRowSql() {
  static const std::string sql = [] {
    std::string marks = "?, ?, ?, ?, ?, ?, ?, ?";  // keys, status, reason, message, t, values
    for (std::size_t m = 0; m < kSampleMetricCount + 5; ++m) marks += ", ?";
    return "INSERT OR IGNORE INTO study_samples (study_id, sample, controller, " + RowColumns() +
           ") VALUES (" + marks + ")";
  }();
  return sql;
}

std::optional<FailureReason> ParseReason(const std::string& name) {
  for (FailureReason r :
       {FailureReason::kNone, FailureReason::kDiverged, FailureReason::kStepBudget,
        FailureReason::kWallTime, FailureReason::kStepSize, FailureReason::kDomain}) {
    if (ToString(r) == name) return r;
  }
  return std::nullopt;
}

/// A row of "SELECT sample, controller, <RowColumns()>".
SampleRow ReadSampleRow(const Statement& s) {
  SampleRow row;
  row.sample = static_cast<std::uint64_t>(s.Int(0));
  row.controller = static_cast<std::size_t>(s.Int(1));
  row.status = s.Text(2) == "succeeded" ? RunStatus::kSucceeded : RunStatus::kFailed;
  row.reason = ParseReason(s.Text(3)).value_or(FailureReason::kNone);
  row.message = s.Text(4);
  row.t_reached = s.Double(5);
  row.values = DecodeDoubles(s.Blob(6));
  int c = 7;
  for (double& v : row.metrics) {
    v = s.IsNull(c) ? std::nan("") : s.Double(c);
    ++c;
  }
  row.t_norm = s.Double(c++);
  if (!s.IsNull(c)) row.assumption2 = s.Int(c) != 0;
  ++c;
  row.rhs_evals = static_cast<long>(s.Int(c++));
  row.wall_time = s.Double(c++);
  if (!s.IsNull(c)) row.objective = s.Double(c);
  return row;
}

/// Recounts samples_done and the counts of a study from its rows.
void Recount(Connection& w, std::int64_t id) {
  w.Prepare("DELETE FROM study_counts WHERE study_id = ?").Bind(1, id).Run();
  w.Prepare(
       "INSERT INTO study_counts (study_id, status, reason, n) SELECT study_id, status, "
       "COALESCE(reason, ''), COUNT(*) FROM study_samples WHERE study_id = ? "
       "GROUP BY status, COALESCE(reason, '')")
      .Bind(1, id)
      .Run();
  w.Prepare(
       "UPDATE studies SET samples_done = (SELECT COUNT(DISTINCT sample) FROM study_samples "
       "WHERE study_id = ?1) WHERE id = ?1")
      .Bind(1, id)
      .Run();
}

}  // namespace

std::string ToString(StudyState s) {
  for (const auto& [state, name] : kStudyStateNames) {
    if (state == s) return name;
  }
  return "interrupted";
}

std::optional<StudyState> ParseStudyState(const std::string& name) {
  for (const auto& [state, n] : kStudyStateNames) {
    if (name == n) return state;
  }
  return std::nullopt;
}

bool IsTerminal(StudyState s) { return s != StudyState::kQueued && s != StudyState::kRunning; }

std::int64_t Store::CreateStudy(const NewStudy& study, std::int64_t now_ms) {
  std::lock_guard lock(write_mutex_);
  Connection& w = *writer_;
  WriteTransaction tx(w);
  Statement s = w.Prepare(
      "INSERT INTO studies (name, description, document, design, state, samples, controllers, "
      "shard_index, shard_count, created_ms, executor) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?) "
      "RETURNING id");
  s.Bind(1, study.name).Bind(2, study.description).Bind(3, study.document).Bind(4, study.design);
  s.Bind(5, ToString(study.state)).Bind(6, study.samples).Bind(7, study.controllers);
  s.Bind(8, study.shard_index).Bind(9, study.shard_count).Bind(10, now_ms);
  s.Bind(11, study.executor).Step();
  const std::int64_t id = s.Int(0);
  s.Run();
  tx.Commit();
  return id;
}

std::optional<StudyRecord> Store::GetStudy(std::int64_t id) {
  Lease c = Reader();
  ReadTransaction tx(*c);
  StudyRecord study;
  {
    Statement s = c->Prepare(std::string("SELECT ") + kStudyColumns + " FROM studies WHERE id = ?");
    s.Bind(1, id);
    if (!s.Step()) return std::nullopt;
    study = ReadStudyRow(s);
  }
  ReadCounts(*c, study);
  return study;
}

std::vector<StudyRecord> Store::ListStudies(const StudyQuery& query) {
  std::string sql = std::string("SELECT ") + kStudyColumns + " FROM studies WHERE 1 = 1";
  if (query.before_id) sql += " AND id < ?";
  if (!query.states.empty()) sql += " AND state IN " + Placeholders(query.states.size());
  if (!query.name_contains.empty()) sql += " AND nonholo_fold(name) LIKE ? ESCAPE '\\'";
  sql += " ORDER BY id DESC LIMIT ?";
  const std::string pattern =
      query.name_contains.empty() ? std::string() : ContainsPattern(query.name_contains);
  Lease c = Reader();
  ReadTransaction tx(*c);
  std::vector<StudyRecord> studies;
  {
    Statement s = c->Prepare(sql);
    int i = 1;
    if (query.before_id) s.Bind(i++, *query.before_id);
    for (StudyState st : query.states) s.Bind(i++, ToString(st));
    if (!pattern.empty()) s.Bind(i++, pattern);
    s.Bind(i, static_cast<std::int64_t>(query.limit));
    while (s.Step()) studies.push_back(ReadStudyRow(s));
  }
  for (StudyRecord& study : studies) ReadCounts(*c, study);
  return studies;
}

std::vector<std::int64_t> Store::FindStudies(const std::string& document, std::int64_t shard_index,
                                             std::int64_t shard_count) {
  Lease c = Reader();
  Statement s = c->Prepare(
      "SELECT id FROM studies WHERE document = ? AND shard_index = ? AND shard_count = ? "
      "ORDER BY id");
  s.Bind(1, document).Bind(2, shard_index).Bind(3, shard_count);
  std::vector<std::int64_t> ids;
  while (s.Step()) ids.push_back(s.Int(0));
  return ids;
}

std::vector<std::int64_t> Store::QueuedStudyIds() {
  Lease c = Reader();
  Statement s = c->Prepare(
      "SELECT id FROM studies WHERE state = 'queued' AND executor = 'local' ORDER BY id");
  std::vector<std::int64_t> ids;
  while (s.Step()) ids.push_back(s.Int(0));
  return ids;
}

bool Store::StartStudy(std::int64_t id, std::int64_t now_ms) {
  std::lock_guard lock(write_mutex_);
  Connection& w = *writer_;
  WriteTransaction tx(w);
  Statement s = w.Prepare(
      "UPDATE studies SET state = 'running', started_ms = COALESCE(started_ms, ?), "
      "attempts = CASE WHEN samples_done > attempt_start OR attempts = 0 THEN 1 "
      "ELSE attempts + 1 END, attempt_start = samples_done "
      "WHERE id = ? AND state = 'queued' RETURNING id");
  s.Bind(1, now_ms).Bind(2, id);
  const bool updated = s.Step();
  s.Run();
  tx.Commit();
  return updated;
}

void Store::ForEachStoredSample(std::int64_t id, const std::function<void(std::uint64_t)>& fn) {
  Lease c = Reader();
  Statement s =
      c->Prepare("SELECT DISTINCT sample FROM study_samples WHERE study_id = ? ORDER BY sample");
  s.Bind(1, id);
  while (s.Step()) fn(static_cast<std::uint64_t>(s.Int(0)));
}

StudyBatchOutcome Store::AddStudyRows(std::int64_t id, std::span<const SampleRow> rows) {
  for (const SampleRow& row : rows) {
    if (row.status == RunStatus::kCancelled) {
      throw std::invalid_argument("a cancelled run is not a sample row to store");
    }
  }
  std::lock_guard lock(write_mutex_);
  Connection& w = *writer_;
  WriteTransaction tx(w);
  StudyBatchOutcome out;
  {
    Statement s = w.Prepare("SELECT 1 FROM studies WHERE id = ?");
    s.Bind(1, id);
    out.found = s.Step();
  }
  if (!out.found) return out;
  std::map<std::pair<std::string, std::string>, std::int64_t> added;
  std::optional<std::uint64_t> counted;  // the last sample counted as new
  for (const SampleRow& row : rows) {
    const std::string blob = EncodeDoubles(row.values);
    Statement s = w.Prepare(InsertRowSql());
    s.Bind(1, id).Bind(2, static_cast<std::int64_t>(row.sample));
    s.Bind(3, static_cast<std::int64_t>(row.controller));
    BindRow(s, row, blob);
    s.Run();
    if (w.Changes() == 0) continue;
    ++added[{ToString(row.status),
             row.reason == FailureReason::kNone ? std::string() : ToString(row.reason)}];
    if (counted != row.sample) {
      counted = row.sample;
      ++out.samples_added;
    }
  }
  for (const auto& [key, n] : added) {
    w.Prepare(
         "INSERT INTO study_counts (study_id, status, reason, n) VALUES (?, ?, ?, ?) "
         "ON CONFLICT (study_id, status, reason) DO UPDATE SET n = n + excluded.n")
        .Bind(1, id)
        .Bind(2, key.first)
        .Bind(3, key.second)
        .Bind(4, n)
        .Run();
  }
  {
    Statement s = w.Prepare(
        "UPDATE studies SET samples_done = samples_done + ? WHERE id = ? RETURNING samples_done");
    s.Bind(1, out.samples_added).Bind(2, id).Step();
    out.samples_done = s.Int(0);
    s.Run();
  }
  tx.Commit();
  return out;
}

bool Store::FinishStudy(std::int64_t id, StudyState state, const std::string& error_reason,
                        const std::string& error_message, std::int64_t now_ms) {
  std::lock_guard lock(write_mutex_);
  Connection& w = *writer_;
  WriteTransaction tx(w);
  Statement s = w.Prepare(
      "UPDATE studies SET state = ?, finished_ms = ?, error_reason = ?, error_message = ? "
      "WHERE id = ? AND state IN ('queued', 'running') RETURNING id");
  s.Bind(1, ToString(state)).Bind(2, now_ms).BindTextOrNull(3, error_reason);
  s.BindTextOrNull(4, error_message).Bind(5, id);
  const bool updated = s.Step();
  s.Run();
  tx.Commit();
  return updated;
}

bool Store::LinkStudyComparisons(std::int64_t id, std::optional<std::int64_t> tuned_job_id,
                                 std::optional<std::int64_t> validation_study_id) {
  std::lock_guard lock(write_mutex_);
  Connection& w = *writer_;
  WriteTransaction tx(w);
  Statement s = w.Prepare(
      "UPDATE studies SET tuned_job_id = ?, validation_study_id = ? WHERE id = ? RETURNING id");
  if (tuned_job_id) {
    s.Bind(1, *tuned_job_id);
  } else {
    s.BindNull(1);
  }
  if (validation_study_id) {
    s.Bind(2, *validation_study_id);
  } else {
    s.BindNull(2);
  }
  s.Bind(3, id);
  const bool updated = s.Step();
  s.Run();
  tx.Commit();
  return updated;
}

bool Store::UpdateStudy(const char* sql, std::int64_t id) {
  std::lock_guard lock(write_mutex_);
  Connection& w = *writer_;
  WriteTransaction tx(w);
  Statement s = w.Prepare(sql);
  s.Bind(1, id);
  const bool updated = s.Step();
  s.Run();
  tx.Commit();
  return updated;
}

bool Store::ReopenStudy(std::int64_t id) {
  return UpdateStudy(
      "UPDATE studies SET state = 'queued', attempts = 0, finished_ms = NULL, error_reason = "
      "NULL, error_message = NULL WHERE id = ?1 AND state IN ('incomplete', 'failed', "
      "'cancelled', 'interrupted') RETURNING id",
      id);
}

bool Store::RequeueStudy(std::int64_t id) {
  return UpdateStudy(
      "UPDATE studies SET state = 'queued', attempts = 0 WHERE id = ?1 AND state = 'running' "
      "RETURNING id",
      id);
}

bool Store::DeleteStudy(std::int64_t id) {
  std::lock_guard lock(write_mutex_);
  Connection& w = *writer_;
  WriteTransaction tx(w);
  Statement s = w.Prepare("DELETE FROM studies WHERE id = ? RETURNING id");
  s.Bind(1, id);
  const bool deleted = s.Step();
  s.Run();
  tx.Commit();
  return deleted;
}

StudyRecoveryReport Store::RecoverStudies(int max_attempts, std::int64_t now_ms) {
  std::lock_guard lock(write_mutex_);
  Connection& w = *writer_;
  WriteTransaction tx(w);
  StudyRecoveryReport report;
  {
    Statement s = w.Prepare(
        "SELECT id, attempts >= ? AND samples_done = attempt_start FROM studies "
        "WHERE state = 'running' AND executor = 'local' ORDER BY id");
    s.Bind(1, max_attempts);
    while (s.Step()) (s.Int(1) ? report.interrupted : report.requeued).push_back(s.Int(0));
  }
  for (std::int64_t id : report.requeued) {
    w.Prepare("UPDATE studies SET state = 'queued' WHERE id = ?").Bind(1, id).Run();
  }
  for (std::int64_t id : report.interrupted) {
    w.Prepare(
         "UPDATE studies SET state = 'interrupted', finished_ms = ?, error_reason = "
         "'interrupted', error_message = 'the server stopped ' || attempts || ' times in a row "
         "while this study ran, without storing a sample in between; it is not resumed again' "
         "WHERE id = ?")
        .Bind(1, now_ms)
        .Bind(2, id)
        .Run();
  }
  tx.Commit();
  return report;
}

void Store::ForEachStudyRow(const StudyRowQuery& q,
                            const std::function<bool(const SampleRow&)>& fn) {
  std::string sql =
      "SELECT sample, controller, " + RowColumns() + " FROM study_samples WHERE study_id = ?";
  if (q.controller) sql += " AND controller = ?";
  if (q.status) sql += " AND status = ?";
  const char* dir = q.descending ? "DESC" : "ASC";
  const bool after_number = q.after && q.after->rank == MetricRank::kNumber;
  if (q.metric) {
    if (*q.metric >= kSampleMetricCount) throw std::invalid_argument("no such metric");
    const std::string m = MetricColumn(*q.metric);
    // MetricRank in SQL; the number orders only rank 0 (a failed run's partial metrics do not).
    const std::string rank =
        "(CASE WHEN status = 'failed' THEN 2 WHEN " + m + " IS NULL THEN 1 ELSE 0 END)";
    const std::string further = q.descending ? " < ?" : " > ?";
    if (after_number) {
      sql += " AND (" + rank + further + " OR (" + rank + " = 0 AND (" + m + further + " OR (" + m +
             " = ? AND (sample, controller) > (?, ?)))))";
    } else if (q.after) {
      sql +=
          " AND (" + rank + further + " OR (" + rank + " = ? AND (sample, controller) > (?, ?)))";
    }
    sql += " ORDER BY " + rank + " " + dir + ", CASE WHEN " + rank + " = 0 THEN " + m + " END " +
           dir + ", sample, controller";
  } else {
    if (q.after) {
      sql += q.descending ? " AND (sample < ? OR (sample = ? AND controller > ?))"
                          : " AND (sample, controller) > (?, ?)";
    }
    sql += std::string(" ORDER BY sample ") + dir + ", controller";
  }
  if (q.limit > 0) sql += " LIMIT ?";

  Lease c = Reader();
  ReadTransaction tx(*c);
  Statement s = c->Prepare(sql);
  int i = 1;
  s.Bind(i++, q.study_id);
  if (q.controller) s.Bind(i++, static_cast<std::int64_t>(*q.controller));
  if (q.status) s.Bind(i++, ToString(*q.status));
  if (q.after) {
    const auto sample = static_cast<std::int64_t>(q.after->sample);
    const auto controller = static_cast<std::int64_t>(q.after->controller);
    if (q.metric) {
      const auto rank = static_cast<std::int64_t>(q.after->rank);
      if (after_number) {
        const double value = q.after->value.value_or(0.0);
        s.Bind(i, rank).Bind(i + 1, value).Bind(i + 2, value);
        i += 3;
      } else {
        s.Bind(i, rank).Bind(i + 1, rank);
        i += 2;
      }
    }
    if (!q.metric && q.descending) s.Bind(i++, sample);
    s.Bind(i, sample).Bind(i + 1, controller);
    i += 2;
  }
  if (q.limit > 0) s.Bind(i, static_cast<std::int64_t>(q.limit));
  while (s.Step()) {
    if (!fn(ReadSampleRow(s))) break;
  }
}

StudyRowKey StudyRowKey::Of(const SampleRow& row, std::optional<std::size_t> metric) {
  StudyRowKey key;
  key.sample = row.sample;
  key.controller = row.controller;
  if (!metric) return key;
  const double v = row.metrics.at(*metric);
  if (row.status == RunStatus::kFailed) {
    key.rank = MetricRank::kFailed;
  } else if (std::isnan(v)) {
    key.rank = MetricRank::kNotANumber;
  } else {
    key.value = v;
  }
  return key;
}

std::vector<SampleRow> Store::ReadStudyRows(const StudyRowQuery& query) {
  std::vector<SampleRow> rows;
  ForEachStudyRow(query, [&](const SampleRow& row) {
    rows.push_back(row);
    return true;
  });
  return rows;
}

StudyMergeOutcome Store::MergeStudy(std::int64_t target_id, const std::string& source_path,
                                    std::int64_t source_id, std::int64_t now_ms) {
  std::lock_guard lock(write_mutex_);
  Connection& w = *writer_;
  w.Prepare("ATTACH DATABASE ? AS source").Bind(1, source_path).Run();
  struct Detach {
    Connection& w;
    ~Detach() {
      try {
        w.Exec("DETACH DATABASE source");
      } catch (const StoreError&) {
        // Nothing to detach.
      }
    }
  } detach{w};
  const std::string version = w.QueryText("PRAGMA source.user_version");
  if (version != w.QueryText("PRAGMA main.user_version")) {
    throw StoreError("database " + source_path + " has schema version " + version +
                     ", not this nonholo's");
  }
  WriteTransaction tx(w);
  StudyMergeOutcome out;
  Statement insert = w.Prepare(
      "INSERT OR IGNORE INTO main.study_samples (study_id, sample, "
      "controller, " +
      RowColumns() + ") SELECT ?, sample, controller, " + RowColumns() +
      " FROM source.study_samples WHERE study_id = ?");
  insert.Bind(1, target_id).Bind(2, source_id).Run();
  out.rows_added = w.Changes();
  if (out.rows_added > 0) Recount(w, target_id);
  {
    Statement s = w.Prepare(
        "UPDATE studies SET state = CASE WHEN samples_done = samples AND shard_count = 1 AND "
        "state IN ('incomplete', 'interrupted') THEN 'succeeded' ELSE state END, "
        "finished_ms = CASE WHEN samples_done = samples AND shard_count = 1 AND state IN "
        "('incomplete', 'interrupted') THEN ? ELSE finished_ms END "
        "WHERE id = ? RETURNING samples_done, state");
    s.Bind(1, now_ms).Bind(2, target_id);
    if (!s.Step()) throw StoreError("study " + std::to_string(target_id) + " does not exist");
    out.samples_done = s.Int(0);
    out.state = ParseStudyState(s.Text(1)).value_or(StudyState::kIncomplete);
    s.Run();
  }
  tx.Commit();
  return out;
}

}  // namespace nonholo
