#include "server/jobs/run_service.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <utility>

#include "engine/format.h"
#include "engine/simulation/simulation.h"
#include "server/json/scenario_json.h"
#include "server/store/series_codec.h"

namespace nonholo {

std::int64_t NowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

RunService::RunService(Store& store, ServiceOptions options)
    : store_(store), options_(std::move(options)) {
  options_.workers = std::max(1, options_.workers);
}

RunService::~RunService() { Shutdown(); }

StartReport RunService::Start() {
  StartReport report;
  report.recovery = store_.Recover(options_.limits.max_attempts, NowMs());
  const std::vector<std::int64_t> queued = store_.QueuedRunIds();
  std::lock_guard lock(mutex_);
  if (started_ || stopping_) return report;
  started_ = true;
  for (std::int64_t id : queued) {  // oldest first
    if (pending_.insert(id).second) queue_.push_back(id);
  }
  report.queued = queued.size();
  for (int i = 0; i < options_.workers; ++i) threads_.emplace_back([this] { WorkerLoop(); });
  return report;
}

void RunService::Shutdown() {
  std::vector<std::function<void()>> hooks;
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    for (auto& [id, active] : active_) active->cancel = true;
    hooks.swap(shutdown_hooks_);
  }
  for (const auto& hook : hooks) hook();
  work_cv_.notify_all();
  done_cv_.notify_all();  // waiters whose runs are all queued need not wait for the workers
  for (std::thread& t : threads_) t.join();
  threads_.clear();
  done_cv_.notify_all();
}

std::vector<ScenarioIssue> RunService::CheckLimits(const Scenario& scenario) const {
  std::vector<ScenarioIssue> issues;
  const SimulationConfig& sim = scenario.simulation;
  const ServiceLimits& lim = options_.limits;
  if (sim.duration > lim.max_duration) {
    issues.push_back({"/simulation/duration", "duration " + FormatNumber(sim.duration) +
                                                  " s exceeds the limit of " +
                                                  FormatNumber(lim.max_duration) + " s"});
  }
  const double rows = std::floor(sim.duration * sim.record_rate) + 1;
  if (rows > lim.max_samples) {
    issues.push_back(
        {"/simulation/record_rate", "duration * record_rate gives " + FormatNumber(rows) +
                                        " recorded samples, over the limit of " +
                                        FormatNumber(lim.max_samples) + " samples per run"});
  }
  const double grid = std::floor(sim.duration * sim.metrics_rate) + 1;
  if (grid > lim.max_metric_samples) {
    issues.push_back({"/simulation/metrics_rate",
                      "duration * metrics_rate gives " + FormatNumber(grid) +
                          " metric samples, over the limit of " +
                          FormatNumber(lim.max_metric_samples) + " samples per run"});
  }
  if (sim.wall_time_limit > lim.max_wall_time) {
    issues.push_back({"/simulation/wall_time_limit",
                      "a wall-clock budget of " + FormatNumber(sim.wall_time_limit) +
                          " s exceeds the limit of " + FormatNumber(lim.max_wall_time) + " s"});
  }
  if (scenario.controllers.size() > lim.max_queue) {
    issues.push_back({"/controllers", std::to_string(scenario.controllers.size()) +
                                          " controllers make as many runs, more than the " +
                                          std::to_string(lim.max_queue) +
                                          " the queue can ever hold"});
  }
  if (sim.max_rhs_evals > lim.max_rhs_evals) {
    issues.push_back(
        {"/simulation/max_rhs_evals", "a budget of " + FormatNumber(sim.max_rhs_evals) +
                                          " right-hand-side evaluations exceeds the limit of " +
                                          FormatNumber(lim.max_rhs_evals)});
  }
  return issues;
}

