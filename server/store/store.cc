#include "server/store/store.h"

#include <sqlite3.h>

#include <algorithm>
#include <array>
#include <span>
#include <string_view>
#include <unordered_map>
#include <utility>

#include "server/store/series_codec.h"
#include "server/store/sqlite.h"

namespace nonholo {

namespace {

// The numbered migrations; migration i (1-based) brings the schema to user_version i.
constexpr std::array<const char*, 3> kMigrations = {
    R"sql(
CREATE TABLE jobs (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  name TEXT NOT NULL,
  scenario TEXT NOT NULL,
  idempotency_key TEXT UNIQUE,
  created_ms INTEGER NOT NULL
);
CREATE TABLE runs (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  job_id INTEGER NOT NULL REFERENCES jobs(id) ON DELETE CASCADE,
  controller_index INTEGER NOT NULL,
  name TEXT NOT NULL,
  controller TEXT NOT NULL,
  label TEXT NOT NULL,
  state TEXT NOT NULL CHECK (state IN
    ('queued', 'running', 'succeeded', 'failed', 'cancelled', 'interrupted')),
  duration REAL NOT NULL,
  created_ms INTEGER NOT NULL,
  started_ms INTEGER,
  finished_ms INTEGER,
  attempts INTEGER NOT NULL DEFAULT 0,
  metrics TEXT,
  assumptions TEXT,
  error_reason TEXT,
  error_message TEXT,
  t_reached REAL,
  rhs_evals INTEGER NOT NULL DEFAULT 0,
  steps INTEGER NOT NULL DEFAULT 0,
  rejected_steps INTEGER NOT NULL DEFAULT 0,
  wall_time REAL NOT NULL DEFAULT 0,
  series_rate REAL NOT NULL DEFAULT 0,
  series_rows INTEGER NOT NULL DEFAULT 0
);
CREATE INDEX runs_by_job ON runs(job_id);
CREATE INDEX runs_by_state ON runs(state, id);
CREATE TABLE series_columns (
  run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  col INTEGER NOT NULL,
  name TEXT NOT NULL,
  unit TEXT NOT NULL,
  PRIMARY KEY (run_id, col)
) WITHOUT ROWID;
CREATE TABLE series_chunks (
  run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  col INTEGER NOT NULL,
  chunk INTEGER NOT NULL,
  format INTEGER NOT NULL,
  data BLOB NOT NULL,
  PRIMARY KEY (run_id, col, chunk)
) WITHOUT ROWID;
)sql",
    R"sql(
CREATE TABLE studies (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  name TEXT NOT NULL,
  description TEXT NOT NULL,
  document TEXT NOT NULL,
  design TEXT NOT NULL,
  state TEXT NOT NULL CHECK (state IN ('queued', 'running', 'succeeded', 'failed', 'cancelled',
                                       'interrupted', 'incomplete')),
  samples INTEGER NOT NULL,
  controllers INTEGER NOT NULL,
  shard_index INTEGER NOT NULL DEFAULT 0,
  shard_count INTEGER NOT NULL DEFAULT 1,
  samples_done INTEGER NOT NULL DEFAULT 0,
  created_ms INTEGER NOT NULL,
  started_ms INTEGER,
  finished_ms INTEGER,
  attempts INTEGER NOT NULL DEFAULT 0,
  attempt_start INTEGER NOT NULL DEFAULT 0,
  error_reason TEXT,
  error_message TEXT,
  executor TEXT NOT NULL DEFAULT 'local'
);
CREATE INDEX studies_by_state ON studies(state, id);
CREATE TABLE study_samples (
  study_id INTEGER NOT NULL REFERENCES studies(id) ON DELETE CASCADE,
  sample INTEGER NOT NULL,
  controller INTEGER NOT NULL,
  status TEXT NOT NULL CHECK (status IN ('succeeded', 'failed')),
  reason TEXT,
  message TEXT,
  t_reached REAL NOT NULL,
  parameters BLOB NOT NULL,
  e_q_table_norm REAL, e_q_l2 REAL, e_q_rms REAL, e_q_max REAL, e_q_final REAL,
  e_q_settling_time REAL, e_q_ultimate_bound REAL,
  e_u_table_norm REAL, e_u_l2 REAL, e_u_rms REAL, e_u_max REAL, e_u_final REAL,
  e_u_settling_time REAL, e_u_ultimate_bound REAL,
  tau_table_norm REAL, tau_l2 REAL, tau_rms REAL, tau_max REAL, tau_final REAL,
  tau_settling_time REAL, tau_ultimate_bound REAL,
  effort REAL,
  t_norm REAL,
  assumption2 INTEGER,
  rhs_evals INTEGER NOT NULL,
  wall_time REAL NOT NULL,
  PRIMARY KEY (study_id, sample, controller)
) WITHOUT ROWID;
CREATE TABLE study_counts (
  study_id INTEGER NOT NULL REFERENCES studies(id) ON DELETE CASCADE,
  status TEXT NOT NULL,
  reason TEXT NOT NULL,
  n INTEGER NOT NULL,
  PRIMARY KEY (study_id, status, reason)
) WITHOUT ROWID;
)sql",
    // Design "optimize": the objective of each evaluation and the comparisons of a tuning.
    R"sql(
ALTER TABLE study_samples ADD COLUMN objective REAL;
ALTER TABLE studies ADD COLUMN tuned_job_id INTEGER;
ALTER TABLE studies ADD COLUMN validation_study_id INTEGER;
)sql",
};

