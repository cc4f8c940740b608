/// @file study_service.cc
/// The study service's lifecycle: a study submitted, queued, activated, run in batches of
/// samples on the run service's workers, stored, concluded, cancelled, resumed, deleted, and
/// handed to an executor when it runs elsewhere.
#include "server/jobs/study_service.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <utility>

#include "engine/scenario/scenario_fields.h"
#include "server/jobs/study_service_active.h"
#include "server/json/scenario_json.h"
#include "server/json/study_json.h"

namespace nonholo {

struct StudyService::Link {
  std::mutex mutex;
  std::condition_variable idle;
  StudyService* service = nullptr;  ///< null once the service is gone
  int running = 0;                  ///< callers inside the service

  /// Calls fn(service) unless the service is gone.
  template <class Fn>
  void With(Fn fn) {
    StudyService* s = nullptr;
    {
      std::lock_guard lock(mutex);
      if (!service) return;
      s = service;
      ++running;
    }
    fn(*s);
    std::lock_guard lock(mutex);
    --running;
    idle.notify_all();
  }
};

StudyService::StudyService(Store& store, RunService& runs, StudyServiceOptions options)
    : store_(store), runs_(runs), options_(std::move(options)), link_(std::make_shared<Link>()) {
  options_.batch_samples = std::max<std::size_t>(1, options_.batch_samples);
  link_->service = this;
  runs_.OnShutdown([link = link_] { link->With([](StudyService& s) { s.Shutdown(); }); });
}

StudyService::~StudyService() {
  Shutdown();
  std::unique_lock lock(link_->mutex);
  link_->service = nullptr;
  link_->idle.wait(lock, [&] { return link_->running == 0; });
}

StudyRecoveryReport StudyService::Start() {
  StudyRecoveryReport report = store_.RecoverStudies(options_.max_attempts, NowMs());
  for (std::int64_t id : store_.QueuedStudyIds()) Post(id);
  if (options_.executor) options_.executor->Start();
  return report;
}

void StudyService::Shutdown() {
  if (options_.executor) options_.executor->Shutdown();
  std::vector<std::shared_ptr<Active>> idle;
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return;
    stopping_ = true;
    for (auto& [id, a] : active_) {
      a->cancel = true;
      if (a->in_flight == 0) idle.push_back(a);
    }
  }
  for (const auto& a : idle) Conclude(a);
  done_cv_.notify_all();
  std::unique_lock lock(mutex_);
  done_cv_.wait(lock, [&] { return active_.empty(); });
}

std::vector<StudyIssue> StudyService::CheckLimits(const Study& study) const {
  std::vector<StudyIssue> issues;
  for (ScenarioIssue& i : runs_.CheckLimits(study.base)) {
    issues.push_back({"/base" + i.pointer, std::move(i.message), {}, i.pointer});
  }
  const bool varies_simulation =
      std::any_of(study.parameters.begin(), study.parameters.end(),
                  [](const Parameter& p) { return p.pointer.starts_with("/simulation/"); });
  if (!issues.empty() || !varies_simulation) return issues;
  const StudyExpansion e(study, limits());
  for (std::uint64_t k = 0; k < e.size(); ++k) {
    const Sample sample = e.Expand(k);
    const std::vector<ScenarioIssue> found = runs_.CheckLimits(e.Materialize(sample));
    if (found.empty()) continue;
    std::string pointer = "/parameters";
    for (std::size_t i = 0; i < study.parameters.size(); ++i) {
      if (PointersOverlap(study.parameters[i].pointer, found[0].pointer)) {
        pointer = "/parameters/" + std::to_string(i);
        break;
      }
    }
    issues.push_back({pointer,
                      "sample " + std::to_string(k) + " asks for more than this server runs: " +
                          found[0].pointer + ": " + found[0].message,
                      k, found[0].pointer});
    break;
  }
  return issues;
}

