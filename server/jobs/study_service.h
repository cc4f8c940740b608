#pragma once
/// @file study_service.h
/// The study service: stores a validated study and runs its samples on the run service's
/// workers, in batches, and computes its statistics from the stored rows. Knows nothing of HTTP.
///
/// Execution: a study is one task in the run service's queue. A worker that takes it claims the
/// study's next not-yet-stored sample, queues the study again at the back (so another worker
/// can run the next batch beside it, and runs submitted meanwhile come first), then runs
/// samples one at a time (every controller on each) until the batch is full (batch_samples
/// samples or batch_time of wall time, whichever comes first) and stores the batch's rows in one
/// transaction. Memory is constant in N: one bit per sample (stored or not), the expansion and
/// one batch of rows. A restart resumes where the rows stop: stored samples are never run
/// again, and a sample is stored whole or not at all.
///
/// Implemented one concept a file: study_service.cc (the lifecycle: submit, queue, batches,
/// conclude, cancel, resume, delete), study_service_tuning.cc (the tunings) and study_report.cc
/// (the reports of the stored rows).

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "engine/studies/study.h"
#include "engine/studies/study_statistics.h"
#include "engine/studies/tuning.h"
#include "server/jobs/run_service.h"
#include "server/jobs/study_executor.h"
#include "server/jobs/study_report.h"
#include "server/store/store.h"

namespace nonholo {

/// Configuration of the study service.
struct StudyServiceOptions {
  std::uint64_t max_samples = 100000;  ///< largest N of one study (--max-study-samples)
  std::size_t batch_samples = 64;      ///< most samples of one batch (one transaction)
  /// A batch ends once it has run this long (after its current sample), so that runs queued
  /// meanwhile wait at most about this long.
  std::chrono::milliseconds batch_time{1000};
  /// Statistics of a running study are recomputed at most this often; a finished study's once.
  std::chrono::milliseconds statistics_refresh{1000};
  int max_attempts = 2;  ///< starts in a row without progress before a study is interrupted
  /// One line on stderr when a study ends or stops here: how many samples this process ran
  /// and how many are stored.
  bool log = true;
  /// Where new studies run: null for this service's workers, else this executor (which must
  /// outlive the service); studies stored with another executor are followed by it.
  StudyExecutor* executor = nullptr;
};

/// The bounds a stored study is read against: none but its own definition's (it was checked
/// against the service's limits when it was submitted).
inline constexpr StudyLimits kStoredStudyLimits{std::numeric_limits<std::uint64_t>::max() - 1};

/// The samples one study runs: k with k mod count = index (a shard of a study split N ways).
struct StudyShard {
  std::int64_t index = 0;
  std::int64_t count = 1;
};

/// What SubmitStudy did.
struct StudySubmitOutcome {
  enum class Kind {
    kAccepted,   ///< stored and queued
    kOverLimit,  ///< a sample asks for more than the run service's limits; see issues
    kStopping,   ///< the service is shutting down
  };
  Kind kind = Kind::kAccepted;
  std::int64_t study_id = 0;
  std::vector<StudyIssue> issues;
};

/// Studies on the run service's workers. Thread-safe.
class StudyService {
 public:
  /// A service over `store` and `runs` (both must outlive it).
  StudyService(Store& store, RunService& runs, StudyServiceOptions options);
  /// Stops the studies it runs (Shutdown).
  ~StudyService();
  StudyService(const StudyService&) = delete;
  StudyService& operator=(const StudyService&) = delete;

  /// Recovers studies found running (re-queued, or interrupted after max_attempts starts
  /// without progress) and queues every queued study, oldest first.
  StudyRecoveryReport Start();
  /// Stops: running batches stop within one sample, their finished samples are stored and the
  /// studies go back to queued, to resume at the next start; returns when they have. Idempotent;
  /// also called when the run service shuts down (whose workers must still be running).
  void Shutdown();

  /// The bounds on studies: N at most max_samples.
  StudyLimits limits() const { return {options_.max_samples}; }
  /// The run service's limits the study breaks, checked on the base and, when a parameter
  /// varies a /simulation field, on every sample (pointers into the study document).
  std::vector<StudyIssue> CheckLimits(const Study& study) const;

  /// Stores a valid study (see ValidateStudy) and queues it here, or hands it to the executor
  /// when there is one. `shard` selects its samples; an "optimize" study is not split
  /// (kOverLimit with an issue at /design/type).
  StudySubmitOutcome Submit(const Study& study, StudyShard shard = {});
  /// The tuned scenario of a finished (or partial) "optimize" study: the base with each
  /// controller's best gains so far.
  static Scenario TunedScenario(const Study& study, const StudyReport& report);
  /// Queues a stored queued study (one that Start() did not queue). False if it is not queued.
  bool Queue(std::int64_t id);