constexpr std::array<std::pair<RunState, const char*>, 6> kStateNames = {{
    {RunState::kQueued, "queued"},
    {RunState::kRunning, "running"},
    {RunState::kSucceeded, "succeeded"},
    {RunState::kFailed, "failed"},
    {RunState::kCancelled, "cancelled"},
    {RunState::kInterrupted, "interrupted"},
}};

constexpr const char* kRunColumns =
    "id, job_id, controller_index, name, controller, label, state, duration, created_ms, "
    "started_ms, finished_ms, attempts, metrics, assumptions, error_reason, error_message, "
    "t_reached, rhs_evals, steps, rejected_steps, wall_time, series_rate, series_rows";

RunRecord ReadRunRow(const Statement& s) {
  RunRecord r;
  r.id = s.Int(0);
  r.job_id = s.Int(1);
  r.controller_index = static_cast<int>(s.Int(2));
  r.name = s.Text(3);
  r.controller = s.Text(4);
  r.label = s.Text(5);
  r.state = ParseRunState(s.Text(6)).value_or(RunState::kInterrupted);
  r.duration = s.Double(7);
  r.created_ms = s.Int(8);
  r.started_ms = s.OptInt(9);
  r.finished_ms = s.OptInt(10);
  r.attempts = static_cast<int>(s.Int(11));
  r.metrics_json = s.Text(12);
  r.assumptions_json = s.Text(13);
  r.error_reason = s.Text(14);
  r.error_message = s.Text(15);
  if (!s.IsNull(16)) r.t_reached = s.Double(16);
  r.stats.rhs_evals = s.Int(17);
  r.stats.steps = s.Int(18);
  r.stats.rejected_steps = s.Int(19);
  r.stats.wall_time = s.Double(20);
  r.series_rate = s.Double(21);
  r.series_rows = s.Int(22);
  return r;
}

/// The job an idempotency key names: replayed when its scenario is `scenario_json`, else a
/// conflict; nothing when the key is new.
std::optional<CreateJobOutcome> LookUpKey(Connection& c, const std::string& key,
                                          const std::string& scenario_json) {
  Statement s = c.Prepare("SELECT id, scenario FROM jobs WHERE idempotency_key = ?");
  s.Bind(1, key);
  if (!s.Step()) return std::nullopt;
  CreateJobOutcome out;
  out.job_id = s.Int(0);
  if (s.Text(1) != scenario_json) {
    out.kind = CreateJobOutcome::Kind::kKeyConflict;
    return out;
  }
  out.kind = CreateJobOutcome::Kind::kReplayed;
  Statement runs = c.Prepare("SELECT id FROM runs WHERE job_id = ? ORDER BY id");
  runs.Bind(1, out.job_id);
  while (runs.Step()) out.run_ids.push_back(runs.Int(0));
  return out;
}

void DeleteSeries(Connection& c, std::int64_t run_id) {
  c.Prepare("DELETE FROM series_chunks WHERE run_id = ?").Bind(1, run_id).Run();
  c.Prepare("DELETE FROM series_columns WHERE run_id = ?").Bind(1, run_id).Run();
}

}  // namespace