StudySubmitOutcome StudyService::Submit(const Study& study, StudyShard shard) {
  StudySubmitOutcome out;
  if (study.design.type == "optimize" && shard.count > 1) {
    out.kind = StudySubmitOutcome::Kind::kOverLimit;
    out.issues.push_back({"/design/type",
                          "an 'optimize' study is not split into shards: each evaluation of a "
                          "tuning depends on the ones before; run it whole",
                          {},
                          {}});
    return out;
  }
  out.issues = CheckLimits(study);
  if (!out.issues.empty()) {
    out.kind = StudySubmitOutcome::Kind::kOverLimit;
    return out;
  }
  {
    std::lock_guard lock(mutex_);
    if (stopping_) {
      out.kind = StudySubmitOutcome::Kind::kStopping;
      return out;
    }
  }
  NewStudy row;
  row.name = study.name;
  row.description = study.description;
  row.document = EncodeStudy(study).dump();
  row.design = study.design.type;
  row.samples = static_cast<std::int64_t>(StudyExpansion(study, limits()).size());
  row.controllers = static_cast<std::int64_t>(study.base.controllers.size());
  row.shard_index = shard.index;
  row.shard_count = shard.count;
  if (options_.executor) row.executor = options_.executor->name();
  out.study_id = store_.CreateStudy(row, NowMs());
  if (options_.executor) {
    options_.executor->Submit(out.study_id);
  } else {
    Post(out.study_id);
  }
  return out;
}

StudyExecutor* StudyService::ExecutorOf(std::int64_t id) {
  if (!options_.executor) return nullptr;
  const std::optional<StudyRecord> study = store_.GetStudy(id);
  return study && study->executor == options_.executor->name() ? options_.executor : nullptr;
}

bool StudyService::Resume(std::int64_t id) {
  if (StudyExecutor* executor = ExecutorOf(id)) return executor->Resume(id);
  return store_.ReopenStudy(id) && Post(id);
}

std::vector<ShardStatus> StudyService::Shards(const StudyRecord& study) {
  if (!options_.executor || study.executor != options_.executor->name()) return {};
  return options_.executor->Shards(study);
}

bool StudyService::Queue(std::int64_t id) {
  const std::optional<StudyRecord> study = store_.GetStudy(id);
  return study && study->state == StudyState::kQueued && Post(id);
}

bool StudyService::Post(std::int64_t id) {
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return false;
    pending_.insert(id);
    // A batch of the concluding study would take this post for its own: Conclude posts again.
    if (auto it = active_.find(id); it != active_.end() && it->second->concluding) {
      it->second->reposted = true;
    }
  }
  return runs_.Post([link = link_, id] { link->With([id](StudyService& s) { s.RunBatch(id); }); });
}

Study StudyService::StoredStudy(const StudyRecord& study) {
  const ParseResult parsed = ParseJsonLimited(study.document);
  if (!parsed.value) throw std::runtime_error("stored study document unreadable: " + parsed.error);
  StudyDecodeResult decoded = ReadStudy(*parsed.value, {});
  if (!decoded.issues.empty()) {
    throw std::runtime_error("stored study document invalid at " + decoded.issues[0].pointer +
                             ": " + decoded.issues[0].message);
  }
  return std::move(decoded.study);
}

std::string StudyService::SampleJobKey(const StudyRecord& study, std::uint64_t k) {
  return "study-" + std::to_string(study.id) + "-" + std::to_string(study.created_ms) + "-sample-" +
         std::to_string(k);
}

std::optional<std::pair<std::int64_t, std::uint64_t>> StudyService::SampleOfJob(
    const JobRecord& job) {
  long long id = 0, created = 0;
  unsigned long long k = 0;
  int end = 0;
  const std::string& key = job.idempotency_key;
  if (std::sscanf(key.c_str(), "study-%lld-%lld-sample-%llu%n", &id, &created, &k, &end) != 3 ||
      static_cast<std::size_t>(end) != key.size() ||
      key != "study-" + std::to_string(id) + "-" + std::to_string(created) + "-sample-" +
                 std::to_string(k)) {
    return std::nullopt;
  }
  return std::pair<std::int64_t, std::uint64_t>{id, k};
}