SubmitOutcome RunService::Submit(const Scenario& scenario, const std::string& idempotency_key) {
  SubmitOutcome out;
  NewJob job;
  job.name = scenario.name;
  job.scenario_json = EncodeScenario(scenario).dump();
  job.duration = scenario.simulation.duration;
  job.idempotency_key = idempotency_key;
  for (std::size_t i = 0; i < scenario.controllers.size(); ++i) {
    const ControllerConfig& c = scenario.controllers[i];
    job.runs.push_back({static_cast<int>(i), ControllerType(c), c.label});
  }
  const auto earlier = [&](const CreateJobOutcome& found) {
    out.job_id = found.job_id;
    out.run_ids = found.run_ids;
    out.kind = found.kind == CreateJobOutcome::Kind::kReplayed ? SubmitOutcome::Kind::kReplayed
                                                               : SubmitOutcome::Kind::kKeyConflict;
    return out;
  };
  if (!idempotency_key.empty()) {
    if (const std::optional<CreateJobOutcome> found =
            store_.FindIdempotent(idempotency_key, job.scenario_json)) {
      return earlier(*found);
    }
  }
  out.issues = CheckLimits(scenario);
  if (!out.issues.empty()) {
    out.kind = SubmitOutcome::Kind::kOverLimit;
    return out;
  }

  std::lock_guard admission(submit_mutex_);
  {
    std::lock_guard lock(mutex_);
    if (stopping_) {
      out.kind = SubmitOutcome::Kind::kStopping;
      return out;
    }
    const auto runs = static_cast<std::size_t>(
        std::count_if(queue_.begin(), queue_.end(), [](const Item& i) { return i.index() == 0; }));
    if (runs + job.runs.size() > options_.limits.max_queue) {
      out.kind = SubmitOutcome::Kind::kQueueFull;
      out.message = "the queue holds at most " + std::to_string(options_.limits.max_queue) +
                    " runs; " + std::to_string(runs) + " are queued and this job adds " +
                    std::to_string(job.runs.size());
      return out;
    }
  }
  // CreateJob looks the key up again: a concurrent request with it may have won meanwhile.
  const CreateJobOutcome created = store_.CreateJob(job, NowMs());
  if (created.kind != CreateJobOutcome::Kind::kCreated) return earlier(created);
  out.job_id = created.job_id;
  out.run_ids = created.run_ids;
  {
    std::lock_guard lock(mutex_);
    for (std::int64_t id : created.run_ids) {
      pending_.insert(id);
      queue_.push_back(id);
    }
  }
  work_cv_.notify_all();
  out.kind = SubmitOutcome::Kind::kAccepted;
  return out;
}

std::optional<double> RunService::Progress(std::int64_t run_id) const {
  std::lock_guard lock(mutex_);
  auto it = active_.find(run_id);
  if (it == active_.end()) return std::nullopt;
  return it->second->progress.load(std::memory_order_relaxed);
}

CancelOutcome RunService::Cancel(std::int64_t run_id, std::chrono::milliseconds wait) {
  std::shared_ptr<Active> active;
  bool was_queued = false;
  {
    std::lock_guard lock(mutex_);
    if (auto it = active_.find(run_id); it != active_.end()) {
      active = it->second;
      active->cancel = true;
    } else if (auto q = FindQueued(run_id); q != queue_.end()) {
      queue_.erase(q);
      pending_.erase(run_id);
      was_queued = true;
    }
  }
  if (active) {
    std::unique_lock lock(mutex_);
    if (!done_cv_.wait_for(lock, wait, [&] { return !pending_.contains(run_id); })) {
      return CancelOutcome::kPending;
    }
    lock.unlock();
    const std::optional<RunRecord> run = store_.GetRun(run_id);
    if (!run) return CancelOutcome::kNotFound;
    return run->state == RunState::kCancelled ? CancelOutcome::kCancelled
                                              : CancelOutcome::kFinished;
  }
  if (store_.CancelQueued(run_id, NowMs())) {
    done_cv_.notify_all();
    return CancelOutcome::kCancelled;
  }
  if (was_queued) return CancelOutcome::kNotFound;  // deleted meanwhile
  const std::optional<RunRecord> run = store_.GetRun(run_id);
  if (!run) return CancelOutcome::kNotFound;
  return CancelOutcome::kFinished;
}

bool RunService::Delete(std::int64_t run_id) {
  {
    std::lock_guard lock(mutex_);
    if (auto it = active_.find(run_id); it != active_.end()) {
      it->second->cancel = true;
    }
    if (auto q = FindQueued(run_id); q != queue_.end()) queue_.erase(q);
    pending_.erase(run_id);
  }
  const bool deleted = store_.DeleteRun(run_id);
  done_cv_.notify_all();
  return deleted;
}

WaitOutcome RunService::WaitForRuns(const std::vector<std::int64_t>& run_ids,
                                    std::chrono::milliseconds timeout) {
  const auto none_in = [&](const auto& set) {
    return std::none_of(run_ids.begin(), run_ids.end(),
                        [&](std::int64_t id) { return set.contains(id); });
  };
  std::unique_lock lock(mutex_);
  done_cv_.wait_for(lock, timeout,
                    [&] { return none_in(pending_) || (stopping_ && none_in(active_)); });
  // While stopping, a run a worker took but did not start leaves pending_ yet stays queued: only
  // the store knows how each run ended.
  if (stopping_ && none_in(active_)) return WaitOutcome::kStopping;
  return none_in(pending_) ? WaitOutcome::kEnded : WaitOutcome::kTimedOut;
}

bool RunService::Post(Task task) {
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return false;
    queue_.push_back(std::move(task));
  }
  work_cv_.notify_one();
  return true;
}

void RunService::OnShutdown(std::function<void()> hook) {
  std::lock_guard lock(mutex_);
  shutdown_hooks_.push_back(std::move(hook));
}