std::string ToString(RunState s) {
  for (const auto& [state, name] : kStateNames) {
    if (state == s) return name;
  }
  return "interrupted";
}

std::optional<RunState> ParseRunState(const std::string& name) {
  for (const auto& [state, n] : kStateNames) {
    if (name == n) return state;
  }
  return std::nullopt;
}

bool IsTerminal(RunState s) { return s != RunState::kQueued && s != RunState::kRunning; }

// ---------------------------------------------------------------------------------------------
// Store

Store::Store(const std::string& path) : path_(path) {
  writer_ = std::make_unique<Connection>(path_, Role::kWriter);
  Connection& w = *writer_;
  if (w.QueryText("PRAGMA journal_mode = WAL") != "wal") {
    throw StoreError("cannot switch database " + path_ + " to WAL mode");
  }
  const std::string check = w.QueryText("PRAGMA quick_check");
  if (check != "ok") throw StoreError("database " + path_ + " failed quick_check: " + check);
  const int version = SchemaVersion();
  if (version > static_cast<int>(kMigrations.size())) {
    throw StoreError("database " + path_ + " has schema version " + std::to_string(version) +
                     ", newer than this nonholo (" + std::to_string(kMigrations.size()) + ")");
  }
  // The version is read again inside each write transaction: another process opening the same
  // new database at the same time (a shard's task and whoever follows it) may have migrated it.
  for (int v = version; v < static_cast<int>(kMigrations.size()); ++v) {
    WriteTransaction tx(w);
    if (std::stoi(w.QueryText("PRAGMA user_version")) > v) continue;
    w.Exec(kMigrations[v]);
    w.Exec(("PRAGMA user_version = " + std::to_string(v + 1)).c_str());
    tx.Commit();
  }
}

Store::~Store() = default;

std::unique_ptr<Connection> Store::Open() {
  return std::make_unique<Connection>(path_, Role::kReader);
}

Store::Lease Store::Reader() {
  {
    std::lock_guard lock(pool_mutex_);
    if (!readers_.empty()) {
      std::unique_ptr<Connection> c = std::move(readers_.back());
      readers_.pop_back();
      return Lease(*this, std::move(c));
    }
  }
  return Lease(*this, Open());
}

int Store::SchemaVersion() {
  Lease c = Reader();
  return std::stoi(c->QueryText("PRAGMA user_version"));
}

CreateJobOutcome Store::CreateJob(const NewJob& job, std::int64_t now_ms) {
  std::lock_guard lock(write_mutex_);
  Connection& w = *writer_;
  WriteTransaction tx(w);
  if (!job.idempotency_key.empty()) {
    if (std::optional<CreateJobOutcome> found =
            LookUpKey(w, job.idempotency_key, job.scenario_json)) {
      return *found;
    }
  }
  CreateJobOutcome out;
  {
    Statement s = w.Prepare(
        "INSERT INTO jobs (name, scenario, idempotency_key, created_ms) VALUES (?, ?, ?, ?) "
        "RETURNING id");
    s.Bind(1, job.name).Bind(2, job.scenario_json).BindTextOrNull(3, job.idempotency_key);
    s.Bind(4, now_ms).Step();
    out.job_id = s.Int(0);
    s.Run();
  }
  for (const NewRun& run : job.runs) {
    Statement s = w.Prepare(
        "INSERT INTO runs (job_id, controller_index, name, controller, label, state, duration, "
        "created_ms) VALUES (?, ?, ?, ?, ?, 'queued', ?, ?) RETURNING id");
    s.Bind(1, out.job_id).Bind(2, run.controller_index).Bind(3, job.name);
    s.Bind(4, run.controller).Bind(5, run.label).Bind(6, job.duration).Bind(7, now_ms);
    s.Step();
    out.run_ids.push_back(s.Int(0));
    s.Run();
  }
  tx.Commit();
  out.kind = CreateJobOutcome::Kind::kCreated;
  return out;
}

std::optional<CreateJobOutcome> Store::FindIdempotent(const std::string& key,
                                                      const std::string& scenario_json) {
  Lease c = Reader();
  ReadTransaction tx(*c);
  return LookUpKey(*c, key, scenario_json);
}