StudyExpansion StudyService::Expansion(const StudyRecord& study) {
  // Checked against the service's limits when it was submitted; bounding it again by its own N
  // refused what N does not bound (a tuning's validation draws, or its inner plants, may
  // outnumber its evaluations), so a stored study is read against its definition only.
  return StudyExpansion(StoredStudy(study), kStoredStudyLimits);
}

std::shared_ptr<StudyService::Active> StudyService::Activate(std::int64_t id) {
  const std::optional<StudyRecord> record = store_.GetStudy(id);
  const auto drop = [&] {
    std::lock_guard lock(mutex_);
    // Not if another worker activated it meanwhile (a study can be queued twice): its
    // Conclude() ends the wait once the final state is stored.
    if (active_.contains(id)) return;
    pending_.erase(id);
    done_cv_.notify_all();
  };
  if (!record || record->state != StudyState::kQueued) {
    drop();
    return nullptr;
  }
  auto a = std::make_shared<Active>();
  a->id = id;
  a->shard = {record->shard_index, std::max<std::int64_t>(1, record->shard_count)};
  try {
    a->expansion = std::make_unique<const StudyExpansion>(Expansion(*record));
    if (record->design == "optimize") {
      a->tuning = std::make_unique<const TuningProblem>(a->expansion->study());
    }
  } catch (const std::exception& e) {
    store_.FinishStudy(id, StudyState::kFailed, "setup", e.what(), NowMs());
    drop();
    return nullptr;
  }
  a->stored.assign(a->expansion->size(), false);
  store_.ForEachStoredSample(id, [&](std::uint64_t k) {
    if (k < a->stored.size()) a->stored[k] = true;
  });
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return nullptr;  // stays queued, for the next start
    if (cancelled_.erase(id) > 0) {
      pending_.erase(id);
      done_cv_.notify_all();
      return nullptr;
    }
    if (auto it = active_.find(id); it != active_.end()) return it->second;
    active_[id] = a;
  }
  if (!store_.StartStudy(id, NowMs())) {  // cancelled or deleted meanwhile
    std::lock_guard lock(mutex_);
    active_.erase(id);
    pending_.erase(id);
    done_cv_.notify_all();
    return nullptr;
  }
  return a;
}

std::optional<std::uint64_t> StudyService::Claim(Active& a) {
  const auto n = static_cast<std::uint64_t>(a.stored.size());
  const auto count = static_cast<std::uint64_t>(a.shard.count);
  const auto index = static_cast<std::uint64_t>(a.shard.index);
  while (a.next < n) {
    const std::uint64_t k = a.next;
    if (k % count != index) {
      a.next += (index + count - k % count) % count;
      continue;
    }
    ++a.next;
    if (!a.stored[k]) return k;
  }
  return std::nullopt;
}

