#pragma once
/// @file store.h
/// The SQLite store: jobs, runs and their series; studies and their sample rows. The only code
/// that speaks SQL. Every
/// statement is prepared with bound parameters. One writer at a time (BEGIN IMMEDIATE behind a
/// mutex) and a pool of reader connections; WAL, synchronous=FULL, busy_timeout, foreign keys.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/simulation/simulation.h"
#include "engine/studies/study_statistics.h"
#include "server/store/chunk_cache.h"
#include "server/store/series_codec.h"

struct sqlite3;

namespace nonholo {

/// Lifecycle of a stored run.
enum class RunState { kQueued, kRunning, kSucceeded, kFailed, kCancelled, kInterrupted };

/// "queued", "running", "succeeded", "failed", "cancelled", "interrupted".
std::string ToString(RunState s);
/// Inverse of ToString; empty for an unknown name.
std::optional<RunState> ParseRunState(const std::string& name);
/// Whether a run in this state will not change any more.
bool IsTerminal(RunState s);

/// A database error (open, migrate, corrupt, I/O). Messages name the database, not the client.
class StoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A run as stored. Timestamps are milliseconds since the Unix epoch.
struct RunRecord {
  std::int64_t id = 0;
  std::int64_t job_id = 0;
  int controller_index = 0;
  std::string name;        ///< scenario name
  std::string controller;  ///< controller type, e.g. "single_stage"
  std::string label;       ///< controller label
  RunState state = RunState::kQueued;
  double duration = 0.0;  ///< simulated horizon of the scenario (s)
  std::int64_t created_ms = 0;
  std::optional<std::int64_t> started_ms;
  std::optional<std::int64_t> finished_ms;
  int attempts = 0;                       ///< how many times a worker started it
  std::string metrics_json;               ///< encoded Metrics; empty before the run ends
  std::string assumptions_json;           ///< encoded AssumptionReport; empty before the run ends
  std::string error_reason;               ///< failure reason or "interrupted"; empty if none
  std::string error_message;              ///< human-readable reason; empty if none
  std::optional<double> t_reached;        ///< last recorded time of an ended run (s)
  RunStats stats;                         ///< counters and wall time of the simulation
  double series_rate = 0.0;               ///< record rate of the stored series (Hz)
  std::int64_t series_rows = 0;           ///< stored rows
  std::vector<std::string> series_names;  ///< stored column names, "t" first
  std::vector<std::string> series_units;  ///< their units
};

/// A job as stored: the resolved scenario and its runs, one per controller.
struct JobRecord {
  std::int64_t id = 0;
  std::string name;
  std::string scenario_json;  ///< the resolved scenario document (all defaults applied)
  std::int64_t created_ms = 0;
  std::vector<std::int64_t> run_ids;  ///< ascending (controller order)
  std::string idempotency_key;        ///< empty: none
};

/// One run to create with a job.
struct NewRun {
  int controller_index = 0;
  std::string controller;
  std::string label;
};

/// A job to create.
struct NewJob {
  std::string name;
  std::string scenario_json;
  double duration = 0.0;
  std::string idempotency_key;  ///< empty: none
  std::vector<NewRun> runs;
};

/// What CreateJob did.
struct CreateJobOutcome {
  enum class Kind {
    kCreated,      ///< a new job and its runs were committed
    kReplayed,     ///< the key was used before with the same scenario: that job is returned
    kKeyConflict,  ///< the key was used before with another scenario: nothing was written
  };
  Kind kind = Kind::kCreated;
  std::int64_t job_id = 0;
  std::vector<std::int64_t> run_ids;
};

/// The end of a run, written in one transaction with its series.
struct FinishedRun {
  RunState state = RunState::kSucceeded;  ///< a terminal state
  std::int64_t finished_ms = 0;
  std::string metrics_json;
  std::string assumptions_json;
  std::string error_reason;
  std::string error_message;
  double t_reached = 0.0;
  RunStats stats;
  const Series* series = nullptr;  ///< may be null or empty
  /// The series' first chunks already encoded (ChunkEncoder::chunks() of its columns), or null:
  /// the others are encoded here.
  const std::vector<std::vector<std::string>>* encoded_chunks = nullptr;
};

/// Filter and page of a run listing (newest first).
struct RunQuery {
  std::optional<std::int64_t> before_id;  ///< only ids below this (the cursor)
  std::vector<RunState> states;           ///< any of these; empty: all
  std::string controller;                 ///< exact controller type; empty: all
  std::string name_contains;  ///< substring of the scenario name, ignoring case; empty: all
  std::size_t limit = 50;
};

/// What start-up recovery did with runs found `running`.
struct RecoveryReport {
  std::vector<std::int64_t> requeued;     ///< set back to queued, to be re-run
  std::vector<std::int64_t> interrupted;  ///< started too often: marked interrupted
};

/// Numbers of runs per state, for the health route.
struct StateCounts {
  std::int64_t queued = 0;
  std::int64_t running = 0;
  std::int64_t total = 0;
};

/// Lifecycle of a stored study. kIncomplete: some samples are missing and nothing is running
/// them (shards imported so far).
enum class StudyState {
  kQueued,
  kRunning,
  kSucceeded,
  kFailed,
  kCancelled,
  kInterrupted,
  kIncomplete
};

/// "queued", "running", "succeeded", "failed", "cancelled", "interrupted", "incomplete".
std::string ToString(StudyState s);
/// Inverse of ToString; empty for an unknown name.
std::optional<StudyState> ParseStudyState(const std::string& name);
/// Whether the study is neither queued nor running.
bool IsTerminal(StudyState s);

/// Rows of a study by status and failure reason ("" for a run that succeeded).
struct StudyCount {
  std::string status;  ///< "succeeded" or "failed"
  std::string reason;  ///< failure reason ("diverged", ...); "" when succeeded
  std::int64_t n = 0;
};

/// A study as stored. Timestamps are milliseconds since the Unix epoch.
struct StudyRecord {
  std::int64_t id = 0;
  std::string name;
  std::string description;
  std::string document;  ///< the resolved study document (canonical JSON text)
  std::string design;    ///< design type
  StudyState state = StudyState::kQueued;
  std::int64_t samples = 0;      ///< N, samples of the whole study
  std::int64_t controllers = 0;  ///< runs per sample
  /// This study runs the samples k with k mod shard_count = shard_index (1: all of them).
  std::int64_t shard_index = 0;
  std::int64_t shard_count = 1;
  std::int64_t samples_done = 0;  ///< samples whose rows are stored
  std::int64_t created_ms = 0;
  std::optional<std::int64_t> started_ms;
  std::optional<std::int64_t> finished_ms;
  int attempts = 0;  ///< starts in a row without a stored sample in between
  std::string error_reason;
  std::string error_message;
  std::string executor = "local";
  std::vector<StudyCount> counts;  ///< rows by status and reason
  /// Design "optimize", once finished: the job of the tuned controllers on the base scenario
  /// and the validation study of the tuned controllers on fresh plants.
  std::optional<std::int64_t> tuned_job_id;
  std::optional<std::int64_t> validation_study_id;
};

/// A study to create.
struct NewStudy {
  std::string name;
  std::string description;
  std::string document;
  std::string design;
  std::int64_t samples = 0;
  std::int64_t controllers = 0;
  std::int64_t shard_index = 0;
  std::int64_t shard_count = 1;
  std::string executor = "local";
  StudyState state = StudyState::kQueued;
};

/// Filter and page of a study listing (newest first).
struct StudyQuery {
  std::optional<std::int64_t> before_id;  ///< only ids below this (the cursor)
  std::vector<StudyState> states;         ///< any of these; empty: all
  std::string name_contains;              ///< substring of the name; empty: all
  std::size_t limit = 50;
};

/// How a row ranks in a sort by a metric, best first: a succeeded run with a number (by the
/// number), a succeeded run without one (NaN), then a failed run, worse than any success
/// whatever its metrics (they cover only [0, t_reached]); ties by (sample, controller).
enum class MetricRank { kNumber = 0, kNotANumber = 1, kFailed = 2 };

/// Where a page of sample rows starts: after the row with this sort key.
struct StudyRowKey {
  MetricRank rank = MetricRank::kNumber;  ///< metric sorts only
  std::optional<double> value;  ///< the sorted metric, for rank kNumber (empty: otherwise)
  std::uint64_t sample = 0;
  std::size_t controller = 0;