std::optional<JobRecord> Store::GetJob(std::int64_t id) {
  Lease c = Reader();
  ReadTransaction tx(*c);
  JobRecord job;
  {
    Statement s = c->Prepare(
        "SELECT id, name, scenario, created_ms, idempotency_key FROM jobs WHERE id = ?");
    s.Bind(1, id);
    if (!s.Step()) return std::nullopt;
    job.id = s.Int(0);
    job.name = s.Text(1);
    job.scenario_json = s.Text(2);
    job.created_ms = s.Int(3);
    job.idempotency_key = s.Text(4);
  }
  Statement runs = c->Prepare("SELECT id FROM runs WHERE job_id = ? ORDER BY id");
  runs.Bind(1, id);
  while (runs.Step()) job.run_ids.push_back(runs.Int(0));
  return job;
}

std::optional<RunRecord> Store::GetRun(std::int64_t id) {
  Lease c = Reader();
  ReadTransaction tx(*c);
  RunRecord run;
  {
    Statement s = c->Prepare(std::string("SELECT ") + kRunColumns + " FROM runs WHERE id = ?");
    s.Bind(1, id);
    if (!s.Step()) return std::nullopt;
    run = ReadRunRow(s);
  }
  Statement cols =
      c->Prepare("SELECT name, unit FROM series_columns WHERE run_id = ? ORDER BY col");
  cols.Bind(1, id);
  while (cols.Step()) {
    run.series_names.push_back(cols.Text(0));
    run.series_units.push_back(cols.Text(1));
  }
  return run;
}

std::vector<RunRecord> Store::ListRuns(const RunQuery& query) {
  std::string sql = std::string("SELECT ") + kRunColumns + " FROM runs WHERE 1 = 1";
  if (query.before_id) sql += " AND id < ?";
  if (!query.states.empty()) sql += " AND state IN " + Placeholders(query.states.size());
  if (!query.controller.empty()) sql += " AND controller = ?";
  if (!query.name_contains.empty()) sql += " AND nonholo_fold(name) LIKE ? ESCAPE '\\'";
  sql += " ORDER BY id DESC LIMIT ?";
  const std::string pattern =
      query.name_contains.empty() ? std::string() : ContainsPattern(query.name_contains);

  Lease c = Reader();
  Statement s = c->Prepare(sql);
  int i = 1;
  if (query.before_id) s.Bind(i++, *query.before_id);
  for (RunState st : query.states) s.Bind(i++, ToString(st));
  if (!query.controller.empty()) s.Bind(i++, query.controller);
  if (!pattern.empty()) s.Bind(i++, pattern);
  s.Bind(i, static_cast<std::int64_t>(query.limit));
  std::vector<RunRecord> runs;
  while (s.Step()) runs.push_back(ReadRunRow(s));
  return runs;
}

std::vector<std::int64_t> Store::QueuedRunIds() {
  Lease c = Reader();
  Statement s = c->Prepare("SELECT id FROM runs WHERE state = 'queued' ORDER BY id");
  std::vector<std::int64_t> ids;
  while (s.Step()) ids.push_back(s.Int(0));
  return ids;
}

StateCounts Store::CountStates() {
  Lease c = Reader();
  Statement s = c->Prepare("SELECT state, COUNT(*) FROM runs GROUP BY state");
  StateCounts counts;
  while (s.Step()) {
    const std::string state = s.Text(0);
    const std::int64_t n = s.Int(1);
    if (state == "queued") counts.queued = n;
    if (state == "running") counts.running = n;
    counts.total += n;
  }
  return counts;
}

bool Store::UpdateQueuedRun(const char* sql, std::int64_t run_id, std::int64_t now_ms) {
  std::lock_guard lock(write_mutex_);
  Connection& w = *writer_;
  WriteTransaction tx(w);
  Statement s = w.Prepare(sql);
  s.Bind(1, now_ms).Bind(2, run_id);
  const bool updated = s.Step();
  s.Run();
  tx.Commit();
  return updated;
}

bool Store::MarkRunning(std::int64_t run_id, std::int64_t now_ms) {
  return UpdateQueuedRun(
      "UPDATE runs SET state = 'running', started_ms = ?, attempts = attempts + 1 "
      "WHERE id = ? AND state = 'queued' RETURNING id",
      run_id, now_ms);
}

