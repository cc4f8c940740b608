#include "server/jobs/study_service.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include "engine/scenario/scenario_fields.h"
#include "server/json/scenario_json.h"
#include "server/json/study_json.h"

namespace nonholo {

/// A study a worker has taken: what its batches share.
struct StudyService::Active {
  std::int64_t id = 0;
  std::unique_ptr<const StudyExpansion> expansion;
  std::unique_ptr<const TuningProblem> tuning;  ///< design "optimize" only
  StudyShard shard;
  std::vector<bool> stored;       ///< per sample: its rows are stored
  std::uint64_t next = 0;         ///< samples below `next` are stored, claimed or not in the shard
  int in_flight = 0;              ///< batches running
  std::uint64_t samples_run = 0;  ///< samples run here (whole ones)
  std::atomic<bool> cancel{false};  ///< stops the simulations of its batches
  bool cancel_requested = false;
  bool deleting = false;
  bool concluding = false;  ///< Conclude() has begun; it stays in active_ until stored
  bool reposted = false;    ///< posted again (resumed) while concluding: Conclude posts it
  std::string error;        ///< why it failed; empty unless it did
};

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

namespace {

/// The median of `v` (reordered), NaN when empty.
double Median(std::vector<double>& v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return Quantile(v, 0.5);
}

/// The ECDF of `sorted` finite values out of `n` runs, thinned to at most kEcdfPoints points at
/// evenly spaced ranks (the first and the last value always among them).
Ecdf ThinEcdf(const std::vector<double>& sorted, std::size_t n) {
  Ecdf out;
  const std::size_t count = sorted.size();
  if (count == 0 || n == 0) return out;
  const std::size_t points = std::min(count, kEcdfPoints);
  for (std::size_t j = 0; j < points; ++j) {
    std::size_t i = points == 1 ? count - 1 : (j * (count - 1) + (points - 1) / 2) / (points - 1);
    // Of equal values, the last: the ECDF's value at x counts every run with that value.
    while (i + 1 < count && sorted[i + 1] == sorted[i]) ++i;
    if (!out.x.empty() && out.x.back() == sorted[i]) continue;
    out.x.push_back(sorted[i]);
    out.p.push_back(static_cast<double>(i + 1) / static_cast<double>(n));
  }
  return out;
}

/// Where |T| - Tbar changes sign between neighbouring grid points, interpolated linearly.
std::vector<std::array<double, 2>> TbarBoundary(const GridTable& grid,
                                                const std::vector<double>& t_norm, double tbar) {
  std::vector<std::array<double, 2>> points;
  const std::vector<double>& xs = grid.axes[0];
  const std::vector<double>& ys = grid.axes[1];
  const auto at = [&](std::size_t i, std::size_t j) { return t_norm[i * ys.size() + j] - tbar; };
  const auto cross = [&](double a, double b, double fa, double fb) {
    return a + (b - a) * fa / (fa - fb);
  };
  for (std::size_t i = 0; i < xs.size(); ++i) {
    for (std::size_t j = 0; j < ys.size(); ++j) {
      const double f = at(i, j);
      if (std::isnan(f)) continue;
      if (j + 1 < ys.size() && !std::isnan(at(i, j + 1)) && (f < 0) != (at(i, j + 1) < 0)) {
        points.push_back({xs[i], cross(ys[j], ys[j + 1], f, at(i, j + 1))});
      }
      if (i + 1 < xs.size() && !std::isnan(at(i + 1, j)) && (f < 0) != (at(i + 1, j) < 0)) {
        points.push_back({cross(xs[i], xs[i + 1], f, at(i + 1, j)), ys[j]});
      }
    }
  }
  std::sort(points.begin(), points.end());
  return points;
}

/// The controller whose |T| is compared with its Tbar: the first single-stage controller whose
/// Tbar the study does not vary.
std::optional<std::size_t> TbarController(const Study& study) {
  for (std::size_t c = 0; c < study.base.controllers.size(); ++c) {
    if (!std::holds_alternative<SingleStageConfig>(study.base.controllers[c].params)) continue;
    const std::string pointer = "/controllers/" + std::to_string(c) + "/Tbar";
    const bool varied = std::any_of(study.parameters.begin(), study.parameters.end(),
                                    [&](const Parameter& p) { return p.pointer == pointer; });
    if (!varied) return c;
  }
  return std::nullopt;
}

/// Whether pointer `a` equals `b` or one contains the other.
bool Overlaps(std::string_view a, std::string_view b) {
  if (a.size() > b.size()) std::swap(a, b);
  return b.starts_with(a) && (a.size() == b.size() || b[a.size()] == '/');
}

constexpr std::size_t kReportCache = 16;

/// Thins the convergence series of `t` to at most kConvergencePoints evaluations: of each run
/// of consecutive evaluations, those of the lowest and of the highest J (each in its order).
void ThinConvergence(TuningSeries& t) {
  const std::size_t n = t.objective.size();
  t.evaluations = n;
  if (n <= kConvergencePoints) return;
  const std::size_t runs = kConvergencePoints / 2;
  const std::size_t run = (n + runs - 1) / runs;
  std::vector<std::size_t> keep;
  for (std::size_t start = 0; start < n; start += run) {
    std::size_t lo = start, hi = start;
    for (std::size_t i = start; i < std::min(n, start + run); ++i) {
      if (t.objective[i] < t.objective[lo]) lo = i;
      if (t.objective[i] > t.objective[hi]) hi = i;
    }
    keep.push_back(std::min(lo, hi));
    if (hi != lo) keep.push_back(std::max(lo, hi));
  }
  const auto select = [&keep](auto& v) {
    std::remove_reference_t<decltype(v)> kept;
    for (std::size_t i : keep) kept.push_back(v[i]);
    v = std::move(kept);
  };
  select(t.evaluation);
  select(t.objective);
  select(t.best_so_far);
}

}  // namespace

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
      if (Overlaps(study.parameters[i].pointer, found[0].pointer)) {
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
  return "study-" + std::to_string(study.id) + "-" + std::to_string(study.created_ms) +
         "-sample-" + std::to_string(k);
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

std::shared_ptr<const StudyReport> StudyService::ComputeReport(Store& store,
                                                               const StudyRecord& record,
                                                               std::vector<std::size_t> metrics) {
  const StudyExpansion e = Expansion(record);
  if (metrics.empty()) {
    for (std::size_t m = 0; m < kSampleMetricCount; ++m) metrics.push_back(m);
  }
  StudyStatisticsBuilder builder(e, metrics);
  const std::size_t controllers = e.study().base.controllers.size();
  std::vector<std::vector<std::vector<double>>> values(
      controllers, std::vector<std::vector<double>>(metrics.size()));
  std::vector<std::size_t> ran(controllers, 0);
  const bool grid2 = e.grid_parameters().size() == 2;
  const std::optional<std::size_t> tbar_controller =
      grid2 ? TbarController(e.study()) : std::nullopt;
  std::vector<std::vector<double>> t_norms(tbar_controller ? e.grid_points() : 0);

  auto report = std::make_shared<StudyReport>();
  const bool optimize = e.study().design.type == "optimize";
  // Design sobol_indices: [c][m][k] each run's value (NaN: failed or not run), 8 bytes a run.
  const bool indices = e.study().design.type == "sobol_indices";
  std::vector<std::vector<std::vector<double>>> by_sample(
      indices ? controllers : 0,
      std::vector<std::vector<double>>(metrics.size(), std::vector<double>(e.size(), NAN)));
  if (optimize) {
    Scenario probe = e.study().base;
    for (std::size_t c = 0; c < controllers; ++c) {
      TuningSeries& t = report->tuning.emplace_back();
      t.parameters = TunedParameters(e.study(), c);
      for (std::size_t i : t.parameters) {
        t.start_gains.push_back(GetNumericField(probe, e.study().parameters[i].pointer));
      }
    }
  }
  const auto add_evaluation = [&](const SampleRow& row) {
    TuningSeries& t = report->tuning[row.controller];
    const double j = row.objective.value_or(HUGE_VAL);
    t.evaluation.push_back(row.sample);
    t.objective.push_back(j);
    if (j < t.best_objective || t.best_gains.empty()) {
      if (j < t.best_objective) t.best_objective = j;
      t.best_evaluation = row.sample;
      t.best_gains.clear();
      for (std::size_t i : t.parameters) t.best_gains.push_back(row.values.at(i));
    }
    t.best_so_far.push_back(t.best_objective);
  };
  std::vector<SampleRow> group;
  const auto flush = [&] {
    if (group.empty()) return;
    const Sample sample = e.Expand(group.front().sample);
    for (SampleRow& row : group) {
      if (optimize) add_evaluation(row);
      row.numbers = sample.numbers;
      ++ran[row.controller];
      if (row.status == RunStatus::kSucceeded) {
        for (std::size_t i = 0; i < metrics.size(); ++i) {
          const double v = row.metrics[metrics[i]];
          if (std::isfinite(v)) values[row.controller][i].push_back(v);
          if (indices) by_sample[row.controller][i][row.sample] = v;
        }
      }
      if (tbar_controller && row.controller == *tbar_controller) {
        t_norms[sample.grid_point].push_back(row.t_norm);
      }
    }
    builder.Add(group);
    ++report->samples_done;
    group.clear();
  };
  StudyRowQuery query;
  query.study_id = record.id;
  store.ForEachStudyRow(query, [&](const SampleRow& row) {
    if (row.sample >= e.size() || row.controller >= controllers) return true;  // not this study's
    if (!group.empty() && group.front().sample != row.sample) flush();
    group.push_back(row);
    return true;
  });
  flush();
  for (TuningSeries& t : report->tuning) ThinConvergence(t);
  report->statistics = builder.Finish();
  for (const std::vector<std::vector<double>>& per_metric : by_sample) {
    std::vector<std::optional<SobolIndices>>& out = report->sobol.emplace_back();
    for (const std::vector<double>& v : per_metric) out.push_back(StudySobolIndices(e, v));
  }
  report->ecdf.resize(controllers);
  for (std::size_t c = 0; c < controllers; ++c) {
    for (std::vector<double>& v : values[c]) {
      std::sort(v.begin(), v.end());
      report->ecdf[c].push_back(ThinEcdf(v, ran[c]));
      std::vector<double>().swap(v);
    }
  }
  if (tbar_controller && report->statistics.grid) {
    std::vector<double> medians;
    for (std::vector<double>& t : t_norms) medians.push_back(Median(t));
    const double tbar =
        std::get<SingleStageConfig>(e.study().base.controllers[*tbar_controller].params).Tbar;
    report->tbar_boundary = TbarBoundary(*report->statistics.grid, medians, tbar);
  }
  return report;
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

void StudyService::RunTuningBatch(const std::shared_ptr<Active>& a) {
  const std::int64_t id = a->id;
  std::uint64_t done = 0;  // the evaluations stored of each controller (whole samples)
  {
    std::unique_lock lock(mutex_);
    if (a->in_flight > 0) return;  // the batch running queues the next one
    const bool stop = stopping_ || a->cancel_requested || !a->error.empty();
    while (done < a->stored.size() && a->stored[done]) ++done;
    if (stop || done == a->stored.size()) {
      lock.unlock();
      Conclude(a);
      return;
    }
    ++a->in_flight;
  }
  const Study& study = a->expansion->study();
  const std::size_t controllers = study.base.controllers.size();
  std::vector<std::vector<double>> known(controllers);
  StudyRowQuery query;
  query.study_id = id;
  store_.ForEachStudyRow(query, [&](const SampleRow& row) {
    if (row.sample < done && row.controller < controllers) {
      known[row.controller].push_back(row.objective.value_or(HUGE_VAL));
    }
    return true;
  });

  RunOptions options;
  options.cancel = &a->cancel;
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::vector<SampleRow>> fresh(controllers);
  std::string failure;
  std::uint64_t count = options_.batch_samples;  // new evaluations of every controller
  try {
    for (std::size_t c = 0; c < controllers; ++c) {
      if (known[c].size() != done) {
        throw std::runtime_error("controller " + std::to_string(c) + " has " +
                                 std::to_string(known[c].size()) + " stored evaluations of " +
                                 std::to_string(done));
      }
      Tune(study, c, known[c], count, [&](std::uint64_t e, std::span<const double> gains) {
        if (c == 0 && !fresh[0].empty() &&
            std::chrono::steady_clock::now() - start >= options_.batch_time) {
          return std::optional<double>();
        }
        SampleRow row = a->tuning->Evaluate(c, e, gains, options);
        if (row.status == RunStatus::kCancelled) return std::optional<double>();
        fresh[c].push_back(std::move(row));
        return fresh[c].back().objective;
      });
      if (c == 0) count = fresh[0].size();
    }
  } catch (const std::exception& e) {
    failure = "the tuning could not run: " + std::string(e.what());
  }
  std::size_t whole = fresh[0].size();
  for (const auto& f : fresh) whole = std::min(whole, f.size());
  std::vector<SampleRow> rows;
  for (std::size_t k = 0; k < whole; ++k) {
    for (std::size_t c = 0; c < controllers; ++c) rows.push_back(std::move(fresh[c][k]));
  }
  const bool found = failure.empty() ? StoreRows(id, rows, &failure) : true;
  bool conclude = false;
  {
    std::lock_guard lock(mutex_);
    a->samples_run += whole;
    if (failure.empty()) {
      for (const SampleRow& row : rows) a->stored[row.sample] = true;
    } else if (a->error.empty()) {
      a->error = failure;
    }
    if (!found) a->deleting = true;
    --a->in_flight;
    conclude = stopping_ || a->cancel_requested || a->deleting || !a->error.empty() ||
               done + whole >= a->stored.size();
  }
  if (conclude) {
    Conclude(a);
  } else {
    Post(id);  // the next batch, behind what was queued meanwhile
  }
}

Scenario StudyService::TunedScenario(const Study& study, const StudyReport& report) {
  Scenario tuned = study.base;
  tuned.name = study.name + " (tuned)";
  for (const TuningSeries& t : report.tuning) {
    for (std::size_t i = 0; i < t.best_gains.size(); ++i) {
      SetNumericField(tuned, study.parameters[t.parameters[i]].pointer, t.best_gains[i]);
    }
  }
  return tuned;
}

void StudyService::StartComparisons(std::int64_t id) {
  const std::optional<StudyRecord> record = store_.GetStudy(id);
  if (!record) return;
  try {
    const Study study = StoredStudy(*record);
    const Scenario tuned = TunedScenario(study, *ComputeReport(store_, *record));
    std::optional<std::int64_t> job;
    const SubmitOutcome submitted = runs_.Submit(tuned, "tuning-" + std::to_string(id));
    if (submitted.kind == SubmitOutcome::Kind::kAccepted ||
        submitted.kind == SubmitOutcome::Kind::kReplayed) {
      job = submitted.job_id;
    }
    std::optional<std::int64_t> validation;
    Study held_out = InnerStudy(study, true);
    if (!held_out.parameters.empty()) {
      held_out.base = tuned;
      held_out.description = "The tuned controllers of study " + std::to_string(id) +
                             " on plants the tuning never saw.";
      if (ValidateStudy(held_out, limits()).empty()) {
        const StudySubmitOutcome out = Submit(held_out);
        if (out.kind == StudySubmitOutcome::Kind::kAccepted) validation = out.study_id;
      }
    }
    store_.LinkStudyComparisons(id, job, validation);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nonholo: the comparisons of study %lld could not start: %s\n",
                 static_cast<long long>(id), e.what());
  }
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

std::shared_ptr<const StudyReport> StudyService::Report(const StudyRecord& study) {
  std::lock_guard lock(report_mutex_);
  const auto now = std::chrono::steady_clock::now();
  if (auto it = cache_.find(study.id); it != cache_.end()) {
    const Cached& c = it->second;
    if (c.report->samples_done == study.samples_done ||
        (!IsTerminal(study.state) && now - c.computed < options_.statistics_refresh)) {
      return c.report;
    }
  }
  std::shared_ptr<const StudyReport> report = ComputeReport(store_, study);
  if (cache_.size() >= kReportCache && !cache_.contains(study.id)) {
    cache_.erase(std::min_element(cache_.begin(), cache_.end(), [](const auto& a, const auto& b) {
      return a.second.computed < b.second.computed;
    }));
  }
  cache_[study.id] = {report, now};
  return report;
}

}  // namespace nonholo