  /// The key of `row` in a sort by `metric` (index into SampleMetrics(); empty: by sample).
  static StudyRowKey Of(const SampleRow& row, std::optional<std::size_t> metric);
};

/// Which sample rows, in which order.
struct StudyRowQuery {
  std::int64_t study_id = 0;
  std::optional<std::size_t> controller;  ///< only this controller's rows
  std::optional<RunStatus> status;        ///< only succeeded or only failed rows
  /// Sort by this metric (index into SampleMetrics()) in MetricRank order, ties by (sample,
  /// controller); empty: by (sample, controller).
  std::optional<std::size_t> metric;
  /// The sample, or the metric's ranking, reversed (worst first: failed runs, then runs
  /// without a number, then the numbers descending); ties still by (sample, controller).
  bool descending = false;
  std::optional<StudyRowKey> after;  ///< keyset cursor: rows after this one
  std::size_t limit = 0;             ///< most rows; 0: all
};

/// What AddStudyRows did.
struct StudyBatchOutcome {
  bool found = false;              ///< the study exists (else nothing was written)
  std::int64_t samples_added = 0;  ///< samples whose rows were new
  std::int64_t samples_done = 0;   ///< samples stored now
};

/// What MergeStudy did.
struct StudyMergeOutcome {
  std::int64_t rows_added = 0;
  std::int64_t samples_done = 0;
  StudyState state = StudyState::kIncomplete;
};

/// What start-up recovery did with studies found `running`.
struct StudyRecoveryReport {
  std::vector<std::int64_t> requeued;     ///< set back to queued, to resume
  std::vector<std::int64_t> interrupted;  ///< started too often without progress
};

class Connection;

/// The database. Thread-safe: any thread may call any method.
class Store {
 public:
  /// Opens (creating if needed) the database at `path`, sets the pragmas, runs `PRAGMA
  /// quick_check` (throws StoreError unless "ok") and applies the numbered migrations.
  explicit Store(const std::string& path);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  /// The path given to the constructor.
  const std::string& path() const { return path_; }
  /// Schema version after migrations (PRAGMA user_version).
  int SchemaVersion();