std::deque<RunService::Item>::iterator RunService::FindQueued(std::int64_t run_id) {
  return std::find_if(queue_.begin(), queue_.end(), [&](const Item& item) {
    const std::int64_t* id = std::get_if<std::int64_t>(&item);
    return id && *id == run_id;
  });
}

void RunService::WorkerLoop() {
  while (true) {
    std::int64_t run_id = 0;
    std::shared_ptr<Active> active;
    Task task;
    {
      std::unique_lock lock(mutex_);
      work_cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      Item item = std::move(queue_.front());
      queue_.pop_front();
      if (Task* t = std::get_if<Task>(&item)) {
        task = std::move(*t);
      } else {
        run_id = std::get<std::int64_t>(item);
        active = std::make_shared<Active>();
        active_[run_id] = active;
      }
    }
    if (task) {
      try {
        task();
      } catch (const std::exception& e) {
        std::fprintf(stderr, "nonholo: a task failed: %s\n", e.what());
      }
      continue;
    }
    try {
      Execute(run_id, *active);
    } catch (const std::exception& e) {
      // The store failed (disk full, I/O error, a refused write): record the run as failed,
      // whether it had started or not, if the store lets us; if even that fails, the run stays
      // as stored and the next start recovers it.
      std::fprintf(stderr, "nonholo: run %lld: %s\n", static_cast<long long>(run_id), e.what());
      try {
        FinishedRun end;
        end.state = RunState::kFailed;
        end.finished_ms = NowMs();
        end.error_reason = "internal";
        end.error_message = "the run's results could not be stored";
        if (!store_.FinishRun(run_id, end)) store_.FailQueued(run_id, end.finished_ms);
      } catch (const std::exception& again) {
        std::fprintf(stderr, "nonholo: run %lld: %s\n", static_cast<long long>(run_id),
                     again.what());
      }
    }
    Finished(run_id);
  }
}

void RunService::Execute(std::int64_t run_id, Active& active) {
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return;  // not started yet: it stays queued for the next start
  }
  if (!store_.MarkRunning(run_id, NowMs())) return;  // cancelled or deleted while queued
  const std::optional<RunRecord> run = store_.GetRun(run_id);
  const std::optional<JobRecord> job = run ? store_.GetJob(run->job_id) : std::nullopt;
  if (!job) return;  // deleted meanwhile

  FinishedRun end;
  RunResult result;
  ChunkEncoder encoder;
  try {
    const ParseResult parsed = ParseJsonLimited(job->scenario_json);
    if (!parsed.value) throw std::runtime_error("stored scenario unreadable: " + parsed.error);
    const DecodeResult decoded = DecodeScenario(*parsed.value);
    if (!decoded.issues.empty()) {
      throw std::runtime_error("stored scenario invalid at " + decoded.issues[0].pointer + ": " +
                               decoded.issues[0].message);
    }
    RunOptions options;
    options.cancel = &active.cancel;
    // Full chunks of the series are encoded while the run goes, so that storing it at the end
    // (a cancel waits for that) has only the last chunks left to encode.
    options.series_block_rows = kChunkRows;
    options.on_series_block = [&encoder](const Series& s) { encoder.EncodeFull(s.columns); };
    options.progress = [&active](double f) { active.progress.store(f, std::memory_order_relaxed); };
    result = Simulate(decoded.scenario, static_cast<std::size_t>(run->controller_index), options);
    end.metrics_json = EncodeMetrics(result.metrics).dump();
    end.assumptions_json = EncodeAssumptions(result.assumptions).dump();
    end.t_reached = result.t_reached;
    end.stats = result.stats;
    end.series = &result.series;
    end.encoded_chunks = &encoder.chunks();
    switch (result.status) {
      case RunStatus::kSucceeded:
        end.state = RunState::kSucceeded;
        break;
      case RunStatus::kFailed:
        end.state = RunState::kFailed;
        end.error_reason = ToString(result.reason);
        end.error_message = result.message;
        break;
      case RunStatus::kCancelled: {
        std::lock_guard lock(mutex_);
        const std::string at = "at t = " + FormatNumber(result.t_reached) + " s";
        if (stopping_) {
          end.state = RunState::kInterrupted;
          end.error_reason = "interrupted";
          end.error_message = "the server shut down " + at;
        } else {
          end.state = RunState::kCancelled;
          end.error_reason = "cancelled";
          end.error_message = "cancelled " + at;
        }
        break;
      }
    }
  } catch (const std::exception& e) {
    end = FinishedRun{};
    end.state = RunState::kFailed;
    end.error_reason = "setup";
    end.error_message = e.what();
  }
  end.finished_ms = NowMs();
  store_.FinishRun(run_id, end);
}

void RunService::Finished(std::int64_t run_id) {
  {
    std::lock_guard lock(mutex_);
    active_.erase(run_id);
    pending_.erase(run_id);
  }
  done_cv_.notify_all();
}

}  // namespace nonholo