void StudyService::RunBatch(std::int64_t id) {
  std::shared_ptr<Active> a;
  {
    std::lock_guard lock(mutex_);
    if (auto it = active_.find(id); it != active_.end()) a = it->second;
  }
  if (!a && !(a = Activate(id))) return;
  if (a->tuning) return RunTuningBatch(a);

  std::uint64_t k = 0;
  {
    std::unique_lock lock(mutex_);
    const bool stop = stopping_ || a->cancel_requested || !a->error.empty();
    const std::optional<std::uint64_t> first = stop ? std::nullopt : Claim(*a);
    if (!first) {
      const bool conclude = a->in_flight == 0;
      lock.unlock();
      if (conclude) Conclude(a);
      return;
    }
    k = *first;
    ++a->in_flight;
  }
  Post(id);  // the next batch, for another worker (behind what was queued meanwhile)

  RunOptions options;
  options.cancel = &a->cancel;
  const auto start = std::chrono::steady_clock::now();
  std::vector<SampleRow> rows;
  std::string failure;
  for (std::size_t done = 0;;) {
    std::vector<SampleRow> sample;
    try {
      sample = RunSample(*a->expansion, k, options);
    } catch (const std::exception& e) {
      failure = "sample " + std::to_string(k) + " could not run: " + e.what();
      break;
    }
    const bool whole = std::none_of(sample.begin(), sample.end(), [](const SampleRow& r) {
      return r.status == RunStatus::kCancelled;
    });
    if (!whole) break;  // stopped within the sample: it is run again when the study resumes
    rows.insert(rows.end(), sample.begin(), sample.end());
    if (++done >= options_.batch_samples ||
        std::chrono::steady_clock::now() - start >= options_.batch_time) {
      break;
    }
    std::lock_guard lock(mutex_);
    if (stopping_ || a->cancel_requested) break;
    const std::optional<std::uint64_t> next = Claim(*a);
    if (!next) break;
    k = *next;
  }

  const bool found = StoreRows(id, rows, &failure);
  bool conclude = false;
  {
    std::lock_guard lock(mutex_);
    a->samples_run +=
        rows.size() / std::max<std::size_t>(1, a->expansion->study().base.controllers.size());
    if (failure.empty()) {
      for (const SampleRow& row : rows) a->stored[row.sample] = true;
    } else if (a->error.empty()) {
      a->error = failure;
      a->cancel = true;  // the other batches stop too
    }
    if (!found) {
      a->deleting = true;
      a->cancel = true;
    }
    --a->in_flight;
    if (a->in_flight == 0) {
      const std::uint64_t saved = a->next;
      const bool left = Claim(*a).has_value();
      a->next = saved;
      conclude = stopping_ || a->cancel_requested || a->deleting || !a->error.empty() || !left;
    }
  }
  if (conclude) Conclude(a);
}

bool StudyService::StoreRows(std::int64_t id, const std::vector<SampleRow>& rows,
                             std::string* failure) {
  if (rows.empty()) return true;
  try {
    return store_.AddStudyRows(id, rows).found;
  } catch (const std::exception& e) {
    *failure = std::string("the study's rows could not be stored: ") + e.what();
    return true;
  }
}

void StudyService::Conclude(const std::shared_ptr<Active>& a) {
  bool stopping = false;
  bool deleting = false;
  bool cancelled = false;
  bool again = false;
  std::string error;
  {
    std::lock_guard lock(mutex_);
    auto it = active_.find(a->id);
    if (it == active_.end() || it->second != a || a->concluding) return;  // concluding already
    a->concluding = true;
    stopping = stopping_;
    deleting = a->deleting;
    cancelled = a->cancel_requested;
    error = a->error;
  }
  const std::int64_t now = NowMs();
  if (deleting) {
    // Delete() removes the study.
  } else if (!error.empty()) {
    std::fprintf(stderr, "nonholo: study %lld failed: %s\n", static_cast<long long>(a->id),
                 error.c_str());
    store_.FinishStudy(a->id, StudyState::kFailed, "internal", error, now);
  } else if (cancelled) {
    const std::optional<StudyRecord> s = store_.GetStudy(a->id);
    store_.FinishStudy(a->id, StudyState::kCancelled, "cancelled",
                       "cancelled after " + std::to_string(s ? s->samples_done : 0) + " of " +
                           std::to_string(a->expansion->size()) + " samples",
                       now);
  } else if (stopping) {
    store_.RequeueStudy(a->id);
  } else {
    if (a->tuning) StartComparisons(a->id);  // linked before the study shows as succeeded
    store_.FinishStudy(a->id, StudyState::kSucceeded, "", "", now);
  }
  if (options_.log) {
    if (const std::optional<StudyRecord> s = store_.GetStudy(a->id)) {
      std::fprintf(stderr, "nonholo: study %lld %s: %llu samples run here, %lld of %lld stored\n",
                   static_cast<long long>(a->id), ToString(s->state).c_str(),
                   static_cast<unsigned long long>(a->samples_run),
                   static_cast<long long>(s->samples_done), static_cast<long long>(s->samples));
    }
  }
  {
    // Only now: whoever waits for the study, or finds it no longer active, reads the state
    // just stored. A study resumed meanwhile stays pending and runs again.
    std::lock_guard lock(mutex_);
    active_.erase(a->id);
    again = a->reposted && !stopping_;
    if (!again) pending_.erase(a->id);
  }
  done_cv_.notify_all();
  if (again) Post(a->id);
}

