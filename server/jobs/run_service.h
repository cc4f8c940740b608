#pragma once
/// @file run_service.h
/// The run service: turns a validated scenario into a job with one run per controller, runs
/// queued runs on a pool of worker threads, reports live progress, cancels, deletes, and
/// recovers after a restart. The same workers run tasks posted by others (a batch of a study's
/// samples), in the same queue. Knows nothing of HTTP; the store is its only memory that
/// survives.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <unordered_set>
#include <variant>
#include <vector>

#include "engine/scenario/scenario.h"
#include "server/store/store.h"

namespace nonholo {

/// How much work the service accepts.
struct ServiceLimits {
  double max_duration = 600.0;      ///< largest simulation.duration (s)
  double max_samples = 2e6;         ///< most recorded rows per run (duration * record_rate + 1)
  double max_metric_samples = 2e7;  ///< most metric grid points (duration * metrics_rate + 1)
  double max_wall_time = 600.0;     ///< largest simulation.wall_time_limit (s)
  double max_rhs_evals = 5e8;       ///< largest simulation.max_rhs_evals
  std::size_t max_queue = 1000;     ///< most queued runs; a job that would exceed it is refused
  int max_attempts = 2;             ///< starts of a run before recovery marks it interrupted
};

/// Configuration of the service.
struct ServiceOptions {
  int workers = 2;  ///< simulation threads
  ServiceLimits limits;
};

/// What Submit did.
struct SubmitOutcome {
  enum class Kind {
    kAccepted,     ///< a new job was stored and its runs queued
    kReplayed,     ///< the idempotency key named an earlier job with the same scenario
    kKeyConflict,  ///< the idempotency key named an earlier job with another scenario
    kOverLimit,    ///< the scenario asks for more than the limits; see issues
    kQueueFull,    ///< the queue has no room for the job's runs; see message
    kStopping,     ///< the service is shutting down
  };
  Kind kind = Kind::kAccepted;
  std::int64_t job_id = 0;
  std::vector<std::int64_t> run_ids;
  std::vector<ScenarioIssue> issues;  ///< kOverLimit: each limit exceeded, with its pointer
  std::string message;                ///< kQueueFull: the limit
};

/// What Cancel did.
enum class CancelOutcome {
  kNotFound,   ///< no such run
  kFinished,   ///< the run had already ended; nothing changed
  kCancelled,  ///< the run is now cancelled
  kPending,    ///< cancellation was requested but the run has not stopped within the wait
};

/// How WaitForRuns ended.
enum class WaitOutcome {
  kEnded,     ///< every run has ended (or no longer exists)
  kTimedOut,  ///< the timeout passed first
  kStopping,  ///< the service is shutting down: none of the runs is running any more (each has
              ///< ended, interrupted ones included, or stays queued for the next start)
};

/// Start-up summary, for the log.
struct StartReport {
  RecoveryReport recovery;
  std::size_t queued = 0;  ///< runs queued after recovery
};

/// Jobs, workers, progress and cancellation. Thread-safe.
class RunService {
 public:
  /// A service over `store` (which must outlive it). Call Start() to recover and run.
  RunService(Store& store, ServiceOptions options);
  /// Calls Shutdown().
  ~RunService();
  RunService(const RunService&) = delete;
  RunService& operator=(const RunService&) = delete;

  /// Recovers runs found running (re-queued, or interrupted after max_attempts starts), queues
  /// every queued run oldest first and starts the workers.
  StartReport Start();

  /// Stops: refuses new jobs, cancels running runs (stored as interrupted with what they had
  /// computed), leaves queued runs queued for the next start, joins the workers. Idempotent.
  void Shutdown();

  /// The limits a scenario breaks (empty: within limits), as issues with JSON pointers.
  std::vector<ScenarioIssue> CheckLimits(const Scenario& scenario) const;

  /// Stores a job for a valid scenario (see Validate) and queues one run per controller.
  /// `idempotency_key` may be empty. A key used before is looked up first: a retry of an
  /// accepted job gets that job back (or the conflict) whatever the limits, the queue or a
  /// shutdown would say now.
  SubmitOutcome Submit(const Scenario& scenario, const std::string& idempotency_key);

  /// Fraction of simulated time done for a running run; empty for any other run.
  std::optional<double> Progress(std::int64_t run_id) const;

  /// Cancels a queued run at once, or a running one, waiting up to `wait` for it to stop.
  CancelOutcome Cancel(std::int64_t run_id, std::chrono::milliseconds wait);

  /// Deletes a run and its data, stopping it first if it runs. False if there is no such run.
  bool Delete(std::int64_t run_id);

  /// Waits until none of the runs is queued or running, or the timeout passes, or the service
  /// stops and none of them is running any more (the store then holds each one's last state).
  WaitOutcome WaitForRuns(const std::vector<std::int64_t>& run_ids,
                          std::chrono::milliseconds timeout);

  /// Work for the workers other than a run (a batch of a study's samples).
  using Task = std::function<void()>;
  /// Queues `task` behind everything queued so far; a worker runs it (an exception it throws is
  /// logged). False, and the task is dropped, when the service is stopping; tasks still queued
  /// at Shutdown() are dropped too.
  bool Post(Task task);
  /// Registers `hook` to be called at the start of Shutdown(), before the workers are joined:
  /// where a task's owner stops the tasks that are running.
  void OnShutdown(std::function<void()> hook);

  /// Number of worker threads.
  int workers() const { return options_.workers; }
  /// The configured limits.
  const ServiceLimits& limits() const { return options_.limits; }

 private:
  /// A run a worker has taken from the queue.
  struct Active {
    std::atomic<bool> cancel{false};
    std::atomic<double> progress{0.0};
  };

  /// A queued item: a run id or a task.
  using Item = std::variant<std::int64_t, Task>;

  void WorkerLoop();
  /// Where run `run_id` waits in the queue, or queue_.end().
  std::deque<Item>::iterator FindQueued(std::int64_t run_id);
  void Execute(std::int64_t run_id, Active& active);
  void Finished(std::int64_t run_id);

  Store& store_;
  ServiceOptions options_;

  std::mutex submit_mutex_;  // serializes admission (queue room) with job creation

  mutable std::mutex mutex_;  // guards everything below
  std::condition_variable work_cv_;
  std::condition_variable done_cv_;
  std::deque<Item> queue_;
  std::vector<std::function<void()>> shutdown_hooks_;
  std::map<std::int64_t, std::shared_ptr<Active>> active_;
  std::unordered_set<std::int64_t> pending_;  // queued or running
  bool started_ = false;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

/// Milliseconds since the Unix epoch, now.
std::int64_t NowMs();

}  // namespace nonholo