bool Store::FinishRun(std::int64_t run_id, const FinishedRun& end) {
  std::lock_guard lock(write_mutex_);
  Connection& w = *writer_;
  WriteTransaction tx(w);
  {
    Statement check = w.Prepare("SELECT 1 FROM runs WHERE id = ? AND state = 'running'");
    check.Bind(1, run_id);
    if (!check.Step()) return false;
  }
  DeleteSeries(w, run_id);
  const Series* series = end.series;
  const std::size_t rows = series ? series->rows() : 0;
  if (series && rows > 0) {
    for (std::size_t col = 0; col < series->columns.size(); ++col) {
      Statement s =
          w.Prepare("INSERT INTO series_columns (run_id, col, name, unit) VALUES (?, ?, ?, ?)");
      s.Bind(1, run_id).Bind(2, static_cast<std::int64_t>(col)).Bind(3, series->names[col]);
      s.Bind(4, col < series->units.size() ? series->units[col] : std::string()).Run();
      const std::vector<double>& data = series->columns[col];
      for (std::size_t chunk = 0; chunk * kChunkRows < rows; ++chunk) {
        const std::size_t begin = chunk * kChunkRows;
        const std::size_t count = std::min(kChunkRows, rows - begin);
        const bool encoded = end.encoded_chunks != nullptr && col < end.encoded_chunks->size() &&
                             chunk < (*end.encoded_chunks)[col].size();
        const std::string blob =
            encoded ? (*end.encoded_chunks)[col][chunk]
                    : EncodeChunk(std::span<const double>(data.data() + begin, count));
        Statement c = w.Prepare(
            "INSERT INTO series_chunks (run_id, col, chunk, format, data) VALUES (?, ?, ?, ?, ?)");
        c.Bind(1, run_id).Bind(2, static_cast<std::int64_t>(col));
        c.Bind(3, static_cast<std::int64_t>(chunk)).Bind(4, kChunkFormat).BindBlob(5, blob).Run();
      }
    }
  }
  Statement s = w.Prepare(
      "UPDATE runs SET state = ?, finished_ms = ?, metrics = ?, assumptions = ?, "
      "error_reason = ?, error_message = ?, t_reached = ?, rhs_evals = ?, steps = ?, "
      "rejected_steps = ?, wall_time = ?, series_rate = ?, series_rows = ? WHERE id = ?");
  s.Bind(1, ToString(end.state)).Bind(2, end.finished_ms);
  s.BindTextOrNull(3, end.metrics_json).BindTextOrNull(4, end.assumptions_json);
  s.BindTextOrNull(5, end.error_reason).BindTextOrNull(6, end.error_message);
  s.Bind(7, end.t_reached).Bind(8, static_cast<std::int64_t>(end.stats.rhs_evals));
  s.Bind(9, static_cast<std::int64_t>(end.stats.steps));
  s.Bind(10, static_cast<std::int64_t>(end.stats.rejected_steps));
  s.Bind(11, end.stats.wall_time).Bind(12, series ? series->rate : 0.0);
  s.Bind(13, static_cast<std::int64_t>(rows)).Bind(14, run_id).Run();
  tx.Commit();
  return true;
}

bool Store::CancelQueued(std::int64_t run_id, std::int64_t now_ms) {
  return UpdateQueuedRun(
      "UPDATE runs SET state = 'cancelled', finished_ms = ?, t_reached = 0, "
      "error_reason = 'cancelled', error_message = 'cancelled before it started' "
      "WHERE id = ? AND state = 'queued' RETURNING id",
      run_id, now_ms);
}

bool Store::FailQueued(std::int64_t run_id, std::int64_t now_ms) {
  return UpdateQueuedRun(
      "UPDATE runs SET state = 'failed', finished_ms = ?, t_reached = 0, "
      "error_reason = 'internal', error_message = 'the run could not be started: the database "
      "refused to record its start' WHERE id = ? AND state = 'queued' RETURNING id",
      run_id, now_ms);
}

bool Store::DeleteRun(std::int64_t run_id) {
  chunks_.DropRun(run_id);
  std::lock_guard lock(write_mutex_);
  Connection& w = *writer_;
  WriteTransaction tx(w);
  std::int64_t job_id = 0;
  {
    Statement s = w.Prepare("DELETE FROM runs WHERE id = ? RETURNING job_id");
    s.Bind(1, run_id);
    if (!s.Step()) return false;
    job_id = s.Int(0);
    s.Run();
  }
  w.Prepare("DELETE FROM jobs WHERE id = ? AND NOT EXISTS (SELECT 1 FROM runs WHERE job_id = ?)")
      .Bind(1, job_id)
      .Bind(2, job_id)
      .Run();
  tx.Commit();
  return true;
}