  /// Creates a job with its runs (all queued) in one transaction, honouring the idempotency key.
  CreateJobOutcome CreateJob(const NewJob& job, std::int64_t now_ms);
  /// What CreateJob would answer for an idempotency key used before: kReplayed (the same
  /// scenario) or kKeyConflict; nothing for a new key. Writes nothing.
  std::optional<CreateJobOutcome> FindIdempotent(const std::string& key,
                                                 const std::string& scenario_json);
  /// The job, or nothing.
  std::optional<JobRecord> GetJob(std::int64_t id);
  /// The run, or nothing.
  std::optional<RunRecord> GetRun(std::int64_t id);
  /// Runs matching the query, newest first, at most query.limit.
  std::vector<RunRecord> ListRuns(const RunQuery& query);
  /// Ids of the queued runs, oldest first.
  std::vector<std::int64_t> QueuedRunIds();
  /// Run counts by state.
  StateCounts CountStates();

  /// queued -> running (attempts + 1). False if the run is not queued (cancelled, deleted).
  bool MarkRunning(std::int64_t run_id, std::int64_t now_ms);
  /// running -> a terminal state with series, metrics and status in one transaction. False if
  /// the run is no longer running (deleted meanwhile); then nothing is written.
  bool FinishRun(std::int64_t run_id, const FinishedRun& end);
  /// queued -> cancelled. False if the run is not queued.
  bool CancelQueued(std::int64_t run_id, std::int64_t now_ms);
  /// queued -> failed ("internal": the run could not be started). False if the run is not
  /// queued.
  bool FailQueued(std::int64_t run_id, std::int64_t now_ms);
  /// Deletes the run and its series (and its job when it was the job's last run). False if
  /// there is no such run.
  bool DeleteRun(std::int64_t run_id);
  /// Start-up recovery: runs found `running` go back to queued if they were started fewer
  /// than `max_attempts` times, else they are marked interrupted.
  RecoveryReport Recover(int max_attempts, std::int64_t now_ms);