std::shared_ptr<StudyService::Active> StudyService::Stop(std::int64_t id, bool Active::*why) {
  std::shared_ptr<Active> a;
  bool idle = false;
  {
    std::lock_guard lock(mutex_);
    if (auto it = active_.find(id); it != active_.end()) {
      a = it->second;
      (*a).*why = true;
      a->cancel = true;
      idle = a->in_flight == 0;
    } else if (pending_.erase(id) > 0) {
      cancelled_.insert(id);
    }
  }
  if (a && idle) Conclude(a);  // no batch in flight would conclude it
  return a;
}

CancelOutcome StudyService::Cancel(std::int64_t id, std::chrono::milliseconds wait) {
  if (StudyExecutor* executor = ExecutorOf(id)) {
    return executor->Cancel(id) ? CancelOutcome::kCancelled : CancelOutcome::kFinished;
  }
  if (const std::shared_ptr<Active> a = Stop(id, &Active::cancel_requested)) {
    std::unique_lock lock(mutex_);
    if (!done_cv_.wait_for(lock, wait, [&] { return !active_.contains(id); })) {
      return CancelOutcome::kPending;
    }
    lock.unlock();
    const std::optional<StudyRecord> s = store_.GetStudy(id);
    if (!s) return CancelOutcome::kNotFound;
    return s->state == StudyState::kCancelled ? CancelOutcome::kCancelled
                                              : CancelOutcome::kFinished;
  }
  if (store_.FinishStudy(id, StudyState::kCancelled, "cancelled", "cancelled before it started",
                         NowMs())) {
    done_cv_.notify_all();
    return CancelOutcome::kCancelled;
  }
  return store_.GetStudy(id) ? CancelOutcome::kFinished : CancelOutcome::kNotFound;
}

bool StudyService::Delete(std::int64_t id) {
  StudyExecutor* executor = ExecutorOf(id);
  if (executor) executor->Cancel(id);  // if it still runs
  if (Stop(id, &Active::deleting)) {
    std::unique_lock lock(mutex_);
    done_cv_.wait_for(lock, std::chrono::seconds(5), [&] { return !active_.contains(id); });
  }
  const bool deleted = store_.DeleteStudy(id);
  if (deleted && executor) executor->Forget(id);
  {
    std::lock_guard lock(report_mutex_);
    cache_.erase(id);
  }
  done_cv_.notify_all();
  return deleted;
}

WaitOutcome StudyService::Wait(std::int64_t id, std::chrono::milliseconds timeout) {
  if (ExecutorOf(id)) {
    // Run elsewhere: the store says when it ended.
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    std::unique_lock lock(mutex_);
    for (;;) {
      lock.unlock();
      const std::optional<StudyRecord> study = store_.GetStudy(id);
      lock.lock();
      if (!study || IsTerminal(study->state)) return WaitOutcome::kEnded;
      if (stopping_) return WaitOutcome::kStopping;
      if (std::chrono::steady_clock::now() >= deadline) return WaitOutcome::kTimedOut;
      done_cv_.wait_until(lock, std::min(deadline, std::chrono::steady_clock::now() +
                                                       std::chrono::milliseconds(200)));
    }
  }
  std::unique_lock lock(mutex_);
  done_cv_.wait_for(lock, timeout, [&] { return stopping_ || !pending_.contains(id); });
  if (!pending_.contains(id)) return WaitOutcome::kEnded;
  return stopping_ ? WaitOutcome::kStopping : WaitOutcome::kTimedOut;
}

}  // namespace nonholo