RecoveryReport Store::Recover(int max_attempts, std::int64_t now_ms) {
  std::lock_guard lock(write_mutex_);
  Connection& w = *writer_;
  WriteTransaction tx(w);
  RecoveryReport report;
  {
    Statement s = w.Prepare("SELECT id, attempts FROM runs WHERE state = 'running' ORDER BY id");
    while (s.Step()) {
      (s.Int(1) < max_attempts ? report.requeued : report.interrupted).push_back(s.Int(0));
    }
  }
  for (std::int64_t id : report.requeued) {
    DeleteSeries(w, id);
    w.Prepare("UPDATE runs SET state = 'queued', started_ms = NULL WHERE id = ?").Bind(1, id).Run();
  }
  for (std::int64_t id : report.interrupted) {
    DeleteSeries(w, id);
    w.Prepare(
         "UPDATE runs SET state = 'interrupted', finished_ms = ?, t_reached = 0, "
         "series_rows = 0, error_reason = 'interrupted', error_message = 'the server stopped "
         "while this run was running, ' || attempts || ' times; it is not retried again' "
         "WHERE id = ?")
        .Bind(1, now_ms)
        .Bind(2, id)
        .Run();
  }
  tx.Commit();
  return report;
}

std::vector<Chunk> Store::ReadChunks(std::int64_t run_id, const std::vector<int>& columns,
                                     std::size_t chunk, bool scan) {
  std::vector<Chunk> out;
  out.reserve(columns.size());
  for (int column : columns) {
    const auto load = [&](std::vector<double>& values) {
      const std::string where = "run " + std::to_string(run_id) + ", column " +
                                std::to_string(column) + ", chunk " + std::to_string(chunk);
      int format = 0;
      std::string blob;
      {
        std::lock_guard lock(series_mutex_);
        if (!series_reader_)
          series_reader_ = std::make_unique<Connection>(path_, Role::kSeriesReader);
        Statement s = series_reader_->Prepare(
            "SELECT format, data FROM series_chunks WHERE run_id = ? AND col = ? AND chunk = ?");
        s.Bind(1, run_id).Bind(2, column).Bind(3, static_cast<std::int64_t>(chunk));
        if (!s.Step()) throw StoreError(where + ": series chunk missing");
        format = static_cast<int>(s.Int(0));
        blob = s.Blob(1);
      }
      try {
        DecodeChunk(format, blob, values);
      } catch (const std::runtime_error& e) {
        throw StoreError(where + ": " + e.what());
      }
    };
    out.push_back(chunks_.Get({run_id, column, static_cast<std::int64_t>(chunk)}, load, scan));
  }
  return out;
}

std::string Store::IntegrityCheck() {
  Lease c = Reader();
  return c->QueryText("PRAGMA integrity_check");
}

// ---------------------------------------------------------------------------------------------
// SeriesCursor

SeriesCursor::SeriesCursor(Store& store, std::int64_t run_id, std::vector<int> columns,
                           std::size_t begin, std::size_t end, bool scan)
    : store_(store),
      run_id_(run_id),
      columns_(std::move(columns)),
      next_(begin),
      end_(end),
      scan_(scan),
      block_(columns_.size()) {}

bool SeriesCursor::Next() {
  if (next_ >= end_) return false;
  const std::size_t chunk = next_ / kChunkRows;
  const std::size_t first = chunk * kChunkRows;
  const std::size_t lo = next_ - first;
  const std::size_t hi = std::min(end_ - first, kChunkRows);
  chunks_.clear();  // one block at a time
  chunks_ = store_.ReadChunks(run_id_, columns_, chunk, scan_);
  for (std::size_t i = 0; i < chunks_.size(); ++i) {
    const std::vector<double>& values = *chunks_[i];
    if (values.size() < hi) {
      throw StoreError("run " + std::to_string(run_id_) + ", column " +
                       std::to_string(columns_[i]) + ", chunk " + std::to_string(chunk) + ": " +
                       std::to_string(values.size()) + " rows stored, " + std::to_string(hi) +
                       " recorded");
    }
    block_[i] = std::span<const double>(values.data() + lo, hi - lo);
  }
  row_ = next_;
  next_ = first + hi;
  return true;
}

}  // namespace nonholo