  /// Chunk `chunk` (rows [chunk * kChunkRows, (chunk + 1) * kChunkRows)) of each of the stored
  /// columns `columns` (indices into series_names) of an ended run, decoded, in that order.
  /// Chunks come from a cache of at most kChunkCacheBytes of decoded values shared by every
  /// reader (ended runs never change; DeleteRun drops a run's chunks); concurrent reads of the
  /// same chunk decode it once, and at most kMaxDecodingBytes are being decoded at any time. A
  /// `scan` reads the cache but adds nothing to it. Throws StoreError for a missing or corrupt
  /// chunk.
  std::vector<Chunk> ReadChunks(std::int64_t run_id, const std::vector<int>& columns,
                                std::size_t chunk, bool scan = false);

  /// Bytes of decoded chunks the cache keeps.
  static constexpr std::size_t kChunkCacheBytes = 64u << 20;
  /// Bytes of chunks being decoded at once (16 chunks of kChunkRows doubles).
  static constexpr std::size_t kMaxDecodingBytes = 16 * kChunkRows * sizeof(double);

  /// Counters of the chunk cache.
  ChunkCacheStats chunk_cache_stats() const { return chunks_.stats(); }

  /// Result of `PRAGMA integrity_check` ("ok" when healthy).
  std::string IntegrityCheck();

  // --- studies (study_store.cc) ---------------------------------------------------------------

  /// Creates a study in state `study.state`; returns its id.
  std::int64_t CreateStudy(const NewStudy& study, std::int64_t now_ms);
  /// The study with its counts, or nothing.
  std::optional<StudyRecord> GetStudy(std::int64_t id);
  /// Studies matching the query, newest first, at most query.limit, with their counts.
  std::vector<StudyRecord> ListStudies(const StudyQuery& query);
  /// Ids of the studies with exactly this document and shard, oldest first.
  std::vector<std::int64_t> FindStudies(const std::string& document, std::int64_t shard_index,
                                        std::int64_t shard_count);
  /// Ids of the queued studies that run on this server's workers (executor "local"), oldest
  /// first.
  std::vector<std::int64_t> QueuedStudyIds();
  /// queued -> running: started_ms (the first time), attempts (1 after progress since the last
  /// start, else + 1). False if the study is not queued.
  bool StartStudy(std::int64_t id, std::int64_t now_ms);
  /// Calls `fn(k)` for every sample k of the study whose rows are stored, ascending.
  void ForEachStoredSample(std::int64_t id, const std::function<void(std::uint64_t)>& fn);
  /// Stores the rows of whole samples (every controller of each) in one transaction. A row
  /// stored already is left as it is (so a sample is never stored twice); samples_done and the
  /// counts grow by what is new. Rows with status kCancelled are refused (std::invalid_argument).
  StudyBatchOutcome AddStudyRows(std::int64_t id, std::span<const SampleRow> rows);
  /// queued or running -> `state` (terminal), with an error (reason, message) unless empty.
  /// False if the study is neither.
  bool FinishStudy(std::int64_t id, StudyState state, const std::string& error_reason,
                   const std::string& error_message, std::int64_t now_ms);
  /// Links a tuning's comparisons (tuned_job_id, validation_study_id). False if no such study.
  bool LinkStudyComparisons(std::int64_t id, std::optional<std::int64_t> tuned_job_id,
                            std::optional<std::int64_t> validation_study_id);
  /// running -> queued (the service stops; it resumes at the next start), attempts back to 0:
  /// an orderly stop is not a failed attempt. False if the study is not running.
  bool RequeueStudy(std::int64_t id);
  /// incomplete, failed, cancelled or interrupted -> queued, its end and error cleared (a
  /// resumed study; its stored rows stay). False if the study is in none of those states.
  bool ReopenStudy(std::int64_t id);
  /// Deletes the study and its rows. False if there is no such study.
  bool DeleteStudy(std::int64_t id);
  /// Start-up recovery: studies of the local executor found `running` go back to queued, unless
  /// they were started `max_attempts` times in a row without a stored sample: those are marked
  /// interrupted.
  StudyRecoveryReport RecoverStudies(int max_attempts, std::int64_t now_ms);
  /// Calls `fn(row)` for the rows of the query, in its order, until `fn` returns false. Rows
  /// come with their parameter values (SampleRow::values) but not their numbers.
  void ForEachStudyRow(const StudyRowQuery& query, const std::function<bool(const SampleRow&)>& fn);
  /// The rows of the query (ForEachStudyRow), collected.
  std::vector<SampleRow> ReadStudyRows(const StudyRowQuery& query);
  /// Copies the rows of study `source_id` in the database file `source_path` into study
  /// `target_id` (rows it has already are left as they are), recounts samples_done and the
  /// counts, and marks an incomplete or interrupted study that is now complete succeeded (other
  /// states are left to whoever runs the study). One transaction. Throws StoreError when the
  /// source cannot be read or has another schema version.
  StudyMergeOutcome MergeStudy(std::int64_t target_id, const std::string& source_path,
                               std::int64_t source_id, std::int64_t now_ms);