  /// Cancels a queued study at once, or a running one, waiting up to `wait` for its batches to
  /// stop (their finished samples are kept).
  CancelOutcome Cancel(std::int64_t id, std::chrono::milliseconds wait);
  /// Runs again what is missing of an incomplete, failed, cancelled or interrupted study (here,
  /// or on its executor: only the shards whose samples are missing). False if it is in none of
  /// those states (or does not exist).
  bool Resume(std::int64_t id);
  /// The shards of a study run by an executor (empty for a study run here).
  std::vector<ShardStatus> Shards(const StudyRecord& study);
  /// Deletes a study and its rows, stopping it first. False if there is no such study.
  bool Delete(std::int64_t id);
  /// Waits until the study is neither queued nor running here, the timeout passes or the
  /// service stops (kStopping: the study no longer runs here and resumes at the next start).
  WaitOutcome Wait(std::int64_t id, std::chrono::milliseconds timeout);

  /// The idempotency key of the job that re-simulates sample k of `study`
  /// ("study-<id>-<created_ms>-sample-<k>": a study deleted and another stored under its id
  /// get other keys), so that asking again gets that job back instead of simulating again.
  static std::string SampleJobKey(const StudyRecord& study, std::uint64_t k);
  /// The study id and sample k a job re-simulates, from its idempotency key; nullopt for any
  /// other job.
  static std::optional<std::pair<std::int64_t, std::uint64_t>> SampleOfJob(const JobRecord& job);

  /// The study of a stored record (its resolved document). Throws std::runtime_error when the
  /// stored document cannot be read.
  static Study StoredStudy(const StudyRecord& study);
  /// StoredStudy, ready to expand.
  static StudyExpansion Expansion(const StudyRecord& study);
  /// The statistics of the study's stored rows over `metrics` (indices into SampleMetrics();
  /// empty: all), computed now from the rows streamed out of the store: memory grows with the
  /// succeeded runs times the metrics (8 bytes each), not with the rows' other columns.
  static std::shared_ptr<const StudyReport> ComputeReport(Store& store, const StudyRecord& study,
                                                          std::vector<std::size_t> metrics = {});
  /// ComputeReport over every metric, cached per (study, samples_done); while the study runs,
  /// recomputed at most every statistics_refresh.
  std::shared_ptr<const StudyReport> Report(const StudyRecord& study);

 private:
  struct Active;
  void RunBatch(std::int64_t id);
  /// A batch of an "optimize" study: one at a time (its evaluations follow one another), the
  /// tunings replayed from the stored objectives, then every controller batch_samples new
  /// evaluations (fewer when batch_time runs out), stored as whole samples.
  void RunTuningBatch(const std::shared_ptr<Active>& a);
  /// A finished tuning's comparisons: a job of the tuned controllers on the base scenario and,
  /// with inner plants, a validation study of them on fresh draws; linked in the study.
  void StartComparisons(std::int64_t id);
  std::shared_ptr<Active> Activate(std::int64_t id);
  /// The next sample of `a` to run, claimed; empty when none is left. Requires mutex_.
  std::optional<std::uint64_t> Claim(Active& a);
  /// Stores the rows of a batch of study `id`; false if the study is gone (deleted). A store
  /// that fails sets `failure` to the reason.
  bool StoreRows(std::int64_t id, const std::vector<SampleRow>& rows, std::string* failure);
  /// Ends an active study whose batches have all stopped: stored as succeeded, cancelled,
  /// failed, or queued again when the service stops.
  void Conclude(const std::shared_ptr<Active>& a);
  /// Stops study `id` here for a cancel or a delete (`why`: &Active::cancel_requested or
  /// &Active::deleting): an active study is flagged and concluded at once when no batch is in
  /// flight, a queued one leaves the queue. Returns the active study, or null if it was not.
  std::shared_ptr<Active> Stop(std::int64_t id, bool Active::*why);
  bool Post(std::int64_t id);
  /// The executor of a stored study run elsewhere; null for one run here.
  StudyExecutor* ExecutorOf(std::int64_t id);

  Store& store_;
  RunService& runs_;
  StudyServiceOptions options_;

  mutable std::mutex mutex_;  // guards the members below
  std::condition_variable done_cv_;
  std::map<std::int64_t, std::shared_ptr<Active>> active_;
  std::set<std::int64_t> pending_;    // queued or running here
  std::set<std::int64_t> cancelled_;  // cancelled before a worker took them
  bool stopping_ = false;

  struct Cached {
    std::shared_ptr<const StudyReport> report;
    std::chrono::steady_clock::time_point computed;
  };
  std::mutex report_mutex_;  // one report computed at a time; guards cache_
  std::map<std::int64_t, Cached> cache_;

  /// What the tasks in the run service's queue and its shutdown hook hold: they reach this
  /// service only while it lives, and its destructor waits for the batches that are running.
  struct Link;
  std::shared_ptr<Link> link_;
};

}  // namespace nonholo