 private:
  class Lease;
  std::unique_ptr<Connection> Open();
  Lease Reader();
  /// Runs `sql`, an UPDATE of a queued run with ?1 = now (ms) and ?2 = the run id that ends in
  /// RETURNING id, in its own write transaction. True if it changed the run.
  bool UpdateQueuedRun(const char* sql, std::int64_t run_id, std::int64_t now_ms);
  /// Runs `sql`, an UPDATE of study ?1 that ends in RETURNING id, in its own write transaction.
  /// True if it changed the study.
  bool UpdateStudy(const char* sql, std::int64_t id);

  std::string path_;
  std::mutex write_mutex_;                            // one writer at a time
  std::unique_ptr<Connection> writer_;                // guarded by write_mutex_
  std::mutex pool_mutex_;                             // guards readers_
  std::vector<std::unique_ptr<Connection>> readers_;  // idle reader connections
  std::mutex series_mutex_;                           // guards series_reader_
  std::unique_ptr<Connection> series_reader_;         // reads series chunks; opened when needed

  ChunkCache chunks_{kChunkCacheBytes, kMaxDecodingBytes, kChunkRows};
};

/// Rows [begin, end) of stored columns of an ended run, read one chunk of rows at a time: memory
/// does not grow with the window, each block spans at most kChunkRows rows.
class SeriesCursor {
 public:
  /// A cursor over rows [begin, end) of `columns` (indices into series_names) of run `run_id`;
  /// `end` must not exceed the run's series_rows. A `scan` leaves the chunk cache as it was
  /// (Store::ReadChunks).
  SeriesCursor(Store& store, std::int64_t run_id, std::vector<int> columns, std::size_t begin,
               std::size_t end, bool scan = false);

  /// Reads the next block; false once the window is done. Throws StoreError for a missing,
  /// short or corrupt chunk.
  bool Next();
  /// The first row of the current block.
  std::size_t row() const { return row_; }
  /// The current block: one span per column, in the order of `columns`, all the same length.
  std::span<const std::span<const double>> block() const { return block_; }

 private:
  Store& store_;
  std::int64_t run_id_;
  std::vector<int> columns_;
  std::size_t next_;
  std::size_t end_;
  bool scan_;
  std::size_t row_ = 0;
  std::vector<Chunk> chunks_;
  std::vector<std::span<const double>> block_;
};

}  // namespace nonholo
